"""How much room a troupe kept on its stage: the measures behind the whole-lion clearance
tests and ``docs/stages.md``.

Pure numpy, batched over frames and dancers. Shapes and units: ``pelvis (F, D, 2)`` every
dancer's pelvis on the floor ``(x, z)`` for ``F`` frames, metres (dancers ``2k`` and
``2k + 1`` are lion ``k``); ``room(points (P, 2)) -> (P,)`` the free room at floor points
(``Stage.clearance``: the distance to the nearest obstacle or the stage edge, negative
inside one).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Points measured along the cloth between a lion's two dancers, both pelvises included.
SPINE_SAMPLES = 9


def pelvis_room(pelvis: Array, room: Callable[[Array], Array]) -> Array:
    """``(F, D)``: the free room round every dancer's pelvis on every frame, metres."""
    f, d, _ = pelvis.shape
    return room(pelvis.reshape(-1, 2)).reshape(f, d)


def spine_room(pelvis: Array, room: Callable[[Array], Array]) -> Array:
    """``(F, L)``: the least free room along the line from each lion's head dancer's pelvis
    to its tail dancer's (the cloth between them), on every frame, metres."""
    s = np.linspace(0.0, 1.0, SPINE_SAMPLES)[None, None, :, None]
    head, tail = pelvis[:, 0::2, None, :], pelvis[:, 1::2, None, :]
    line = head + s * (tail - head)  # (F, L, S, 2)
    f, lions, samples, _ = line.shape
    out: Array = room(line.reshape(-1, 2)).reshape(f, lions, samples).min(axis=2)
    return out


def lion_gaps(pelvis: Array) -> Array:
    """``(F, D)``: every dancer's distance to the nearest dancer of another lion on every
    frame, metres (``inf`` with one lion)."""
    d = pelvis.shape[1]
    gap = np.linalg.norm(pelvis[:, :, None, :] - pelvis[:, None, :, :], axis=-1)  # (F, D, D)
    lion = np.arange(d) // 2
    gap[:, lion[:, None] == lion[None, :]] = np.inf
    out: Array = gap.min(axis=2)
    return out
