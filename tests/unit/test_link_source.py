"""The Link source's logic over a scripted session (a fake: the real one is tested with real
peers in ``tests/integration/test_link.py``): one sample a frame, our tempos handed to the
session before the next sample, trace lines on changes, the same frames from the same
samples."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rhycap_live.app import OPEN_STAGE, RunOptions, Show, assemble, build_director
from rhycap_live.core.events import MidiEvent
from rhycap_live.core.link_grid import LinkGrid, LinkSample
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.live.link_source import LinkedSource
from rhycap_live.run.loop import run_frames
from rhycap_live.run.source import conductor_for


class ScriptedSession:
    """A session at 120 BPM from beat 0 at run time 0 that takes our tempos; a peer joins
    at 1 s. Records what it was asked."""

    def __init__(self) -> None:
        self.asked: list[tuple[str, float, float]] = []
        self._t, self._beat, self._bpm = 0.0, 0.0, 120.0

    def sample(self, t: float) -> LinkSample:
        self.asked.append(("sample", t, 0.0))
        beat = self._beat + (t - self._t) * self._bpm / 60.0
        return LinkSample(t, beat, self._bpm, peers=int(t >= 1.0))

    def propose(self, t: float, bpm: float) -> None:
        self.asked.append(("propose", t, bpm))
        self._beat += (t - self._t) * self._bpm / 60.0
        self._t, self._bpm = t, bpm


HITS = [(0.5 + 0.4 * k, 56) for k in range(5)] + [(0.3 + 0.55 * k, 36) for k in range(5)]


def taps(t: float) -> list[MidiEvent]:
    """Cowbell taps at 150 BPM from 0.5 s (the General MIDI mapping's tap pad), and kicks."""
    hits = sorted(h for h in HITS if t - 1 / 60 < h[0] <= t)
    return [MidiEvent(x, "kit", "note_on", 10, note, 100) for x, note in hits]


def run(tmp_path: Path, name: str) -> tuple[list[dict[str, Any]], ScriptedSession]:
    director = build_director(None)  # no stage: nothing to plan
    conductor = conductor_for(director, default_mapping(), 100.0, "fixed")
    conductor.link = LinkGrid(100.0)
    session = ScriptedSession()
    source = LinkedSource(conductor, taps, None, session)  # type: ignore[arg-type]
    trace = tmp_path / name
    options = RunOptions(seconds=3.0, trace=trace)
    show = Show(director, OPEN_STAGE, conductor)
    run_frames(assemble(show, source, options, {}, None, seconds=3.0))
    return [json.loads(x) for x in trace.read_text().splitlines()], session


def test_one_sample_a_frame_and_our_tempo_in_the_frame_that_took_it(tmp_path: Path) -> None:
    lines, session = run(tmp_path, "a.jsonl")
    samples = [t for kind, t, _ in session.asked if kind == "sample"]
    assert samples == [k / 60 for k in range(181)]  # once a frame, though asked twice
    proposals = [(i, t, bpm) for i, (kind, t, bpm) in enumerate(session.asked) if kind != "sample"]
    assert [round(bpm, 6) for _, _, bpm in proposals] == [150.0, 150.0]  # the 4th and 5th taps
    for i, t, _ in proposals:  # handed over in the frame that took the tap, after its sample
        assert session.asked[i - 1][0] == "sample" and t <= session.asked[i - 1][1] < t + 1 / 60
    links = [x for x in lines if x["type"] == "link"]
    assert [(x["t"], x["tempo_bpm"], x["peers"]) for x in links] == [
        (0.0, 120.0, 0),
        (1.0, 120.0, 1),
        (round(proposals[0][1], 6), 150.0, 1),  # from the fourth tap's time
    ]
    order = [x["type"] for x in lines]
    assert order.index("link") == 1  # the first, before the first frame


def test_the_same_samples_give_the_same_trace(tmp_path: Path) -> None:
    first, _ = run(tmp_path, "a.jsonl")
    second, _ = run(tmp_path, "b.jsonl")
    assert first == second
    assert any(x["type"] == "action" for x in first)
