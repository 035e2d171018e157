"""The two behaviours of the paper: the head dancer leads, the tail dancer follows.

Both turn a stance action of a batch of ``M`` dancers into a ``posers.StepContext``: where the
free foot lands, where the pelvis settles, which way the dancer faces.

Shapes: ``pose (M, LOWER)`` the dancers' lower-body key pose at the start of the action;
``(M, 2)`` horizontal points ``(x, z)`` in metres; ``(M,)`` yaws in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import keypose as kp
from .body import INDEX, Body
from .forms import STANCES, lerp
from .posers import StepContext
from .rotations import yaw_of

Array = NDArray[np.float64]


_RANGED = ("width", "stride", "bias", "pelvis_height", "free_turnout")
_FIXED = ("free_heel", "body_turn")


def _stance_table() -> tuple[Array, Array, Array]:
    """Each stance's ranged values, moderate ``(F, 5)`` and extreme minus moderate, and its
    fixed values ``(F, 2)``, by form number (NaN rows: no such form)."""
    size = max(STANCES) + 1
    lo, span, fixed = (
        np.full((size, 5), np.nan),
        np.full((size, 5), np.nan),
        np.full((size, 2), np.nan),
    )
    for number, stance in STANCES.items():
        for j, name in enumerate(_RANGED):
            moderate, extreme = getattr(stance, name)
            lo[number, j], span[number, j] = moderate, extreme - moderate
        fixed[number] = [getattr(stance, name) for name in _FIXED]
    return lo, span, fixed


#: ``_stance_table()``, made once: the arithmetic of ``forms.lerp``, looked up by form.
_LO, _SPAN, _FIXED_VALUES = _stance_table()


def _form_values(forms: NDArray[np.int_], e: Array) -> dict[str, Array]:
    """Per-dancer values of each destination stance ``forms (M,)`` at exaggeration ``e``
    (one table look-up for the batch, the same values as ``forms.lerp``)."""
    ranged = _LO[forms] + _SPAN[forms] * e[:, None]
    fixed = _FIXED_VALUES[forms]
    out = {name: ranged[:, j] for j, name in enumerate(_RANGED)}
    out.update({name: fixed[:, j] for j, name in enumerate(_FIXED)})
    return out


def _foot_xz(pose: Array, feet: NDArray[np.int_]) -> Array:
    """Horizontal positions ``(M, 2)`` of each row's foot ``feet (M,)``."""
    cols = np.asarray(kp.FOOT_BASE)[feet][:, None] + [kp.FOOT_X, kp.FOOT_Z]
    out: Array = pose[np.arange(pose.shape[0])[:, None], cols]
    return out


#: The tail's step may be this much longer than the destination stance's own step.
STEP_SLACK = 1.25
#: The farthest the tail's pelvis settles from its planted foot, horizontally, metres.
MAX_LEAN = 0.62
#: The tail's free foot lands at least this far from its stance foot, metres.
MIN_STEP = 0.12


def _limit_step(step: Array, values: dict[str, Array]) -> Array:
    """Steps ``(M, 2)`` with their length limited to ``[MIN_STEP, STEP_SLACK * own step]``."""
    length = np.linalg.norm(step, axis=1)
    longest = STEP_SLACK * np.hypot(values["width"], values["stride"])
    limited = np.clip(length, MIN_STEP, longest)
    scale = np.where(length > 1e-9, limited / np.where(length > 1e-9, length, 1.0), 1.0)
    out: Array = step * scale[:, None]
    return out


def advances(form: int, e: Array) -> Array:
    """How far (metres) a full step of stance ``form`` moves the pelvis once the lion walks
    (by one stride, alternating legs): ``(M,)`` for exaggerations ``e (M,)``."""
    return lerp(STANCES[form].stride, e)


def _context(
    body: Body,
    pose: Array,
    free: NDArray[np.int_],
    e: Array,
    facing: Array,
    free_xz: Array,
    pelvis_xz: Array,
    values: dict[str, Array],
    height_offset: Array,
    pelvis_pitch: Array,
) -> StepContext:
    sign = kp.SIDE_SIGN[free]
    heel = values["free_heel"]
    # Toes down on a raised heel so the toe tip stays on the floor (cat stance).
    toe = body.toe
    pitch = np.where(heel > 0, np.arcsin(np.clip(heel / np.hypot(toe[1], toe[2]), 0, 1)), 0.0)
    hips = np.stack([body.offsets[INDEX["l_hip"]], body.offsets[INDEX["r_hip"]]])
    leg = body.segment(INDEX["l_knee"]) + body.segment(INDEX["l_ankle"])
    return StepContext(
        free=free,
        e=e,
        facing=facing,
        free_target=np.stack([free_xz[:, 0], body.ankle_height + heel, free_xz[:, 1]], axis=1),
        free_yaw=facing + sign * values["free_turnout"],
        free_pitch=pitch,
        pelvis_target=pelvis_xz,
        pelvis_height=values["pelvis_height"] + height_offset,
        pelvis_yaw=facing - sign * values["body_turn"],
        pelvis_pitch=pelvis_pitch,
        hip_offsets=hips,
        leg_reach=leg,
        ankle_height=body.ankle_height,
    )


def lead(
    body: Body,
    pose: Array,
    stance_leg: NDArray[np.int_],
    forms: NDArray[np.int_],
    e: Array,
    facing: Array,
    height_offset: Array,
    pelvis_pitch: Array,
    stride_scale: Array | None = None,
) -> StepContext:
    """Leading: the head dancer steps along its facing vector.

    The free foot lands ``width`` to its own side and ``stride`` ahead of the planted stance
    foot, measured in the frame of the facing; the pelvis settles at ``bias`` of the way from
    the stance foot to it. Stepping twice on the same stance leg steps in place.

    Args:
        stance_leg: ``(M,)`` index of the planted foot (kp.LEFT / kp.RIGHT).
        forms: ``(M,)`` destination stance numbers.
        facing: ``(M,)`` the facing yaw to step along.
        height_offset, pelvis_pitch: ``(M,)`` the role's posture (see ``core.director``).
        stride_scale: ``(M,)`` fraction of the stance's stride to take (1 by default; 0 steps
            on the spot, for turning or arriving).
    """
    free = 1 - stance_leg
    values = _form_values(forms, e)
    stance_xz = _foot_xz(pose, stance_leg)
    lateral = (kp.SIDE_SIGN[free] * values["width"])[:, None] * kp.left_xz(facing)
    scale = np.ones(pose.shape[0]) if stride_scale is None else stride_scale
    free_xz = stance_xz + lateral + (values["stride"] * scale)[:, None] * kp.forward_xz(facing)
    pelvis_xz = stance_xz + values["bias"][:, None] * (free_xz - stance_xz)
    # On the spot (marking time, turning, arrived) the pelvis stays where it is and the free
    # foot lands half the stance's width to its own side of it, so the lion does not drift.
    spot = scale <= 0.0
    if np.any(spot):
        here = pose[:, [0, 2]]
        half = (0.5 * kp.SIDE_SIGN[free] * np.abs(values["width"]))[:, None] * kp.left_xz(facing)
        free_xz = np.where(spot[:, None], here + half, free_xz)
        pelvis_xz = np.where(spot[:, None], here, pelvis_xz)
    return _context(
        body, pose, free, e, facing, free_xz, pelvis_xz, values, height_offset, pelvis_pitch
    )


def follow_pelvis(pose: Array, leader_pelvis: Array, distance: float) -> Array:
    """Steps 1 and 2 of following: the tail's new pelvis ``(M, 2)``, ``distance`` behind
    ``leader_pelvis (M, 2)`` on the line from the tail's pelvis to it."""
    direction = leader_pelvis - pose[:, [0, 2]]
    norm = np.linalg.norm(direction, axis=1, keepdims=True)
    current = kp.forward_xz(pose[:, kp.FACING])
    unit = np.where(norm > 1e-9, direction / np.where(norm > 1e-9, norm, 1.0), current)
    out: Array = leader_pelvis - distance * unit
    return out


def follow(
    body: Body,
    pose: Array,
    stance_leg: NDArray[np.int_],
    forms: NDArray[np.int_],
    e: Array,
    leader_pelvis: Array,
    distance: float,
    height_offset: Array,
    pelvis_pitch: Array,
    pelvis_xz: Array | None = None,
) -> StepContext:
    """Following (the paper's three steps) for the tail dancer.

    1. face the leader's new pelvis: ``F = P'_H - P_T``;
    2. put the pelvis ``distance`` (L) behind it: ``P'_T = P'_H - L F / |F|``;
    3. put the free foot where the pelvis is midway: ``P_free = P_stance + 2 (P'_T - P_stance)``.

    The reflection in step 3 has no memory of how far apart the feet already are: when the
    leader's pelvis moves farther than the tail's feet are spread (a long bow-and-arrow
    stride after a square horse stance), the formula asks for a split that alternates
    between too long and nothing. So the step is limited, along the same direction, to
    ``STEP_SLACK`` times the destination stance's own step length (and to at least
    ``MIN_STEP``); within that, the free foot is exactly where the paper puts it.

    Args:
        leader_pelvis: ``(M, 2)`` the head dancer's new pelvis ``(x, z)``.
        distance: L in metres.
        pelvis_xz: ``(M, 2)`` where the pelvis must go instead of step 2's point (the
            director passes a point of the head's trail where step 2 would hit an
            obstacle); the tail still faces the leader's pelvis from there.
    """
    free = 1 - stance_leg
    values = _form_values(forms, e)
    if pelvis_xz is None:
        pelvis_xz = follow_pelvis(pose, leader_pelvis, distance)
    # P'_H - P'_T is parallel to the paper's F = P'_H - P_T when P'_T comes from step 2.
    toward = leader_pelvis - pelvis_xz
    norm = np.linalg.norm(toward, axis=1, keepdims=True)
    current = kp.forward_xz(pose[:, kp.FACING])
    unit = np.where(norm > 1e-9, toward / np.where(norm > 1e-9, norm, 1.0), current)
    stance_xz = _foot_xz(pose, stance_leg)
    # The pelvis cannot go farther from the planted foot than the leg reaches; the tail
    # lags a little and catches up at the next step.
    lean = pelvis_xz - stance_xz
    far = np.linalg.norm(lean, axis=1)
    scale = np.minimum(1.0, MAX_LEAN / np.maximum(far, 1e-9))
    pelvis_xz = stance_xz + lean * scale[:, None]
    free_xz = stance_xz + _limit_step(2.0 * (pelvis_xz - stance_xz), values)
    facing = yaw_of(unit)
    facing = pose[:, kp.FACING] + np.angle(np.exp(1j * (facing - pose[:, kp.FACING])))
    return _context(
        body, pose, free, e, facing, free_xz, pelvis_xz, values, height_offset, pelvis_pitch
    )
