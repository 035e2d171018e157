"""The conductor: hits through the General MIDI mapping onto the grid, as director commands."""

from __future__ import annotations

from pathlib import Path

import pytest

from rhycap_live.core.commands import ActionCommand, GoalCommand
from rhycap_live.core.conductor import Conductor
from rhycap_live.core.events import MidiEvent
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.formats.play import load_play

BPM = 120.0
S16 = 60.0 / (4 * BPM)  # 0.125 s
PLAYS = Path(__file__).resolve().parents[2] / "plays"


def note(t: float, n: int, velocity: int = 100, channel: int = 10) -> MidiEvent:
    return MidiEvent(t, "kit", "note_on", channel, n, velocity)


def cc(t: float, control: int, value: int) -> MidiEvent:
    return MidiEvent(t, "kit", "control_change", 10, control=control, value=value)


def conductor(**kw: object) -> Conductor:
    return Conductor(default_mapping(), 1, BPM, **kw)  # type: ignore[arg-type]


def actions(c: Conductor, t: float) -> list[ActionCommand]:
    return [x for x in c.due(t) if isinstance(x, ActionCommand)]


def test_kick_steps_on_the_grid_alternating_legs() -> None:
    c = conductor()
    out = []
    for k in range(3):
        c.feed(note(k * 4 * S16 + 0.01, 36))  # a little late each time
        out += actions(c, k * 4 * S16 + 0.02)
    assert [a.kind for a in out] == ["stance"] * 3
    assert [a.code.side for a in out] == [1, 2, 1]
    assert all(a.source == "midi" and a.code.form == 1 and a.code.duration == 4 for a in out)
    # late hits start at once and still end on their grid line + duration
    for k, a in enumerate(out):
        assert a.t == pytest.approx(k * 4 * S16 + 0.01)
        assert a.t + a.seconds == pytest.approx(k * 4 * S16 + 4 * S16)


def test_early_hit_waits_for_its_line_and_a_newer_hit_replaces_it() -> None:
    c = conductor()
    c.feed(note(4 * S16 + 0.0, 36))  # starts a step at once, busy until 8 S16
    assert len(actions(c, 4 * S16)) == 1
    c.feed(note(5 * S16, 38, velocity=20))  # snare: a gesture, on its own slot
    c.feed(note(6 * S16 - 0.01, 36, velocity=30))  # waits: the dancer is busy
    c.feed(note(7 * S16 - 0.01, 36, velocity=120))  # replaces the waiting step
    assert [a.kind for a in actions(c, 7 * S16)] == ["gesture"]
    steps = actions(c, 8 * S16)
    assert len(steps) == 1 and steps[0].t == pytest.approx(8 * S16)
    assert steps[0].code.ex_digit == round(120 / 127 * 9)
    assert actions(c, 20.0) == []


def test_hits_report_mapping_and_grid() -> None:
    c = conductor()
    hit = c.feed(note(0.3, 38))
    assert hit is not None and hit.command == "gesture 1" and hit.grid_t == pytest.approx(0.25)
    unmapped = c.feed(note(0.5, 99))
    assert unmapped is not None and unmapped.command is None
    for other in (MidiEvent(0.6, "kit", "note_off", 10, 36, 0),
                  MidiEvent(0.6, "kit", "other", 0, detail="sysex"),
                  MidiEvent(0.6, "kit", "other", 0, detail="active_sensing")):  # fmt: skip
        assert c.feed(other) is None
    assert [a.kind for a in actions(c, 1.0)] == ["gesture"]


def test_stance_accent_and_controllers_shape_the_next_step() -> None:
    c = conductor()
    c.feed(note(0.0, 50))  # high tom: stance 5 (cross step) for the next steps
    c.feed(note(0.0, 49))  # crash: accent
    c.feed(cc(0.0, 4, 127))  # hi-hat pedal: timing 1
    c.feed(note(0.0, 36, velocity=10))
    (a,) = actions(c, 0.0)
    assert a.code.form == 5 and a.code.ex_digit == 9 and a.ex == 1.0 and a.timing == 1.0
    c.feed(note(1.0, 36, velocity=10))
    (b,) = actions(c, 1.0)
    assert b.code.form == 5 and b.code.ex_digit == 1 and b.ex == 0.5  # the accent was used


def test_tap_tempo_sets_the_free_grid() -> None:
    c = conductor()
    for k in range(5):
        c.feed(note(10.0 + k * 0.6, 56))  # cowbell: tap, 100 BPM
    assert c.tempo_source == "tap"
    assert c.bpm(13.0) == pytest.approx(100.0, abs=0.5)


def test_goal_pads_and_phrases() -> None:
    play = load_play(PLAYS / "lion_awakes.toml")
    c = conductor(phrases={"plays/lion_awakes.toml": play, "plays/sneaking_lion.toml": "gone"})
    c.feed(note(0.1, 60))  # hi bongo: goal left
    (goal,) = [x for x in c.due(0.1) if isinstance(x, GoalCommand)]
    assert goal.direction == "left" and goal.goal is None
    c.feed(note(0.3, 52))  # Chinese cymbal: the phrase starts at the next bar
    phrase = actions(c, 10.0)
    assert phrase and min(a.t for a in phrase) == pytest.approx(16 * S16)
    c.feed(note(3.0, 55))  # a phrase whose play did not load: reported, no crash
    assert any("gone" in m for m in c.messages)


def test_midi_clock_becomes_the_grid() -> None:
    c = conductor()
    c.feed(MidiEvent(0.0, "daw", "start"))
    period = 60.0 / (100.0 * 24)  # 100 BPM
    for k in range(24 * 8):
        c.feed(MidiEvent(0.001 + k * period, "daw", "clock"))
    assert c.tempo_source == "clock"
    assert c.bpm(2.0) == pytest.approx(100.0, abs=0.5)
    t = 0.001 + 24 * 4 * period + 0.01  # a hair after a beat
    hit = c.feed(note(t, 36))
    assert hit is not None and hit.grid_t == pytest.approx(0.001 + 24 * 4 * period, abs=1e-6)


def test_a_files_tempo_map_holds_against_taps_and_tempo_keys() -> None:
    """A recording's tempo map is the grid, as a running clock is live: the cowbell's taps
    are hits (their hit records say ``tap``) but move nothing, said once; the hi-hat pedal
    still sets the timing."""
    c = conductor()
    song = [(0.5 * k, 100.0 + k % 7) for k in range(420)]  # 420 changes up to 209.5 s
    c.follow_tempo_map(song, "file")
    assert c.tempo_source == "file" and c.bpm(26.4) == 100.0 + 52 % 7
    hits = [c.feed(note(26.33 + k * 0.6, 56)) for k in range(6)]  # four taps and more
    assert [h.command for h in hits if h is not None] == ["tap"] * 6
    c.set_tempo(30.0, 140.0, "fixed")  # the window's + key
    assert [c.bpm(t) for t, _ in song] == [bpm for _, bpm in song]  # the map is intact
    assert c.tempo_source == "file"
    assert list(c.messages) == [
        "tap tempo ignored: the file's tempo map sets the grid",
        "tempo change ignored: the file's tempo map sets the grid",
    ]
    c.feed(cc(31.0, 4, 127))
    c.feed(note(31.0, 36))
    (a,) = actions(c, 32.0)  # on its line
    assert a.timing == 1.0 and a.tempo_bpm == c.bpm(31.0)


def test_a_clock_in_the_file_wins_over_its_tempo_map() -> None:
    c = conductor()
    c.follow_tempo_map([(0.0, 120.0), (1.0, 90.0)], "file")
    c.feed(MidiEvent(0.0, "f.mid", "start"))
    period = 60.0 / (100.0 * 24)
    for k in range(24 * 8):
        c.feed(MidiEvent(k * period, "f.mid", "clock"))
    assert c.tempo_source == "clock" and c.bpm(4.0) == pytest.approx(100.0, abs=0.5)
    c.feed(MidiEvent(24 * 8 * period, "f.mid", "stop"))
    assert c.bpm(4.0) == 90.0  # stopped: the file's map again


def test_tempo_since_gives_the_taps_own_time() -> None:
    """What a recording notes as the time of a tapped tempo: the tap, not the frame."""
    c = conductor()
    assert c.tempo_since(5.0) == 0.0
    for k in range(4):
        c.feed(note(10.0 + k * 0.6, 56))
    assert c.tempo_source == "tap" and c.tempo_since(11.81) == pytest.approx(11.8)
    c.feed(MidiEvent(12.0, "daw", "start"))
    assert c.tempo_since(12.5) == 12.5  # a running clock's tempo moves with every clock
