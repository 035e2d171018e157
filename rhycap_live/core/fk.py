"""Forward kinematics batched over dancers.

Shapes: ``N`` dancers, ``J = 15`` joints.

- ``root (N, 3)``: world position of the pelvis, metres.
- ``local (N, J, 3, 3)``: each joint's rotation relative to its parent (the pelvis's is its
  world rotation).
- returns ``positions (N, J, 3)`` world joint positions in metres and ``world (N, J, 3, 3)``
  world rotations.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .body import INDEX, PARENTS, Body

Array = NDArray[np.float64]
Index = NDArray[np.intp]


def _levels() -> tuple[tuple[Index, Index], ...]:
    """The joints below the pelvis by depth in the tree, each level's joints ``(K,)`` and
    their parents ``(K,)`` (a parent is always a level up)."""
    depth = [0] * len(PARENTS)
    for j in range(1, len(PARENTS)):
        depth[j] = depth[PARENTS[j]] + 1
    out = []
    for d in range(1, max(depth) + 1):
        joints = np.array([j for j in range(len(PARENTS)) if depth[j] == d], dtype=np.intp)
        out.append((joints, np.array([PARENTS[j] for j in joints], dtype=np.intp)))
    return tuple(out)


#: Joints by depth: the skeleton is four levels deep, so forward kinematics is four batched
#: products over all dancers and the level's joints (each joint's product as a loop over
#: the joints would compute it: the same numbers, bit for bit).
LEVELS = _levels()


def forward(body: Body, root: Array, local: Array) -> tuple[Array, Array]:
    """World joint positions ``(N, J, 3)`` and rotations ``(N, J, 3, 3)`` of a batch of poses
    (one batched product per level of the skeleton, over all ``N`` dancers)."""
    n = root.shape[0]
    positions = np.empty((n, len(PARENTS), 3))
    world = np.empty((n, len(PARENTS), 3, 3))
    positions[:, 0] = root
    world[:, 0] = local[:, 0]
    for joints, parents in LEVELS:
        above = world[:, parents]
        positions[:, joints] = (
            positions[:, parents] + (above @ body.offsets[joints][..., None])[..., 0]
        )
        world[:, joints] = above @ local[:, joints]
    return positions, world


def end_sites(body: Body, positions: Array, world: Array) -> dict[str, Array]:
    """World positions ``(N, 3)`` of the crown, fingertips and toe tips (BVH end sites)."""

    def site(joint: str, offset: Array) -> Array:
        j = INDEX[joint]
        return positions[:, j] + world[:, j] @ offset

    return {
        "head_top": site("head", body.head_top),
        "l_hand": site("l_wrist", body.hand),
        "r_hand": site("r_wrist", body.hand),
        "l_toe": site("l_ankle", body.toe),
        "r_toe": site("r_ankle", body.toe),
    }
