"""Rhythm (``rhycap_live.core.rhythm``): tempo, exaggeration and timing (the paper's formulas)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rhycap_live.core.rhythm import (
    TIMING_C,
    action_seconds,
    anticipation_seconds,
    effective_exaggeration,
    key_times,
    sixteenth_seconds,
)

digits = st.floats(min_value=0.0, max_value=0.9, allow_nan=False)
runs = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)
units = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)


# -- tempo -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("bpm", "seconds"), [(100.0, 0.15), (60.0, 0.25), (120.0, 0.125), (92.0, 60.0 / 368.0)]
)
def test_sixteenth_seconds_is_a_quarter_of_a_beat(bpm: float, seconds: float) -> None:
    assert sixteenth_seconds(bpm) == pytest.approx(seconds, rel=1e-15)
    assert 4.0 * sixteenth_seconds(bpm) == pytest.approx(60.0 / bpm, rel=1e-15)


def test_faster_tempo_gives_shorter_notes() -> None:
    assert sixteenth_seconds(132.0) < sixteenth_seconds(100.0) < sixteenth_seconds(60.0)


@pytest.mark.parametrize("sixteenths", range(1, 10))
def test_action_seconds_counts_sixteenths(sixteenths: int) -> None:
    assert action_seconds(sixteenths, 100.0) == pytest.approx(0.15 * sixteenths, rel=1e-15)
    assert action_seconds(sixteenths, 112.0) == pytest.approx(
        sixteenths * 60.0 / (4.0 * 112.0), rel=1e-15
    )


def test_four_sixteenths_last_one_beat() -> None:
    assert action_seconds(4, 92.0) == pytest.approx(60.0 / 92.0, rel=1e-15)


# -- timing ------------------------------------------------------------------------------


def test_timing_constant_is_the_papers() -> None:
    assert TIMING_C == 0.4


@pytest.mark.parametrize(("timing", "share"), [(0.0, 0.5), (0.5, 0.7), (1.0, 0.9)])
def test_anticipation_share(timing: float, share: float) -> None:
    t_a = 0.6
    assert anticipation_seconds(t_a, timing) == pytest.approx(share * t_a, rel=1e-14)
    assert anticipation_seconds(t_a, timing) == pytest.approx((0.5 + 0.4 * timing) * t_a)


@given(units, st.floats(min_value=0.01, max_value=10.0))
def test_anticipation_within_the_action(timing: float, t_a: float) -> None:
    anti = anticipation_seconds(t_a, timing)
    assert 0.5 * t_a - 1e-12 <= anti <= 0.9 * t_a + 1e-12


# -- exaggeration ------------------------------------------------------------------------


@given(digits)
def test_run_half_plays_the_script_as_written(d: float) -> None:
    assert float(effective_exaggeration(d, 0.5)) == d


@given(digits)
def test_run_zero_is_moderate_and_run_one_is_extreme(d: float) -> None:
    assert float(effective_exaggeration(d, 0.0)) == 0.0
    assert float(effective_exaggeration(d, 1.0)) == pytest.approx(1.0, abs=1e-15)


@given(digits, runs)
def test_exaggeration_formula(d: float, r: float) -> None:
    expected = d * 2.0 * r if r <= 0.5 else d + (1.0 - d) * (2.0 * r - 1.0)
    assert float(effective_exaggeration(d, r)) == pytest.approx(expected, abs=1e-15)


@given(digits, runs)
def test_exaggeration_stays_in_unit_range(d: float, r: float) -> None:
    e = float(effective_exaggeration(d, r))
    assert 0.0 <= e <= 1.0 + 1e-15


@given(digits)
def test_exaggeration_continuous_at_half(d: float) -> None:
    eps = 1e-9
    below = float(effective_exaggeration(d, 0.5 - eps))
    above = float(effective_exaggeration(d, 0.5 + eps))
    assert abs(below - d) < 1e-8
    assert abs(above - d) < 1e-8


@given(digits, runs, runs)
def test_exaggeration_monotone_in_run(d: float, r1: float, r2: float) -> None:
    lo, hi = min(r1, r2), max(r1, r2)
    assert float(effective_exaggeration(d, lo)) <= float(effective_exaggeration(d, hi)) + 1e-15


@given(digits, digits, runs)
def test_exaggeration_monotone_in_digit(d1: float, d2: float, r: float) -> None:
    lo, hi = min(d1, d2), max(d1, d2)
    assert float(effective_exaggeration(lo, r)) <= float(effective_exaggeration(hi, r)) + 1e-15


def test_exaggeration_broadcasts() -> None:
    d = np.array([0.0, 0.3, 0.9])
    r = np.array([[0.0], [0.25], [0.5], [0.75], [1.0]])
    e = effective_exaggeration(d, r)
    assert e.shape == (5, 3)
    np.testing.assert_allclose(e[2], d, atol=0.0)
    np.testing.assert_allclose(e[1], 0.5 * d, atol=1e-15)
    np.testing.assert_allclose(e[3], d + 0.5 * (1.0 - d), atol=1e-15)
    np.testing.assert_allclose(e[0], 0.0, atol=0.0)
    np.testing.assert_allclose(e[4], 1.0, atol=1e-15)


# -- key times ---------------------------------------------------------------------------

ANTI, ACT = "anticipation", "action"


@pytest.mark.parametrize("timing", [0.0, 0.5, 1.0])
@pytest.mark.parametrize(("n_anti", "n_act"), [(1, 1), (3, 4), (2, 6), (1, 2)])
def test_key_times_split_the_phases(timing: float, n_anti: int, n_act: int) -> None:
    start, t_a = 2.0, 0.6
    phases = [ANTI] * n_anti + [ACT] * n_act
    times = key_times(phases, start, t_a, timing)
    split = start + (0.5 + 0.4 * timing) * t_a
    assert times.shape == (n_anti + n_act + 1,)
    assert times[0] == start
    np.testing.assert_allclose(
        times[1 : n_anti + 1], start + (split - start) * np.arange(1, n_anti + 1) / n_anti
    )
    assert times[n_anti] == pytest.approx(split, abs=1e-12)
    np.testing.assert_allclose(
        times[n_anti + 1 :], split + (start + t_a - split) * np.arange(1, n_act + 1) / n_act
    )
    assert times[-1] == pytest.approx(start + t_a, abs=1e-12)
    assert np.all(np.diff(times) > 0.0)


def test_key_times_of_a_stance_action() -> None:
    # The SAG of a plain step: PT1 PT2 PF2 | PT3 PF1 PF3 PT1 at 100 bpm, 4 sixteenths.
    phases = [ANTI, ANTI, ANTI, ACT, ACT, ACT, ACT]
    times = key_times(phases, 0.0, action_seconds(4, 100.0), 0.5)
    np.testing.assert_allclose(times, [0.0, 0.14, 0.28, 0.42, 0.465, 0.51, 0.555, 0.6], atol=1e-12)


def test_empty_anticipation_holds_the_start_pose_until_the_split() -> None:
    start, t_a, timing = 1.0, 0.8, 1.0
    times = key_times([ACT, ACT], start, t_a, timing)
    split = start + 0.9 * t_a
    # The start pose is keyed at the split: a long hold before a sudden move.
    assert times[0] == pytest.approx(split, abs=1e-12)
    np.testing.assert_allclose(times[1:], [split + 0.5 * (start + t_a - split), start + t_a])


def test_empty_action_phase_holds_the_last_key_pose_after_the_split() -> None:
    start, t_a, timing = 1.0, 0.8, 0.0
    times = key_times([ANTI, ANTI], start, t_a, timing)
    split = start + 0.5 * t_a
    assert times[0] == start
    np.testing.assert_allclose(times[1:], [start + 0.5 * (split - start), split])
    # No key after the split: the timeline holds the last pose through the action phase.
    assert times[-1] <= start + t_a


def test_key_times_of_a_batch_are_those_of_each_action() -> None:
    phases = [ANTI, ANTI, ACT, ACT, ACT]
    lengths = np.array([0.6, 0.45, 1.2])
    timings = np.array([0.0, 0.5, 1.0])
    batch = key_times(phases, 1.25, lengths, timings)
    assert batch.shape == (3, len(phases) + 1)
    for row, length, timing in zip(batch, lengths, timings, strict=True):
        assert row.tobytes() == key_times(phases, 1.25, float(length), float(timing)).tobytes()
    held = key_times([ACT], 0.5, lengths, timings)  # no anticipation: keyed from the split
    assert held[:, 0].tolist() == (0.5 + (0.5 + 0.4 * timings) * lengths).tolist()


def test_no_posers_is_a_single_start_key() -> None:
    times = key_times([], 0.5, 0.6, 0.5)
    assert times.shape == (1,)
