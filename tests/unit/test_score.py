"""The measures of ``rhycap-live score`` (``core.score``) on cases whose answer is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rhycap_live.core.action_graph import GESTURE_GRAPH, STANCE_GRAPH
from rhycap_live.core.rhythm import key_times
from rhycap_live.core.score import (
    BEAT_SIGMA_S,
    accent_times,
    action_shape,
    beat_alignment,
    chance_alignment,
    foot_skate,
    grid_distances,
    motion_beats,
    nearest_distances,
    segment_speeds,
)

FPS = 100.0
#: Half a frame: the pair speeds sit at frame midpoints.
T0 = 0.5 / FPS
PERIOD = 0.5  # a speed minimum every half second


def _swinging(seconds: float = 3.75, dancers: int = 2, joints: int = 15):
    """Joints swinging as ``cos(2 pi (t - T0) / (2 PERIOD))`` along x: the speed of each
    pair of frames is exactly proportional to ``|sin|`` at the pair's midpoint, zero at
    ``T0 + k PERIOD`` (the run ends between two of them, at a speed maximum)."""
    t = np.arange(round(seconds * FPS) + 1) / FPS
    x = 0.3 * np.cos(np.pi * (t - T0) / PERIOD)
    pos = np.zeros((t.size, dancers, joints, 3))
    pos[..., 0] = x[:, None, None]
    pos[..., 1] = 1.0 + np.arange(joints)[None, None, :] * 0.05  # joints at their heights
    return t, pos


def test_segment_speeds_are_mean_joint_speeds_at_midpoints() -> None:
    t = np.array([0.0, 0.1, 0.3])
    pos = np.zeros((3, 2, 2, 3))
    pos[1, 0, 0, 0] = 0.1  # one joint of four moves 0.1 m in 0.1 s, then back in 0.2 s
    speeds, at = segment_speeds(t, pos)
    assert speeds == pytest.approx([0.25, 0.125])
    assert at == pytest.approx([0.05, 0.2])


def test_motion_beats_are_the_speed_minima() -> None:
    t, pos = _swinging()
    beats = motion_beats(*segment_speeds(t, pos))
    assert beats == pytest.approx(T0 + PERIOD * np.arange(8), abs=1e-9)


def test_a_held_pose_gives_a_beat_where_it_stops_and_where_it_starts() -> None:
    speeds = np.array([3.0, 2.0, 0.0, 0.0, 0.0, 1.0, 2.0, 1.0, 2.0])
    at = np.arange(speeds.size, dtype=float)
    assert motion_beats(speeds, at).tolist() == [2.0, 4.0, 7.0]
    # from rest at the start, coming to rest at the end
    assert motion_beats(np.array([0.0, 1.0, 0.5]), np.arange(3.0)).tolist() == [0.0, 2.0]


def test_motion_on_the_beats_scores_one_and_50_ms_off_scores_exp_minus_half() -> None:
    t, pos = _swinging()
    motion = motion_beats(*segment_speeds(t, pos))
    music = T0 + PERIOD * np.arange(8)
    assert beat_alignment(music, motion) == pytest.approx(1.0, abs=1e-9)
    assert beat_alignment(music + 0.05, motion) == pytest.approx(math.exp(-0.5), abs=1e-6)
    # the direction is music -> motion: extra motion beats do not lower the score
    assert beat_alignment(music[::2], motion) == pytest.approx(1.0, abs=1e-9)
    assert math.isnan(beat_alignment(np.zeros(0), motion))
    assert beat_alignment(music, np.zeros(0)) == 0.0


def test_nearest_distances_against_brute_force() -> None:
    rng = np.random.default_rng(12)
    q, c = rng.uniform(0, 10, 200), rng.uniform(0, 10, 37)
    brute = np.min(np.abs(q[:, None] - c[None, :]), axis=1)
    assert nearest_distances(q, c) == pytest.approx(brute)


def test_chance_alignment_is_what_random_motion_beats_score() -> None:
    rng = np.random.default_rng(4)
    rate, seconds = 6.0, 4000.0
    motion = np.sort(rng.uniform(0, seconds, round(rate * seconds)))
    music = rng.uniform(100.0, seconds - 100.0, 20000)
    assert beat_alignment(music, motion) == pytest.approx(chance_alignment(rate), abs=0.01)
    assert chance_alignment(0.0) == 0.0
    # very dense beats: every music beat has one on it
    assert chance_alignment(1e6) == pytest.approx(1.0, abs=1e-4)
    assert 0.0 < chance_alignment(1.0) < chance_alignment(10.0) < 1.0
    assert BEAT_SIGMA_S == 0.05


def test_every_composed_action_has_one_shape() -> None:
    for graph, kind in ((STANCE_GRAPH, "stance"), (GESTURE_GRAPH, "gesture")):
        for a in range(1, 6):
            for b in range(1, 6):
                path = graph.compose(a, b)
                shape = action_shape(kind, [n.poser for n in path])
                assert shape is not None
                assert shape.phases == tuple(n.phase for n in path)
                accent = path[shape.accent - 1]
                if kind == "stance":  # the landing: PF3, or the triangle step's settle
                    assert accent.poser == ("PT1" if (a, b) == (4, 4) else "PF3")
                else:
                    assert accent.phase == "action"
                    assert all(n.phase == "anticipation" for n in path[: shape.accent - 1])
    assert action_shape("stance", ["PH1"]) is None
    assert action_shape("dance", ["PT1"]) is None


def test_the_triangle_steps_landing_is_its_settle_not_its_skimming_touch() -> None:
    # 4 -> 4: shift_in rise lift | sink clear touch sweep settle; the foot is set down at
    # the settle, the last key (the touch only skims the floor beside the stance foot)
    shape = action_shape("stance", ["PT1", "PT2", "PF2", "PT3", "PF1", "PF3", "PF1", "PT1"])
    assert shape is not None and shape.accent == 8
    got = accent_times(shape, np.array([2.0]), np.array([2.8]), np.array([0.5]))
    assert got == pytest.approx([2.8])


def test_the_landing_is_the_touch_key_time() -> None:
    # a 4 -> 1 step: shift_in rise lift | sink swing touch settle; timing 0.5, 0.8 s long
    shape = action_shape("stance", ["PT1", "PT2", "PF2", "PT3", "PF1", "PF3", "PT1"])
    assert shape is not None
    split = 0.7 * 0.8
    landing = 2.0 + split + (0.8 - split) * 3 / 4
    got = accent_times(shape, np.array([2.0]), np.array([2.8]), np.array([0.5]))
    assert got == pytest.approx([landing])
    many = accent_times(shape, np.array([0.0, 1.0]), np.array([1.0, 1.5]), np.array([0.0, 1.0]))
    want = [key_times(shape.phases, s, e - s, r)[shape.accent] for s, e, r in
            ((0.0, 1.0, 0.0), (1.0, 1.5, 1.0))]  # fmt: skip
    assert many == pytest.approx(want)
    # a gesture's apex: a thrust ends the action
    thrust = action_shape("gesture", ["PH1", "PH3", "PH2"])
    assert thrust is not None
    assert accent_times(thrust, np.array([1.0]), np.array([2.0]), np.array([0.5])) == (
        pytest.approx([2.0])
    )


def test_grid_distances_from_the_latest_anchor() -> None:
    step = np.full(4, 0.125)
    times = np.array([1.0, 1.13, 1.3, 2.004])
    d = grid_distances(times, step, np.array([0.0, 1.3]))
    assert d == pytest.approx([0.0, 0.005, 0.0, 0.75 - 0.704])  # 6 lines after 1.3
    # before the first anchor: its lattice extended back
    assert grid_distances(np.array([0.26]), np.array([0.125]), np.array([1.0])) == (
        pytest.approx([0.01])
    )


def test_a_planted_foot_sliding_at_a_tenth_reports_a_tenth() -> None:
    t = np.arange(0, 4.0, 1 / 60)
    ankles = np.zeros((t.size, 1, 2, 3))
    ankles[..., 1] = 0.08
    ankles[:, 0, 0, 0] = 0.1 * t  # the left foot slides at 0.1 m/s on the floor
    ankles[:, 0, 1, 1] += 0.3 * (np.sin(2 * np.pi * t) > 0.5)  # the right is up a third
    ankles[:, 0, 1, 2] = np.where(ankles[:, 0, 1, 1] > 0.1, 0.5 * t, 0.0)  # moving only up
    skate = foot_skate(t, ankles)
    # the right foot moves only while lifted (and lands back at z = 0 from up, a pair
    # that is not planted in both frames): its planted pairs are still
    assert skate.max_speed == pytest.approx(0.1)
    planted_right = (ankles[1:, 0, 1, 1] < 0.09) & (ankles[:-1, 0, 1, 1] < 0.09)
    n_left, n_right = t.size - 1, int(planted_right.sum())
    assert skate.mean_speed == pytest.approx(0.1 * n_left / (n_left + n_right))
    assert skate.planted_share == pytest.approx((n_left + n_right) / (2 * (t.size - 1)))
    only_left = foot_skate(t, ankles[:, :, :1].repeat(2, axis=2))
    assert only_left.mean_speed == pytest.approx(0.1)
    still = ankles.copy()
    still[:, 0, 0, 0] = 0.0
    assert foot_skate(t, still).max_speed == 0.0


def test_a_foot_just_above_the_tolerance_is_not_planted() -> None:
    t = np.arange(0, 1.0, 0.1)
    ankles = np.zeros((t.size, 1, 2, 3))
    ankles[..., 1] = 0.08 + 0.02 * (np.arange(t.size) % 2)[:, None, None]  # every other up
    ankles[..., 0] = t[:, None, None]  # always moving 1 m/s
    skate = foot_skate(t, ankles)
    assert math.isnan(skate.mean_speed) and skate.planted_share == 0.0
    assert foot_skate(t, ankles, tolerance=0.03).mean_speed == pytest.approx(1.0)
