"""The live show's run assembly with a fake port behind the same edge contract as
``PortInput.poll()`` and a wall clock stepped by hand: hits land in the trace, the recorder
records them, a recording replays to the same actions, and a sink that fails to open closes
what was opened before it. (The real ports are tested over JACK: test_live_jack.py.)"""

from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from manual_time import ManualTime

from rhycap_live.app import RunOptions, Show, View, ViewFactory, replay
from rhycap_live.core.events import MidiEvent
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.formats.smf import load_midi
from rhycap_live.live.recorder import Recorder, journal_path
from rhycap_live.live.show import LiveOptions, PortOpener, run_live
from rhycap_live.run.clock import WallClock
from rhycap_live.run.loop import DUE_SLACK, RunSummary
from rhycap_live.run.source import EventSource


@dataclass
class Status:
    name: str
    state: str = "connected"


@dataclass
class FakePort:
    """A port whose messages ``(t, bytes)`` arrive at their time on ``clock``."""

    clock: WallClock
    sends: list[tuple[float, tuple[int, ...]]]
    status: Status = field(default_factory=lambda: Status("fake-kit"))
    closed: bool = False
    _next: int = 0

    def poll(self) -> list[MidiEvent]:
        # what came by the frame's time (the loop runs a frame within DUE_SLACK of it)
        now, out = self.clock.now() + DUE_SLACK, []
        while self._next < len(self.sends) and self.sends[self._next][0] <= now:
            t, raw = self.sends[self._next]
            channel = (raw[0] & 0x0F) + 1
            if raw[0] & 0xF0 == 0x90:
                out.append(MidiEvent(t, "fake-kit", "note_on", channel, raw[1], raw[2], raw=raw))
            else:
                out.append(MidiEvent(t, "fake-kit", "control_change", channel, control=raw[1],
                                     value=raw[2], raw=raw))  # fmt: skip
            self._next += 1
        return out

    def close(self) -> None:
        self.closed = True


#: Kicks, snares, a crash and a tom with hi-hat pedal moves between them.
SENDS = [(0.5 + 0.21 * k, (0x99, (36, 38, 49, 45)[k % 4], 30 + 7 * k)) for k in range(12)] + [
    (0.6 + 0.21 * k, (0xB9, 4, 10 * k)) for k in range(12)
]
SENDS.sort()


def fake_ports() -> tuple[PortOpener, list[FakePort]]:
    """An opener of one fake port (as ``open_ports`` opens the real ones), and the ports."""
    ports: list[FakePort] = []

    def opener(stack: contextlib.ExitStack, clock: WallClock) -> list[EventSource]:
        port = FakePort(clock, SENDS)
        stack.callback(port.close)
        ports.append(port)
        return [port]

    return opener, ports


def live_run(
    options: RunOptions, record: Path | None = None, view: ViewFactory | None = None
) -> tuple[RunSummary, list[FakePort]]:
    """``live`` on the fake port, on a wall clock stepped by hand."""
    time = ManualTime()
    opener, ports = fake_ports()
    live = LiveOptions(virtual=("fake-kit",), record=record)
    summary = run_live(
        default_mapping(), None, options, live, view, opener, WallClock(time, time.sleep)
    )
    return summary, ports


def lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_hits_from_the_port_land_in_the_trace_with_their_arrival_times(tmp_path: Path) -> None:
    trace = tmp_path / "live.jsonl"
    summary, ports = live_run(RunOptions(seconds=4.0, trace=trace))
    hits = [line for line in lines(trace) if line["type"] == "hit"]
    notes = [(t, raw) for t, raw in SENDS if raw[0] == 0x99]
    assert [h["note"] for h in hits] == [raw[1] for _, raw in notes]
    assert [h["t"] for h in hits] == pytest.approx([t for t, _ in notes])
    assert summary.hits == len(notes) and summary.frames == 241
    assert any(line["type"] == "action" and line["source"] == "midi" for line in lines(trace))
    assert ports[0].closed


def test_the_recorder_records_every_message_and_replays_to_the_same_actions(
    tmp_path: Path,
) -> None:
    record, trace = tmp_path / "show.mid", tmp_path / "live.jsonl"
    live_run(RunOptions(seconds=4.0, trace=trace), record)
    recording = load_midi(record)
    got = [(e.t, e.raw) for e in recording.events if e.type in ("note_on", "control_change")]
    assert [raw for _, raw in got] == [raw for _, raw in SENDS]
    assert [t for t, _ in got] == pytest.approx([t for t, _ in SENDS], abs=2e-3)
    replayed = tmp_path / "replay.jsonl"
    replay(recording, default_mapping(), RunOptions(seconds=4.0, trace=replayed))

    def actions(path: Path) -> list[tuple[object, ...]]:
        return [(a["dancer"], a["kind"], a["code"], round(a["t_start"], 3))
                for a in lines(path) if a["type"] == "action"]  # fmt: skip

    assert actions(trace) == actions(replayed) != []


def test_a_sink_that_fails_to_open_closes_the_recorder_and_the_ports(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    closed: list[Path] = []
    close = Recorder.close

    def noted(self: Recorder) -> None:
        close(self)
        closed.append(self.path)

    monkeypatch.setattr(Recorder, "close", noted)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    record = tmp_path / "show.mid"
    time = ManualTime()
    opener, ports = fake_ports()
    live = LiveOptions(virtual=("fake-kit",), record=record)
    options = RunOptions(seconds=1.0, trace=blocker / "live.jsonl")
    with pytest.raises(OSError):  # the trace opens after the recorder, under a file
        run_live(default_mapping(), None, options, live, None, opener, WallClock(time, time.sleep))
    assert closed == [record] and ports[0].closed
    assert load_midi(record).events == ()  # saved whole, if empty


def test_a_view_that_fails_to_open_closes_the_ports_and_makes_nothing(tmp_path: Path) -> None:
    ports: list[FakePort] = []

    def broken_view(show: Show) -> View:
        raise RuntimeError("no GL here")

    record, trace = tmp_path / "show.mid", tmp_path / "live.jsonl"
    time = ManualTime()
    opener, ports = fake_ports()
    live = LiveOptions(virtual=("fake-kit",), record=record)
    with pytest.raises(RuntimeError, match="no GL"):
        run_live(default_mapping(), None, RunOptions(seconds=1.0, trace=trace), live,
                 broken_view, opener, WallClock(time, time.sleep))  # fmt: skip
    assert ports[0].closed
    assert not record.exists() and not trace.exists()  # the view opens first


def test_a_recording_that_cannot_be_saved_is_said_once_and_the_show_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    record = tmp_path / "show.mid"

    class Swapping(ManualTime):
        """At 2 s of show the recording's path becomes a folder (as a mistaken ``mkdir``)."""

        def sleep(self, seconds: float) -> None:
            super().sleep(seconds)
            if self.now >= 52.0 and not record.is_dir():
                record.unlink()
                record.mkdir()

    time = Swapping()
    opener, ports = fake_ports()
    live = LiveOptions(virtual=("fake-kit",), record=record)
    options = RunOptions(seconds=4.0)
    summary = run_live(default_mapping(), None, options, live, None, opener,
                       WallClock(time, time.sleep))  # fmt: skip
    assert summary.frames == 241 and ports[0].closed
    said = [line for line in capsys.readouterr().err.splitlines() if "recording:" in line]
    assert said == [f"rhycap-live: recording: cannot save {record}: Is a directory"]
    journal = [json.loads(line) for line in journal_path(record).read_text().splitlines()]
    assert [tuple(line["raw"]) for line in journal if "raw" in line] == [r for _, r in SENDS]


@dataclass
class LatePort:
    """A port polled late: what it hands over was stamped after the frame's time."""

    stamps: list[float]
    status: Status = field(default_factory=lambda: Status("late-kit"))

    def poll(self) -> list[MidiEvent]:
        out = [MidiEvent(t, "late-kit", "note_on", 10, 36, 100, raw=(0x99, 36, 100))
               for t in self.stamps]  # fmt: skip
        self.stamps = []
        return out

    def close(self) -> None:
        pass


def test_a_message_polled_for_a_frame_counts_as_arrived_by_that_frame() -> None:
    from rhycap_live.app import OPEN_STAGE, build_director
    from rhycap_live.run.source import PortEvents, Source, conductor_for

    port = LatePort([0.9995, 1.0004, 1.0007, 1.009])
    events = PortEvents([port])
    director = build_director(OPEN_STAGE)
    source = Source(conductor_for(director, default_mapping(), 120.0, "fixed"), events)
    hits, commands = source.due(1.0)
    # the frame of t = 1 woke 0.7 ms late: what it polled arrived by it, in arrival order;
    # the loop ran late by more for the last one (catching up): it waits for its own frame
    assert [h.t for h in hits] == [0.9995, 1.0, 1.0]
    assert [e.t for e in source.polled] == [0.9995, 1.0, 1.0]
    assert events(1.005) == [] and [e.t for e in events(1.0 + 1 / 60)] == [1.009]
    director.schedule(commands)
    director.advance(1.0)
    # ... so the frame of t = 1 carries their accents (a later stamp would wait a frame)
    assert sorted(director.accents.start[0][director.accents.amplitude[0] > 0]) == [
        0.9995,
        1.0,
        1.0,
    ]


def test_live_prepared_ahead_and_a_replay_of_its_input_give_the_same_trace_bytes(
    tmp_path: Path,
) -> None:
    """On the wall clock the loop prepares each frame ahead (``Director.prepare`` while it
    waits); on file time it runs the same steps without waiting. The same events at the same
    times give the same frames, hits and actions, byte for byte."""
    from rhycap_live.core.commands import PlaySettings
    from rhycap_live.formats.smf import Recording

    settings = PlaySettings(tempo_bpm=100.0)
    live_trace, replay_trace = tmp_path / "live.jsonl", tmp_path / "replay.jsonl"
    summary, _ = live_run(RunOptions(settings=settings, seconds=4.0, trace=live_trace))
    assert summary.profile is None
    after = WallClock(lambda: 0.0, started=True)
    after.time = lambda: 1e9  # the port polled once, after every send
    events = tuple(FakePort(after, SENDS).poll())
    recording = Recording(events, ((0.0, 100.0),), 4.0, "fake-kit")
    replay(recording, default_mapping(), RunOptions(settings, seconds=4.0, trace=replay_trace))
    live_lines = live_trace.read_text().splitlines()
    replay_lines = replay_trace.read_text().splitlines()
    assert live_lines[1:] == replay_lines[1:]  # all but the header (what the input was)
    kinds = {json.loads(line)["type"] for line in live_lines[1:]}
    assert {"hit", "action", "frame"} <= kinds


def test_a_pad_on_a_line_of_the_play_under_the_pads_takes_the_step_of_the_play(
    tmp_path: Path,
) -> None:
    """``live --play``: a kick just before a line on which the play steps is quantised to
    that line; it and the play's step come due before the frame is prepared, in one batch,
    and the pad wins (the drum leads the lion)."""
    from rhycap_live.formats.bundled import PLAY, bundled_file
    from rhycap_live.formats.play import load_play

    play = load_play(bundled_file(PLAY, "procession"))

    def run(sends: list[tuple[float, tuple[int, ...]]], trace: Path) -> list[dict]:
        time = ManualTime()

        def opener(stack: contextlib.ExitStack, clock: WallClock) -> list[EventSource]:
            return [FakePort(clock, sends)]

        live = LiveOptions(virtual=("fake-kit",))
        options = RunOptions(seconds=4.0, trace=trace)
        run_live(default_mapping(), play, options, live, None, opener, WallClock(time, time.sleep))
        return [a for a in lines(trace) if a["type"] == "action" and a["dancer"] == 0]

    alone = [a for a in run([], tmp_path / "play.jsonl") if a["kind"] == "stance"]
    line = alone[3]["t_start"]
    assert alone[3]["source"] == "play"
    kicked = run([(line - 0.01, (0x99, 36, 100))], tmp_path / "kick.jsonl")
    (at_line,) = [a for a in kicked if a["kind"] == "stance" and a["t_start"] == line]
    assert at_line["source"] == "midi"
