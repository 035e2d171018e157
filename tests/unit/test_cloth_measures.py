"""The cloth's two measures: how far the dancers poke through the costume
(``scene.poke_through``) and where the sheet folds (``scene.cloth_fold``), on made-up sheets
whose answers are known, at rest, on a calm play and on a sharp turn on the spot."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from rhycap_live.bench.cloth import LIMIT, ClothMeter, measure_play, plays_dir, sharp_turn
from rhycap_live.core.body import adult
from rhycap_live.core.director import Director, default_starts
from rhycap_live.scene.cloth_fold import folds
from rhycap_live.scene.costume import (
    COLUMNS,
    ROWS,
    costume_joint_matrices,
    costume_model,
    sheet,
    skin,
)
from rhycap_live.scene.dancer import SEGMENTS, surface_samples
from rhycap_live.scene.palette import PALETTES
from rhycap_live.scene.poke_through import body_points, poke_through, signed_depths

Array = NDArray[np.float64]


def _flat_sheet() -> tuple[Array, Array]:
    """A flat sheet in the plane y = 1, rows along z and columns along x, 5 cm apart,
    its outside up (``(1, ROWS, COLUMNS, 3)`` positions and normals)."""
    z, x = np.meshgrid(np.arange(ROWS) * 0.05, np.arange(COLUMNS) * 0.05, indexing="ij")
    grid = np.stack([x, np.ones_like(x), z], axis=-1)[None]
    normals = np.broadcast_to([0.0, 1.0, 0.0], grid.shape).copy()
    return grid, normals


def test_depth_on_a_flat_sheet() -> None:
    grid, normals = _flat_sheet()
    mid = np.array([0.5 * 0.05 * (COLUMNS - 1), 1.0, 0.5 * 0.05 * (ROWS - 1)])
    points = np.array(
        [
            mid + np.array([0.012, 0.02, 0.013]),  # 2 cm out, between vertices
            mid + np.array([0.0, -0.3, 0.0]),  # inside
            [-0.2, 0.5, mid[2]],  # beyond the sheet's edge: past it, not through it
        ]
    )[None]
    depth, row, col = signed_depths(grid, normals, points)
    np.testing.assert_allclose(depth[0, :2], [0.02, -0.3], atol=1e-9)
    assert depth[0, 2] == -np.inf
    np.testing.assert_allclose(row[0, 0], (mid[2] + 0.013) / 0.05, atol=1e-9)
    np.testing.assert_allclose(col[0, 0], (mid[0] + 0.012) / 0.05, atol=1e-9)
    owner = np.array([3.0, 2.0, len(SEGMENTS) + 10.0])
    poke = poke_through(grid, normals, points, owner)
    np.testing.assert_allclose(poke.depth, [0.02])
    assert poke.dancer[0] == 0 and SEGMENTS[int(poke.segment[0])].name == "l_upper_arm"
    assert "on top" in poke.where(0) and "head dancer's l_upper_arm" in poke.where(0)


def test_surface_samples_cover_the_drawn_body() -> None:
    body = adult()
    local, segment = surface_samples(body)
    assert local.shape == (len(segment), 3) and set(segment) == set(range(len(SEGMENTS)))
    thigh = [s.name for s in SEGMENTS].index("l_thigh")
    radii = np.linalg.norm(local[segment == thigh][:, [0, 2]], axis=1)
    # the thigh's tube from 9.5 cm at the hip to 7.5 at the knee, samples all along it
    assert radii.min() > 0.07 and radii.max() < 0.1
    along = np.sort(np.abs(local[segment == thigh][:, 1]))
    assert np.diff(np.unique(np.round(along, 4))).max() <= 0.03 + 1e-9


def test_nothing_through_or_folded_at_rest() -> None:
    poses = Director(default_starts(2)).advance(0.0).poses
    heads = np.array([0, 2])
    model = costume_model(PALETTES[0])
    pos, nrm = skin(model, costume_joint_matrices(poses, heads))
    points, owner = body_points(poses, heads, surface_samples(adult()))
    assert points.shape[:2] == (2, len(owner))
    poke = poke_through(sheet(pos), sheet(nrm), points, owner)
    np.testing.assert_array_equal(poke.depth, 0.0)
    f = folds(sheet(model.mesh.positions[None])[0], sheet(pos), sheet(nrm))
    np.testing.assert_array_equal(f.count, 0)
    np.testing.assert_allclose(f.smallest, 1.0, atol=1e-4)


def test_a_row_pushed_back_over_the_next_is_folded() -> None:
    grid, normals = _flat_sheet()
    folded = grid.copy()
    folded[0, 10, 5:9, 2] += 0.09  # past row 11: the cloth crosses itself there
    f = folds(grid[0], folded, normals)
    assert f.turned[0] > 0 and f.count[0] >= f.turned[0]
    squashed = grid.copy()
    squashed[0, 10:, :, 2] = grid[0, 10, 0, 2] + 0.2 * (grid[0, 10:, :, 2] - grid[0, 10, 0, 2])
    f = folds(grid[0], squashed, normals)
    assert f.turned[0] == 0 and f.count[0] == 2 * (ROWS - 11) * (COLUMNS - 1)
    np.testing.assert_allclose(f.smallest[0], 0.2, atol=1e-9)


def test_a_calm_play_keeps_the_dancers_inside() -> None:
    """The Sneaking Lion at 10 fps: no dancer through the cloth by more than 1 cm."""
    run = measure_play(plays_dir() / "sneaking_lion.toml", 10.0)
    assert run.frames > 100
    assert run.worst <= LIMIT, (run.worst, run.where, run.worst_t)


@pytest.mark.xfail(strict=True, reason="issue 12: the cloth still folds on a sharp turn")
def test_no_folds_on_a_sharp_turn() -> None:
    meter = ClothMeter("turn")
    worst = 0
    for _, poses in sharp_turn(7, 120.0):
        pos, nrm = skin(meter.model, costume_joint_matrices(poses, np.array([0])))
        worst = max(worst, int(folds(meter.bind, sheet(pos), sheet(nrm)).count[0]))
    assert worst == 0
