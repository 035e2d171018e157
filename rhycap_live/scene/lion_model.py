"""One whole lion as a single skinned model: both dancers' bodies, the lion head (shell, jaw,
eyelids, ears) and the costume, each vertex on up to four of the lion's bones.

The show draws every lion of a palette with one instanced draw: ``lion_mesh`` is built once
per palette, ``lion_bones`` gives all lions' bone matrices each frame, batched.

Bones (``B = BONES``): ``0 .. J-1`` the head dancer's joints, ``J .. 2J-1`` the tail
dancer's, then the lion head, its jaw, its eyelids and its ears (``LION_HEAD``, ``JAW``,
``EYELIDS``, ``L_EAR``, ``R_EAR``),
then the costume's influences from ``COSTUME`` on (each already multiplied by its inverse
bind matrix). Shapes: ``L`` lions; matrices
``(L, B, 4, 4)``; mesh bones and weights ``(V, 4)``.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import NDArray

from ..core.body import Body, J
from ..core.pose_solver import PoseBatch
from .costume import COSTUME_JOINTS, costume_joint_matrices, costume_model
from .dancer import SEGMENTS, joint_matrices, segment_colour, segment_mesh
from .lion_head import (
    HingedPart,
    LionHeadModel,
    ear_amount,
    expression,
    head_matrices,
    hinge_matrix,
    lion_head_model,
)
from .mesh import Mesh, merge
from .palette import PALETTES, LionPalette

Array = NDArray[np.float64]

HEAD_DANCER, TAIL_DANCER = 0, J
LION_HEAD, JAW, EYELIDS, L_EAR, R_EAR = range(2 * J, 2 * J + 5)
COSTUME = 2 * J + 5
BONES = COSTUME + len(COSTUME_JOINTS)
EARS = (L_EAR, R_EAR)


def dancer_mesh(body: Body, palette: LionPalette, first_bone: int) -> tuple[Mesh, Array]:
    """A dancer's segments coloured for ``palette``, and each vertex's bone ``(V,)``
    (its segment's joint, counted from ``first_bone``)."""
    meshes = [segment_mesh(s, body).coloured(segment_colour(s, palette)) for s in SEGMENTS]
    bones = np.concatenate(
        [
            np.full(m.vertices, first_bone + s.joint, np.float64)
            for s, m in zip(SEGMENTS, meshes, strict=True)
        ]
    )
    return merge(meshes), bones


def rigid(bones: Array) -> tuple[Array, Array]:
    """``(V, 4)`` bone indices and weights of vertices each rigidly on one bone."""
    b = np.zeros((bones.shape[0], 4))
    b[:, 0] = bones
    w = np.zeros((bones.shape[0], 4))
    w[:, 0] = 1.0
    return b, w


def lion_mesh(body: Body, palette: LionPalette) -> tuple[Mesh, Array, Array]:
    """The whole lion in ``palette``: mesh, bone indices ``(V, 4)`` and weights ``(V, 4)``."""
    head = lion_head_model(palette)
    parts = [
        dancer_mesh(body, palette, HEAD_DANCER),
        dancer_mesh(body, palette, TAIL_DANCER),
        (head.shell, np.full(head.shell.vertices, float(LION_HEAD))),
        (head.jaw.mesh, np.full(head.jaw.mesh.vertices, float(JAW))),
        (head.eyelids.mesh, np.full(head.eyelids.mesh.vertices, float(EYELIDS))),
        *((ear.mesh, np.full(ear.mesh.vertices, float(bone))) for ear, bone in _ears(head)),
    ]
    bones, weights = rigid(np.concatenate([b for _, b in parts]))
    costume = costume_model(palette)
    mesh = merge([*(m for m, _ in parts), costume.mesh])
    bones = np.concatenate([bones, COSTUME + costume.influences.astype(np.float64)])
    weights = np.concatenate([weights, costume.weights.astype(np.float64)])
    return mesh, bones, weights


def lion_bones(poses: PoseBatch, t: float) -> Array:
    """``(L, B, 4, 4)`` the bone matrices of every lion at ``t`` seconds (dancers ``2k``
    and ``2k + 1`` are lion ``k``)."""
    joints = joint_matrices(poses.positions, poses.world)  # (N, J, 4, 4)
    lions = joints.shape[0] // 2
    heads = 2 * np.arange(lions)
    out = np.empty((lions, BONES, 4, 4))
    out[:, : 2 * J] = joints.reshape(lions, 2 * J, 4, 4)
    head = head_matrices(poses, heads)
    blink, mouth = expression(t, poses, heads)
    model, inverse_bind = _shared_parts()
    out[:, LION_HEAD] = head
    out[:, JAW] = head @ hinge_matrix(model.jaw, mouth)
    out[:, EYELIDS] = head @ hinge_matrix(model.eyelids, blink)
    ears = ear_amount(poses, heads)
    for ear, bone in _ears(model):
        out[:, bone] = head @ hinge_matrix(ear, ears)
    out[:, COSTUME:] = costume_joint_matrices(poses, heads) @ inverse_bind
    return out


def _ears(head: LionHeadModel) -> list[tuple[HingedPart, int]]:
    """Each ear of ``head`` with its bone."""
    return list(zip(head.ears, EARS, strict=True))


@functools.cache
def _shared_parts() -> tuple[LionHeadModel, Array]:
    """The head's hinges and the costume's inverse binds: the same for every palette."""
    return lion_head_model(PALETTES[0]), costume_model(PALETTES[0]).inverse_bind
