"""A dancer's visible body: rigid segments (tapered tubes, spheres, shoes) on the joints.

Each segment rides one joint: its geometry is given in that joint's local frame (at rest all
local frames coincide with the world axes, so a child's rest offset is where the bone ends).
The show draws segment ``s`` of dancer ``n`` with ``segment_matrices(...)[n, s]`` applied to
``SEGMENT_MESHES[s]``; the glTF export skins the same meshes rigidly to the same joints.

Shapes: ``N`` dancers, ``J = 15`` joints, ``S = len(SEGMENTS)``; positions ``(N, J, 3)``
metres, world rotations ``(N, J, 3, 3)``, matrices ``(N, S, 4, 4)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.body import INDEX, Body
from .mesh import Mesh, box, merge, tapered_tube, uv_sphere
from .palette import SKIN, LionPalette

Array = NDArray[np.float64]

#: Which palette entry colours a segment: a LionPalette field, or ``skin``/``shirt``.
ColourRole = str

#: The dancers' tunic, under the costume (linear RGB).
SHIRT = (0.85, 0.80, 0.70)


@dataclass(frozen=True)
class Segment:
    """A rigid piece of the body on joint ``joint``.

    Attributes:
        name: what it is.
        joint: the joint it moves with (index into ``core.body.JOINTS``).
        child: the joint the tube reaches (its rest offset gives the length), or -1 for a
            piece of fixed size (head, hands, shoes).
        radii: tube radius at the joint and at the child, metres (a sphere's radius for
            the head and hands; half width, half height, length for shoes).
        colour: its ColourRole.
    """

    name: str
    joint: int
    child: int
    radii: tuple[float, ...]
    colour: ColourRole


SEGMENTS: tuple[Segment, ...] = (
    Segment("torso", INDEX["pelvis"], INDEX["chest"], (0.15, 0.17), "shirt"),
    Segment("chest", INDEX["chest"], INDEX["head"], (0.17, 0.08), "shirt"),
    Segment("head", INDEX["head"], -1, (0.11,), "skin"),
    Segment("l_upper_arm", INDEX["l_shoulder"], INDEX["l_elbow"], (0.055, 0.045), "shirt"),
    Segment("l_forearm", INDEX["l_elbow"], INDEX["l_wrist"], (0.045, 0.035), "skin"),
    Segment("l_hand", INDEX["l_wrist"], -1, (0.045,), "skin"),
    Segment("r_upper_arm", INDEX["r_shoulder"], INDEX["r_elbow"], (0.055, 0.045), "shirt"),
    Segment("r_forearm", INDEX["r_elbow"], INDEX["r_wrist"], (0.045, 0.035), "skin"),
    Segment("r_hand", INDEX["r_wrist"], -1, (0.045,), "skin"),
    Segment("hips", INDEX["pelvis"], -1, (0.16, 0.09, 0.11), "trousers"),
    Segment("l_thigh", INDEX["l_hip"], INDEX["l_knee"], (0.095, 0.075), "trousers"),
    Segment("l_shin", INDEX["l_knee"], INDEX["l_ankle"], (0.075, 0.065), "trousers"),
    Segment("l_shoe", INDEX["l_ankle"], -1, (0.05, 0.045, 0.26), "shoes"),
    Segment("r_thigh", INDEX["r_hip"], INDEX["r_knee"], (0.095, 0.075), "trousers"),
    Segment("r_shin", INDEX["r_knee"], INDEX["r_ankle"], (0.075, 0.065), "trousers"),
    Segment("r_shoe", INDEX["r_ankle"], -1, (0.05, 0.045, 0.26), "shoes"),
)
S = len(SEGMENTS)
#: ``(S,)`` the joint each segment rides.
SEGMENT_JOINTS = np.array([s.joint for s in SEGMENTS], dtype=np.int_)


def _tube_placement(offset: Array) -> Array:
    """``(4, 4)`` taking the unit tube (y from 0 to 1) onto the bone from 0 to ``offset``."""
    length = float(np.linalg.norm(offset))
    y = offset / length
    helper = np.array([0.0, 0.0, 1.0]) if abs(y[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2] = x, y * length, z
    return m


def segment_mesh(segment: Segment, body: Body) -> Mesh:
    """The segment's geometry in its joint's local frame (white; colour it by role)."""
    if segment.child >= 0:
        r0, r1 = segment.radii
        return tapered_tube(r0, r1).transformed(_tube_placement(body.offsets[segment.child]))
    if segment.name == "head":
        # the skull sits above the head joint (the base of the neck), the face forward
        return uv_sphere(segment.radii[0]).transformed(_translation((0.0, 0.1, 0.02)))
    if segment.name == "hips":
        w, h, d = segment.radii
        return uv_sphere(1.0).transformed(np.diag([w, h, d, 1.0]) @ _translation((0, -0.2, 0)))
    if segment.name.endswith("shoe"):
        w, h, length = segment.radii
        sole = -body.ankle_height
        return merge(
            [
                box((2 * w, h, length), (0.0, sole + h / 2, length / 2 - 0.07)),
                box((2 * w * 0.9, 0.6 * h, 0.1), (0.0, sole + 1.3 * h, -0.03)),
            ]
        )
    return uv_sphere(segment.radii[0])


#: Segments around each tube ring of ``segment_mesh`` (``mesh.tapered_tube``'s default).
TUBE_SEGMENTS = 12


def surface_samples(body: Body, step: float = 0.03) -> tuple[Array, NDArray[np.int_]]:
    """Points on the drawn surface of a dancer of ``body``: ``(P, 3)`` each in its
    segment's joint frame (as ``segment_mesh``), and ``(P,)`` the segment (index into
    ``SEGMENTS``) each lies on. A tube is sampled in rings of ``TUBE_SEGMENTS`` (the mesh's
    own) at most ``step`` metres apart along the bone (its mesh is straight between its end
    rings, so a sample can be mid-way); a piece of fixed size by its mesh's vertices."""
    points, owner = [], []
    phi = np.linspace(0.0, 2 * np.pi, TUBE_SEGMENTS, endpoint=False)
    ring = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], axis=-1)
    for s, segment in enumerate(SEGMENTS):
        if segment.child >= 0:
            offset = body.offsets[segment.child]
            r0, r1 = segment.radii
            y = np.linspace(0.0, 1.0, max(2, int(np.ceil(np.linalg.norm(offset) / step)) + 1))
            unit = (r0 + (r1 - r0) * y)[:, None, None] * ring + y[:, None, None] * [0, 1, 0]
            m = _tube_placement(offset)
            p = unit.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]
        else:
            p = segment_mesh(segment, body).positions.astype(np.float64)
        points.append(p)
        owner.append(np.full(len(p), s, dtype=np.int_))
    return np.concatenate(points), np.concatenate(owner)


def _translation(v: tuple[float, float, float]) -> Array:
    m = np.eye(4)
    m[:3, 3] = v
    return m


def segment_colour(segment: Segment, palette: LionPalette) -> tuple[float, float, float]:
    """The linear RGB colour of ``segment`` on a dancer of a lion of ``palette``."""
    if segment.colour == "skin":
        return SKIN
    if segment.colour == "shirt":
        return SHIRT
    colour: tuple[float, float, float] = getattr(palette, segment.colour)
    return colour


def joint_matrices(positions: Array, world: Array) -> Array:
    """``(N, J, 4, 4)`` each joint's world transform from its position and rotation."""
    n, j = positions.shape[:2]
    m = np.zeros((n, j, 4, 4))
    m[..., :3, :3] = world
    m[..., :3, 3] = positions
    m[..., 3, 3] = 1.0
    return m


def segment_matrices(positions: Array, world: Array) -> Array:
    """``(N, S, 4, 4)`` world transform of every segment's joint frame, for every dancer."""
    return joint_matrices(positions, world)[:, SEGMENT_JOINTS]
