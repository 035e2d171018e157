"""The cloth beside the head dancer's arms, pushed out by the arms under it: the costume's
sleeve frames.

The head dancer holds the lion head, so his arms turn with it. When the head turns against
the lion's body, an elbow swings back against the flank behind the rim, which follows the
body; skinned only to the bones it would let the arm through. The tail dancer's hands hold
the head dancer's waist under the same flank, and push it too. A sleeve frame is a derived
influence of the costume (``costume.SLEEVES``): the cloth there takes a share of it, and it
moves as that cloth moves (where the patch's skinned points go, turned as the lion), pushed out
along the patch's outward normal just as far as the arm needs to stay under the cloth. A
pure function of the pose and the other influences, so the GPU skin and the glTF skin carry
it like any joint.

Shapes: ``L`` lions, ``K`` influences, ``R`` sheet points of a patch, ``Q`` samples along an
arm; world metres.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: Room kept between an arm's surface and the cloth over it, metres.
MARGIN = 0.012
#: The farthest a sleeve pushes its cloth out, metres.
MAX_PUSH = 0.4
#: Cloth whose share of its sleeve is below this is not where the push is measured (it
#: would need the push many times over): a probe holds only the cloth at or above it.
MEASURED_SHARE = 0.25


@dataclass(frozen=True)
class SleeveProbe:
    """The two patches of cloth the sleeves push (left, right), from the bind lion.

    Attributes:
        points: ``(2, R, 3)`` the patch's sheet points in the bind pose, world.
        normals: ``(2, R, 3)`` their outward unit normals there.
        weights: ``(2, R, K)`` their weights over the costume's influences without the
            sleeves (rows sum to 1).
        share: ``(2, R)`` how much of each point follows its sleeve.
        inverse_bind: ``(K, 4, 4)`` the influences' inverse bind transforms.
        line: ``(3, 3)`` the rotation of the bind lion's line.
    """

    points: Array
    normals: Array
    weights: Array
    share: Array
    inverse_bind: Array
    line: Array

    @functools.cached_property
    def out(self) -> Array:
        """``(2, 3)`` each patch's outward direction in the bind pose (its normals' mean by
        share): the way its sleeve pushes it."""
        out = np.sum(self.share[..., None] * self.normals, axis=1)
        return np.asarray(out / np.linalg.norm(out, axis=-1, keepdims=True), np.float64)

    @functools.cached_property
    def gain(self) -> Array:
        """``(2, R)`` how far each point moves along its own normal for a push of 1 m: its
        share, seen along the push (at least 0.3 of it)."""
        along = np.sum(self.normals * self.out[:, None], axis=-1)
        return np.asarray(self.share * np.maximum(along, 0.3), np.float64)


def sleeve_frames(
    probe: SleeveProbe, matrices: Array, line: Array, arms: Array, radii: Array
) -> Array:
    """``(L, 2, 4, 4)`` the world transforms (rigid) of the left and right sleeve frames.

    ``matrices (L, K, 4, 4)``: the influences' world transforms (the sleeves' own columns
    unused); ``line (L, 3, 3)``: the lion's line's rotation (``costume._between``); ``arms
    (L, 2, Q, 3)``: points along the arms under the left and right sleeve; ``radii (Q,)``: the
    arm's radius at each. Each frame turns as the lion's line turned from the bind pose and
    goes where its patch's skinned points went (their centroid, by share), then out along
    the patch's outward normal just as far as puts every arm point measured against it
    ``MARGIN`` under the cloth. (A rigid fit of the patch turned it with the head dancer's
    chest when his head turned far against the lion, and drew the cloth into his torso.)"""
    lions, k = matrices.shape[:2]
    sides, r = probe.share.shape
    skinning = (matrices @ probe.inverse_bind)[:, :, :3, :]  # (L, K, 3, 4)
    # every patch point's blended (3, 4) matrix: one (2R, K) x (K, L * 12) product
    flat = skinning.transpose(1, 0, 2, 3).reshape(k, lions * 12)
    blend = (probe.weights.reshape(sides * r, k) @ flat).reshape(sides, r, lions, 3, 4)
    blend = np.ascontiguousarray(blend.transpose(2, 0, 1, 3, 4))  # (L, 2, R, 3, 4)
    p = probe.points
    now = (blend[..., :3] @ p[..., None])[..., 0] + blend[..., 3]  # (L, 2, R, 3)
    rot = np.repeat((line @ probe.line.T)[:, None], sides, axis=1)  # (L, 2, 3, 3)
    w = probe.share / probe.share.sum(axis=-1, keepdims=True)
    c0 = np.sum(w[..., None] * p, axis=1)  # (2, 3)
    c1 = np.sum(w[..., None] * now, axis=2)  # (L, 2, 3)
    shift = c1 - (rot @ c0[..., None])[..., 0]
    # per arm point: the nearest cloth point (|q|^2 - 2 p.q orders them), how far the arm
    # point is out past it along its normal, and the push that puts it MARGIN under
    d2 = np.sum(now**2, axis=-1)[:, :, None] - 2.0 * (arms @ np.swapaxes(now, -1, -2))
    near = np.argmin(d2, axis=-1)  # (L, 2, Q)
    at = np.take_along_axis(now, near[..., None], axis=2)
    bind_n = probe.normals[np.arange(sides)[None, :, None], near]  # (L, 2, Q, 3) in the bind
    n = (rot[:, :, None] @ bind_n[..., None])[..., 0]
    depth = np.sum((arms - at) * n, axis=-1) + radii + MARGIN
    gain = probe.gain[np.arange(sides)[None, :, None], near]
    push = np.clip(np.max(depth / gain, axis=-1), 0.0, MAX_PUSH)  # (L, 2)
    out_dir = (rot @ probe.out[..., None])[..., 0]
    m = np.zeros((*push.shape, 4, 4))
    m[..., :3, :3] = rot
    m[..., :3, 3] = shift + push[..., None] * out_dir
    m[..., 3, 3] = 1.0
    return m
