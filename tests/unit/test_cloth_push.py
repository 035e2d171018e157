"""The sleeve frames (``scene.cloth_push``): on a flat patch of cloth, an arm out through it
pushes the patch out just over it; an arm under it does not move it."""

from __future__ import annotations

import numpy as np

from rhycap_live.scene.cloth_push import MARGIN, SleeveProbe, sleeve_frames

SHARE = 0.8


def _probe() -> SleeveProbe:
    """Two flat patches (left at x = 0.4, right at x = -0.4, normals out), 5 x 5 points 5 cm
    apart, following one influence (identity bind) with the sleeve's share SHARE."""
    y, z = np.meshgrid(np.linspace(0.9, 1.1, 5), np.linspace(-0.1, 0.1, 5))
    left = np.stack([np.full(25, 0.4), y.ravel(), z.ravel()], -1)
    right = left * [-1.0, 1.0, 1.0]
    normals = np.stack([np.tile([1.0, 0.0, 0.0], (25, 1)), np.tile([-1.0, 0.0, 0.0], (25, 1))])
    return SleeveProbe(
        points=np.stack([left, right]),
        normals=normals,
        weights=np.ones((2, 25, 1)),
        share=np.full((2, 25), SHARE),
        inverse_bind=np.eye(4)[None],
        line=np.eye(3),
    )


def _skinned(
    probe: SleeveProbe, frames: np.ndarray, influence: np.ndarray | None = None
) -> np.ndarray:
    """``(L, 2, R, 3)`` the patches skinned: the share SHARE on the sleeve ``frames (L, 2, 4,
    4)``, the rest on the one ``influence (4, 4)`` (identity: still)."""
    m = np.eye(4) if influence is None else influence
    rest = probe.points @ m[:3, :3].T + m[:3, 3]
    moved = np.einsum("lsij,srj->lsri", frames[..., :3, :3], probe.points)
    return (1.0 - SHARE) * rest + SHARE * (moved + frames[..., None, :3, 3])


def test_an_arm_through_the_cloth_pushes_it_out_just_over_it() -> None:
    probe = _probe()
    radius = 0.04
    # the left arm 5 cm out through the left patch, the right arm 10 cm under the right one
    arms = np.array([[[[0.45, 1.0, 0.0]], [[-0.3, 1.0, 0.0]]]])
    frames = sleeve_frames(probe, np.eye(4)[None, None], np.eye(3)[None], arms, np.array([radius]))
    skinned = _skinned(probe, frames)
    np.testing.assert_allclose(frames[0, :, :3, :3], np.broadcast_to(np.eye(3), (2, 3, 3)))
    np.testing.assert_allclose(skinned[0, 0, :, 0], 0.45 + radius + MARGIN, atol=1e-9)
    np.testing.assert_allclose(skinned[0, 1], probe.points[1], atol=1e-12)


def test_the_patch_goes_where_its_cloth_goes_turned_as_the_lion() -> None:
    probe = _probe()
    turn = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # 90 deg about y
    influence = np.eye(4)
    influence[:3, :3] = turn
    influence[:3, 3] = [1.0, 0.0, 2.0]
    far = np.full((1, 2, 1, 3), [1.0, 1.0, 2.0])  # the arms in the turned lion, under the cloth
    frames = sleeve_frames(probe, influence[None, None], turn[None], far, np.array([0.04]))
    np.testing.assert_allclose(frames[0, :, :3, :3], np.broadcast_to(turn, (2, 3, 3)))
    moved = np.einsum("ij,srj->sri", turn, probe.points) + influence[:3, 3]
    np.testing.assert_allclose(_skinned(probe, frames, influence)[0], moved, atol=1e-9)
