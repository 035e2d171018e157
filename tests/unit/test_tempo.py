"""Tempo and grid (``rhycap_live.core.tempo``): MIDI clock following, tap tempo, free grid."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rhycap_live.core.events import MidiEvent
from rhycap_live.core.rhythm import sixteenth_seconds
from rhycap_live.core.tempo import (
    LOST_MIN_S,
    ClockFollower,
    FreeGrid,
    Grid,
    TapTempo,
    estimate_period,
    fold_intervals,
)

seeds = st.integers(min_value=0, max_value=2**32 - 1)


def clock_times(
    tempi: list[float] | np.ndarray, t0: float = 1.0, jitter: float = 0.0, seed: int = 0
) -> np.ndarray:
    """Arrival times of ``len(tempi) + 1`` clocks, interval ``k`` at tempo ``tempi[k]`` BPM,
    each clock displaced by uniform jitter of ``±jitter`` seconds."""
    periods = 60.0 / (24.0 * np.asarray(tempi, dtype=np.float64))
    times = t0 + np.concatenate([[0.0], np.cumsum(periods)])
    rng = np.random.default_rng(seed)
    return times + rng.uniform(-jitter, jitter, len(times))


def started(times: np.ndarray | list[float], t_start: float = 0.5) -> ClockFollower:
    f = ClockFollower()
    f.start(t_start)
    for t in times:
        f.clock(float(t))
    return f


def ramp_tempi(a: float, b: float) -> np.ndarray:
    """4 beats at ``a``, a 4-beat ramp linear in beats to ``b``, 4 beats at ``b``."""
    ramp = a + (b - a) * (np.arange(96) + 0.5) / 96.0
    return np.concatenate([np.full(96, a), ramp, np.full(96, b)])


# -- the tempo estimate --------------------------------------------------------------------


@settings(deadline=None)
@given(bpm=st.floats(min_value=60.0, max_value=200.0), seed=seeds)
def test_clock_tempo_holds_within_half_a_bpm_under_1ms_jitter(bpm: float, seed: int) -> None:
    times = clock_times([bpm] * (24 * 8), jitter=1e-3, seed=seed)
    f = ClockFollower()
    f.start(0.5)
    for k, t in enumerate(times):
        f.clock(float(t))
        if k >= 2 * 24:  # from two beats in
            assert abs(f.bpm(float(t)) - bpm) < 0.5
    assert abs(f.bpm(float(times[-1])) - bpm) < 0.2  # after 8 beats


def test_clock_tempo_at_120_is_exact_without_jitter() -> None:
    f = started(clock_times([120.0] * 48))
    assert f.estimate == pytest.approx(120.0, rel=1e-9)
    assert f.window == 49


@settings(deadline=None, max_examples=50)
@given(seed=seeds, up=st.booleans())
def test_clock_tempo_follows_a_ramp_within_a_beat(seed: int, up: bool) -> None:
    a, b = (100.0, 140.0) if up else (140.0, 100.0)
    tempi = ramp_tempi(a, b)
    times = clock_times(tempi, jitter=1e-3, seed=seed)
    f = ClockFollower()
    f.start(0.5)
    estimates = []
    for t in times:
        f.clock(float(t))
        estimates.append(f.bpm(float(t)))
    true = np.concatenate([[a], tempi])  # tempo of the interval ending at clock k
    for k in range(96 + 24, 192 + 1):  # in the ramp, from its second beat
        lo, hi = sorted((true[k - 24], true[k]))  # the tempo within the last beat
        assert lo - 1.0 <= estimates[k] <= hi + 1.0
    assert abs(estimates[192 + 24] - b) < 2.0  # one beat after the ramp's end
    assert abs(estimates[-1] - b) < 0.5


def test_a_young_run_holds_the_old_tempo_unless_it_clearly_differs() -> None:
    f = started(clock_times([120.0] * 96))  # until 3.0 s
    f.stop(3.1)
    f.resume(4.0)
    for t in clock_times([121.0] * 20, t0=4.01):  # 0.8 % faster: held for a beat
        f.clock(float(t))
    assert f.estimate == pytest.approx(120.0)
    f.stop(6.0)
    f.resume(7.0)
    times = clock_times([150.0] * 20, t0=7.01)
    for k, t in enumerate(times):  # 25 % faster: shows after half a beat
        f.clock(float(t))
        if k + 1 == 11:
            assert f.estimate == pytest.approx(120.0)
    assert f.estimate == pytest.approx(150.0)


def test_estimate_period_of_too_few_clocks_is_none() -> None:
    assert estimate_period(np.array([1.0])) is None
    assert estimate_period(np.array([1.0, 1.0, 1.0])) is None
    fit = estimate_period(np.array([1.0, 1.5]))
    assert fit is not None
    assert fit[0] == pytest.approx(0.5)


# -- transport and position ----------------------------------------------------------------


def test_start_resets_and_the_first_clock_is_line_zero() -> None:
    f = ClockFollower()
    assert f.status(0.0) == "no clock"
    assert not f.running
    times = clock_times([120.0] * 12)  # 13 clocks
    f = started(times)
    assert f.running
    assert f.tick == 13
    assert f.status(float(times[-1])) == "running"
    assert f.line_time(0) == times[0]
    assert f.line_time(1) == times[6]
    assert f.line_time(2) == times[12]
    f.start(float(times[-1]) + 0.01)
    assert f.tick == 0


def test_a_grid_line_is_every_6_clocks() -> None:
    times = clock_times([120.0] * 60)  # exact: a clock every 1/48 s
    f = started(times)
    for k in range(0, 61, 6):
        assert f.nearest_line(float(times[k]) + 0.004) == (k // 6, times[k])
        assert f.nearest_line(float(times[k]) - 0.004) == (k // 6, times[k])
        assert f.grid_time(float(times[k]) + 0.06) == times[k]
    t_last = float(times[-1])  # clock 60 is line 10; the next lines are predicted
    assert f.line_time(11) == pytest.approx(t_last + 0.125)
    i, t_line = f.nearest_line(t_last + 0.1)
    assert i == 11
    assert t_line == pytest.approx(t_last + 0.125)
    assert f.sixteenth(t_last) == pytest.approx(0.125)


def test_stop_freezes_and_continue_resumes_from_the_stop_position() -> None:
    times = clock_times([120.0] * 40)  # 41 clocks: position 41
    f = started(times)
    t_stop = float(times[-1]) + 0.01
    f.stop(t_stop)
    assert not f.running
    assert f.status(t_stop) == "stopped"
    for t in clock_times([120.0] * 10, t0=t_stop + 0.01):  # clock goes on while stopped
        f.clock(float(t))
    assert f.tick == 41
    assert f.nearest_line(5.0) == (7, 5.0)  # frozen: the hit's line is at the hit
    assert f.line_time(7) is None
    f.resume(6.0)
    assert f.running
    more = clock_times([120.0] * 7, t0=6.01)
    for t in more:
        f.clock(float(t))
    assert f.tick == 49
    assert f.line_time(7) == more[1]  # position 42 = line 7
    assert f.line_time(8) == more[7]  # position 48 = line 8


def test_song_position_moves_the_position_while_stopped_only() -> None:
    f = started(clock_times([120.0] * 10))
    f.song_position(2.0, 32)
    assert f.tick == 11  # ignored while running
    f.stop(2.1)
    f.song_position(2.2, 32)  # 32 sixteenths = bar 3
    assert f.tick == 192
    f.resume(2.3)
    times = clock_times([120.0] * 6, t0=2.31)
    for t in times:
        f.clock(float(t))
    assert f.line_time(32) == times[0]
    assert f.line_time(33) == times[6]
    f.stop(3.0)
    with pytest.raises(ValueError):
        f.song_position(3.1, -1)


def test_feed_takes_midi_events() -> None:
    f = ClockFollower()
    events = [MidiEvent(0.0, "p", "songpos", position=4), MidiEvent(0.1, "p", "continue")]
    events += [MidiEvent(float(t), "p", "clock") for t in clock_times([100.0] * 30, t0=0.2)]
    events += [MidiEvent(1.1, "p", "note_on", channel=10, note=38, velocity=90)]
    for e in events:
        f.feed(e)
    assert f.running
    assert f.tick == 24 + 31
    assert f.estimate == pytest.approx(100.0)
    f.feed(MidiEvent(1.2, "p", "stop"))
    assert not f.running
    f.feed(MidiEvent(1.3, "p", "start"))
    assert f.running
    assert f.tick == 0


def test_clock_without_transport_only_measures_unless_assumed_running() -> None:
    times = clock_times([90.0] * 30)
    f = ClockFollower()
    for t in times:
        f.clock(float(t))
    assert not f.running
    assert f.tick == 0
    assert f.status(float(times[-1])) == "stopped"
    assert f.estimate == pytest.approx(90.0)
    g = ClockFollower(assume_running=True)
    for t in times:
        g.clock(float(t))
    assert g.running
    assert g.tick == 31
    assert g.line_time(0) == times[0]


def test_clock_lost_after_the_threshold_holds_the_tempo() -> None:
    times = clock_times([140.0] * 96, jitter=1e-3, seed=3)
    f = started(times)
    last = float(times[-1])
    held = f.bpm(last)
    assert abs(held - 140.0) < 0.5
    assert not f.lost(last + LOST_MIN_S - 0.001)
    assert f.lost(last + LOST_MIN_S + 0.001)
    assert f.status(last + 1.0) == "clock lost"
    assert f.bpm(last + 10.0) == held
    # The grid goes on from the last clock at the held tempo.
    i, t_line = f.nearest_line(last + 1.0)
    assert t_line == pytest.approx(last + (6 * i - 96) * 60.0 / (24.0 * held))
    assert abs(t_line - (last + 1.0)) <= 0.5 * sixteenth_seconds(held) + 1e-9
    # The clock comes back slower: a new run, which shows once it clearly differs.
    back = clock_times([100.0] * 30, t0=last + 2.0)
    for t in back:
        f.clock(float(t))
    assert f.status(float(back[-1])) == "running"
    assert f.estimate == pytest.approx(100.0)


def test_lost_threshold_is_three_periods_below_30_bpm() -> None:
    f = started(clock_times([20.0] * 30))  # a clock every 125 ms
    last = 1.0 + 30 * 0.125
    assert not f.lost(last + 0.37)
    assert f.lost(last + 0.38)


def test_start_without_clock_is_lost_after_the_threshold() -> None:
    f = ClockFollower(default_bpm=100.0)
    f.start(1.0)
    assert f.status(1.1) == "running"
    assert f.nearest_line(1.1) == (0, 1.1)
    assert f.status(1.3) == "clock lost"
    assert f.bpm(1.3) == 100.0


def test_time_must_not_go_backwards() -> None:
    f = started([1.0, 1.02])
    with pytest.raises(ValueError):
        f.clock(1.01)
    with pytest.raises(ValueError):
        ClockFollower(default_bpm=0.0)


# -- tap tempo -----------------------------------------------------------------------------


def taps(tap: TapTempo, times: list[float]) -> list[float | None]:
    return [tap.tap(t) for t in times]


def test_steady_taps_give_the_tempo_from_the_fourth() -> None:
    tap = TapTempo()
    out = taps(tap, [0.0, 0.5, 1.0, 1.5, 2.0])
    assert out[:3] == [None, None, None]
    assert out[3] == pytest.approx(120.0)
    assert out[4] == pytest.approx(120.0)
    assert tap.bpm == pytest.approx(120.0)


@given(
    bpm=st.floats(min_value=32.0, max_value=290.0),  # jitter may push 300 out of range
    n=st.integers(min_value=4, max_value=16),
    seed=seeds,
)
def test_jittered_taps_give_the_tempo_within_2_percent(bpm: float, n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    times = np.arange(n) * 60.0 / bpm + rng.uniform(-0.005, 0.005, n)
    tap = TapTempo()
    out = taps(tap, [float(t) for t in times])
    assert out[-1] is not None
    assert out[-1] == pytest.approx(bpm, rel=0.02)


def test_an_outlier_tap_is_rejected() -> None:
    tap = TapTempo()
    taps(tap, [0.0, 0.5, 1.0, 1.5, 2.0])
    assert tap.tap(2.65) is not None  # 150 ms late: both its intervals are outliers
    assert tap.bpm == pytest.approx(120.0)
    assert tap.tap(3.0) == pytest.approx(120.0)
    tap = TapTempo()
    out = taps(tap, [0.0, 0.5, 1.0, 1.15, 1.5, 2.0, 2.5])  # a stray tap at 1.15
    assert out[-1] == pytest.approx(120.0)


def test_half_time_and_double_time_keep_the_tempo() -> None:
    tap = TapTempo()
    taps(tap, [0.0, 0.5, 1.0, 1.5])
    out = taps(tap, [2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5])  # half time
    assert out == [pytest.approx(120.0)] * 8
    out = taps(tap, [9.75, 10.0, 10.25, 10.5, 10.75, 11.0, 11.25, 11.5])  # double time
    assert out == [pytest.approx(120.0)] * 8
    out = taps(tap, [12.5, 13.0, 13.5])  # a missed tap at 12.0 changes nothing
    assert out == [pytest.approx(120.0)] * 3


def test_a_pause_starts_a_new_count() -> None:
    tap = TapTempo()
    taps(tap, [0.0, 0.5, 1.0, 1.5])
    out = taps(tap, [3.6, 4.6, 5.6, 6.6])  # a 2.1 s pause, then 60 BPM: not folded
    assert out[:3] == [None, None, None]
    assert tap.bpm is not None
    assert out[3] == pytest.approx(60.0)
    assert tap.count == 4
    tap.reset()
    assert tap.count == 0
    assert tap.bpm == pytest.approx(60.0)


def test_flams_are_ignored_and_the_range_is_enforced() -> None:
    tap = TapTempo()
    taps(tap, [0.0, 0.5, 1.0, 1.5])
    assert tap.tap(1.52) is None  # a flam
    assert tap.tap(2.0) == pytest.approx(120.0)
    fast = TapTempo()
    assert taps(fast, [0.0, 0.1, 0.2, 0.3]) == [None] * 4  # 600 BPM
    assert fast.bpm is None
    with pytest.raises(ValueError):
        tap.tap(1.0)
    with pytest.raises(ValueError):
        TapTempo(min_bpm=200.0, max_bpm=100.0)


def test_fold_intervals() -> None:
    out = fold_intervals(np.array([0.5, 1.0, 0.25, 0.7, 0.3, 1.1]), 0.5)
    assert out.tolist() == pytest.approx([0.5, 0.5, 0.5, 0.7, 0.3, 0.55])


# -- the free grid -------------------------------------------------------------------------


def test_free_grid_lines_from_the_origin() -> None:
    grid = FreeGrid(120.0, origin=2.0)
    assert grid.sixteenth(0.0) == pytest.approx(0.125)
    assert grid.bpm(5.0) == 120.0
    assert grid.nearest_line(2.0) == (0, 2.0)
    assert grid.nearest_line(2.3) == (2, 2.25)
    assert grid.nearest_line(2.2) == (2, 2.25)
    assert grid.nearest_line(2.1) == (1, 2.125)
    assert grid.nearest_line(2.0625) == (1, 2.125)  # a tie goes to the later line
    assert grid.nearest_line(1.8) == (-2, 1.75)
    assert grid.line_time(-8) == pytest.approx(1.0)


def test_free_grid_tempo_change_keeps_the_phase() -> None:
    grid = FreeGrid(120.0, origin=0.0)
    grid.set_tempo(1.0625, 60.0)  # at line 8.5
    assert grid.position(1.0625) == pytest.approx(8.5)
    assert grid.line_time(8) == pytest.approx(1.0)
    assert grid.line_time(9) == pytest.approx(1.0625 + 0.125)  # half a new sixteenth on
    assert grid.line_time(10) == pytest.approx(1.0625 + 0.375)
    assert grid.bpm(1.0) == 120.0
    assert grid.bpm(1.1) == 60.0
    assert grid.sixteenth(1.1) == pytest.approx(0.25)
    i, t_line = grid.nearest_line(1.1)
    assert i == 9
    assert t_line == pytest.approx(1.1875)
    grid.set_tempo(2.0, 90.0)
    grid.set_tempo(2.0, 100.0)  # a second change at the same time replaces the first
    assert grid.bpm(2.0) == 100.0
    with pytest.raises(ValueError):
        grid.set_tempo(3.0, 0.0)
    with pytest.raises(ValueError):
        FreeGrid(math.nan)


def test_a_tempo_change_before_the_last_replaces_the_map_from_there() -> None:
    """A free grid refuses no time: a change before the last one (a tap into a grid that
    holds a file's whole tempo map) holds from its time on, the later changes dropped."""
    grid = FreeGrid(120.0)
    for k in range(1, 400):  # a whole song's tempo map
        grid.set_tempo(0.5 * k, 100.0 + k % 7)
    at = grid.position(26.33)
    grid.set_tempo(26.33, 80.0)
    assert grid.position(26.33) == pytest.approx(at)  # the phase is kept
    assert grid.bpm(26.0) == 100.0 + 52 % 7  # earlier changes stay
    assert grid.bpm(26.33) == grid.bpm(199.0) == 80.0
    assert grid.line_time(round(at) + 8) == pytest.approx(
        26.33 + (round(at) + 8 - at) * sixteenth_seconds(80.0)
    )
    grid.set_tempo(-1.0, 60.0)  # before the origin: the whole map
    assert grid.bpm(0.0) == grid.bpm(300.0) == 60.0


@given(
    changes=st.lists(
        st.tuples(
            st.floats(min_value=0.01, max_value=3.0), st.floats(min_value=30.0, max_value=300.0)
        ),
        max_size=6,
    ),
    probe=st.floats(min_value=-2.0, max_value=20.0),
)
def test_free_grid_position_is_continuous_and_lines_invert(
    changes: list[tuple[float, float]], probe: float
) -> None:
    grid = FreeGrid(100.0, origin=0.5)
    widest = max([sixteenth_seconds(bpm) for _, bpm in changes] + [sixteenth_seconds(100.0)])
    t = 0.5
    for dt, bpm in changes:
        t += dt
        before = grid.position(t)
        grid.set_tempo(t, bpm)
        assert grid.position(t) == pytest.approx(before, abs=1e-9)
    i, t_line = grid.nearest_line(probe)
    assert grid.position(t_line) == pytest.approx(i, abs=1e-6)
    assert abs(t_line - probe) <= 0.5 * widest + 1e-9
    assert grid.line_time(i) <= grid.line_time(i + 1)


def test_both_grids_are_grids() -> None:
    grids: list[Grid] = [FreeGrid(120.0), started(clock_times([120.0] * 30))]
    for grid in grids:
        index, t_line = grid.nearest_line(1.2)
        assert isinstance(index, int)
        assert abs(t_line - 1.2) <= 0.0625 + 1e-9
        assert grid.sixteenth(1.2) == pytest.approx(sixteenth_seconds(grid.bpm(1.2)))
