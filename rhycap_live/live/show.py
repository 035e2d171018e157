"""The live show, headless: MIDI ports in, the director on the wall clock, the trace out.

The same frame loop as a replay (``app.run_frames``); only the clock differs: each frame
waits for the wall clock, the ports are drained (every message keeps its arrival time), the
conductor maps and quantises, the director advances. It runs until ``--seconds`` or
SIGINT/SIGTERM and then closes its ports and files cleanly. Port trouble (a pulled cable, a
lost clock, a missing phrase) is reported on stderr and the lion keeps dancing.
"""

from __future__ import annotations

import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

from ..app import (
    OPEN_STAGE,
    RunOptions,
    RunSummary,
    Show,
    ViewFactory,
    build_director,
    goal_commands,
    grid_beat_time,
    load_phrases,
    resolve_stage,
)
from ..app import run_frames as _run_frames
from ..core.commands import Command, PlaySettings
from ..core.conductor import Conductor, HitRecord
from ..core.events import MidiEvent
from ..core.mapping import Mapping
from ..core.play_cursor import PlayCursor
from ..core.script import Play
from .drums_out import DrumsOut
from .ports import PortInput, pick_api
from .recorder import Recorder


@dataclass(frozen=True)
class LiveOptions:
    """What ``rhycap-live live`` was asked for."""

    ports: tuple[str, ...] = ()
    virtual: tuple[str, ...] = ()
    midi_api: str | None = None
    record: Path | None = None
    drums_out: str | None = None


class _Stop:
    """Set by SIGINT/SIGTERM; the loop finishes its frame and returns."""

    def __init__(self) -> None:
        self.requested = False
        self._old: dict[int, Any] = {}

    def __enter__(self) -> _Stop:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.requested = True

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def run_live(
    mapping: Mapping,
    play: Play | None,
    options: RunOptions,
    live: LiveOptions,
    view: ViewFactory | None = None,
) -> RunSummary:
    """Run the show until ``options.seconds``, a signal or the window's closing; returns
    what it did. With a ``view`` (the window) port trouble is shown on screen too."""
    _, api = pick_api(live.midi_api)
    start = time.monotonic()

    def now() -> float:
        return time.monotonic() - start

    inputs = [PortInput(api, name, now) for name in live.ports]
    inputs += [PortInput(api, name, now, virtual=True) for name in live.virtual]
    plays = [play] if play is not None else []
    stage = resolve_stage(options, plays) or OPEN_STAGE
    director = build_director(stage)
    bpm, source = _tempo(play, options.settings)
    phrases = load_phrases(mapping)
    accent = options.settings.accent
    conductor = Conductor(mapping, director.lions, bpm, source, phrases, accent)
    conductor.busy = director.busy_until
    # the stage's goal keys on the beats of the starting tempo (a clock may drift from them)
    director.schedule(goal_commands(stage, grid_beat_time(conductor)))
    cursor = PlayCursor(play, director.lions, options.settings) if play is not None else None
    recorder = Recorder(live.record, bpm) if live.record is not None else None
    drums = DrumsOut(api, live.drums_out) if live.drums_out is not None else None
    shown: dict[str, str] = {}
    reported: list[str] = []  # the conductor's messages printed so far

    def report(key: str, text: str) -> None:
        if shown.get(key) != text:
            shown[key] = text
            print(f"rhycap-live: {text}", file=sys.stderr, flush=True)

    def feed(t: float) -> tuple[list[HitRecord], list[Command]]:
        events: list[MidiEvent] = []
        for port in inputs:
            events += port.poll()
            report(f"port {port.name}", f"port {port.status.name}: {port.status.state}")
        events.sort(key=lambda e: e.t)
        hits = [h for h in (conductor.feed(e) for e in events) if h is not None]
        if recorder is not None:
            for event in events:
                recorder.record(event)
            recorder.tempo(conductor.tempo_since(t), conductor.bpm(t))  # a tap's own time
            recorder.tick(now())
        report(
            "tempo",
            f"tempo {conductor.bpm(t):.0f} BPM ({conductor.tempo_source}), "
            f"clock {conductor.clock.status(t)}",
        )
        for message in conductor.messages[len(reported) :]:
            report(f"msg {message}", message)
            reported.append(message)
        commands = conductor.due(t)
        if cursor is not None:
            commands += cursor.due(conductor.grid, t)
            if drums is not None:
                notes, channel = mapping.drums_out, mapping.drums_out_channel
                drums.add(cursor.sounds(conductor.grid, t, notes, channel))
                drums.send_due(now())
        return hits, commands

    shown_view = None
    if view is not None:
        show = Show(
            director,
            stage,
            conductor,
            plays,
            None,
            options.seconds,
            options.fps,
            ports=lambda: [(p.name, p.status.state) for p in inputs],
            settings=options.settings,
            clock=now,
        )
        shown_view = view(show)

    with _Stop() as stop:

        def pace(t: float) -> bool:
            if stop.requested:
                return False
            if shown_view is not None:
                return shown_view.pace(t) and not stop.requested
            wait = t - now()
            if wait > 0:
                time.sleep(wait)
            return not stop.requested

        header = {
            "live": {"ports": list(live.ports), "virtual": list(live.virtual)},
            "mapping": {"name": mapping.name, "source": mapping.source},
        }
        try:
            return _run_frames(
                director, stage, options.seconds, options, header, feed, pace, shown_view
            )
        finally:
            for port in inputs:
                port.close()
            if recorder is not None:
                recorder.close()
            if drums is not None:
                drums.close()


def _tempo(play: Play | None, settings: PlaySettings) -> tuple[float, str]:
    if settings.tempo_bpm is not None:
        return settings.tempo_bpm, "fixed"
    if play is not None:
        return play.tempo_bpm, "play"
    return 100.0, "fixed"
