"""The stage, goal, decal and whole-lion geometry the show draws (pure numpy)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rhycap_live.core.body import adult
from rhycap_live.core.director import Director, default_starts
from rhycap_live.core.stage import Polygon
from rhycap_live.formats.stage import load_stage
from rhycap_live.scene import decals
from rhycap_live.scene.lion_model import BONES, lion_bones, lion_mesh
from rhycap_live.scene.mesh import Mesh
from rhycap_live.scene.palette import PALETTES
from rhycap_live.scene.stage_model import (
    GOAL_BONES,
    ear_clip,
    goal_bones,
    goal_model,
    prism,
    stage_mesh,
)

REPO = Path(__file__).resolve().parents[2]


def outward(mesh: Mesh) -> np.ndarray:
    """Per triangle: whether its winding agrees with its vertices' normals."""
    p = mesh.positions[mesh.indices].astype(np.float64)
    face = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return np.einsum("ij,ij->i", face, mesh.normals[mesh.indices].mean(axis=1)) > 0


def test_ear_clipping_covers_a_concave_polygon_exactly() -> None:
    # an L shape (area 3), counter-clockwise
    pts = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], np.float64)
    tris = ear_clip(pts)
    assert tris.shape == (4, 3)
    a, b, c = pts[tris[:, 0]], pts[tris[:, 1]], pts[tris[:, 2]]
    areas = 0.5 * ((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    assert np.all(areas > 0) and areas.sum() == pytest.approx(3.0)


@pytest.mark.parametrize("flip", [False, True])
def test_a_wall_prism_faces_outwards_whichever_way_it_was_wound(flip: bool) -> None:
    pts = ((0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0))
    mesh = prism(Polygon(pts[::-1] if flip else pts), 0.4)
    assert outward(mesh).all()
    top = np.isclose(mesh.positions[:, 1], 0.4)
    assert top.any() and mesh.positions[:, 1].min() == 0.0


def test_every_bundled_stage_builds_with_valid_indices() -> None:
    for path in sorted((REPO / "plays" / "stages").glob("*.toml")):
        mesh = stage_mesh(load_stage(path))
        assert mesh.indices.max() < mesh.vertices, path.name
        assert np.isfinite(mesh.positions).all()


def test_the_butterfly_flutters_round_the_greens() -> None:
    mesh, bones = goal_model()
    assert bones.shape == (mesh.vertices,)
    assert set(np.unique(bones)) == set(range(GOAL_BONES))
    goals = np.array([[1.0, 2.0], [-3.0, 0.5]])
    a, b = goal_bones(goals, 0.0), goal_bones(goals, 0.05)
    assert a.shape == (2, GOAL_BONES, 4, 4)
    assert np.allclose(a[:, 0, [0, 2], 3], goals)  # the greens stand on the goal
    body = a[:, 1, :3, 3]
    assert np.all(np.hypot(*(body[:, [0, 2]] - goals).T) < 0.6) and np.all(body[:, 1] > 1.0)
    assert not np.allclose(a[:, 2], b[:, 2])  # the wings beat
    assert a[0, 1, 1, 3] != a[1, 1, 1, 3]  # each butterfly keeps its own phase


def test_shadows_shrink_and_fade_as_a_dancer_rises() -> None:
    pelvis = np.array([[0.0, 0.9, 0.0], [2.0, 1.4, 0.0]])
    pos, col = decals.shadows(pelvis, np.array([0.9, 0.9]))
    half = pos.shape[0] // 2
    assert np.ptp(pos[:half, 0]) > np.ptp(pos[half:, 0])
    assert col[:half, 3].max() > col[half:, 3].max()
    assert np.all(pos[:, 1] > 0)  # a hair above the carpet


def test_the_whole_lion_model_and_its_bones_agree() -> None:
    body = adult()
    mesh, bones, weights = lion_mesh(body, PALETTES[1])
    assert bones.shape == weights.shape == (mesh.vertices, 4)
    assert bones.max() < BONES and np.allclose(weights.sum(axis=1), 1.0)
    director = Director(default_starts(3))
    poses = director.advance(0.0).poses
    mats = lion_bones(poses, 0.0)
    assert mats.shape == (3, BONES, 4, 4) and np.isfinite(mats).all()
    # skinning the model with the bones of lion 0 puts the costume at its bind place
    world = np.einsum("vk,vkij,vj->vi", weights, mats[0][bones.astype(int)],
                      np.column_stack([mesh.positions, np.ones(mesh.vertices)]))  # fmt: skip
    assert world[:, 1].min() > -0.01  # nothing under the floor
    # lions 1 and 2 are the same model moved sideways with their dancers
    offset = poses.root[2, 0] - poses.root[0, 0]
    world2 = np.einsum("vk,vkij,vj->vi", weights, mats[1][bones.astype(int)],
                       np.column_stack([mesh.positions, np.ones(mesh.vertices)]))  # fmt: skip
    assert np.allclose(world2[:, 0] - world[:, 0], offset, atol=1e-6)
