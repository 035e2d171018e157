"""The ten posers of the paper's Table 1, batched over dancers.

A poser makes one key pose from the previous one: ``poser(pose, ctx, node) -> pose`` with
``pose (M, LOWER)`` for the foot and torso posers or ``(M, UPPER)`` for the hand posers
(layouts in ``core.keypose``). The context carries the action's parameters per dancer
(exaggeration ``e`` in 0..1, the planned step or the gesture's facing); the graph node
carries the poser's mode (``Dir`` or ``Bias``). Exaggeration moves every key pose between a
moderate pose (e = 0) and an extreme one (e = 1) using the ranges in ``core.forms``.

=====  ================  =========  ===========================================
 id     name              params     key pose
=====  ================  =========  ===========================================
 PF1    shift leg         EX, Dir    free foot moves horizontally (to the step
                                     target, or round the stance foot)
 PF2    lift leg          EX         free foot rises, toes pointing
 PF3    lower leg         EX         free foot comes down, heel first when extreme
 PT1    shift between     EX, Bias   pelvis moves between the feet
 PT2    lift up           EX         pelvis rises on the stance leg
 PT3    lower down        EX         pelvis sinks to the stance's depth
 PH1    aim               EX, Dir    lion head turns to a facing direction
 PH2    push              EX         lion head pushed out (up, out or bowing)
 PH3    pull              EX         lion head drawn in
 PH4    spin              EX         lion head rolls
=====  ================  =========  ===========================================
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import keypose as kp
from .action_graph import Node
from .forms import AIM_DIRECTIONS, HANDS, REST_HEAD, STEP, lerp
from .reach import REACH, soft_upper
from .rotations import rot_x, rot_y

Array = NDArray[np.float64]

#: The lowest a pelvis is ever put to keep both feet in reach, metres.
MIN_PELVIS = 0.6
#: PF2: the lifted ankle stays at least this far below the pelvis, metres.
LIFT_BELOW_PELVIS = 0.42
#: How far the pelvis moves towards its new place while the free foot lands (PF3).
LANDING_SHIFT = 0.5
#: PF3: a free foot farther than this from its place comes down only to skim, metres.
SKIM_AWAY = 0.01


@dataclass(frozen=True)
class StepContext:
    """What a batch of ``M`` dancers' stance action aims at (from the behaviours).

    Attributes:
        free: ``(M,)`` int, index of the free foot (kp.LEFT or kp.RIGHT).
        e: ``(M,)`` effective exaggeration.
        facing: ``(M,)`` new facing yaw, radians.
        free_target: ``(M, 3)`` final ankle position of the free foot, metres.
        free_yaw, free_pitch: ``(M,)`` final free-foot yaw and pitch, radians.
        pelvis_target: ``(M, 2)`` final pelvis ``(x, z)``, metres.
        pelvis_height: ``(M,)`` final pelvis height, metres.
        pelvis_yaw: ``(M,)`` final pelvis yaw, radians.
        pelvis_pitch: ``(M,)`` the role's constant pelvis pitch (for the reach of the legs).
        hip_offsets: ``(2, 3)`` left and right hip offsets from the pelvis, metres.
        leg_reach: longest hip-to-ankle distance the knees allow, metres.
        ankle_height: ankle height of a flat foot, metres.
    """

    free: NDArray[np.int_]
    e: Array
    facing: Array
    free_target: Array
    free_yaw: Array
    free_pitch: Array
    pelvis_target: Array
    pelvis_height: Array
    pelvis_yaw: Array
    pelvis_pitch: Array
    hip_offsets: Array
    leg_reach: float
    ankle_height: float

    @property
    def stance(self) -> NDArray[np.int_]:
        return 1 - self.free


def join_contexts(first: StepContext, second: StepContext) -> StepContext:
    """One context ``(M1 + M2, ...)`` of two batches of the same body (the heads' and the
    tails'), so that their key poses are made in one batch; the body's constants (hips,
    reach, ankle height) come from ``first``."""

    def cat(a: Array, b: Array) -> Array:
        return np.concatenate([a, b])

    f, s = first, second
    return StepContext(
        free=np.concatenate([f.free, s.free]),
        e=cat(f.e, s.e),
        facing=cat(f.facing, s.facing),
        free_target=cat(f.free_target, s.free_target),
        free_yaw=cat(f.free_yaw, s.free_yaw),
        free_pitch=cat(f.free_pitch, s.free_pitch),
        pelvis_target=cat(f.pelvis_target, s.pelvis_target),
        pelvis_height=cat(f.pelvis_height, s.pelvis_height),
        pelvis_yaw=cat(f.pelvis_yaw, s.pelvis_yaw),
        pelvis_pitch=cat(f.pelvis_pitch, s.pelvis_pitch),
        hip_offsets=f.hip_offsets,
        leg_reach=f.leg_reach,
        ankle_height=f.ankle_height,
    )


def take_rows(
    ctx: StepContext, rows: NDArray[np.int_], other: StepContext, source: NDArray[np.int_]
) -> StepContext:
    """``ctx`` with its ``rows`` replaced by the rows ``source`` of ``other`` (a context of
    the same body; a new context, ``ctx`` is not changed)."""

    def put(a: NDArray[Any], b: NDArray[Any]) -> NDArray[Any]:
        out = a.copy()
        out[rows] = b[source]
        return out

    c, o = ctx, other
    return replace(
        c,
        free=put(c.free, o.free),
        e=put(c.e, o.e),
        facing=put(c.facing, o.facing),
        free_target=put(c.free_target, o.free_target),
        free_yaw=put(c.free_yaw, o.free_yaw),
        free_pitch=put(c.free_pitch, o.free_pitch),
        pelvis_target=put(c.pelvis_target, o.pelvis_target),
        pelvis_height=put(c.pelvis_height, o.pelvis_height),
        pelvis_yaw=put(c.pelvis_yaw, o.pelvis_yaw),
        pelvis_pitch=put(c.pelvis_pitch, o.pelvis_pitch),
    )


@dataclass(frozen=True)
class GestureContext:
    """Parameters of a batch of ``M`` gestures: facing digits ``(M,)`` and exaggeration."""

    facing: NDArray[np.int_]
    e: Array


def _cols(
    pose: Array, feet: NDArray[np.int_], field: int
) -> tuple[NDArray[np.int_], NDArray[np.int_]]:
    """Row indices and the column of ``field`` of each row's foot ``feet (M,)``."""
    rows = np.arange(pose.shape[0])
    return rows, np.asarray(kp.FOOT_BASE)[feet] + field


def _get(pose: Array, feet: NDArray[np.int_], field: int) -> Array:
    rows, cols = _cols(pose, feet, field)
    out: Array = pose[rows, cols]
    return out


def _set(pose: Array, feet: NDArray[np.int_], field: int, value: Array) -> None:
    rows, cols = _cols(pose, feet, field)
    pose[rows, cols] = value


def _xz(pose: Array, feet: NDArray[np.int_]) -> Array:
    return np.stack([_get(pose, feet, kp.FOOT_X), _get(pose, feet, kp.FOOT_Z)], axis=-1)


def _set_xz(pose: Array, feet: NDArray[np.int_], xz: Array) -> None:
    _set(pose, feet, kp.FOOT_X, xz[:, 0])
    _set(pose, feet, kp.FOOT_Z, xz[:, 1])


def pelvis_height_cap(pose: Array, ctx: StepContext, feet: tuple[int, ...]) -> Array:
    """Highest pelvis ``(M,)`` at which each listed foot (kp.LEFT/RIGHT) stays in reach.

    The hip sits at ``pelvis + R(yaw, pitch) @ hip_offset``; with horizontal distance ``d``
    to its ankle, the hip may be at most ``sqrt(reach^2 - d^2)`` above it.
    """
    cap = np.full(pose.shape[0], np.inf)
    for each in _foot_caps(pose, ctx, feet):
        cap = np.minimum(cap, each)
    return cap


def _foot_caps(pose: Array, ctx: StepContext, feet: tuple[int, ...]) -> list[Array]:
    """The highest pelvis ``(M,)`` for each listed foot alone (see :func:`pelvis_height_cap`;
    the pelvis rotation made once for all of them)."""
    rot = rot_y(pose[:, kp.PELVIS_YAW]) @ rot_x(ctx.pelvis_pitch)
    reach = REACH * ctx.leg_reach
    out = []
    for index in feet:
        hip = rot @ ctx.hip_offsets[index]
        ankle = pose[:, kp.FOOT_BASE[index] : kp.FOOT_BASE[index] + 3]
        d = np.hypot(pose[:, 0] + hip[:, 0] - ankle[:, 0], pose[:, 2] + hip[:, 2] - ankle[:, 2])
        rise = np.sqrt(np.maximum(reach * reach - d * d, 0.0))
        out.append(ankle[:, 1] + rise - hip[:, 1])
    return out


def _inside(point: Array, centre: Array, radius: Array) -> NDArray[np.bool_]:
    """``(M, K)`` whether each of ``K`` candidate points ``(M, K, 2)`` lies in both discs
    ``centre (M, 2, 2)``, ``radius (M, 2)``."""
    gap = np.linalg.norm(point[:, :, None, :] - centre[:, None, :, :], axis=-1)
    out: NDArray[np.bool_] = np.all(gap <= radius[:, None, :] + 1e-9, axis=-1)
    return out


def keep_near(pose: Array, ctx: StepContext) -> Array:
    """The key poses ``(M, LOWER)`` with each pelvis moved (horizontally, the least it
    can) to where both hips are within reach of their ankles at the destination stance's
    depth (``ctx.pelvis_height``): a dancer shifts his weight only as far as his other leg
    still reaches without sinking below the stance. Where no place serves both feet, the
    pelvis goes between them, short of each by the same share of its reach (the pelvis
    then sinks further, see :func:`_cap`)."""
    m = pose.shape[0]
    rot = rot_y(pose[:, kp.PELVIS_YAW]) @ rot_x(ctx.pelvis_pitch)
    hips = np.stack([rot @ ctx.hip_offsets[k] for k in (kp.LEFT, kp.RIGHT)], axis=1)
    ankles = np.stack([pose[:, b : b + 3] for b in kp.FOOT_BASE], axis=1)  # (M, 2, 3)
    reach = REACH * ctx.leg_reach
    depth = ctx.pelvis_height[:, None] + hips[..., 1] - ankles[..., 1]
    radius = np.sqrt(np.maximum(reach * reach - np.maximum(depth, 0.0) ** 2, 0.0))
    centre = ankles[..., [0, 2]] - hips[..., [0, 2]]  # pelvis places right over each ankle
    here = pose[:, [0, 2]]
    # candidates: where it is, its projection onto each disc, the two corners of the lens
    towards = here[:, None, :] - centre
    dist = np.linalg.norm(towards, axis=-1)
    unit = towards / np.maximum(dist, 1e-12)[..., None]
    onto = np.where((dist > radius)[..., None], centre + radius[..., None] * unit, here[:, None])
    axis = centre[:, 1] - centre[:, 0]
    apart = np.maximum(np.linalg.norm(axis, axis=-1), 1e-12)
    along = (apart**2 + radius[:, 0] ** 2 - radius[:, 1] ** 2) / (2.0 * apart)
    half = np.sqrt(np.maximum(radius[:, 0] ** 2 - along**2, 0.0))
    u = axis / apart[:, None]
    normal = np.stack([-u[:, 1], u[:, 0]], axis=-1)
    foot = centre[:, 0] + along[:, None] * u
    corners = np.stack([foot + half[:, None] * normal, foot - half[:, None] * normal], axis=1)
    cands = np.concatenate([here[:, None], onto, corners], axis=1)  # (M, 5, 2)
    ok = _inside(cands, centre, radius)
    cost = np.where(ok, np.linalg.norm(cands - here[:, None], axis=-1), np.inf)
    best = np.argmin(cost, axis=1)
    chosen = cands[np.arange(m), best]
    # no place serves both: between the two discs, each missed by the same share of reach
    share = radius[:, 0] / np.maximum(radius[:, 0] + radius[:, 1], 1e-12)
    between = centre[:, 0] + share[:, None] * axis
    out = pose.copy()
    out[:, [0, 2]] = np.where(np.isfinite(cost.min(axis=1))[:, None], chosen, between)
    return out


def _cap(pose: Array, ctx: StepContext, both: bool) -> Array:
    feet = (kp.LEFT, kp.RIGHT)
    pose = keep_near(pose, ctx)
    if both:
        cap = pelvis_height_cap(pose, ctx, feet)
    else:
        caps = np.stack(_foot_caps(pose, ctx, feet), axis=1)
        cap = caps[np.arange(pose.shape[0]), ctx.stance]
    out = pose.copy()
    # Feet too far apart for any height: keep a dancer's depth; IK flags the foot instead.
    out[:, kp.PELVIS_Y] = np.minimum(out[:, kp.PELVIS_Y], np.maximum(cap, MIN_PELVIS))
    return out


def _land(pose: Array, ctx: StepContext) -> Array:
    """With the free foot coming down, the pelvis starts towards the new stance (half way)
    and sinks no more than both feet on the floor need."""
    out = pose.copy()
    out[:, [0, 2]] += LANDING_SHIFT * (ctx.pelvis_target - pose[:, [0, 2]])
    return _cap(out, ctx, both=True)


# -- torso posers ------------------------------------------------------------------------


def pt1_shift_between(pose: Array, ctx: StepContext, node: Node) -> Array:
    """PT1: pelvis between the feet. ``bias=stance``: onto the stance foot (the start of every
    step; extreme goes all the way over it); ``bias=form``: to the new stance's place, turned
    to its yaw, the free foot settling flat (the end of every step)."""
    out = pose.copy()
    stance_xz = _xz(pose, ctx.stance)
    if node.param("bias") == "stance":
        b = lerp(STEP.shift_bias, ctx.e)[:, None]
        out[:, [0, 2]] = stance_xz + b * (_xz(pose, ctx.free) - stance_xz)
        out[:, kp.FACING] = ctx.facing
        # A foot left on its toes (cat stance) comes down flat as the weight moves onto it.
        _set(out, ctx.stance, kp.FOOT_Y, np.full(len(out), ctx.ankle_height))
        _set(out, ctx.stance, kp.FOOT_PITCH, np.zeros(len(out)))
        return _cap(out, ctx, both=True)
    out[:, [0, 2]] = ctx.pelvis_target
    out[:, kp.PELVIS_Y] = ctx.pelvis_height
    out[:, kp.PELVIS_YAW] = ctx.pelvis_yaw
    _set(out, ctx.free, kp.FOOT_Y, ctx.free_target[:, 1])
    _set(out, ctx.free, kp.FOOT_PITCH, ctx.free_pitch)
    return _cap(out, ctx, both=True)


def pt2_lift_up(pose: Array, ctx: StepContext, node: Node) -> Array:
    """PT2: the pelvis rises over the stance leg (higher when extreme), within reach."""
    out = pose.copy()
    out[:, kp.PELVIS_Y] += lerp(STEP.rise, ctx.e)
    return _cap(out, ctx, both=True)


def pt3_lower_down(pose: Array, ctx: StepContext, node: Node) -> Array:
    """PT3: the pelvis sinks to the destination stance's depth (deeper when extreme), turning
    half-way to the new pelvis yaw."""
    out = pose.copy()
    out[:, kp.PELVIS_Y] = ctx.pelvis_height
    out[:, kp.PELVIS_YAW] = 0.5 * (pose[:, kp.PELVIS_YAW] + ctx.pelvis_yaw)
    return _cap(out, ctx, both=False)


# -- foot posers -------------------------------------------------------------------------


def pf1_shift_leg(pose: Array, ctx: StepContext, node: Node) -> Array:
    """PF1: the free foot moves horizontally. ``to=target``: to its new place and yaw (on the
    floor if it is already down); ``to=clear``: beside the stance foot on its own side, half
    way forward, so that it passes round the stance leg (wider when extreme)."""
    out = pose.copy()
    if node.param("to") == "clear":
        stance_xz = _xz(pose, ctx.stance)
        fwd = kp.forward_xz(ctx.facing)
        left = kp.left_xz(ctx.facing)
        here = np.sum((_xz(pose, ctx.free) - stance_xz) * fwd, axis=1)
        there = np.sum((ctx.free_target[:, [0, 2]] - stance_xz) * fwd, axis=1)
        side = kp.SIDE_SIGN[ctx.free] * lerp(STEP.clearance, ctx.e)
        point = stance_xz + side[:, None] * left + (0.5 * (here + there))[:, None] * fwd
        _set_xz(out, ctx.free, point)
        _set(out, ctx.free, kp.FOOT_YAW, 0.5 * (_get(pose, ctx.free, kp.FOOT_YAW) + ctx.free_yaw))
        return out
    _set_xz(out, ctx.free, ctx.free_target[:, [0, 2]])
    _set(out, ctx.free, kp.FOOT_YAW, ctx.free_yaw)
    down = _get(pose, ctx.free, kp.FOOT_Y) <= ctx.free_target[:, 1] + 0.03
    _set(
        out,
        ctx.free,
        kp.FOOT_Y,
        np.where(down, ctx.free_target[:, 1], _get(pose, ctx.free, kp.FOOT_Y)),
    )
    _set(
        out,
        ctx.free,
        kp.FOOT_PITCH,
        np.where(down, ctx.free_pitch, _get(pose, ctx.free, kp.FOOT_PITCH)),
    )
    # in the air the foot reaches out no farther than the pelvis, sinking, can follow
    return np.where(down[:, None], _land(out, ctx), _cap(out, ctx, both=True))


def pf2_lift_leg(pose: Array, ctx: StepContext, node: Node) -> Array:
    """PF2: the free foot rises straight up, toes pointing down (knee-high when extreme)."""
    out = pose.copy()
    lifted = _get(pose, ctx.free, kp.FOOT_Y) + lerp(STEP.lift, ctx.e)
    # The knee rises no higher than the hip allows: a low (tail) dancer lifts less.
    _set(out, ctx.free, kp.FOOT_Y, np.minimum(lifted, pose[:, kp.PELVIS_Y] - LIFT_BELOW_PELVIS))
    _set(out, ctx.free, kp.FOOT_PITCH, lerp(STEP.point, ctx.e))
    return out


def pf3_lower_leg(pose: Array, ctx: StepContext, node: Node) -> Array:
    """PF3: the free foot comes down to the floor where it is; when extreme it lands heel
    first (toes up, the ankle raised so the heel just touches) like a stamp. A foot that is
    not over its place yet (the triangle step's, beside the stance foot: the sweep carries it
    on) comes down only to skim the floor, so that it never slides along it."""
    out = pose.copy()
    stamp = lerp(STEP.stamp, ctx.e)
    away = np.hypot(*(_xz(pose, ctx.free) - ctx.free_target[:, [0, 2]]).T) > SKIM_AWAY
    hover = np.where(away, STEP.skim, lerp(STEP.touch_hover, ctx.e))
    heel_lift = 0.09 * np.sin(stamp)
    _set(out, ctx.free, kp.FOOT_Y, ctx.free_target[:, 1] + hover + heel_lift)
    _set(out, ctx.free, kp.FOOT_PITCH, ctx.free_pitch - stamp)
    return _land(out, ctx)


def landing_index(path: Sequence[Node]) -> int:
    """Index in ``path`` (a stance action's nodes, as ``STANCE_GRAPH.compose`` gives them)
    of the key pose at which the free foot comes down on its place: the first PF3 after the
    PF1 that takes the foot to its target (``swing touch``). Where that PF1 comes after the
    PF3 (the triangle step's ``clear touch sweep``), the PF3 is away from the place and only
    skims (:func:`pf3_lower_leg`); the foot is set down by the key pose after the PF1 (the
    settle, :func:`pt1_shift_between`)."""
    to_target = [i for i, n in enumerate(path) if n.poser == "PF1" and n.param("to") != "clear"]
    if not to_target:
        raise ValueError(f"a stance path without a PF1 to the target: {[n.id for n in path]}")
    last = to_target[-1]
    after = [i for i, n in enumerate(path) if i > last and n.poser == "PF3"]
    if after:
        return after[0]
    if last + 1 >= len(path):
        raise ValueError(f"a stance path ending on its PF1: {[n.id for n in path]}")
    return last + 1


# -- hand posers -------------------------------------------------------------------------

#: PH2 ``up``: how gradually the head's elevation comes to ``HANDS.push_top``, radians.
PUSH_EASE = 0.25


def ph1_aim(pose: Array, ctx: GestureContext, node: Node) -> Array:
    """PH1: the lion head turns towards the facing digit's direction (further when extreme);
    ``share`` is how much of the way this key pose goes, and it straightens roll and reach."""
    share = float(node.param("share", "1"))
    out = pose.copy()
    target = np.empty((pose.shape[0], 2))
    for digit, (moderate, extreme) in AIM_DIRECTIONS.items():
        rows = ctx.facing == digit
        for i in (0, 1):
            target[rows, i] = lerp((moderate[i], extreme[i]), ctx.e[rows])
    out[:, kp.AZIMUTH] += share * (target[:, 0] - pose[:, kp.AZIMUTH])
    out[:, kp.ELEVATION] += share * (target[:, 1] - pose[:, kp.ELEVATION])
    for col, rest in (
        (kp.REACH, REST_HEAD.reach),
        (kp.ROLL, 0.0),
        (kp.PITCH, 0.0),
        (kp.LEAN, REST_HEAD.lean),
    ):
        out[:, col] += share * (rest - pose[:, col])
    return out


def ph2_push(pose: Array, ctx: GestureContext, node: Node) -> Array:
    """PH2: the arms push the head out. ``style=up`` thrusts it high, ``out`` reaches forward,
    ``bow`` pushes it low with a deep nod and a forward lean."""
    out = pose.copy()
    style = node.param("style", "up")
    out[:, kp.REACH] = lerp(HANDS.push_reach, ctx.e)
    if style == "up":
        # the arms lift the head only as high as they reach: one push-up after another
        # eases under the top rather than climbing on
        rise = pose[:, kp.ELEVATION] + lerp(HANDS.push_rise, ctx.e)
        out[:, kp.ELEVATION] = soft_upper(rise, HANDS.push_top, PUSH_EASE)
        out[:, kp.PITCH] = -0.5 * lerp(HANDS.push_rise, ctx.e)
    elif style == "bow":
        out[:, kp.ELEVATION] = lerp(HANDS.bow_drop, ctx.e)
        out[:, kp.PITCH] = lerp(HANDS.bow_pitch, ctx.e)
        out[:, kp.LEAN] = lerp(HANDS.bow_lean, ctx.e)
    else:
        out[:, kp.LEAN] = pose[:, kp.LEAN] + 0.5 * lerp(HANDS.bow_lean, ctx.e)
    return out


def ph3_pull(pose: Array, ctx: GestureContext, node: Node) -> Array:
    """PH3: the arms draw the head in towards the chest, the torso leaning back a little."""
    out = pose.copy()
    out[:, kp.REACH] = lerp(HANDS.pull_reach, ctx.e)
    out[:, kp.LEAN] = lerp(HANDS.pull_lean, ctx.e)
    out[:, kp.PITCH] = -0.3 * lerp(HANDS.push_rise, ctx.e)
    return out


def ph4_spin(pose: Array, ctx: GestureContext, node: Node) -> Array:
    """PH4: the head rolls about its forward axis; ``turn`` gives the sense (+1 / -1)."""
    out = pose.copy()
    out[:, kp.ROLL] = float(node.param("turn", "1")) * lerp(HANDS.spin_roll, ctx.e)
    return out


StancePoser = Callable[[Array, StepContext, Node], Array]
GesturePoser = Callable[[Array, GestureContext, Node], Array]

STANCE_POSERS: dict[str, StancePoser] = {
    "PF1": pf1_shift_leg,
    "PF2": pf2_lift_leg,
    "PF3": pf3_lower_leg,
    "PT1": pt1_shift_between,
    "PT2": pt2_lift_up,
    "PT3": pt3_lower_down,
}
GESTURE_POSERS: dict[str, GesturePoser] = {
    "PH1": ph1_aim,
    "PH2": ph2_push,
    "PH3": ph3_pull,
    "PH4": ph4_spin,
}
