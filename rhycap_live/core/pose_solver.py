"""Whole-body poses from key-pose vectors: targets for pelvis, feet and hands, then one
batched IK call for every limb of every dancer, then forward kinematics.

Shapes: ``N`` dancers, ``J = 15`` joints; ``lower (N, LOWER)`` and ``upper (N, UPPER)``
key-pose vectors (``core.keypose``); results ``root (N, 3)``, ``local (N, J, 3, 3)``,
``positions (N, J, 3)`` in metres, y up.

The head dancer holds the lion head with both hands: the head's centre sits ``reach`` metres
from the middle of his shoulders, at the gesture's azimuth and elevation in his lower body's
frame, and his hands grip its two handles. The tail dancer bends forward at the hips and
holds the head dancer's belt.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from . import fk, ik
from . import keypose as kp
from .accent import TAIL_BEND_MAX, accented_bend
from .body import INDEX, LIMBS, Body
from .face import CHANNELS, smoothstep
from .posers import MIN_PELVIS
from .reach import (
    REACH,
    ankle_ceiling,
    distance_floor,
    pelvis_ceiling,
    pitch_to_reach,
    soft_lower,
    soft_upper,
)
from .rotations import norm, rot_x, rot_y, rot_z

Array = NDArray[np.float64]

#: Extra forward bend of a follower's chest per metre the leader is farther than usual, rad/m.
FOLLOW_LEAN = 1.6
#: Lion-head handles in the head's own frame (x left, y up, z forward), metres.
HANDLES = np.array([[0.19, -0.06, -0.10], [-0.19, -0.06, -0.10]])
#: The highest the head dancer's neck (his head joint) may be up the lion head's own y axis
#: from its centre, metres: above it his skull (0.1 m over the neck, 0.11 m round) comes out
#: through the top of the shell (``scene.lion_head``). The bundled plays and the Groove
#: sessions hold it under 0.14; a head held low and drawn in would put it at 0.27.
NECK_UNDER_HEAD = 0.16
#: With the lion head held far out in front, his neck this far behind its centre along its
#: own z (metres, from the first to the second), the shell comes down to its back rim (0.14 m
#: up its frame at 0.53 m back): he ducks his own head forward, by up to DUCK radians, so his
#: skull goes into the shell and under the rim instead of out through the cloth sewn to it.
NECK_BEHIND_HEAD = (0.3, 0.5)
DUCK = 0.5
#: Where the tail dancer's hands hold the head dancer's belt, in his pelvis frame.
BELT = np.array([[0.16, 0.02, -0.09], [-0.16, 0.02, -0.09]])
#: Elbow pole directions in the frame of the upper body's heading: out, down, a little back.
ELBOW_POLES = np.array([[0.7, -1.0, -0.35], [-0.7, -1.0, -0.35]])
#: ... the head dancer's, who holds the lion head: less out, so his elbows stay inside the
#: costume sewn to the head's back rim (out as far as the tail dancer's, they came out past
#: the rim's ends when he raised the head).
CARRIER_ELBOW_POLES = np.array([[0.35, -1.0, -0.35], [-0.35, -1.0, -0.35]])
#: How gradually the reach limits come in (``core.reach``): the pelvis sinks over its last
#: this many metres above the feet's limit, the follower's chest bends over this many
#: radians, the lion head is held out over this many metres.
#: The limbs (l_arm, r_arm, l_leg, r_leg) whose end orientation the key poses wish rather
#: than require: a foot's pitch and turn-out, eased into what the ankle allows.
_FEET = np.array([False, False, True, True])
PELVIS_EASE = 0.03
#: ... and a lifted foot comes down over its last this many metres above where its leg
#: would fold too far.
FOOT_EASE = 0.03
LEAN_EASE = 0.08
REACH_EASE = 0.02


@dataclass(frozen=True)
class Posture:
    """Constant posture of a role, radians and metres.

    Attributes:
        pelvis_pitch: forward tilt of the pelvis (hip flexion of the whole upper body).
        chest_pitch: forward bend of the chest on the pelvis.
        head_pitch: nod of the dancer's own head (negative looks up).
        height_offset: added to every stance's pelvis height.
        grip_pitch: turn of the gripping hands about the holder's x axis; -pi/2 points the
            fingers straight forward, more negative tilts them up.
    """

    pelvis_pitch: float
    chest_pitch: float
    head_pitch: float
    height_offset: float
    grip_pitch: float


HEAD_POSTURE = Posture(
    pelvis_pitch=0.04, chest_pitch=0.0, head_pitch=0.0, height_offset=0.0, grip_pitch=-2.0
)
TAIL_POSTURE = Posture(
    pelvis_pitch=0.55, chest_pitch=0.8, head_pitch=-0.9, height_offset=-0.05, grip_pitch=-1.27
)


@dataclass(frozen=True)
class PoseBatch:
    """Poses of ``N`` dancers.

    Attributes:
        root: ``(N, 3)`` pelvis positions, metres.
        local: ``(N, J, 3, 3)`` joint rotations relative to their parents.
        positions: ``(N, J, 3)`` world joint positions, metres.
        world: ``(N, J, 3, 3)`` world joint rotations.
        clamped: ``(N, 4)`` limbs (l_arm, r_arm, l_leg, r_leg) whose target was out of reach.
        held_at: ``(N, 3)`` the centre of what the dancer's hands hold: the lion head for a
            carrier, the leader's pelvis (belt) for a follower, metres.
        held_rot: ``(N, 3, 3)`` its orientation (columns: its x left, y up, z forward).
        face: ``(N, CHANNELS)`` the lion's face on a carrier's row (``core.face``: what the
            hits' accents add, jaw, flash, ears, then the followed mouth, each 0..1; the
            solver gives the accents' and a zero mouth, ``Director.advance`` the mouth);
            zero elsewhere.
    """

    root: Array
    local: Array
    positions: Array
    world: Array
    clamped: NDArray[np.bool_]
    held_at: Array
    held_rot: Array
    face: Array = field(default_factory=lambda: np.zeros((0, len(CHANNELS))))

    def with_rows(self, rows: NDArray[np.int_], part: PoseBatch) -> PoseBatch:
        """These poses with the dancers ``rows (R,)`` replaced by ``part`` (a batch of
        ``R``, in that order)."""
        out = []
        for f in fields(PoseBatch):
            mine, theirs = getattr(self, f.name), getattr(part, f.name)
            if f.name == "face" and mine.shape[0] != self.root.shape[0]:
                mine = np.zeros((self.root.shape[0], theirs.shape[1]))
            mine = mine.copy()
            mine[rows] = theirs
            out.append(mine)
        return PoseBatch(*out)

    def face_of(self, rows: NDArray[np.int_]) -> Array:
        """``(R, CHANNELS)`` the face channels of dancers ``rows`` (zeros when none were
        set)."""
        if self.face.shape[0] != self.root.shape[0]:
            return np.zeros((len(rows), len(CHANNELS)))
        out: Array = self.face[rows]
        return out


def off_rows(body: Body, joints: tuple[int, ...]) -> Array:
    """``(len(joints), 3)`` the rest offsets of ``joints`` from their parents, metres."""
    out: Array = np.array(body.offsets[list(joints)])
    return out


def limb_chains(body: Body, n: int) -> ik.LimbChain:
    """The ``4 n`` limbs of ``n`` dancers, dancer-major (dancer i, limb k at ``4 i + k``)."""
    upper = np.array([body.limb_lengths(limb)[0] for limb in LIMBS])
    lower = np.array([body.limb_lengths(limb)[1] for limb in LIMBS])
    end_max = np.array([body.ball_max[limb.end] for limb in LIMBS])

    def tile(a: Array) -> Array:
        return np.tile(a, (n, *([1] * (a.ndim - 1))))

    return ik.LimbChain(
        upper=tile(upper),
        lower=tile(lower),
        hinge_axis=tile(np.array([limb.hinge_axis for limb in LIMBS])),
        bend=tile(np.array([limb.bend for limb in LIMBS])),
        hinge_min=np.full(4 * n, body.hinge_min),
        hinge_max=np.full(4 * n, body.hinge_max),
        end_max=tile(end_max),
    )


#: How many sets of rows :meth:`PoseSolver.solve` keeps the constants of (the lions a
#: frame's hits accent: a handful of sets in a show).
ROW_SETS_KEPT = 64


@dataclass(frozen=True)
class _Rows:
    """The troupe's constants for some of its dancers (``M`` of them): their limbs
    (``4 M``), whether each carries a lion head ``(M,)``, each one's leader's row in the
    whole troupe ``(M,)`` (a carrier's own), chest pitch ``(M,)``, pelvis and head tilts
    ``(M, 3, 3)``, what the hands grip ``(M, 2, 3)`` and the grip's turn ``(M, 3, 3)``."""

    chains: ik.LimbChain
    carriers: NDArray[np.bool_]
    lead: NDArray[np.int_]
    chest_pitch: Array
    pelvis_tilt: Array
    head_tilt: Array
    grips: Array
    grip: Array

    def take(self, rows: NDArray[np.int_]) -> _Rows:
        """The constants of the dancers ``rows`` of these."""
        limbs = (4 * rows[:, None] + np.arange(4)).reshape(-1)
        chains = ik.LimbChain(*(getattr(self.chains, f.name)[limbs] for f in fields(ik.LimbChain)))
        return _Rows(
            chains,
            self.carriers[rows],
            self.lead[rows],
            self.chest_pitch[rows],
            self.pelvis_tilt[rows],
            self.head_tilt[rows],
            self.grips[rows],
            self.grip[rows],
        )


#: What :meth:`PoseSolver.solve` takes for the whole troupe: ``lower``, ``upper``,
#: ``bend`` and ``face`` (None, None without accents running).
SolveInputs = tuple[Array, Array, Array | None, Array | None]


class PoseService(Protocol):
    """Solves poses elsewhere (a second process: ``run.pose_worker``) with a solver built as
    this troupe's, so the same inputs give the same poses bit for bit."""

    def ask(self, inputs: SolveInputs) -> Callable[[float], PoseBatch | None]:
        """Start solving ``inputs``; returns what takes the poses, waiting up to so many
        seconds for them (None when they have not come: the caller solves them itself)."""
        ...


class PoseSolver:
    """Solves the poses of a fixed troupe of dancers (constant arrays built once).

    Args:
        body: the dancers' build.
        postures: one Posture per dancer.
        leaders: ``(N,)`` for each dancer the row of the dancer whose belt it holds, or -1
            for a dancer who carries the lion head.
        hold_distance: the pelvis-to-pelvis distance at which a follower holds the belt in
            his constant posture, metres.
    """

    def __init__(
        self,
        body: Body,
        postures: list[Posture],
        leaders: list[int],
        hold_distance: float = 0.78,
    ) -> None:
        self.body = body
        self.postures = list(postures)
        self.n = len(postures)
        self.chains = limb_chains(body, self.n)
        self.pelvis_pitch = np.array([p.pelvis_pitch for p in postures])
        self.chest_pitch = np.array([p.chest_pitch for p in postures])
        self.head_pitch = np.array([p.head_pitch for p in postures])
        self.height_offset = np.array([p.height_offset for p in postures])
        self.grip = rot_x(np.array([p.grip_pitch for p in postures]))
        self.leaders = np.array(leaders, dtype=np.int_)
        self.carriers = self.leaders < 0
        self.hold_distance = hold_distance
        # constant per troupe: made once, not every frame
        self._all = _Rows(
            self.chains,
            self.carriers,
            np.where(self.carriers, np.arange(self.n), self.leaders),
            self.chest_pitch,
            rot_x(self.pelvis_pitch),
            rot_x(self.head_pitch),
            np.where(self.carriers[:, None, None], HANDLES[None], BELT[None]),
            self.grip,
        )
        self._some: dict[bytes, _Rows] = {}
        near, far = self.chains.reach
        arm, leg = LIMBS[0], LIMBS[2]
        self._arm_near, self._arm_far = float(near[0]), float(far[0])
        self._leg_near, self._leg_far = float(near[2]), float(far[2])
        self._shoulders = off_rows(body, (arm.root, LIMBS[1].root))
        self._hips = off_rows(body, (leg.root, LIMBS[3].root))

    def _rows(self, rows: NDArray[np.int_] | None) -> _Rows:
        """The constants of dancers ``rows`` (all when None), made once per set of rows."""
        if rows is None:
            return self._all
        key = rows.tobytes()
        got = self._some.get(key)
        if got is None:
            if len(self._some) >= ROW_SETS_KEPT:
                self._some.clear()
            got = self._some[key] = self._all.take(rows)
        return got

    @staticmethod
    def _roll(carriers: NDArray[np.bool_]) -> Array:
        """``(4 M, 3)`` the axis each limb's end may turn about: a carrier's hands round the
        bars of the lion head's handles (their grip's x axis, along the head's); none
        elsewhere (zeros)."""
        roll = np.zeros((len(carriers), 4, 3))
        roll[carriers, :2, 0] = 1.0
        return roll.reshape(-1, 3)

    @staticmethod
    def _ease_end(carriers: NDArray[np.bool_]) -> NDArray[np.bool_]:
        """``(4 M,)`` the limbs whose end's turn is a wish (eased into its cone, not
        flagged): the feet, and a follower's hands on his leader's belt (a carrier's hands
        hold the handles' bars as they are)."""
        ease = np.tile(_FEET, (len(carriers), 1))
        ease[~carriers, :2] = True
        out: NDArray[np.bool_] = ease.reshape(-1)
        return out

    def _kept_height(self, lower: Array, pelvis_rot: Array) -> Array:
        """The pelvis heights ``(M,)`` of key poses ``lower (M, LOWER)`` (pelvis rotations
        ``(M, 3, 3)``), sunk where a foot would be out of reach: eased under the highest
        pelvis both legs allow at ``REACH`` of their length, never below ``MIN_PELVIS``
        (a foot too far for any height stays out of reach, and is flagged)."""
        hips = np.einsum("nij,kj->nki", pelvis_rot, self._hips)
        hips[..., 0] += lower[:, None, 0]
        hips[..., 2] += lower[:, None, 2]
        ankles = np.stack([lower[:, b : b + 3] for b in kp.FOOT_BASE], axis=1)
        ceiling = np.maximum(pelvis_ceiling(hips, ankles, REACH * self._leg_far), MIN_PELVIS)
        return soft_upper(lower[:, kp.PELVIS_Y], ceiling, PELVIS_EASE)

    def _kept_feet(self, lower: Array, root: Array, pelvis_rot: Array) -> Array:
        """The ankles' targets ``(M, 2, 3)`` of key poses ``lower (M, LOWER)`` with the pelvis
        at ``root (M, 3)`` (rotations ``(M, 3, 3)``): a lifted foot eased down where the pelvis
        sinks onto it faster than it comes down (between key poses of a quick step), so that
        its leg never folds closer than the knee allows (``REACH`` of its nearest reach)."""
        feet = np.stack([lower[:, b : b + 3] for b in kp.FOOT_BASE], axis=1)
        hips = root[:, None, :] + np.einsum("nij,kj->nki", pelvis_rot, self._hips)
        limit = ankle_ceiling(hips, feet, self._leg_near / REACH)
        feet[..., 1] = soft_upper(feet[..., 1], limit, FOOT_EASE)
        return feet

    def _belt_lean(self, belt: Array, chest_pos: Array, yaw: Array, c: _Rows, lean: Array) -> Array:
        """A follower's lean ``(M,)`` bent further forward where his hands would not reach
        the belt ``belt (M, 2, 3)`` (from his chest at ``chest_pos (M, 3)``, heading
        ``yaw (M,)``): eased over the least bend that brings both within ``REACH`` of an
        arm's length, within his chest's range (``TAIL_BEND_MAX``)."""
        points = np.einsum("nji,nkj->nki", rot_y(yaw), belt - chest_pos[:, None, :])
        shoulders = np.broadcast_to(self._shoulders, belt.shape)
        pitch = pitch_to_reach(shoulders, points, REACH * self._arm_far)
        base = np.arctan2(c.pelvis_tilt[:, 2, 1], c.pelvis_tilt[:, 1, 1]) + c.chest_pitch
        bent = soft_lower(lean, pitch - base, LEAN_EASE)
        out: Array = np.minimum(bent, np.maximum(lean, TAIL_BEND_MAX - c.chest_pitch))
        return out

    def solve(
        self,
        lower: Array,
        upper: Array,
        bend: Array | None = None,
        face: Array | None = None,
        rows: NDArray[np.int_] | None = None,
    ) -> PoseBatch:
        """Poses of all dancers from their key-pose vectors; ``bend (N,)`` (radians) bends a
        follower's chest further forward (a hit's accent echoing in the tail dancer's back),
        kept within his chest's range; ``face (N, FACE)`` (the accents', ``core.accent``)
        is carried to the batch's first channels (zeros when None; the mouth is the
        director's). ``rows (R,)``: solve only those dancers (a batch of ``R``, row for row
        what the whole batch gives them; a follower reads his leader's row of ``lower``)."""
        c = self._rows(rows)
        body, n = self.body, len(c.carriers)
        off = body.offsets
        everyone = lower
        if rows is not None:
            lower, upper = lower[rows], upper[rows]
            bend = None if bend is None else bend[rows]
            face = None if face is None else face[rows]
        yaw = lower[:, kp.PELVIS_YAW]
        pelvis_rot = rot_y(yaw) @ c.pelvis_tilt
        root = lower[:, kp.PELVIS].copy()
        # The pelvis sinks as far as the feet's reach needs (every frame, between key poses
        # too); a follower's hands find his leader's belt where the leader's pelvis is.
        root[:, 1] = self._kept_height(lower, pelvis_rot)
        led = everyone[c.lead]  # each dancer's leader's key pose (a carrier's own)
        if rows is None:
            led_pelvis = root[c.lead]
        else:
            led_rot = rot_y(led[:, kp.PELVIS_YAW]) @ self._all.pelvis_tilt[c.lead]
            led_pelvis = led[:, kp.PELVIS].copy()
            led_pelvis[:, 1] = self._kept_height(led, led_rot)

        carry = c.carriers[:, None, None]
        az, el = upper[:, kp.AZIMUTH], upper[:, kp.ELEVATION]
        # A follower leans in when the leader draws ahead and straightens when he comes
        # back, so that his hands keep hold of the belt.
        gap = np.hypot(*(led[:, [0, 2]] - lower[:, [0, 2]]).T)
        lean = np.clip(FOLLOW_LEAN * (gap - self.hold_distance), -0.35, 0.45)
        if bend is not None:
            lean = lean + accented_bend(c.chest_pitch + lean, bend)
        chest_pos = root + pelvis_rot @ off[INDEX["chest"]]
        lead_rot = rot_y(led[:, kp.PELVIS_YAW])
        belt = led_pelvis[:, None, :] + np.einsum("nij,kj->nki", lead_rot, BELT)
        lean = np.where(c.carriers, lean, self._belt_lean(belt, chest_pos, yaw, c, lean))
        chest_local = np.where(
            carry, rot_y(0.35 * az) @ rot_x(upper[:, kp.LEAN]), rot_x(c.chest_pitch + lean)
        )
        head_local = np.where(carry, rot_y(0.3 * az) @ rot_x(-0.3 * el), c.head_tilt)
        chest_world = pelvis_rot @ chest_local
        shoulder_mid = chest_pos + chest_world @ np.array([0.0, off[INDEX["l_shoulder"], 1], 0.0])

        # Lion head (carriers) or the leader's belt (followers): hand targets (N, 2, 3).
        head_yaw = yaw + az
        head_turn = rot_y(head_yaw)
        head_dir = head_turn @ np.array([0.0, 0.0, 1.0])
        head_dir = np.cos(el)[:, None] * head_dir + np.sin(el)[:, None] * np.array([0.0, 1.0, 0.0])
        head_rot = head_turn @ rot_x(upper[:, kp.PITCH] - 0.5 * el) @ rot_z(-upper[:, kp.ROLL])
        # The arms keep the head out from the chest: the elbows never fold shut. And the lion
        # head rests over the dancer's own head, never sinks onto it: held low and drawn in,
        # it is lifted up its own y axis until his neck is NECK_UNDER_HEAD below its centre
        # (the lift moves the arms' nearest reach: the lift is found twice, then the reach
        # from the lifted head, so the elbows keep their fold; mostly nothing is lifted).
        handles = np.einsum("nij,kj->nki", head_rot, HANDLES)
        shoulders = chest_pos[:, None, :] + np.einsum("nij,kj->nki", chest_world, self._shoulders)
        neck = chest_pos + chest_world @ off[INDEX["head"]]
        up = head_rot[:, :, 1]

        def reach_from(lift: Array) -> Array:
            base = shoulder_mid + lift[:, None] * up
            near = self._arm_near / REACH
            nearest = distance_floor(base[:, None, :] + handles - shoulders, head_dir, near)
            return soft_lower(upper[:, kp.REACH], nearest, REACH_EASE)

        def lift_at(reach: Array) -> Array:
            rise = np.einsum("ni,ni->n", neck - shoulder_mid - reach[:, None] * head_dir, up)
            lifted = rise - soft_upper(rise, NECK_UNDER_HEAD, REACH_EASE)
            return np.where(c.carriers, lifted, 0.0)  # a follower holds no head

        head_reach = reach_from(np.zeros(n))
        lift = lift_at(head_reach)
        if np.any(lift > 0.0):
            lift = lift_at(reach_from(lift))
            head_reach = reach_from(lift)
        head_centre = shoulder_mid + lift[:, None] * up + head_reach[:, None] * head_dir
        hold_centre = np.where(carry[:, :, 0], head_centre, led_pelvis)
        hold_rot = np.where(carry, head_rot, lead_rot)
        grips = c.grips
        hands = hold_centre[:, None, :] + np.einsum("nij,nkj->nki", hold_rot, grips)
        # A belt beyond even the bent chest's reach: the hands slide along their line to it;
        # one nearer the shoulder than the folded elbow allows (the leader's pelvis swaying
        # back into a close follower): they press on along that line, past it.
        to_hand = hands - shoulders
        length = norm(to_hand)
        slid = soft_upper(length, REACH * self._arm_far, REACH_EASE)
        slid = soft_lower(slid, self._arm_near / REACH, REACH_EASE)
        scale = np.where(carry[:, :, 0] | (length <= 0.0), 1.0, slid / np.maximum(length, 1e-12))
        hands = shoulders + to_hand * scale[..., None]
        # A follower's hands point the way he reaches: towards the leader, whichever way the
        # leader's pelvis has turned.
        reach = led[:, [0, 2]] - lower[:, [0, 2]]
        reach_rot = rot_y(np.arctan2(reach[:, 0], reach[:, 1]))
        hand_frame = np.where(carry, head_rot, reach_rot)
        hand_rot = np.repeat((hand_frame @ c.grip)[:, None], 2, axis=1)

        feet_pos = self._kept_feet(lower, root, pelvis_rot)
        feet_yaw = np.stack([lower[:, b + kp.FOOT_YAW] for b in kp.FOOT_BASE], axis=1)
        feet_pitch = np.stack([lower[:, b + kp.FOOT_PITCH] for b in kp.FOOT_BASE], axis=1)
        feet_turn = rot_y(feet_yaw)
        feet_rot = feet_turn @ rot_x(feet_pitch)
        knee_poles = feet_turn @ np.array([0.0, 0.15, 1.0])
        elbow_poles = np.einsum(
            "nij,nkj->nki",
            rot_y(yaw + 0.35 * az * c.carriers),
            np.where(c.carriers[:, None, None], CARRIER_ELBOW_POLES, ELBOW_POLES),
        )

        limb_root = np.empty((n, 4, 3))
        parent_rot = np.empty((n, 4, 3, 3))
        for k, limb in enumerate(LIMBS):
            if limb.parent == INDEX["chest"]:
                limb_root[:, k] = chest_pos + chest_world @ off[limb.root]
                parent_rot[:, k] = chest_world
            else:
                limb_root[:, k] = root + pelvis_rot @ off[limb.root]
                parent_rot[:, k] = pelvis_rot
        target = np.concatenate([hands, feet_pos], axis=1)
        target_rot = np.concatenate([hand_rot, feet_rot], axis=1)
        poles = np.concatenate([elbow_poles, knee_poles], axis=1)

        sol = ik.solve(
            c.chains,
            limb_root.reshape(-1, 3),
            parent_rot.reshape(-1, 3, 3),
            target.reshape(-1, 3),
            target_rot.reshape(-1, 3, 3),
            poles.reshape(-1, 3),
            soft=True,
            ease_end=self._ease_end(c.carriers),
            end_roll=self._roll(c.carriers),
        )
        local = np.empty((n, len(off), 3, 3))
        local[:, INDEX["pelvis"]] = pelvis_rot
        local[:, INDEX["chest"]] = chest_local
        behind = -np.einsum("ni,ni->n", neck - head_centre, head_rot[:, :, 2])
        duck = np.where(c.carriers, DUCK * smoothstep(behind, *NECK_BEHIND_HEAD), 0.0)
        local[:, INDEX["head"]] = head_local @ rot_x(duck)
        root_local = sol.root_local.reshape(n, 4, 3, 3)
        hinge = sol.hinge_rot.reshape(n, 4, 3, 3)
        end_local = sol.end_local.reshape(n, 4, 3, 3)
        for k, limb in enumerate(LIMBS):
            local[:, limb.root] = root_local[:, k]
            local[:, limb.mid] = hinge[:, k]
            local[:, limb.end] = end_local[:, k]
        positions, world = fk.forward(body, root, local)
        clamped = sol.clamped.reshape(n, 4)
        channels = np.zeros((n, len(CHANNELS)))
        if face is not None:
            channels[:, : face.shape[1]] = face
        return PoseBatch(root, local, positions, world, clamped, hold_centre, hold_rot, channels)
