"""A stance's sway drawn in beside an obstacle (``core.sway``)."""

from __future__ import annotations

import numpy as np
import pytest

from rhycap_live.core.stage import Circle, LionSpec, Stage
from rhycap_live.core.sway import on_line, pull_in

DISC = Circle(0.0, 0.0, 1.0)
STAGE = Stage((-5.0, -5.0, 5.0, 5.0), 0.05, (DISC,), (LionSpec((3.0, -3.0, 0.0)),))
NEED = 0.75


def test_on_line_is_the_nearest_point_of_the_segment() -> None:
    start, end = np.array([[0.0, 0.0]]), np.array([[2.0, 0.0]])
    points = np.array([[[1.0, 1.0], [-1.0, 0.5], [3.0, -2.0]]])
    expected = np.array([[1.0, 0.0], [0.0, 0.0], [2.0, 0.0]])
    assert np.allclose(on_line(points, start, end)[0], expected)


def test_keys_far_from_obstacles_are_kept_as_they_are() -> None:
    pelvis = np.array([[[3.0, -3.0], [3.2, -2.8]]])
    out = pull_in(pelvis, np.array([[3.0, -3.1]]), np.array([[3.0, -2.7]]), STAGE.clearance, NEED)
    assert out is pelvis


def test_a_sway_towards_an_obstacle_is_drawn_in_just_enough() -> None:
    # a step along x = 2 (1 m from the disc: room to spare); the keys sway 0.5 m towards it
    start, end = np.array([[2.0, -0.3]]), np.array([[2.0, 0.3]])
    pelvis = np.array([[[1.5, -0.2], [1.6, 0.0], [2.3, 0.2]]])
    out = pull_in(pelvis, start, end, STAGE.clearance, NEED)
    room = STAGE.clearance(out[0])
    assert room[:2] == pytest.approx([NEED, NEED], abs=1e-3)  # no more drawn in than needed
    assert np.all(room >= NEED)
    assert out[0, 2] == pytest.approx(pelvis[0, 2])  # a sway away from it is kept
    # each key moved along its own line to the step (its z stays, only x comes back)
    assert out[0, :2, 1] == pytest.approx(pelvis[0, :2, 1])
    assert np.all(out[0, :2, 0] > pelvis[0, :2, 0])


def test_a_step_whose_line_is_too_close_puts_the_pelvis_on_the_line() -> None:
    start, end = np.array([[1.5, -0.3]]), np.array([[1.5, 0.3]])  # 0.5 m from the disc
    pelvis = np.array([[[1.3, 0.0]]])
    out = pull_in(pelvis, start, end, STAGE.clearance, NEED)
    assert out[0, 0] == pytest.approx([1.5, 0.0])


def test_pull_in_is_deterministic_and_batched() -> None:
    rng = np.random.default_rng(7)
    start = rng.uniform(-3, 3, (20, 2))
    end = start + rng.uniform(-0.3, 0.3, (20, 2))
    pelvis = start[:, None, :] + rng.uniform(-0.4, 0.4, (20, 4, 2))
    a = pull_in(pelvis, start, end, STAGE.clearance, NEED)
    b = pull_in(pelvis.copy(), start, end, STAGE.clearance, NEED)
    assert np.array_equal(a, b)
    one = np.stack([pull_in(pelvis[i : i + 1], start[i : i + 1], end[i : i + 1],
                            STAGE.clearance, NEED)[0] for i in range(20)])  # fmt: skip
    assert np.array_equal(a, one)
