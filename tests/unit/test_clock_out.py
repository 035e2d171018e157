"""The clock out's plan (``core.clock_out``): pulses from the grid, the transport, a tempo
change mid-beat. Pure: the plan is stepped by hand, as the sender steps it."""

from __future__ import annotations

import itertools
import time

import pytest

from rhycap_live.core.clock_out import (
    CLOCK,
    CONTINUE,
    MIN_GAP,
    START,
    START_LEAD,
    STOP,
    ClockOutPlan,
    PulseMap,
    Send,
    pulse_map,
    song_position,
)
from rhycap_live.core.tempo import ClockFollower, FreeGrid
from rhycap_live.live.clock_out import wall_origin
from rhycap_live.run.clock import WallClock


def run_plan(plan: ClockOutPlan, maps: list[tuple[float, PulseMap]], until: float) -> list[Send]:
    """Step ``plan`` as the sender does: each send at its time under the newest map whose
    time has come (``maps``: (from when, map), in time order)."""
    sent: list[Send] = []
    now = maps[0][0]
    while True:
        current = [m for t, m in maps if t <= now][-1]
        send = plan.next(current, now)
        coming = [t for t, _ in maps if now < t <= send.t]
        if coming:  # a new map arrives before the send is due: ask again then
            now = coming[0]
            continue
        if send.t > until:
            return sent
        now = max(now, send.t)
        plan.sent(send, now)
        sent.append(send)


def pulses(sent: list[Send]) -> list[Send]:
    return [s for s in sent if s.pulse is not None]


@pytest.mark.parametrize("bpm", [60.0, 100.0, 133.0, 250.0])
def test_pulses_fall_on_the_free_grid_24_a_quarter(bpm: float) -> None:
    grid = FreeGrid(bpm)
    plan = ClockOutPlan()
    sent = run_plan(plan, [(0.0, pulse_map(grid, 0.0))], until=8 * 60.0 / bpm)
    clocks = pulses(sent)
    for s in clocks:
        line, rest = divmod(s.pulse, 6)
        assert s.messages == ((CLOCK,),)
        want = grid.line_time(line) + rest * grid.sixteenth(0.0) / 6
        assert s.t == pytest.approx(want, abs=1e-9)
    gaps = [b.t - a.t for a, b in itertools.pairwise(clocks)]
    assert gaps == pytest.approx([60.0 / (24 * bpm)] * len(gaps))
    assert [b.pulse - a.pulse for a, b in itertools.pairwise(clocks)] == [1] * len(gaps)


def test_the_transport_starts_at_the_origin_with_start() -> None:
    grid = FreeGrid(120.0, origin=0.5)  # line 0 comes after the lead
    sent = run_plan(ClockOutPlan(), [(0.0, pulse_map(grid, 0.0))], until=1.0)
    assert sent[0].messages == ((START,),)
    assert sent[1].pulse == 0 and sent[1].t == pytest.approx(0.5)
    assert sent[0].t < sent[1].t


def test_later_the_transport_starts_on_a_bar_with_its_song_position() -> None:
    grid = FreeGrid(120.0)  # a sixteenth 0.125 s, a bar 2 s
    now = 3.0
    sent = run_plan(ClockOutPlan(), [(now, pulse_map(grid, now))], until=5.0)
    assert sent[0].messages == (song_position(32), (CONTINUE,))
    assert sent[0].messages[0] == (0xF2, 32, 0)
    first = sent[1]
    assert first.pulse == 6 * 32 and first.t == pytest.approx(4.0)
    assert sent[0].t < first.t


def test_a_bar_too_close_to_now_is_skipped() -> None:
    grid = FreeGrid(120.0)
    now = 4.0 - START_LEAD / 2  # bar 2 is less than the lead away
    sent = run_plan(ClockOutPlan(), [(now, pulse_map(grid, now))], until=7.0)
    assert sent[0].messages[0] == song_position(48)


def test_song_position_wraps_on_a_bar() -> None:
    assert song_position(16384 + 32) == song_position(32)
    assert song_position(0x3FFF) == (0xF2, 0x7F, 0x7F)


@pytest.mark.parametrize("new_bpm", [80.0, 140.0, 240.0])
@pytest.mark.parametrize("where", [0.1, 0.5, 0.9])
def test_a_tap_mid_beat_bends_the_pulses_without_burst_or_gap(new_bpm: float, where: float) -> None:
    """The tempo changes at a tap inside a sixteenth, learnt a frame (16 ms) later: the
    pulses go on from where they were at the new tempo, never closer than MIN_GAP."""
    grid = FreeGrid(120.0)
    tap = 2.0 + where * grid.sixteenth(0.0)
    maps = [(0.0, pulse_map(grid, 0.0))]
    grid.set_tempo(tap, new_bpm)
    learnt = tap + 1 / 60
    maps.append((learnt, pulse_map(grid, learnt)))
    clocks = pulses(run_plan(ClockOutPlan(), maps, until=6.0))
    old, new = 60.0 / (24 * 120.0), 60.0 / (24 * new_bpm)
    gaps = [b.t - a.t for a, b in itertools.pairwise(clocks)]
    assert min(gaps) >= MIN_GAP * min(old, new) - 1e-12
    assert max(gaps) <= max(old, new) * 1.5
    assert [b.pulse - a.pulse for a, b in itertools.pairwise(clocks)] == [1] * len(gaps)
    # a beat after the tap the pulses are the grid's again, exactly
    for s in clocks:
        if s.t > tap + 0.5:
            line, rest = divmod(s.pulse, 6)
            want = grid.line_time(line) + rest * grid.sixteenth(s.t) / 6
            assert s.t == pytest.approx(want, abs=1e-9)


def frame_maps(grid: FreeGrid, until: float, fps: float = 60.0) -> list[tuple[float, PulseMap]]:
    """The maps the sink hands over, frame by frame: only those that change the pulses."""
    maps: list[tuple[float, PulseMap]] = []
    for k in range(int(until * fps) + 1):
        m = pulse_map(grid, k / fps)
        if not maps or not m.same_as(maps[-1][1]):
            maps.append((k / fps, m))
    return maps


def test_a_tempo_change_on_a_line_of_a_tempo_map_is_exact() -> None:
    """A tempo map changes on a line between two frames: the frame before it hands over
    a map whose two periods give the pulses on both sides of the line at once."""
    grid = FreeGrid(100.0)
    change = grid.line_time(41)  # 6.15 s: not on a frame
    grid.set_tempo(change, 150.0)
    maps = frame_maps(grid, change + 1.0)
    assert len(maps) == 2  # the start, and the frame before the change
    clocks = pulses(run_plan(ClockOutPlan(), maps, until=change + 1.0))
    for s in clocks:
        line, rest = divmod(s.pulse, 6)
        want = grid.line_time(line) + rest * grid.sixteenth(grid.line_time(line)) / 6
        assert s.t == pytest.approx(want, abs=1e-9)
    assert any(s.t > change for s in clocks) and any(s.t < change for s in clocks)


def test_a_map_that_moves_the_song_stops_and_restarts_on_a_bar() -> None:
    """A clock in starts: the grid is now the clock's (a new song: its lines are counted
    from its Start): Stop, then a position and Continue on its next bar."""
    free = FreeGrid(120.0)
    clock = ClockFollower(default_bpm=120.0)
    maps = [(3.0, pulse_map(free, 3.0))]
    clock.start(6.03)
    for k in range(48 * 6):
        clock.clock(6.03 + k * 60.0 / (24 * 120.0))
    maps.append((6.1, pulse_map(clock, 6.1, song=1)))
    sent = run_plan(ClockOutPlan(), maps, until=9.0)
    kinds = [s.messages[-1] for s in sent]
    stop = kinds.index((STOP,))
    assert sent[stop].t == pytest.approx(6.1)
    assert kinds[stop + 1] == (CONTINUE,)
    line = sent[stop + 1].messages[0][1] + 128 * sent[stop + 1].messages[0][2]
    assert line % 16 == 0
    restart = sent[stop + 2]
    assert restart.pulse == 6 * line
    assert restart.t == pytest.approx(clock.line_time(line), abs=1e-9)


def test_a_tempo_learnt_a_little_late_catches_up_at_most_twice_as_fast() -> None:
    """A tap from 100 to 150 BPM learnt 0.2 s late (a slow frame): the next pulses are
    overdue by less than a sixteenth; they come at most twice as fast until they are on
    the grid again, and the clock never stops."""
    grid = FreeGrid(100.0)
    maps = [(0.0, pulse_map(grid, 0.0))]
    grid.set_tempo(4.0, 150.0)
    maps.append((4.2, pulse_map(grid, 4.2)))
    sent = run_plan(ClockOutPlan(), maps, until=7.0)
    assert all(s.messages[-1] != (STOP,) for s in sent)
    clocks = pulses(sent)
    gaps = [b.t - a.t for a, b in itertools.pairwise(clocks)]
    assert min(gaps) == pytest.approx(MIN_GAP * 60.0 / (24 * 150.0))
    for s in (s for s in clocks if s.t > 5.0):
        line, rest = divmod(s.pulse, 6)
        assert s.t == pytest.approx(grid.line_time(line) + rest * grid.sixteenth(5.0) / 6)


def test_a_tempo_learnt_after_a_long_stall_restarts_on_a_bar() -> None:
    """Learnt a second late, the pulses would be more than a sixteenth behind: rather
    than race to catch up, Stop, then a position and Continue on the grid's next bar."""
    grid = FreeGrid(100.0)
    maps = [(0.0, pulse_map(grid, 0.0))]
    grid.set_tempo(4.0, 150.0)
    maps.append((5.0, pulse_map(grid, 5.0)))
    sent = run_plan(ClockOutPlan(), maps, until=8.0)
    kinds = [s.messages[-1] for s in sent]
    stop = kinds.index((STOP,))
    assert sent[stop].t == pytest.approx(5.0) and kinds[stop + 1] == (CONTINUE,)
    for s in pulses(sent[stop:]):
        line, rest = divmod(s.pulse, 6)
        assert s.t == pytest.approx(grid.line_time(line) + rest * grid.sixteenth(5.0) / 6)
    gaps = [b.t - a.t for a, b in itertools.pairwise(pulses(sent[stop:]))]
    assert gaps == pytest.approx([60.0 / (24 * 150.0)] * len(gaps))


def test_same_as_ignores_a_new_anchor_on_the_same_pulses() -> None:
    grid = FreeGrid(120.0)
    a, b = pulse_map(grid, 1.0), pulse_map(grid, 1.3)
    assert a.anchor != b.anchor and b.same_as(a)
    assert not pulse_map(grid, 1.3, song=1).same_as(a)
    grid.set_tempo(1.31, 121.0)
    assert not pulse_map(grid, 1.32).same_as(a)


def test_pulse_map_anchor_is_the_next_line() -> None:
    grid = FreeGrid(120.0)
    m = pulse_map(grid, 1.01)
    assert m.anchor == 6 * 9 and m.t == pytest.approx(1.125)
    assert m.first_at(1.01) == 6 * 8 + 1
    assert m.time(m.first_at(1.01)) >= 1.01
    assert m.time(m.first_at(1.01) - 1) < 1.01


def test_the_origin_of_a_clock_on_another_time_base_is_given_on_time_monotonic() -> None:
    """A ``--link`` show's clock counts on Link's clock, not ``time.monotonic``."""
    plain = WallClock(started=True)
    assert wall_origin(plain) == plain.origin
    other = WallClock(lambda: time.monotonic() + 5000.0, started=True)
    origin = wall_origin(other)
    assert origin is not None
    assert origin == pytest.approx(other.origin - 5000.0, abs=0.001)
    assert wall_origin(WallClock()) is None  # not started
