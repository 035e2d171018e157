"""Where a lion's mesh is in the world, and how far into a stage's props it goes.

The whole-lion clearance tests and the stage benchmark need the lion as the window draws
it: every vertex of ``lion_model.lion_mesh`` skinned by ``lion_bones`` (on the CPU, as the
GPU's shader does: each vertex the weighted sum of its bones' matrices). A prop stands for
an obstacle from the floor up to its height (``stage_model.PROP_HEIGHT``): a vertex below
that height inside the obstacle's outline is inside the prop.

Shapes: ``L`` lions, ``V`` vertices of one lion's mesh; positions ``(L, V, 3)`` metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.body import Body
from ..core.pose_solver import PoseBatch
from ..core.stage import Stage
from .lion_model import BONES, COSTUME, LION_HEAD, lion_bones, lion_mesh
from .palette import PALETTES
from .stage_model import prop_height

Array = NDArray[np.float64]

#: What each vertex of a lion belongs to (``LionParts.part``).
PARTS = ("dancers", "lion head", "costume")
DANCERS, HEAD, CLOTH = range(3)


@dataclass(frozen=True)
class LionParts:
    """One lion's mesh ready for skinning on the CPU: ``points (V, 4)`` homogeneous rest
    positions, ``weights (V, B)`` every vertex's weight on every bone (at most four are not
    0), and ``part (V,)`` the index into :data:`PARTS` of each vertex."""

    points: Array
    weights: Array
    part: NDArray[np.intp]


def lion_parts(body: Body) -> LionParts:
    """The mesh of a lion of ``body`` (the colours play no part)."""
    mesh, bones, weights = lion_mesh(body, PALETTES[0])
    b = bones.astype(np.intp)
    dense = np.zeros((mesh.vertices, BONES))
    np.add.at(dense, (np.repeat(np.arange(mesh.vertices), 4), b.ravel()), weights.ravel())
    first = b[:, 0]
    part = np.where(first < LION_HEAD, DANCERS, np.where(first < COSTUME, HEAD, CLOTH))
    points = np.concatenate([mesh.positions.astype(np.float64), np.ones((mesh.vertices, 1))], 1)
    return LionParts(points, dense, part.astype(np.intp))


def lion_vertices(parts: LionParts, poses: PoseBatch, t: float) -> Array:
    """``(L, V, 3)``: every lion's vertices in the world at ``t`` seconds."""
    bones = lion_bones(poses, t)[:, :, :3, :]  # (L, B, 3, 4)
    lions = bones.shape[0]
    # every vertex's blended (3, 4) matrix for every lion: one (V, B) x (B, L * 12) product
    blend = (parts.weights @ bones.transpose(1, 0, 2, 3).reshape(BONES, -1)).reshape(
        -1, lions, 3, 4
    )
    out: Array = np.einsum("vlij,vj->lvi", blend, parts.points)
    return out


def prop_depth(stage: Stage, vertices: Array) -> Array:
    """``(L, V)``: how deep each vertex is inside a prop, metres (0 outside every prop or
    above it)."""
    flat = vertices.reshape(-1, 3)
    depth = np.zeros(flat.shape[0])
    for obstacle in stage.obstacles:
        low = np.flatnonzero(flat[:, 1] < prop_height(obstacle))
        if low.size:
            inside = -obstacle.distance(flat[low][:, [0, 2]])
            depth[low] = np.maximum(depth[low], inside)
    return depth.reshape(vertices.shape[:2])
