"""Which hits the run sounds: a play's beat tracks, a replay's recorded hits, not a live kit."""

from __future__ import annotations

from pathlib import Path

from rhycap_live.app import Show, build_director
from rhycap_live.core.commands import PlaySettings
from rhycap_live.core.conductor import Conductor
from rhycap_live.core.events import MidiEvent
from rhycap_live.core.mapping import Mapping
from rhycap_live.formats.play import load_play
from rhycap_live.formats.smf import Recording
from rhycap_live.show.audio import sounds_of
from rhycap_live.show.soundtrack import play_sounds

REPO = Path(__file__).resolve().parents[2]


def show_of(**kwargs: object) -> Show:
    director = build_director(None)
    conductor = Conductor(Mapping("test"), 1, 100.0)
    return Show(director, None, conductor, **kwargs)  # type: ignore[arg-type]


def test_a_play_sounds_its_beat_tracks_and_a_replay_its_hits() -> None:
    play = load_play(REPO / "plays" / "sneaking_lion.toml")
    assert sounds_of(show_of(plays=[play])) == play_sounds([play], PlaySettings())
    events = (
        MidiEvent(0.5, "f", "note_on", 10, 36, 100),
        MidiEvent(0.6, "f", "note_off", 10, 36, 0),
        MidiEvent(1.0, "f", "note_on", 10, 38, 80),
    )
    recording = Recording(events, ((0.0, 120.0),), 2.0, "f")
    sounds = sounds_of(show_of(recording=recording))
    assert [(s.t, s.instrument) for s in sounds] == [(0.5, "drum"), (1.0, "strike")]
    assert sounds_of(show_of(plays=[play], clock=lambda: 0.0)) == []  # live: the kit sounds
