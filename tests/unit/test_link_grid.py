"""Link's grid from samples (pure), the conductor's precedence among grids, and the play
under the pads on a Link grid; the session itself is tested with real peers in
``tests/integration/test_link.py``."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_conductor import PLAYS

from rhycap_live.core.commands import PlaySettings
from rhycap_live.core.conductor import Conductor
from rhycap_live.core.events import MidiEvent
from rhycap_live.core.link_grid import LinkGrid, LinkSample
from rhycap_live.core.play_cursor import PlayCursor
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.formats.play import load_play


def session(t: float, bpm: float, beat0: float) -> LinkSample:
    """A session at constant ``bpm`` that was at beat ``beat0`` at run time 0."""
    return LinkSample(t, beat0 + t * bpm / 60.0, bpm)


@given(
    bpm=st.floats(40.0, 240.0),
    beat0=st.floats(-100.0, 100.0),
    t=st.floats(0.0, 30.0),
    q=st.sampled_from([3.0, 4.0, 7.0]),
)
def test_lines_are_the_sessions_sixteenths_and_line_0_a_bar(
    bpm: float, beat0: float, t: float, q: float
) -> None:
    grid = LinkGrid(100.0, quantum=q)
    grid.feed(session(0.0, bpm, beat0))
    grid.feed(session(t, bpm, beat0))
    i, t_line = grid.nearest_line(t + 0.01)
    beat = beat0 + t_line * bpm / 60.0
    assert 4 * beat == pytest.approx(round(4 * beat), abs=1e-6)  # a sixteenth of the session
    assert abs(t_line - t - 0.01) <= grid.sixteenth(t) / 2 + 1e-9
    origin = beat0 + grid.line_time(0) * bpm / 60.0
    assert origin / q == pytest.approx(round(origin / q), abs=1e-6)  # a Link bar
    # the first bar from the start; a session a hair (float noise, under a microsecond: the
    # trace's resolution) past a bar line counts as on it
    assert -1e-6 <= grid.line_time(0) < q * 60.0 / bpm + 1e-9
    assert grid.line_time(i) == pytest.approx(t_line)
    assert grid.bpm(t) == bpm


def test_a_timeline_jump_starts_the_count_on_the_next_bar_a_tempo_change_does_not() -> None:
    grid = LinkGrid(120.0)
    grid.feed(LinkSample(0.0, 0.3, 120.0))  # alone: line 0 at beat 4
    assert grid.line_time(0) == pytest.approx((4 - 0.3) * 0.5)
    grid.feed(LinkSample(1.0 / 60, 0.3 + 1 / 30 + 0.03, 140.0))  # a tempo change between frames
    assert grid.line_time(0) == pytest.approx(1 / 60 + (4 - 0.3 - 1 / 30 - 0.03) * 60 / 140)
    grid.feed(LinkSample(0.5, -1.36, 140.0))  # joined a session: its timeline
    assert grid.line_time(0) == pytest.approx(0.5 + 1.36 * 60 / 140)
    assert grid.peers == 0 and grid.status() == "link: 0 peers"


def test_our_tempo_keeps_the_beat_and_waits_for_the_session() -> None:
    grid = LinkGrid(120.0)
    grid.feed(LinkSample(0.0, 0.0, 120.0, peers=1))
    line_before = grid.nearest_line(1.0)
    grid.propose(1.0, 90.0)
    assert grid.beat_at(1.0) == pytest.approx(2.0)  # continuous at the change
    assert grid.nearest_line(1.0) == pytest.approx(line_before)
    assert grid.line_time(12) == pytest.approx(1.0 + 1.0 * 60 / 90)
    assert grid.bpm(1.0) == 90.0 and grid.changed_at(2.0) == 1.0
    assert grid.take_proposals() == [(1.0, 90.0)]
    assert grid.take_proposals() == []
    grid.propose(2.0, 5000.0)  # as Link clamps it
    assert grid.take_proposals() == [(2.0, 999.0)] and grid.bpm(2.0) == 999.0
    assert grid.status() == "link: 1 peer"


def test_start_stop_sync_counts_from_the_bar_the_session_started_on() -> None:
    grid = LinkGrid(120.0, start_stop=True)
    grid.feed(LinkSample(0.0, 1.0, 120.0))
    assert grid.waiting and grid.status() == "link: 0 peers, stopped"
    grid.feed(LinkSample(1.0, 3.0, 120.0, playing=True, start_beat=7.9999999))  # to start
    assert not grid.waiting
    assert grid.line_time(0) == pytest.approx(1.0 + (8.0 - 3.0) * 0.5)  # on beat 8, a bar
    grid.feed(LinkSample(4.0, 9.0, 120.0, playing=False))
    assert grid.waiting
    grid.feed(LinkSample(5.0, 11.0, 120.0, playing=True, start_beat=10.5))
    assert grid.line_time(0) == pytest.approx(5.0 + (12.0 - 11.0) * 0.5)


def test_bad_tempo_and_quantum_are_refused() -> None:
    with pytest.raises(ValueError, match="quantum"):
        LinkGrid(120.0, quantum=0.0)
    grid = LinkGrid(120.0)
    for bpm in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="tempo"):
            grid.feed(LinkSample(0.0, 0.0, bpm))


def _conductor() -> Conductor:
    c = Conductor(default_mapping(), 1, 100.0)
    c.link = LinkGrid(100.0)
    return c


def test_a_running_clock_wins_over_link_which_wins_over_the_free_grid() -> None:
    c = _conductor()
    assert c.grid is c.link  # following Link: it holds the grid from the start
    c.follow_link(LinkSample(0.0, 0.0, 128.0, peers=1))
    assert c.grid is c.link and c.tempo_source == "link" and c.bpm(0.0) == 128.0
    c.feed(MidiEvent(0.1, "daw", "start"))
    for k in range(30):
        c.feed(MidiEvent(0.1 + k * 60 / (24 * 90), "daw", "clock"))
    assert c.grid is c.clock and c.tempo_source == "clock"
    c.set_tempo(1.0, 140.0, "fixed")  # the + key: the clock holds, Link is left alone
    assert c.link is not None and c.link.proposals == []
    c.feed(MidiEvent(1.5, "daw", "stop"))
    c.follow_link(LinkSample(1.5, 3.2, 128.0, peers=1))
    assert c.grid is c.link and c.tempo_source == "link"


def test_taps_and_keys_go_to_the_session_while_link_holds_the_grid() -> None:
    c = _conductor()
    c.follow_link(LinkSample(0.0, 0.0, 100.0, peers=1))
    for k in range(4):  # the General MIDI cowbell taps 150 BPM
        c.feed(MidiEvent(1.0 + 0.4 * k, "kit", "note_on", 10, 56, 100))
    assert c.link is not None
    assert c.link.take_proposals() == [(pytest.approx(2.2), pytest.approx(150.0))]
    assert c.bpm(2.3) == pytest.approx(150.0) and c.tempo_source == "link"
    assert c.tempo_since(3.0) == pytest.approx(2.2)
    c.set_tempo(3.0, 154.0, "fixed")  # the + key
    assert c.link.take_proposals() == [(3.0, 154.0)]
    assert c.free.bpm(3.0) == 100.0  # the free grid is not what moved


def test_the_play_waits_for_the_sessions_start_and_begins_on_its_bar() -> None:
    play = load_play(PLAYS / "sneaking_lion.toml")
    grid = LinkGrid(play.tempo_bpm, start_stop=True)
    cursor = PlayCursor(play, 1, PlaySettings())
    first = min(a.column for a in [*play.stance, *play.gesture])
    grid.feed(LinkSample(0.0, 0.0, 120.0))
    assert cursor.due(grid, 0.0) == []
    got = []
    for k in range(1, 200):  # the session starts at 0.5 s, on beat 1: our line 0 at beat 4
        t = k / 60
        playing = t >= 0.5
        grid.feed(LinkSample(t, 2 * t, 120.0, playing, 1.0 if playing else None))
        got += cursor.due(grid, t)
    assert got and got[0].t == pytest.approx(2.0 + first * 0.125)
    assert all(4 * (2 * a.t) == pytest.approx(round(8 * a.t)) for a in got)  # on lines
