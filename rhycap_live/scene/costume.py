"""The lion's body: the costume sewn to the back rim of the head, as a skinned cloth mesh.

The cloth runs from the lion head's back rim over the head dancer's back and the tail
dancer's bent back to a rounded rear and a tail behind the tail dancer's pelvis, and hangs
down both sides to about knee height. It is one linear-blend-skinned mesh: every vertex
follows up to four of the ``K`` influences of ``COSTUME_JOINTS`` (the lion head, the two
dancers' hips, chests and knees), with weights that blend smoothly along the body, so the
show can deform it every frame and the glTF export can store it as a skin.

Frames: world, metres, y up (``core.body``). Shapes: ``V`` vertices, ``K`` influences, ``L``
lions; ``weights (V, 4)``, ``influences (V, 4)``, ``inverse_bind (K, 4, 4)``, joint matrices
``(L, K, 4, 4)``, skinned positions and normals ``(L, V, 3)``.

The sheet is a function of two parameters: ``u`` 0..1 along the body (0 the head's rim, 1 the
rear hem) and ``v`` -1..1 across it (-1 the left hem, 0 the spine, 1 the right hem); its
decorations (scales, fringe, tail) are placed by ``(u, v)`` and take the weights there.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.body import INDEX
from ..core.director import Director, default_starts
from ..core.face import smoothstep
from ..core.pose_solver import PoseBatch
from ..core.rotations import rot_y
from .cloth_push import MEASURED_SHARE, SleeveProbe, sleeve_frames
from .dancer import SEGMENTS
from .lion_head import back_rim, head_matrices
from .mesh import Mesh, flipped, grid_indices, merge, spikes, surface, swept_tube
from .palette import LionPalette

Array = NDArray[np.float64]

#: The centre of a dancer's skull in his head joint's frame (``scene.dancer``), metres.
SKULL = np.array([0.0, 0.1, 0.02])

#: The influences: the lion head, then ``role.joint`` of the lion's two dancers (their
#: chest) and the frames of ``DERIVED_JOINTS``, which are no dancer's joint (their hips,
#: and the ``thigh`` frames that move the skirt a little with the knees).
COSTUME_JOINTS: tuple[str, ...] = (
    "lion_head",
    "head.hips",
    "head.chest",
    "tail.hips",
    "tail.chest",
    "head.l_thigh",
    "head.r_thigh",
    "tail.l_thigh",
    "tail.r_thigh",
    "tail.skull",
    "head.l_sleeve",
    "head.r_sleeve",
)
#: The influences derived from the poses (:func:`derived_matrices`), every one turned as the
#: lion's line (the tail dancer's chest to the head dancer's pelvis), not as a dancer's
#: bone, and placed at a joint of his (``_DERIVED_AT``): the cloth beside it goes where the
#: joint goes but does not turn with his body, which would swing the flanks and the hem, half
#: a metre out, round him (a head dancer turned 20 degrees against his lion in a lunge drew
#: the flank across his own thigh). The ``hips`` frames are at a dancer's pelvis; the
#: ``thigh`` frames on his knees (the skirt goes out with a knee in a wide stance); the
#: ``tail.skull`` frame at the tail dancer's skull (the cloth over and beside his head goes
#: where his head goes when the head dancer turns and he lags aside, without nodding with it;
#: it alone also turns a share, ``SKULL_TURN``, of the head dancer's turn against the line).
DERIVED_JOINTS: tuple[str, ...] = (
    "head.hips",
    "tail.hips",
    "head.l_thigh",
    "head.r_thigh",
    "tail.l_thigh",
    "tail.r_thigh",
    "tail.skull",
    "head.l_sleeve",
    "head.r_sleeve",
)
#: The cloth beside the head dancer's arms follows these, pushed out by his arms and the
#: tail dancer's forearms (``scene.cloth_push``): the left one, then the right.
SLEEVES: tuple[str, ...] = ("head.l_sleeve", "head.r_sleeve")
_SLEEVE_COLUMNS = [COSTUME_JOINTS.index(name) for name in SLEEVES]
_DERIVED_COLUMNS = [COSTUME_JOINTS.index(name) for name in DERIVED_JOINTS]
#: The joint each part of a derived frame is at (``skull``: his skull's centre, ``SKULL``).
_DERIVED_AT = {"hips": "pelvis", "l_thigh": "l_knee", "r_thigh": "r_knee"}
#: Which dancer of a lion a role is (its row after the head dancer's).
_ROLE_ROW = {"head": 0, "tail": 1}
#: The share of the head dancer's turn against his lion (his chest's, about the lion's up)
#: that the ``tail.skull`` frame takes: the cloth from the head's rim, which turns with him,
#: to the body, which does not, twists along its length instead of all at the rim (linear
#: blending of frames 90 degrees apart folded it there, and let his arms through).
SKULL_TURN = 0.5

#: Grid of the sheet: rows along the body, columns across (odd: a column on the spine).
ROWS = 30
COLUMNS = 29
#: Half the angle of the head's back rim the cloth is sewn to, radians either side of the top.
RIM_SPREAD = np.radians(78.0)
#: Fraction of the columns (either side of the spine) that are sewn to the rim.
RIM_COLUMNS = 0.5
#: Exponent of the sheet's cross-section (2 a half ellipse, more: squarer shoulders).
ARCH_POWER = 3.0
#: How much wider the hem is than the cloth's widest point higher up (fraction).
FLARE = 0.12
#: The rear: where along the body the rounded back begins, and how far back it reaches (m).
REAR_START = 0.72
REAR_DEPTH = 0.38
#: Length of the fringe under the hem and the lining's gap inside the cloth, metres.
FRINGE = 0.07
LINING_GAP = 0.006
#: The head holds the cloth this close to its rim, metres (only there, so that turning it
#: does not drag the whole front of the costume round); elsewhere the weights fall off as
#: the distance to the dancers' bones to this power.
RIM_HOLD = 0.18
#: The sleeves: the most of the cloth's weight one takes, on the cloth from NEAR to FAR
#: metres of its arm's bones (in the bind pose) and only past the head's hold on the rim,
#: fading in over RIM_GAP metres (so a point follows at most four influences).
SLEEVE_SHARE = 0.8
SLEEVE_NEAR, SLEEVE_FAR = 0.2, 0.55
SLEEVE_RIM_GAP = 0.08
#: The cloth over the tail dancer's forearm on the side (his hands at the head dancer's
#: waist) takes this share of the most of a sleeve, from NEAR to FAR metres of it.
TAIL_FOREARM_SHARE = 0.7
TAIL_FOREARM_NEAR, TAIL_FOREARM_FAR = 0.1, 0.3
WEIGHT_POWER = 4.0
#: How strongly an influence draws the cloth, against the others' inverse distance weights
#: (1 if not listed): the thighs only a little (a skirt, not trousers), the tail dancer's
#: skull strongly...
STRENGTH: dict[str, float] = {
    "head.l_thigh": 0.5,
    "head.r_thigh": 0.5,
    "tail.l_thigh": 0.5,
    "tail.r_thigh": 0.5,
    "tail.skull": 10.0,
}
#: ...but only within this distance of its bones, metres (fading from half of it).
ZONE: dict[str, float] = {"tail.skull": 0.7}
#: Room over the tail dancer's head: the spine's height above his head joint, metres.
HEAD_ROOM = 0.40


@dataclass(frozen=True)
class SkinnedMesh:
    """A mesh skinned to named influences (linear blend skinning).

    Attributes:
        mesh: the bind-pose mesh, world coordinates of the bind lion.
        joints: the ``K`` influence names (``COSTUME_JOINTS``).
        weights: ``(V, 4)`` float32 influence weights, each row summing to 1.
        influences: ``(V, 4)`` uint16 indices into ``joints``.
        inverse_bind: ``(K, 4, 4)`` the inverses of the influences' bind-pose world
            transforms.
    """

    mesh: Mesh
    joints: tuple[str, ...]
    weights: NDArray[np.float32]
    influences: NDArray[np.uint16]
    inverse_bind: Array


@dataclass(frozen=True)
class _Layout:
    """Where the cloth goes, in the bind lion's floor frame (the head dancer's pelvis on the
    floor, x left, y up, z forward), metres: a few cross-sections (keys) along the body."""

    rim: Array  # (C, 3) the rim points the cloth is sewn to, left to right over the top
    key_u: Array  # (Q,) where the keys are along the body
    z_top: Array  # (Q,) z of the cross-section's top (spine)
    y_top: Array  # (Q,) height of the spine
    z_hem: Array  # (Q,) z of the cross-section's hem
    y_hem: Array  # (Q,) height of the hem
    width: Array  # (Q,) half width
    bones: dict[str, Array]  # per influence, (S, 2, 3) the segments the cloth is weighted by
    arms: Array  # (2, 2, 2, 3) the head dancer's left and right upper arm and forearm
    tail_forearms: Array  # (2, 1, 2, 3) the tail dancer's left and right forearm


def _joint_matrix(poses: PoseBatch, rows: NDArray[np.int_], joint: int) -> Array:
    m = np.zeros((len(rows), 4, 4))
    m[:, :3, :3] = poses.world[rows, joint]
    m[:, :3, 3] = poses.positions[rows, joint]
    m[:, 3, 3] = 1.0
    return m


def _between(poses: PoseBatch, heads: NDArray[np.int_]) -> Array:
    """``(L, 4, 4)`` frames of the lions whose head dancers are ``heads (L,)``: half-way
    between the head dancer's pelvis and the tail dancer's chest, z along the line from the
    tail dancer's chest to the head dancer's pelvis, y as near up as that allows (rigid,
    right-handed)."""
    h = np.asarray(heads, dtype=np.int_)
    front = poses.positions[h, INDEX["pelvis"]]
    back = poses.positions[h + 1, INDEX["chest"]]
    z = front - back
    z /= np.maximum(np.linalg.norm(z, axis=-1, keepdims=True), 1e-9)
    y = np.array([0.0, 1.0, 0.0]) - z[:, 1:2] * z
    y /= np.maximum(np.linalg.norm(y, axis=-1, keepdims=True), 1e-9)
    m = np.zeros((len(h), 4, 4))
    m[:, :3, 0] = np.cross(y, z)
    m[:, :3, 1] = y
    m[:, :3, 2] = z
    m[:, :3, 3] = 0.5 * (front + back)
    m[:, 3, 3] = 1.0
    return m


def derived_matrices(poses: PoseBatch, heads: NDArray[np.int_]) -> Array:
    """``(L, D, 4, 4)`` world transforms (rigid) of the ``DERIVED_JOINTS`` of the lions whose
    head dancers are the rows ``heads (L,)``."""
    return costume_joint_matrices(poses, heads)[:, _DERIVED_COLUMNS]


def costume_joint_matrices(poses: PoseBatch, heads: NDArray[np.int_]) -> Array:
    """``(L, K, 4, 4)`` world transforms of the ``COSTUME_JOINTS`` of the lions whose head
    dancers are the rows ``heads (L,)`` (each tail dancer is the next row)."""
    h = np.asarray(heads, dtype=np.int_)
    line = _between(poses, h)
    out = _placed_matrices(poses, h, line)
    arms = _arm_samples(poses, h)
    out[:, _SLEEVE_COLUMNS] = sleeve_frames(_sleeve_probe(), out, line[:, :3, :3], arms, _ARM_RADII)
    return out


def _placed_matrices(poses: PoseBatch, h: NDArray[np.int_], line: Array) -> Array:
    """``(L, K, 4, 4)`` the influences' world transforms but the sleeves' (identity): the
    lion head, the dancers' joints, the frames placed at their joints and turned as the
    lion's ``line (L, 4, 4)`` (:func:`_between`)."""
    out = np.repeat(np.eye(4)[None, None], len(h), axis=0).repeat(len(COSTUME_JOINTS), axis=1)
    for k, name in enumerate(COSTUME_JOINTS):
        if name == "lion_head":
            out[:, k] = head_matrices(poses, h)
            continue
        if name in SLEEVES:
            continue
        role, part = name.split(".")
        r = h + _ROLE_ROW[role]
        if part in INDEX:
            out[:, k] = _joint_matrix(poses, r, INDEX[part])
            continue
        out[:, k] = line
        if part == "skull":
            turn = SKULL_TURN * _turn_against(line, poses.world[h, INDEX["chest"]])
            out[:, k, :3, :3] = line[:, :3, :3] @ rot_y(turn)
            skull = poses.world[r, INDEX["head"]] @ SKULL
            out[:, k, :3, 3] = poses.positions[r, INDEX["head"]] + skull
        else:
            out[:, k, :3, 3] = poses.positions[r, INDEX[_DERIVED_AT[part]]]
    return out


def _turn_against(line: Array, bone: Array) -> Array:
    """``(L,)`` how far the rotations ``bone (L, 3, 3)`` are turned against the frames ``line
    (L, 4, 4)`` about the line's y (radians, to the left > 0)."""
    rel = np.swapaxes(line[:, :3, :3], -1, -2) @ bone
    return np.asarray(np.arctan2(rel[:, 0, 2] - rel[:, 2, 0], rel[:, 0, 0] + rel[:, 2, 2]))


#: Where the sleeves' push is measured along each of the head dancer's arms: this many
#: points along the upper arm and as many along the forearm; and as many along the tail
#: dancer's forearm on that side (his hands hold the head dancer's waist, under the flank).
_ARM_POINTS = 5
_ARM_BONES = (("shoulder", "elbow"), ("elbow", "wrist"))
_ARM_STARTS, _ARM_ENDS = (
    np.array([[INDEX[f"{side}_{bone[k]}"] for bone in _ARM_BONES] for side in ("l", "r")])
    for k in (0, 1)
)
_ARM_RADII = np.concatenate(
    [
        np.linspace(seg.radii[0], seg.radii[1], _ARM_POINTS)
        for name in ("l_upper_arm", "l_forearm", "l_forearm")
        for seg in SEGMENTS
        if seg.name == name
    ]
)


def _arm_samples(poses: PoseBatch, h: NDArray[np.int_]) -> Array:
    """``(L, 2, Q, 3)`` points along the left and right arms under the sleeves of the lions
    whose head dancers are ``h``: ``_ARM_POINTS`` from the head dancer's shoulder to his
    elbow, as many from his elbow to his wrist, as many from the tail dancer's elbow to his
    wrist."""
    start = np.concatenate(
        [poses.positions[h][:, _ARM_STARTS], poses.positions[h + 1][:, _ARM_STARTS[:, 1:]]], axis=2
    )
    end = np.concatenate(
        [poses.positions[h][:, _ARM_ENDS], poses.positions[h + 1][:, _ARM_ENDS[:, 1:]]], axis=2
    )
    t = np.linspace(0.0, 1.0, _ARM_POINTS)[:, None]
    points = start[:, :, :, None] + t * (end - start)[:, :, :, None]  # (L, 2, 3, P, 3)
    return points.reshape(len(h), 2, 3 * _ARM_POINTS, 3)


@functools.cache
def _sleeve_probe() -> SleeveProbe:
    """The cloth the sleeves push, from the default bind lion (:func:`bind_pose`): each
    sleeve's points with at least MEASURED_SHARE of it. A costume bound elsewhere moves
    the same, as the frames are motions from there."""
    bind = bind_pose()
    layout, frame = _layout(bind)
    one = np.array([0])
    line = _between(bind, one)
    u, v = _grid(layout)
    local = _sheet(layout, u, v).reshape(-1, 3)
    dense = _weights(layout, local)
    share = dense[:, _SLEEVE_COLUMNS].T  # (2, P)
    # each sleeve's patch: the points where the push is measured (as many on each side)
    count = int(np.sum(share[0] >= MEASURED_SHARE))
    keep = np.argsort(-share, axis=1, kind="stable")[:, :count]  # (2, R)
    rest = dense[keep]
    rest[..., _SLEEVE_COLUMNS] = 0.0
    rest /= rest.sum(axis=-1, keepdims=True)
    normals = _sheet_normal(layout, u, v).reshape(-1, 3)
    probe = SleeveProbe(
        points=local[keep] @ frame[:3, :3].T + frame[:3, 3],
        normals=normals[keep] @ frame[:3, :3].T,
        weights=rest,
        share=np.take_along_axis(share, keep, axis=1),
        inverse_bind=np.linalg.inv(_placed_matrices(bind, one, line)[0]),
        line=line[0, :3, :3],
    )
    for a in vars(probe).values():
        a.flags.writeable = False  # cached: shared by every caller
    return probe


def _floor_frame(bind: PoseBatch) -> Array:
    """``(4, 4)`` the bind lion's floor frame in world: on the floor under the head dancer's
    pelvis, turned to his heading."""
    forward = bind.world[0, INDEX["pelvis"]][:, 2]
    yaw = np.arctan2(forward[0], forward[2])
    c, s = np.cos(yaw), np.sin(yaw)
    m = np.eye(4)
    m[:3, :3] = [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
    m[0, 3], m[2, 3] = bind.positions[0, INDEX["pelvis"], 0], bind.positions[0, INDEX["pelvis"], 2]
    return m


def _layout(bind: PoseBatch) -> tuple[_Layout, Array]:
    """The cloth's layout from the bind lion's pose, and the floor frame it is given in."""
    frame = _floor_frame(bind)
    to_local = np.linalg.inv(frame)
    head = to_local @ head_matrices(bind, np.array([0]))[0]
    rim = back_rim(15, RIM_SPREAD) @ head[:3, :3].T + head[:3, 3]

    def local(row: int, joint: str) -> Array:
        p = bind.positions[row, INDEX[joint]]
        return np.asarray(to_local[:3, :3] @ p + to_local[:3, 3], np.float64)

    def skull(row: int) -> Array:
        p = bind.positions[row, INDEX["head"]] + bind.world[row, INDEX["head"]] @ SKULL
        return np.asarray(to_local[:3, :3] @ p + to_local[:3, 3], np.float64)

    def body(row: int, role: str) -> None:
        """Segments of a dancer's upper body (chest, neck, skull, shoulders: what his chest
        joint moves, the skull his ``skull`` frame's if there is one), lower body (spine,
        hips: his ``hips`` frame's) and thighs (his ``thigh`` frames')."""
        j = {name: local(row, name) for name in INDEX}
        upper = [(j["chest"], j["head"]), (j["l_shoulder"], j["r_shoulder"])]
        if f"{role}.skull" in COSTUME_JOINTS:
            bones[f"{role}.skull"] = np.array([(j["head"], skull(row))])
        else:
            upper.append((j["head"], skull(row)))
        bones[f"{role}.chest"] = np.array(upper)
        bones[f"{role}.hips"] = np.array([(j["pelvis"], j["chest"]), (j["l_hip"], j["r_hip"])])
        for side in ("l", "r"):
            bones[f"{role}.{side}_thigh"] = np.array([(j[f"{side}_hip"], j[f"{side}_knee"])])

    bones = {"lion_head": np.stack([rim[:-1], rim[1:]], axis=1)}
    for role, row in _ROLE_ROW.items():
        body(row, role)
    tail_head = local(1, "head")
    tail_chest = local(1, "chest")
    tail_pelvis = local(1, "pelvis")
    knee = 0.5 * (local(0, "l_knee")[1] + local(1, "l_knee")[1])
    top = rim[len(rim) // 2]
    hem = knee + 0.11
    z_rear = tail_pelvis[2] - 0.06
    layout = _Layout(
        rim=rim,
        key_u=np.array([0.0, 0.24, 0.5, REAR_START]),
        z_top=np.array([top[2], tail_head[2] - 0.06, tail_chest[2], z_rear]),
        y_top=np.array(
            [top[1], tail_head[1] + HEAD_ROOM, tail_chest[1] + 0.33, tail_pelvis[1] + 0.42]
        ),
        z_hem=np.array([-0.06, -0.2, tail_chest[2] + 0.08, z_rear]),
        y_hem=np.array([hem + 0.04, hem, hem, hem + 0.02]),
        width=np.array([0.40, 0.46, 0.48, 0.47]),
        bones={name: bones[name] for name in COSTUME_JOINTS if name not in SLEEVES},
        arms=np.array(
            [
                [(local(0, f"{side}_{a}"), local(0, f"{side}_{b}")) for a, b in _ARM_BONES]
                for side in ("l", "r")
            ]
        ),
        tail_forearms=np.array(
            [[(local(1, f"{side}_elbow"), local(1, f"{side}_wrist"))] for side in ("l", "r")]
        ),
    )
    return layout, frame


def _key(layout: _Layout, values: Array, u: Array) -> Array:
    """A key parameter at ``u``: smooth between keys, constant past the last."""
    k = np.clip(np.searchsorted(layout.key_u, u, side="right") - 1, 0, len(layout.key_u) - 2)
    u0, u1 = layout.key_u[k], layout.key_u[k + 1]
    t = smoothstep((u - u0) / (u1 - u0), 0.0, 1.0)
    # blend the segment's ends, half-way to a straight line so the keys are not flat spots
    t = 0.5 * t + 0.5 * np.clip((u - u0) / (u1 - u0), 0.0, 1.0)
    return np.asarray(values[k] + (values[k + 1] - values[k]) * t, np.float64)


def _arch_table() -> tuple[Array, Array]:
    """``(s, theta)``: the superellipse angle at arc length ``s`` (0 at the spine, 1 at the
    hem) of a typical cross-section (0.45 m wide, 0.85 m tall), so that evenly spaced
    columns are evenly spaced on the cloth."""
    theta = np.linspace(0.0, 0.5 * np.pi, 257)
    e = 2.0 / ARCH_POWER
    pts = np.stack([0.45 * np.sin(theta) ** e, 0.85 * np.cos(theta) ** e], -1)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    s /= s[-1]
    s.flags.writeable = False
    theta.flags.writeable = False
    return s, theta


_ARCH_S, _ARCH_THETA = _arch_table()


def _arch(v: Array) -> tuple[Array, Array]:
    """``(across, height)``: the cross-section's shape at ``v``, -1..1 and 0..1."""
    v = np.asarray(v, np.float64)
    theta = np.interp(np.minimum(np.abs(v), 1.0), _ARCH_S, _ARCH_THETA)
    e = 2.0 / ARCH_POWER
    return np.sign(v) * np.sin(theta) ** e, np.cos(theta) ** e


def _body(layout: _Layout, u: Array, v: Array) -> Array:
    """``(..., 3)`` the cloth of the body (no rim yet) at ``(u, v)``, floor frame."""
    across, height = _arch(v)
    uu = np.minimum(u, REAR_START)
    width = _key(layout, layout.width, uu) * (1.0 + FLARE * (1.0 - height) ** 2)
    y_hem = _key(layout, layout.y_hem, uu)
    rise = _key(layout, layout.y_top, uu) - y_hem
    z_hem = _key(layout, layout.z_hem, uu)
    z_top = _key(layout, layout.z_top, uu)
    # the rear: the last cross-section tips back about its hem line into a quarter dome
    psi = 0.5 * np.pi * np.clip((u - REAR_START) / (1.0 - REAR_START), 0.0, 1.0)
    x = -width * across
    y = y_hem + rise * height * np.cos(psi)
    z = z_hem + (z_top - z_hem) * height - REAR_DEPTH * height * np.sin(psi)
    return np.stack([x, y, z], axis=-1)


def _front(layout: _Layout, v: Array) -> Array:
    """``(..., 3)`` the cloth's front edge at ``v``: sewn to the rim in the middle, hanging
    free down the head dancer's sides to the hem."""
    v = np.asarray(v, np.float64)
    rim = layout.rim
    s = np.clip(v / RIM_COLUMNS, -1.0, 1.0)
    # columns run from the left hem (-1) to the right (+1); the rim from left to right
    at = (s + 1.0) * 0.5 * (len(rim) - 1)
    k = np.clip(np.floor(at).astype(int), 0, len(rim) - 2)
    f = (at - k)[..., None]
    sewn = rim[k] * (1.0 - f) + rim[k + 1] * f
    t = np.clip((np.abs(v) - RIM_COLUMNS) / (1.0 - RIM_COLUMNS), 0.0, 1.0)[..., None]
    end = np.where((v < 0)[..., None], rim[0], rim[-1])
    hem = _body(layout, np.zeros_like(v), np.sign(v))
    # down the side: the edge bows out a little, clear of the elbows
    out = np.sin(np.pi * t) * 0.05 * np.stack([-np.sign(v), 0 * v, 0 * v], -1)
    hanging = end + (hem - end) * t + out
    return np.asarray(np.where(t > 0, hanging, sewn), np.float64)


def _sheet(layout: _Layout, u: Array, v: Array) -> Array:
    """``(..., 3)`` the cloth at ``(u, v)``, floor frame."""
    u = np.asarray(u, np.float64)
    v = np.asarray(v, np.float64)
    fade = (1.0 - smoothstep(u, 0.0, 0.2))[..., None]
    return _body(layout, u, v) + fade * (_front(layout, v) - _body(layout, np.zeros_like(u), v))


def _sheet_normal(layout: _Layout, u: Array, v: Array) -> Array:
    """``(..., 3)`` the cloth's outward unit normal at ``(u, v)``."""
    h = 1e-3
    # one-sided at the edges: the cross-section is symmetric about its hem (v = +-1)
    du = _sheet(layout, np.minimum(u + h, 1.0), v) - _sheet(layout, np.maximum(u - h, 0.0), v)
    dv = _sheet(layout, u, np.minimum(v + h, 1.0)) - _sheet(layout, u, np.maximum(v - h, -1.0))
    n = np.cross(du, dv)
    return np.asarray(n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12))


def _weights(layout: _Layout, points: Array) -> Array:
    """``(P, K)`` each influence's weight at the cloth points ``points (P, 3)`` (floor
    frame); rows sum to 1 and at most four are > 0.

    The lion head holds the cloth within RIM_HOLD of its rim (fading smoothly to nothing
    there); the rest follows the body influences (the dancers' hips, chests and thighs,
    and the tail dancer's skull frame) by inverse distance to their bones to the power
    WEIGHT_POWER, scaled by each one's STRENGTH and faded out beyond its ZONE, so the cloth
    follows what is under it and blends smoothly in between. The fourth largest body weight
    is taken off all of them, so that at most three body weights (four with the head's) are
    > 0 and the weights stay continuous. Past the head's hold, a sleeve takes its share
    (:func:`_sleeve_shares`) of the cloth beside its arm from the body weights."""
    lion = 1.0 - smoothstep(_distance(points, layout.bones["lion_head"]), 0.0, RIM_HOLD)
    bodies = [name for name in COSTUME_JOINTS if name != "lion_head" and name not in SLEEVES]
    d = np.stack([_distance(points, layout.bones[name]) for name in bodies], axis=-1)
    w = np.maximum(d, 1e-4) ** -WEIGHT_POWER
    w *= np.array([STRENGTH.get(name, 1.0) for name in bodies])
    for i, name in enumerate(bodies):
        if name in ZONE:
            w[:, i] *= 1.0 - smoothstep(d[:, i], 0.5 * ZONE[name], ZONE[name])
    w /= w.sum(axis=-1, keepdims=True)
    if len(bodies) > 3:
        w = np.maximum(w - np.sort(w, axis=-1)[:, -4:-3], 0.0)
    sleeves = _sleeve_shares(layout, points)
    w *= ((1.0 - lion - sleeves.sum(axis=-1)) / w.sum(axis=-1))[:, None]
    out = np.zeros((len(points), len(COSTUME_JOINTS)))
    out[:, COSTUME_JOINTS.index("lion_head")] = lion
    out[:, [COSTUME_JOINTS.index(name) for name in bodies]] = w
    out[:, [COSTUME_JOINTS.index(name) for name in SLEEVES]] = sleeves
    return out


def _sleeve_shares(layout: _Layout, points: Array) -> Array:
    """``(P, 2)`` the share of the left and right sleeve in the cloth points ``points (P,
    3)`` (floor frame, x to the left): up to SLEEVE_SHARE on the cloth near the head
    dancer's arm's bones (and TAIL_FOREARM_SHARE of it near the tail dancer's forearm's),
    none within the head's hold on the rim, none across the spine on the other side."""
    rim = _distance(points, layout.bones["lion_head"])
    past_rim = smoothstep(rim, RIM_HOLD, RIM_HOLD + SLEEVE_RIM_GAP)
    out = np.zeros((len(points), 2))
    for k, side in enumerate((1.0, -1.0)):
        near = 1.0 - smoothstep(_distance(points, layout.arms[k]), SLEEVE_NEAR, SLEEVE_FAR)
        tail = _distance(points, layout.tail_forearms[k])
        tail_near = 1.0 - smoothstep(tail, TAIL_FOREARM_NEAR, TAIL_FOREARM_FAR)
        near = np.maximum(near, TAIL_FOREARM_SHARE * tail_near)
        beside = smoothstep(side * points[:, 0], 0.08, 0.2)
        out[:, k] = SLEEVE_SHARE * near * beside * past_rim
    return out


def _distance(points: Array, segments: Array) -> Array:
    """``(P,)`` distance from each of ``points (P, 3)`` to the nearest of ``segments
    (S, 2, 3)``."""
    a = segments[None, :, 0]
    ab = segments[None, :, 1] - a
    t = np.einsum("psi,psi->ps", points[:, None] - a, ab) / np.maximum(
        np.einsum("psi,psi->ps", ab, ab), 1e-12
    )
    near = a + np.clip(t, 0.0, 1.0)[..., None] * ab
    return np.asarray(np.linalg.norm(points[:, None] - near, axis=-1).min(axis=1), np.float64)


def _colour_sheet(palette: LionPalette, u: Array, v: Array) -> Array:
    """``(..., 3)`` the cloth's colour: main, with an accent band above the hem."""
    _, height = _arch(v)
    rgb = np.broadcast_to(np.asarray(palette.main), (*np.shape(u), 3)).copy()
    band = (height > 0.06) & (height < 0.16)
    rgb[band] = palette.accent
    return rgb


def _scales(layout: _Layout, palette: LionPalette) -> tuple[Mesh, Array, Array]:
    """Staggered rows of accent scales over the back and the flanks: rounded flaps a little
    off the cloth, each pointing to the tail, edged with the trim colour. Returns the mesh and
    the ``(u, v)`` of its vertices."""
    rows_u = _rows(layout, 17, 0.12, 0.9)
    cu_list, cv_list = [], []
    for i, uc in enumerate(rows_u):
        # fewer across the narrowing rear; every other row shifted by half a scale
        reach = 0.62 * (1.0 - 0.55 * float(smoothstep(uc, 0.72, 0.95)))
        step = 0.105
        vc = np.arange(-reach, reach + 1e-9, step) + (0.5 * step if i % 2 else 0.0)
        vc = vc[np.abs(vc) <= reach]
        cu_list.append(np.full(len(vc), uc))
        cv_list.append(vc)
    cu = np.concatenate(cu_list)
    cv = np.concatenate(cv_list)
    # a flap: flat, on the cloth's tangent plane at its centre and a little off it, its root
    # towards the head and a half-ring round towards the tail; it moves with its centre
    centre = _sheet(layout, cu, cv)
    normal = _sheet_normal(layout, cu, cv)
    h = 1e-3
    s_u = (_sheet(layout, np.minimum(cu + h, 1.0), cv) - _sheet(layout, cu - h, cv)) / (2 * h)
    s_v = (_sheet(layout, cu, cv + h) - _sheet(layout, cu, cv - h)) / (2 * h)
    along = _unit(s_u - np.sum(s_u * normal, axis=-1, keepdims=True) * normal)
    across = np.cross(normal, along)
    ang = np.linspace(-0.5 * np.pi, 0.5 * np.pi, 5)
    a_u = np.concatenate([[-0.015], 0.07 * np.cos(ang)])
    a_v = np.concatenate([[0.0], 0.065 * np.sin(ang)])
    # lifted clear of the cloth where it bulges under the flap; every other row a little
    # higher, so each overlaps the one in front of it
    under = _sheet(
        layout,
        np.clip(cu[:, None] + a_u / np.linalg.norm(s_u, axis=-1)[:, None], 0.0, 1.0),
        np.clip(cv[:, None] + a_v / np.linalg.norm(s_v, axis=-1)[:, None], -1.0, 1.0),
    )
    bulge = np.einsum("pki,pi->pk", under - centre[:, None], normal).max(axis=1)
    lift = 0.01 + np.maximum(bulge, 0.0) + 0.004 * (np.arange(len(cu)) % 2)
    pos = (
        centre[:, None]
        + a_u[None, :, None] * along[:, None]
        + a_v[None, :, None] * across[:, None]
        + (lift[:, None] * normal)[:, None]
    )
    normals = np.repeat(normal[:, None], 6, axis=1)
    u = np.repeat(cu[:, None], 6, axis=1)
    v = np.repeat(cv[:, None], 6, axis=1)
    k = np.arange(4)
    fan = np.stack([np.zeros(4, int), 1 + k, 2 + k], -1)
    idx = (fan[None] + 6 * np.arange(len(cu))[:, None, None]).reshape(-1, 3)
    flat = pos.reshape(-1, 3)
    idx = _facing(flat, idx, normals.reshape(-1, 3))
    accent = np.asarray(palette.accent)
    rgb = np.broadcast_to(0.7 * accent + 0.3 * np.asarray(palette.trim), (len(cu), 6, 3)).copy()
    rgb[:, 0] = accent
    rgb[:, 2:5] = accent
    mesh = Mesh(
        flat.astype(np.float32),
        normals.reshape(-1, 3).astype(np.float32),
        rgb.reshape(-1, 3).astype(np.float32),
        idx.astype(np.uint32),
    )
    return mesh, u.ravel(), v.ravel()


def _facing(pos: Array, idx: NDArray[np.int_], normals: Array) -> NDArray[np.int_]:
    """``idx`` with every triangle wound to face its vertices' ``normals``."""
    face = np.cross(pos[idx[:, 1]] - pos[idx[:, 0]], pos[idx[:, 2]] - pos[idx[:, 0]])
    wrong = np.einsum("ij,ij->i", face, normals[idx].sum(axis=1)) < 0
    out = idx.copy()
    out[wrong] = idx[wrong][:, [0, 2, 1]]
    return out


def _fringe(layout: _Layout, palette: LionPalette) -> tuple[Mesh, Array, Array]:
    """A zigzag of fur under the hem, round both sides and the rear, seen from both sides."""
    s = np.linspace(0.0, REAR_START, 2 * ROWS)
    # along the left hem from the front to the rear, round the rear, up the right side
    u = np.concatenate([s, np.ones(COLUMNS - 2), s[::-1]])
    v = np.concatenate(
        [np.full_like(s, -1.0), np.linspace(-1.0, 1.0, COLUMNS)[1:-1], np.ones_like(s)]
    )
    top = _sheet(layout, u, v)
    drop = np.where(np.arange(len(u)) % 2 == 0, FRINGE, 0.55 * FRINGE)
    outward = _sheet_normal(layout, u, v)
    tip = top + np.stack([0 * u, -drop, 0 * u], -1) + 0.02 * outward
    grid = np.stack([top, tip])
    uv_u = np.stack([u, u]).ravel()
    uv_v = np.stack([v, v]).ravel()
    rgb = np.broadcast_to(np.asarray(palette.trim), grid.shape)
    outer = surface(grid, rgb)
    outer = _outward(outer, outward)
    inner = flipped(outer)
    inner = Mesh(
        inner.positions - (LINING_GAP * np.tile(outward, (2, 1))).astype(np.float32),
        inner.normals,
        inner.colours,
        inner.indices,
    )
    return merge([outer, inner]), np.concatenate([uv_u, uv_u]), np.concatenate([uv_v, uv_v])


def _outward(mesh: Mesh, outward: Array) -> Mesh:
    """``mesh`` turned to face ``outward (V/2, 3)`` (one per column of a 2-row strip)."""
    ref = np.tile(outward, (2, 1))
    if float(np.sum(mesh.normals * ref)) < 0:
        return flipped(mesh)
    return mesh


def _tail(layout: _Layout, palette: LionPalette) -> tuple[Mesh, Array, Array]:
    """The tail: a short curl up and back off the rear, ending in a tuft."""
    u0, v0 = 0.84, 0.0
    root = _sheet(layout, np.array(u0), np.array(v0))
    n = _sheet_normal(layout, np.array(u0), np.array(v0))
    back = np.array([0.0, 0.25, -1.0])
    t = np.linspace(0.0, 1.0, 6)[:, None]
    centres = root + 0.26 * t * _unit(n + back) + 0.1 * t**2 * np.array([0.0, 1.0, 0.0])
    radii = 0.07 * (1.0 - 0.55 * t[:, 0])
    radii[-1] = 0.0
    # closed at the root too, a little inside the cloth
    centres = np.concatenate([[root - 0.003 * n], centres])
    radii = np.concatenate([[0.0], radii])
    tube = swept_tube(centres, radii, 10).coloured(palette.accent)
    end = centres[-2]
    dirs = np.array(
        [
            [0.0, 0.6, -1.0],
            [0.5, 0.3, -1.0],
            [-0.5, 0.3, -1.0],
            [0.3, -0.3, -1.0],
            [-0.3, -0.3, -1.0],
            [0.0, 1.0, -0.4],
        ]
    )
    tuft = spikes(
        np.repeat(end[None], len(dirs), 0), end + 0.17 * _unit(dirs), 0.04, segments=5
    ).coloured(palette.trim)
    mesh = merge([tube, tuft])
    return mesh, np.full(mesh.vertices, u0), np.full(mesh.vertices, v0)


def _unit(v: Array) -> Array:
    return np.asarray(v / np.linalg.norm(v, axis=-1, keepdims=True), np.float64)


def bind_pose() -> PoseBatch:
    """The pose the costume is bound in: one lion at rest at the origin, facing +z."""
    return Director(default_starts(1)).advance(0.0).poses


def costume_model(palette: LionPalette, bind: PoseBatch | None = None) -> SkinnedMesh:
    """The costume of a lion of ``palette``, skinned to ``COSTUME_JOINTS`` in the pose of
    ``bind`` (rows 0 and 1: the head and tail dancer of one lion; default :func:`bind_pose`)."""
    pose = bind if bind is not None else bind_pose()
    layout, frame = _layout(pose)
    u, v = _grid(layout)
    grid = _sheet(layout, u, v)
    # rows run to the tail, columns from left to right: d/du x d/dv points out of the body
    cloth = surface(grid, _colour_sheet(palette, u, v))
    lining_pos = grid - LINING_GAP * _sheet_normal(layout, u, v)
    dark = 0.45 * np.asarray(palette.main)
    lining = flipped(surface(lining_pos, np.broadcast_to(dark, grid.shape)))
    # the cut edge between the cloth and its lining, all the way round
    loop = boundary(ROWS, COLUMNS)
    edge_pos = np.stack([grid.reshape(-1, 3)[loop], lining_pos.reshape(-1, 3)[loop]])
    edge = flipped(surface(edge_pos, np.broadcast_to(dark, edge_pos.shape), wrap=True))
    scales, su, sv = _scales(layout, palette)
    fringe, fu, fv = _fringe(layout, palette)
    tail, tu, tv = _tail(layout, palette)
    local = merge([cloth, lining, edge, scales, fringe, tail])
    edge_u = np.tile(u.ravel()[loop], 2)
    edge_v = np.tile(v.ravel()[loop], 2)
    all_u = np.concatenate([u.ravel(), u.ravel(), edge_u, su, fu, tu])
    all_v = np.concatenate([v.ravel(), v.ravel(), edge_v, sv, fv, tv])
    local = _drop_degenerate(local)
    mesh = local.transformed(frame)
    dense = _weights(layout, _sheet(layout, all_u, all_v).reshape(-1, 3))
    order = np.argsort(-dense, axis=1, kind="stable")[:, :4]
    weights = np.take_along_axis(dense, order, axis=1)
    weights /= weights.sum(axis=1, keepdims=True)
    bind_matrices = costume_joint_matrices(pose, np.array([0]))[0]
    return SkinnedMesh(
        mesh=mesh,
        joints=COSTUME_JOINTS,
        weights=weights.astype(np.float32),
        influences=order.astype(np.uint16),
        inverse_bind=np.linalg.inv(bind_matrices),
    )


def _grid(layout: _Layout) -> tuple[Array, Array]:
    """``(u, v)``, ``(ROWS, COLUMNS)`` each: the sheet's grid, rows evenly spaced along the
    spine, columns evenly across from the left hem to the right."""
    u = _rows(layout, ROWS)[:, None] * np.ones((1, COLUMNS))
    v = np.ones((ROWS, 1)) * np.linspace(-1.0, 1.0, COLUMNS)[None, :]
    return u, v


def _rows(layout: _Layout, count: int, start: float = 0.0, end: float = 1.0) -> Array:
    """``(count,)`` values of ``u`` evenly spaced along the spine, from the fraction
    ``start`` of its length to ``end``."""
    fine = np.linspace(0.0, 1.0, 400)
    spine = _sheet(layout, fine, np.zeros_like(fine))
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(spine, axis=0), axis=1))])
    at = np.linspace(start, end, count) * s[-1]
    return np.asarray(np.interp(at, s, fine), np.float64)


def boundary(rows: int, cols: int) -> NDArray[np.int_]:
    """Indices of a ``rows x cols`` grid's border, once round: the first row, the last
    column, the last row backwards, the first column backwards."""
    grid = np.arange(rows * cols).reshape(rows, cols)
    return np.concatenate([grid[0], grid[1:, -1], grid[-1, -2::-1], grid[-2:0:-1, 0]])


def _drop_degenerate(mesh: Mesh) -> Mesh:
    """``mesh`` without its zero-area triangles (the rear's corners)."""
    p = mesh.positions.astype(np.float64)
    t = mesh.indices
    area = np.linalg.norm(np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]), axis=1)
    return Mesh(mesh.positions, mesh.normals, mesh.colours, t[area > 1e-10])


def sheet(points: NDArray[np.floating]) -> Array:
    """``(L, ROWS, COLUMNS, 3)`` the outer cloth's grid out of skinned costume points
    ``(L, V, 3)`` (positions or normals: the grid's vertices come first in the mesh)."""
    p = np.asarray(points, np.float64)
    return p[:, : ROWS * COLUMNS].reshape(p.shape[0], ROWS, COLUMNS, 3)


@functools.cache
def sheet_triangles() -> NDArray[np.int_]:
    """``(T, 3)`` the outer cloth grid's triangles (of :func:`sheet`'s ``ROWS * COLUMNS``
    vertices, two a quad as ``mesh.surface`` winds them)."""
    tri = grid_indices(ROWS, COLUMNS, wrap=False).astype(np.int_)
    tri.flags.writeable = False  # cached: shared by every caller
    return tri


def skin(
    model: SkinnedMesh, joint_matrices: Array
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """Linear blend skinning of ``model`` for ``L`` lions: ``joint_matrices (L, K, 4, 4)``
    (from :func:`costume_joint_matrices`) -> ``positions (L, V, 3)`` and unit
    ``normals (L, V, 3)``, float32, world."""
    k = len(model.joints)
    v = model.mesh.vertices
    dense = np.zeros((v, k), np.float32)
    np.add.at(dense, (np.repeat(np.arange(v), 4), model.influences.ravel()), model.weights.ravel())
    skinning = (np.asarray(joint_matrices, np.float64) @ model.inverse_bind)[:, :, :3, :]
    lions = skinning.shape[0]
    # every vertex's blended (3, 4) matrix for every lion: one (V, K) x (K, L * 12) product
    flat = skinning.astype(np.float32).transpose(1, 0, 2, 3).reshape(k, lions * 12)
    blend = (dense @ flat).reshape(v, lions, 3, 4)
    p = model.mesh.positions[:, None, :, None]
    n = model.mesh.normals[:, None, :, None]
    # (x, y, z) against the matrix columns, written out (a reduction over 3 is slower)
    pos = blend[..., 0] * p[:, :, 0] + blend[..., 1] * p[:, :, 1] + blend[..., 2] * p[:, :, 2]
    pos += blend[..., 3]
    nrm = blend[..., 0] * n[:, :, 0] + blend[..., 1] * n[:, :, 1] + blend[..., 2] * n[:, :, 2]
    nrm /= np.maximum(np.linalg.norm(nrm, axis=-1, keepdims=True), 1e-12)
    return (
        np.ascontiguousarray(pos.transpose(1, 0, 2), dtype=np.float32),
        np.ascontiguousarray(nrm.transpose(1, 0, 2), dtype=np.float32),
    )
