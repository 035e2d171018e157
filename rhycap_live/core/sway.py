"""Keeping a step's sway off the obstacles.

The navigator checks where a step ends: both dancers' pelvises there keep the planner's
radius (``Body.clearance``) from every obstacle and the stage edge. Between its start and
its end a stance step's key poses move the pelvis off that straight line: the anticipation
draws it back, the weight shifts onto the stance leg, a bow stance lunges (up to 0.3 m on
the bundled plays). Beside an obstacle that sway would carry the dancer, and the costume
over him, into it. A dancer standing by a wall makes the same step with less sway: so
here a key pose whose pelvis comes nearer an obstacle than ``need`` has its pelvis drawn
back towards the step's line, just as far as it must, and the feet are left where the
step puts them (a planted foot never moves).

Units: metres on the floor ``(x, z)``. Shapes: ``M`` dancers, ``K`` key poses.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Halvings of the search for how much of a key's sway is kept (2^-12 of a 0.3 m sway:
#: well under a millimetre).
SEARCH_STEPS = 12


def on_line(points: Array, start: Array, end: Array) -> Array:
    """The point of the segment ``start (M, 2)`` -> ``end (M, 2)`` nearest each of
    ``points (M, K, 2)``: ``(M, K, 2)``."""
    ab = (end - start)[:, None, :]
    denom = np.maximum(np.sum(ab * ab, axis=-1), 1e-18)
    t = np.clip(np.sum((points - start[:, None, :]) * ab, axis=-1) / denom, 0.0, 1.0)
    out: Array = start[:, None, :] + t[..., None] * ab
    return out


def pull_in(
    pelvis: Array,
    start: Array,
    end: Array,
    clearance: Callable[[Array], Array],
    need: float,
) -> Array:
    """The key poses' pelvises ``pelvis (M, K, 2)`` of steps from ``start (M, 2)`` to
    ``end (M, 2)``, each kept ``need`` metres from the obstacles: a pelvis nearer than that
    is moved towards its nearest point of the step's line, keeping the largest share of its
    sway that keeps ``need`` (none, when the line itself is nearer: the pelvis is then on
    the line). ``clearance(points (P, 2)) -> (P,)`` is the free room at points (the stage's
    distance to its obstacles and edge). Pure: the same keys give the same answer; where
    every pelvis keeps ``need`` already, ``pelvis`` itself is returned (not a copy), so a
    caller can tell nothing moved by identity."""
    shape = pelvis.shape
    flat = pelvis.reshape(-1, 2)
    room = clearance(flat)
    close = np.flatnonzero(room < need)
    if close.size == 0:
        return pelvis
    line = on_line(pelvis, start, end).reshape(-1, 2)[close]
    sway = flat[close] - line
    lo = np.zeros(close.size)  # a share of the sway that keeps need (or the line's)
    hi = np.ones(close.size)  # one that does not
    for _ in range(SEARCH_STEPS):
        mid = 0.5 * (lo + hi)
        ok = clearance(line + mid[:, None] * sway) >= need
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    out = flat.copy()
    out[close] = line + lo[:, None] * sway
    return out.reshape(shape)
