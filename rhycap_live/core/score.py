"""How musical a dance is: the measures of ``rhycap-live score`` (definitions in ``docs/score.md``).

Pure numpy, batched over frames, dancers and joints; no I/O, no clock. Shapes and units:

- ``times (F,)`` frame times, seconds; ``joints (F, D, J, 3)`` every dancer's joint positions,
  metres, y up (the trace's frame lines).
- speeds ``(F - 1,)``: the dancers' mean joint speed over each pair of consecutive frames,
  m/s, placed at the pair's midpoint time ``(F - 1,)`` seconds.
- music beats ``(M,)`` and motion beats ``(B,)``: times, seconds.
- ``ankles (F, D, 2, 3)``: the left and right ankle of every dancer, metres.

The measures:

- **beat alignment** (Bailando's BAS): for each music beat the distance ``d`` to the nearest
  motion beat, scored ``mean(exp(-d^2 / (2 sigma^2)))`` with ``sigma = 50 ms``. Motion beats
  are the local minima of the mean joint speed (:func:`motion_beats`).
- **accents on the grid**: the share of actions whose key accent (a stance's landing, where
  ``core.posers.landing_index`` says the foot comes down on its place; a gesture's apex:
  :func:`accent_times`) lies within 10 ms of a sixteenth line.
- **foot skating** (as EDGE measures it): the horizontal speed of an ankle while it is
  planted (within ``PLANT_TOLERANCE_M`` of its lowest height, on both frames of a pair).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import NDArray

from .action_graph import GESTURE_GRAPH, STANCE_GRAPH, ActionGraph
from .posers import landing_index
from .rhythm import key_times

Array = NDArray[np.float64]

#: Bailando's beat-alignment width: sigma of the Gaussian on a beat's distance, seconds.
BEAT_SIGMA_S = 0.05
#: An action's key accent counts as on the grid within this of a sixteenth line, seconds.
GRID_TOLERANCE_S = 0.010
#: An ankle is planted while it is at most this far above its lowest height, metres.
PLANT_TOLERANCE_M = 0.01


# ---------------------------------------------------------------- beat alignment


def joint_velocities(times: Array, joints: Array) -> tuple[Array, Array]:
    """Every joint's velocity over each pair of consecutive frames, and when.

    ``times (F,)`` seconds, ``joints (F, D, J, 3)`` metres. Returns ``velocities (F - 1, D,
    J, 3)`` m/s, ``(x[k + 1] - x[k]) / (t[k + 1] - t[k])`` (forward differences: no
    smoothing), and ``midpoints (F - 1,)`` seconds, the time each belongs to, ``(t[k] +
    t[k + 1]) / 2``.
    """
    t = np.asarray(times, dtype=np.float64)
    x = np.asarray(joints, dtype=np.float64)
    if t.ndim != 1 or x.ndim != 4 or x.shape[0] != t.shape[0] or x.shape[-1] != 3:
        raise ValueError(f"expected times (F,) and joints (F, D, J, 3), got {t.shape}, {x.shape}")
    dt = np.diff(t)
    if np.any(dt <= 0.0):
        raise ValueError("frame times must increase")
    velocities: Array = np.diff(x, axis=0) / dt[:, None, None, None]
    return velocities, 0.5 * (t[1:] + t[:-1])


def segment_speeds(times: Array, joints: Array) -> tuple[Array, Array]:
    """The mean joint speed over each pair of consecutive frames, and when.

    ``times (F,)`` seconds, ``joints (F, D, J, 3)`` metres. Returns ``speeds (F - 1,)`` m/s,
    the mean over all ``D`` dancers and ``J`` joints of ``|x[k + 1] - x[k]| / (t[k + 1] -
    t[k])`` (:func:`joint_velocities`), and ``midpoints (F - 1,)`` seconds.
    """
    velocities, at = joint_velocities(times, joints)
    step = np.linalg.norm(velocities, axis=-1)  # (F - 1, D, J)
    speeds: Array = step.reshape(step.shape[0], -1).mean(axis=1)
    return speeds, at


def motion_beats(speeds: Array, at: Array) -> Array:
    """Times ``(B,)`` of the local minima of ``speeds (S,)`` (sampled at ``at (S,)`` s).

    A sample is a minimum when it is below one neighbour and not above the other: a single
    lowest sample gives one beat, a flat bottom (a held pose, equal speeds) a beat where the
    motion comes to rest and one where it starts again. Beyond the first and the last sample
    the speed counts as infinite: a run that starts from rest has a beat where it starts
    moving, one that ends at rest where it stops.
    """
    s = np.asarray(speeds, dtype=np.float64)
    if s.shape[0] < 2:
        return np.zeros(0)
    padded = np.concatenate(([np.inf], s, [np.inf]))
    mid, before, after = padded[1:-1], padded[:-2], padded[2:]
    stops = (mid < before) & (mid <= after)
    starts = (mid <= before) & (mid < after)
    out: Array = np.asarray(at, dtype=np.float64)[stops | starts]
    return out


def nearest_distances(targets: Array, candidates: Array) -> Array:
    """For each of ``targets (M,)`` the distance to the nearest of ``candidates (B,)``
    (seconds; ``inf`` when there are no candidates)."""
    q = np.asarray(targets, dtype=np.float64)
    c = np.sort(np.asarray(candidates, dtype=np.float64))
    if c.size == 0:
        return np.full(q.shape, np.inf)
    right = np.clip(np.searchsorted(c, q), 0, c.size - 1)
    left = np.clip(right - 1, 0, c.size - 1)
    out: Array = np.minimum(np.abs(q - c[left]), np.abs(q - c[right]))
    return out


def beat_alignment(music: Array, motion: Array, sigma: float = BEAT_SIGMA_S) -> float:
    """Bailando's beat-alignment score of motion beats ``motion (B,)`` against music beats
    ``music (M,)`` (seconds): ``mean over music beats of exp(-d^2 / (2 sigma^2))``, ``d`` the
    distance from the music beat to the nearest motion beat. 1 when every music beat has a
    motion beat on it; NaN without music beats; 0 without motion beats."""
    m = np.asarray(music, dtype=np.float64)
    if m.size == 0:
        return math.nan
    d = nearest_distances(m, motion)
    return float(np.mean(np.exp(-(d * d) / (2.0 * sigma * sigma))))


def chance_alignment(rate: float, sigma: float = BEAT_SIGMA_S) -> float:
    """The beat alignment that motion beats at random (a Poisson process of ``rate`` beats
    a second, independent of the music) score on average: with the nearest distance ``d``
    distributed as ``P(d > x) = exp(-2 rate x)``, ``E[exp(-d^2 / 2 sigma^2)] = 2 rate sigma
    sqrt(pi / 2) exp(2 rate^2 sigma^2) erfc(sqrt(2) rate sigma)``. Dense motion beats score
    high by chance alone; a dance is aligned by as much as it scores above this."""
    if rate <= 0.0:
        return 0.0
    a = math.sqrt(2.0) * rate * sigma
    # exp(a^2) erfc(a), computed without overflow for large a
    scaled = math.exp(a * a) * math.erfc(a) if a < 20.0 else 1.0 / (a * math.sqrt(math.pi))
    return 2.0 * rate * sigma * math.sqrt(math.pi / 2.0) * scaled


# ---------------------------------------------------------------- accents on the grid


@dataclass(frozen=True)
class ActionShape:
    """An action's key poses as the graphs compose it: each poser's phase, and which key
    pose is its accent (index into the key times, 0 being the start pose)."""

    phases: tuple[str, ...]
    accent: int


@cache
def _shapes(graph: ActionGraph) -> dict[tuple[str, ...], ActionShape]:
    """Every poser sequence ``graph`` composes (all pairs of forms) and its shape."""
    out: dict[tuple[str, ...], ActionShape] = {}
    for a in range(1, 6):
        for b in range(1, 6):
            path = graph.compose(a, b)
            phases = tuple(n.phase for n in path)
            if graph is STANCE_GRAPH:
                accent = 1 + landing_index(path)  # where the poser sets the free foot down
            else:  # a gesture's apex: the first key pose of its action phase
                accent = 1 + phases.index("action")
            shape = ActionShape(phases, accent)
            posers = tuple(n.poser for n in path)
            if out.setdefault(posers, shape) != shape:
                raise ValueError(f"{graph.name}: {posers} composes with two shapes")
    return out


def action_shape(kind: str, posers: Sequence[str]) -> ActionShape | None:
    """The shape of a ``stance`` or ``gesture`` action with ``posers`` (a trace's action
    line), or None when the graphs compose no such action."""
    graph = STANCE_GRAPH if kind == "stance" else GESTURE_GRAPH if kind == "gesture" else None
    return None if graph is None else _shapes(graph).get(tuple(posers))


def accent_times(shape: ActionShape, t_start: Array, t_end: Array, timing: Array) -> Array:
    """Key-accent times ``(M,)`` seconds of ``M`` actions of one ``shape``: the key time of
    its accent pose as ``core.rhythm.key_times`` places it (anticipation posers share the
    time up to the split, the others the rest), for actions ``t_start (M,)`` to ``t_end
    (M,)`` with ``timing (M,)``."""
    start = np.asarray(t_start, dtype=np.float64)
    length = np.asarray(t_end, dtype=np.float64) - start
    keys = key_times(shape.phases, 0.0, length, np.asarray(timing, dtype=np.float64))
    out: Array = start + keys[..., shape.accent]
    return out


def grid_distances(times: Array, sixteenth: Array, anchors: Array) -> Array:
    """Distance ``(A,)`` seconds from each of ``times (A,)`` to the nearest sixteenth line of
    its grid: lines every ``sixteenth (A,)`` seconds through the latest of ``anchors (G,)``
    (times known to be on the grid: a play's start, a hit's grid line) at or before it, or
    through the first anchor when none is."""
    t = np.asarray(times, dtype=np.float64)
    step = np.asarray(sixteenth, dtype=np.float64)
    a = np.sort(np.asarray(anchors, dtype=np.float64))
    if a.size == 0:
        raise ValueError("no grid anchors")
    base = a[np.clip(np.searchsorted(a, t, side="right") - 1, 0, a.size - 1)]
    r = (t - base) / step
    out: Array = np.abs(r - np.round(r)) * step
    return out


# ---------------------------------------------------------------- foot skating


@dataclass(frozen=True)
class FootSkate:
    """Foot skating of a run.

    Attributes:
        mean_speed: mean horizontal ankle speed over the planted frame pairs, m/s (NaN when
            no foot is ever planted).
        max_speed: the largest of them, m/s.
        planted_share: the share of (frame pair, dancer, foot) in which the foot is planted.
    """

    mean_speed: float
    max_speed: float
    planted_share: float


def foot_skate(times: Array, ankles: Array, tolerance: float = PLANT_TOLERANCE_M) -> FootSkate:
    """Foot skating of ``ankles (F, D, 2, 3)`` metres at ``times (F,)`` seconds.

    An ankle is planted in a frame when its height is at most ``tolerance`` above its own
    lowest height in the run (per dancer and foot); a pair of consecutive frames in which it
    is planted in both gives a horizontal (x-z) speed, displacement over the frame time.
    """
    t = np.asarray(times, dtype=np.float64)
    x = np.asarray(ankles, dtype=np.float64)
    if x.ndim != 4 or x.shape[0] != t.shape[0] or x.shape[2:] != (2, 3):
        raise ValueError(f"expected ankles (F, D, 2, 3) at times (F,), got {x.shape}, {t.shape}")
    if t.shape[0] < 2:
        return FootSkate(math.nan, math.nan, 0.0)
    height = x[..., 1]
    planted = height <= height.min(axis=0) + tolerance  # (F, D, 2)
    pairs = planted[1:] & planted[:-1]  # (F - 1, D, 2)
    dt = np.diff(t)[:, None, None]
    speed = np.linalg.norm(np.diff(x[..., [0, 2]], axis=0), axis=-1) / dt
    on = speed[pairs]
    if on.size == 0:
        return FootSkate(math.nan, math.nan, 0.0)
    return FootSkate(float(on.mean()), float(on.max()), float(pairs.mean()))
