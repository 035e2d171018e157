"""The live show, headless: MIDI ports in, the director on the wall clock, the trace out.

The same run assembly and frame loop as a replay (``run.loop``); only the source (the ports,
drained each frame: every message keeps its arrival time) and the clock (the wall clock)
differ; the recorder, drums out and the terminal report are sinks beside the trace. It runs
until ``--seconds`` or SIGINT/SIGTERM and then closes its ports and files cleanly. Port
trouble (a pulled cable, a lost clock, a missing phrase) is reported on stderr and the lion
keeps dancing.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any

from ..app import (
    OPEN_STAGE,
    RunOptions,
    Show,
    ViewFactory,
    assemble,
    build_director,
    goal_commands,
    grid_beat_time,
    load_phrases,
    resolve_stage,
)
from ..core.commands import PlaySettings
from ..core.latency import InputLatency
from ..core.link_grid import LinkGrid
from ..core.mapping import Mapping
from ..core.play_cursor import PlayCursor
from ..core.script import Play
from ..osc.endpoint import Target
from ..osc.listen import OscIn
from ..run.clock import WallClock
from ..run.loop import RunSummary, run_frames
from ..run.sinks import SinkFactory
from ..run.source import EventSource, PortEvents, Source, conductor_for
from .clock_out import clock_out_sink
from .link_session import LinkOptions, LinkSession
from .link_source import LinkedSource
from .ports import PortInput, pick_api
from .sinks import DrumsOutSink, RecorderSink, TerminalReport


@dataclass(frozen=True)
class LiveOptions:
    """What ``rhycap-live live`` was asked for."""

    ports: tuple[str, ...] = ()
    virtual: tuple[str, ...] = ()
    midi_api: str | None = None
    record: Path | None = None
    drums_out: str | None = None
    #: ``--osc-in``: where to listen for OSC commands (``osc.endpoint.Target``).
    osc_in: Target | None = None
    clock_out: str | None = None
    #: ``--link``: follow an Ableton Link session (None: no Link).
    link: LinkOptions | None = None


class StopOnSignal:
    """Set by SIGINT/SIGTERM; the loop finishes its pass and returns."""

    def __init__(self) -> None:
        self.stopped = False
        self._old: dict[int, Any] = {}

    def requested(self) -> bool:
        return self.stopped

    def __enter__(self) -> StopOnSignal:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.stopped = True

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


#: Opens the show's input ports on the run's clock (the real ones: ``open_ports``).
PortOpener = Callable[[contextlib.ExitStack, WallClock], list[EventSource]]


def open_ports(live: LiveOptions, api: int | None) -> PortOpener:
    """The ``--port`` and ``--virtual`` inputs of ``live`` on the MIDI ``api`` (None when
    it has none) and its ``--osc-in``, each closed by the stack (also when a later one
    fails to open)."""

    def opener(stack: contextlib.ExitStack, clock: WallClock) -> list[EventSource]:
        ports: list[EventSource] = []
        for name, virtual in [(n, False) for n in live.ports] + [(n, True) for n in live.virtual]:
            port = PortInput(_picked(api), name, clock, virtual=virtual)
            stack.callback(port.close)
            ports.append(port)
        if live.osc_in is not None:
            osc = OscIn(live.osc_in, clock)
            stack.callback(osc.close)
            ports.append(osc)
        return ports

    return opener


def run_live(
    mapping: Mapping,
    play: Play | None,
    options: RunOptions,
    live: LiveOptions,
    view: ViewFactory | None = None,
    ports: PortOpener | None = None,
    clock: WallClock | None = None,
) -> RunSummary:
    """Run the show until ``options.seconds``, a signal or the window's closing; returns
    what it did. With a ``view`` (the window) port trouble is shown on screen too.
    ``ports`` opens the inputs (default: ``live``'s real ports; tests pass fakes) and
    ``clock`` is the show's wall clock (default: ``time.monotonic`` from now; with
    ``live.link``, Link's clock, which a clock given must count on too)."""
    session = None
    if live.link is not None:
        bpm = _tempo(play, options.settings)[0]  # ours, the session's while we are alone
        session = LinkSession(bpm, live.link.quantum, live.link.start_stop)
        clock = clock if clock is not None else WallClock(session.host_seconds)
    clock = clock if clock is not None else WallClock()
    clock.start()
    try:
        return _run_live(mapping, play, options, live, view, ports, clock, session)
    finally:
        if session is not None:
            session.close()


def _run_live(
    mapping: Mapping,
    play: Play | None,
    options: RunOptions,
    live: LiveOptions,
    view: ViewFactory | None,
    ports: PortOpener | None,
    clock: WallClock,
    session: LinkSession | None,
) -> RunSummary:
    """``run_live`` on a started ``clock`` (and in ``session``, when following Link)."""
    # the MIDI API is picked once (each try opens a client), and only when a port needs it
    # (None: no part of this run opens a port)
    midi_in = ports is None and bool(live.ports or live.virtual)
    needs_api = midi_in or live.drums_out is not None or live.clock_out is not None
    api = pick_api(live.midi_api)[1] if needs_api else None
    opener = ports if ports is not None else open_ports(live, api)
    plays = [play] if play is not None else []
    stage = resolve_stage(options, plays) or OPEN_STAGE
    director = build_director(stage)
    bpm, tempo_source = _tempo(play, options.settings)
    phrases = load_phrases(mapping, bundled_too=live.osc_in is not None)
    conductor = conductor_for(
        director, mapping, bpm, tempo_source, phrases, options.settings.accent
    )
    # the stage's goal keys on the beats of the starting tempo (a clock may drift from them)
    director.schedule(goal_commands(stage, grid_beat_time(conductor)))
    cursor = PlayCursor(play, director.lions, options.settings) if play is not None else None
    header = {
        "live": {
            "ports": list(live.ports),
            "virtual": list(live.virtual),
            "osc_in": None if live.osc_in is None else live.osc_in.text,
        },
        "mapping": {"name": mapping.name, "source": mapping.source},
    }
    if session is not None and live.link is not None:
        session.at_origin(clock.origin)
        conductor.link = LinkGrid(bpm, live.link.quantum, live.link.start_stop)
        header["link"] = {
            "quantum": live.link.quantum,
            "start_stop": live.link.start_stop,
            "host_origin_us": session.host_micros(0.0),
        }
    with contextlib.ExitStack() as stack:
        inputs = opener(stack, clock)
        latency = InputLatency(options.midi_offset_s, mapping)
        source = (
            Source(conductor, PortEvents(inputs), cursor, latency)
            if session is None
            else LinkedSource(conductor, PortEvents(inputs), cursor, session, latency)
        )
        sinks: list[SinkFactory] = []
        if live.record is not None:
            record = live.record
            sinks.append(lambda: RecorderSink(record, bpm, source, clock))
        if live.drums_out is not None:
            drums = live.drums_out
            out_api = _picked(api)
            sinks.append(lambda: DrumsOutSink(out_api, drums, cursor, conductor, mapping, clock))
        if live.clock_out is not None:
            sinks.append(clock_out_sink(_picked(api), live.clock_out, conductor, clock))
        sinks.append(lambda: TerminalReport(inputs, conductor))
        show = Show(
            director,
            stage,
            conductor,
            plays,
            None,
            options.seconds,
            options.fps,
            ports=lambda: [(p.status.name, p.status.state) for p in inputs],
            settings=options.settings,
            clock=clock,
        )
        run = assemble(show, source, options, header, view, sinks, stage, options.seconds)
        run.stop = stack.enter_context(StopOnSignal()).requested
        return run_frames(run)


def _picked(api: int | None) -> int:
    """The MIDI API picked for a port (picked whenever a port is opened)."""
    assert api is not None, "a port needs a MIDI API"
    return api


def _tempo(play: Play | None, settings: PlaySettings) -> tuple[float, str]:
    if settings.tempo_bpm is not None:
        return settings.tempo_bpm, "fixed"
    if play is not None:
        return play.tempo_bpm, "play"
    return 100.0, "fixed"
