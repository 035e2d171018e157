"""Analytic inverse kinematics for 7-DOF limbs, batched (in the spirit of IKAN, Tolani et al.).

A limb is a ball root (shoulder/hip, 3 DOF), a hinge (elbow/knee, 1 DOF) and a ball end
(wrist/ankle, 3 DOF). For a target position and orientation of the end joint:

1. the hinge angle follows from the reach distance (law of cosines);
2. the middle joint lies on a circle around the root-target axis; the swivel angle picks the
   point on it: the side the ``pole`` direction points to, turned by ``swivel`` radians;
3. the root rotation maps the rest upper bone onto root->mid with the bend plane through the
   target; the end rotation is what remains of the target orientation, limited to a cone.

Shapes: ``M`` limbs (all limbs of all dancers at once); ``(M, 3)`` world points and
directions in metres; ``(M, 3, 3)`` rotations; ``(M,)`` lengths and angles in radians. Rest
bones point along local -y. No iteration: a handful of numpy calls for any ``M``.

Unreachable targets (too far, too near for the hinge range, or an end orientation beyond
its cone) are clamped to the nearest reachable pose and flagged in ``IKSolution.clamped``;
the result is never NaN. With ``soft=True`` the last of the reach is eased instead
(``core.reach``): a target within ``REACH`` of the farthest reach (or the nearest) is
reached exactly, one past it is approached smoothly, so the elbow or knee never snaps
straight (or shut); the flag still marks a target that was out of reach. ``ease_end``
does the same for the end joints' orientation where it is a wish (a foot's pitch): turned
back gradually into the cone, and not flagged.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from .reach import REACH, soft_lower, soft_upper
from .rotations import axis_angle, cross, norm, normalize

Array = NDArray[np.float64]

_DOWN = np.array([0.0, -1.0, 0.0])
_REACH_TOL = 1e-9
#: How gradually an eased end joint (``solve``'s ``ease_end``) comes to its cone, radians.
END_EASE = 0.15


@dataclass(frozen=True)
class LimbChain:
    """Constant description of ``M`` limbs (see ``core.body.Limb``).

    Attributes:
        upper, lower: ``(M,)`` segment lengths, metres.
        hinge_axis: ``(M, 3)`` hinge axis in the upper segment's frame.
        bend: ``(M, 3)`` local direction the lower segment bends towards (perpendicular to -y).
        hinge_min, hinge_max: ``(M,)`` flexion range, radians, within ``[0, pi)``.
        end_max: ``(M,)`` largest rotation angle of the end joint from rest, radians.
    """

    upper: Array
    lower: Array
    hinge_axis: Array
    bend: Array
    hinge_min: Array
    hinge_max: Array
    end_max: Array

    @cached_property
    def reach(self) -> tuple[Array, Array]:
        """:func:`reach_range` of these limbs (made once)."""
        return reach_range(self)

    @cached_property
    def rest_frame_t(self) -> Array:
        """``(M, 3, 3)`` the transpose of each upper segment's rest frame (local ``-y``, the
        bend direction, their cross product as columns), made once."""
        local_a1 = np.broadcast_to(_DOWN, self.bend.shape)
        local = np.stack([local_a1, self.bend, np.cross(local_a1, self.bend)], axis=-1)
        return np.swapaxes(local, 1, 2)


@dataclass(frozen=True)
class IKSolution:
    """Joint rotations of ``M`` solved limbs.

    Attributes:
        root_local: ``(M, 3, 3)`` root rotation relative to the parent's world rotation.
        hinge: ``(M,)`` hinge flexion, radians.
        hinge_rot: ``(M, 3, 3)`` the hinge joint's rotation (``hinge`` about the hinge axis).
        end_local: ``(M, 3, 3)`` end rotation relative to the lower segment.
        mid: ``(M, 3)`` world position of the elbow/knee.
        end: ``(M, 3)`` world position reached by the wrist/ankle.
        clamped: ``(M,)`` True where the target was out of reach and was clamped.
    """

    root_local: Array
    hinge: Array
    hinge_rot: Array
    end_local: Array
    mid: Array
    end: Array
    clamped: NDArray[np.bool_]


def reach_range(chain: LimbChain) -> tuple[Array, Array]:
    """Nearest and farthest reach ``(M,)`` of each limb in metres, set by the hinge range."""
    a, b = chain.upper, chain.lower

    def reach(theta: Array) -> Array:
        return np.sqrt(a * a + b * b + 2.0 * a * b * np.cos(theta))

    return reach(chain.hinge_max), reach(chain.hinge_min)


def soft_reach(dist: Array, lo: Array, hi: Array) -> Array:
    """Reach distances ``(M,)`` eased into ``[lo, hi]`` (metres): ``dist`` itself from
    ``lo / REACH`` to ``REACH * hi``, beyond that approaching the limit smoothly (never quite
    straight, never quite folded shut), continuous in ``dist`` with its first derivative."""
    far = soft_upper(dist, hi, (1.0 - REACH) * hi)
    return soft_lower(far, lo, (1.0 / REACH - 1.0) * lo)


def _perpendicular(v: Array) -> Array:
    """Some unit vector perpendicular to each unit ``v`` ``(M, 3)``."""
    helper = np.where(np.abs(v[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    return normalize(cross(v, helper))


def _limit_rotation(
    m: Array, max_angle: Array, ease: NDArray[np.bool_] | None = None
) -> tuple[Array, NDArray[np.bool_]]:
    """Rotations ``(M, 3, 3)`` with their angle capped at ``max_angle`` ``(M,)``, and where
    each was over it; the rows ``ease`` (``(M,)``, optional) are eased under the cap over
    its last ``END_EASE`` radians instead (``core.reach.soft_upper``) and never count as
    over."""
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]  # np.trace's sum, in its order
    cos = np.clip((trace - 1.0) * 0.5, -1.0, 1.0)
    angle = np.arccos(cos)
    over = angle > max_angle + 1e-12
    target = np.minimum(angle, max_angle)
    change = over
    if ease is not None:
        eased = soft_upper(angle, max_angle, END_EASE)
        target = np.where(ease, eased, target)
        change = np.where(ease, angle > max_angle - END_EASE, over)
        over = over & ~ease
    if not np.any(change):
        return m, over
    skew = np.stack([m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]], -1)
    # Near a half turn the skew part vanishes; the axis is then the dominant column of R + I.
    sym = m + np.eye(3)
    col = np.take_along_axis(
        sym, np.argmax(np.linalg.norm(sym, axis=1), axis=1)[:, None, None], axis=2
    )[:, :, 0]
    axis = normalize(np.where((np.linalg.norm(skew, axis=1) > 1e-6)[:, None], skew, col))
    capped = axis_angle(axis, target)
    return np.where(change[:, None, None], capped, m), over


def _angle(m: Array) -> Array:
    """Rotation angles ``(M,)`` of rotations ``m (M, 3, 3)``, radians."""
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    out: Array = np.arccos(np.clip((trace - 1.0) * 0.5, -1.0, 1.0))
    return out


def _rolled(asked: Array, axis: Array, max_angle: Array) -> Array:
    """End rotations ``asked (M, 3, 3)`` turned about ``axis (M, 3)`` (their own frame's;
    zero rows are left) towards the turn that makes their angle least: not at all up to
    ``2 END_EASE`` inside the cone ``max_angle (M,)``, fully from ``END_EASE`` inside it,
    with a smooth step between. ``trace(A R(a, phi))`` is ``a.A.a + C cos phi + S sin phi``
    (Rodrigues), least turned at ``phi = atan2(S, C)``."""
    a = axis
    aa = np.einsum("ni,nij,nj->n", a, asked, a)
    c = asked[:, 0, 0] + asked[:, 1, 1] + asked[:, 2, 2] - aa
    # trace(A [a]x) for the cross-product matrix [a]x
    s = (
        a[:, 0] * (asked[:, 1, 2] - asked[:, 2, 1])
        + a[:, 1] * (asked[:, 2, 0] - asked[:, 0, 2])
        + a[:, 2] * (asked[:, 0, 1] - asked[:, 1, 0])
    )
    best = np.arctan2(s, c)
    u = np.clip((_angle(asked) - (max_angle - 2.0 * END_EASE)) / END_EASE, 0.0, 1.0)
    share = u * u * (3.0 - 2.0 * u)
    has = norm(a) > 0.0
    if not np.any(has & (share > 0.0)):
        return asked
    turn = axis_angle(normalize(np.where(has[:, None], a, [[1.0, 0.0, 0.0]])), share * best)
    out: Array = np.where((has & (share > 0.0))[:, None, None], asked @ turn, asked)
    return out


def solve(
    chain: LimbChain,
    root: Array,
    parent_rot: Array,
    target: Array,
    target_rot: Array,
    pole: Array,
    swivel: Array | float = 0.0,
    soft: bool = False,
    ease_end: NDArray[np.bool_] | None = None,
    end_roll: Array | None = None,
) -> IKSolution:
    """Solve ``M`` limbs at once.

    Args:
        chain: the limbs' constant lengths, axes and limits.
        root: ``(M, 3)`` world position of each shoulder/hip.
        parent_rot: ``(M, 3, 3)`` world rotation of the chest (arms) or pelvis (legs).
        target: ``(M, 3)`` wanted world position of the wrist/ankle.
        target_rot: ``(M, 3, 3)`` wanted world rotation of the wrist/ankle.
        pole: ``(M, 3)`` world direction the elbow/knee should point to (need not be unit or
            perpendicular to the limb axis).
        swivel: ``(M,)`` or scalar extra turn of the elbow/knee about the root-target axis,
            radians, positive by the right-hand rule about root->target.
        soft: ease the reach distance into the limb's range (:func:`soft_reach`) rather than
            clamping it.
        ease_end: ``(M,)`` limbs whose end orientation is a wish rather than a constraint
            (a foot's pitch and turn-out): eased into the end joint's cone, turned back
            about its own axis over the last ``END_EASE`` radians, and not flagged.
        end_roll: ``(M, 3)`` an axis of the target's own frame about which the end may turn
            (a hand round the bar it grips; zero: none): as the end nears its cone it turns
            about it, gradually, to where its joint turns least (:func:`_rolled`).
    """
    lo, hi = chain.reach
    d = target - root
    dist = norm(d)
    down = parent_rot @ _DOWN
    axis = normalize(d, fallback=down)
    clamped = (dist > hi + _REACH_TOL) | (dist < lo - _REACH_TOL)
    reach = np.clip(soft_reach(dist, lo, hi) if soft else dist, lo, hi)

    a, b = chain.upper, chain.lower
    cos_hinge = np.clip((reach * reach - a * a - b * b) / (2.0 * a * b), -1.0, 1.0)
    hinge = np.clip(np.arccos(cos_hinge), chain.hinge_min, chain.hinge_max)
    cos_alpha = np.clip((a * a + reach * reach - b * b) / (2.0 * a * reach), -1.0, 1.0)
    sin_alpha = np.sqrt(1.0 - cos_alpha * cos_alpha)

    # Swivel: the unit direction u, perpendicular to the axis, towards which the mid joint lies.
    u = pole - np.sum(pole * axis, axis=1, keepdims=True) * axis
    flat = norm(u) <= 1e-9  # the pole along the limb: any perpendicular will do
    if flat.any():
        u = u.copy()
        u[flat] = _perpendicular(axis[flat])
    u = normalize(u)
    phi = np.broadcast_to(np.asarray(swivel, dtype=np.float64), (root.shape[0],))
    u = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * cross(axis, u)

    upper_dir = cos_alpha[:, None] * axis + sin_alpha[:, None] * u
    # The lower bone bends away from u in the plane (axis, u); this stays unit and well
    # defined for a straight limb (alpha = 0 gives -u).
    bend_dir = sin_alpha[:, None] * axis - cos_alpha[:, None] * u
    mid = root + a[:, None] * upper_dir

    # Upper segment frame: local (-y, bend, -y x bend) -> world (upper_dir, bend_dir, ...).
    world = np.stack([upper_dir, bend_dir, cross(upper_dir, bend_dir)], axis=-1)
    upper_rot = world @ chain.rest_frame_t
    hinge_rot = axis_angle(chain.hinge_axis, hinge)
    lower_rot = upper_rot @ hinge_rot
    lower_dir = lower_rot @ _DOWN
    end = mid + b[:, None] * lower_dir

    asked = np.swapaxes(lower_rot, 1, 2) @ target_rot
    if end_roll is not None:
        asked = _rolled(asked, end_roll, chain.end_max)
    end_local, over = _limit_rotation(asked, chain.end_max, ease_end)
    return IKSolution(
        root_local=np.swapaxes(parent_rot, 1, 2) @ upper_rot,
        hinge=hinge,
        hinge_rot=hinge_rot,
        end_local=end_local,
        mid=mid,
        end=end,
        clamped=clamped | over,
    )
