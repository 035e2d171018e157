"""The live show's own sinks: the MIDI recorder (``--record``), drums out (``--drums-out``)
and the terminal report (port, tempo and clock changes, the conductor's messages on stderr).

Each takes what it needs from the run when made (the source's polled events, the conductor's
grid, the run's wall clock) and follows the run's sink shape (``observe``, ``close``).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from ..core.conductor import Conductor, HitRecord
from ..core.director import Frame
from ..core.mapping import Mapping
from ..core.play_cursor import PlayCursor
from ..run.source import EventSource, Source
from .drums_out import DrumsOut
from .recorder import Recorder


class RecorderSink:
    """``--record``: every message the source polled for a frame, and the grid's tempo as it
    changes (from a tap's own time), kept crash-safe by ``Recorder``. Saved on close, also
    when the run failed (a recording of a show is never dropped). Trouble saving goes to
    the conductor's messages, so the terminal and the window say it as they say a port's
    (after the show, on stderr)."""

    name = "recorder"

    def __init__(self, path: Path, bpm: float, source: Source, now: Callable[[], float]):
        self.recorder = Recorder(path, bpm)
        self.source = source
        self.now = now

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        conductor, t = self.source.conductor, frame.t
        for event in self.source.polled:
            self.recorder.record(event)
        self.recorder.tempo(conductor.tempo_since(t), conductor.bpm(t))
        if self.recorder.tick(self.now()):  # trouble is looked for once a save, not a frame
            for problem in self.recorder.problems():
                conductor.messages.append(f"recording: {problem}")

    def close(self, failed: bool) -> None:
        self.recorder.close()
        for problem in self.recorder.problems():
            print(f"rhycap-live: recording: {problem}", file=sys.stderr, flush=True)


class DrumsOutSink:
    """``--drums-out``: the play's beat tracks as notes on an output port, each sent once its
    grid line has come (within a frame of it), on the mapping's notes and channel (without a
    play the port is opened and stays silent)."""

    name = "drums out"

    def __init__(
        self,
        api: int,
        port: str,
        cursor: PlayCursor | None,
        conductor: Conductor,
        mapping: Mapping,
        now: Callable[[], float],
    ) -> None:
        self.drums = DrumsOut(api, port)
        self.cursor, self.conductor, self.mapping, self.now = cursor, conductor, mapping, now

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        if self.cursor is None:
            return
        m = self.mapping
        self.drums.add(self.cursor.sounds(self.conductor.grid, frame.t, m.drums_out,
                                          m.drums_out_channel))  # fmt: skip
        self.drums.send_due(self.now())

    def close(self, failed: bool) -> None:
        self.drums.close()


class TerminalReport:
    """Says on stderr what changed: each port's state, the tempo and the clock's state, and
    every message of the conductor (once each)."""

    name = "report"

    def __init__(self, ports: Sequence[EventSource], conductor: Conductor) -> None:
        self.ports, self.conductor = ports, conductor
        self.shown: dict[str, str] = {}
        self.read = 0  # the conductor's messages reported so far

    def report(self, key: str, text: str) -> None:
        if self.shown.get(key) != text:
            self.shown[key] = text
            print(f"rhycap-live: {text}", file=sys.stderr, flush=True)

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        c, t = self.conductor, frame.t
        for k, port in enumerate(self.ports):
            self.report(f"port {k}", f"port {port.status.name}: {port.status.state}")
        self.report("tempo", f"tempo {c.bpm(t):.0f} BPM ({c.tempo_source}), "
                    f"clock {c.clock.status(t)}")  # fmt: skip
        if c.link is not None:
            self.report("link", c.link.status())
        for message in c.messages.since(self.read):
            self.report(f"msg {message}", message)
        self.read = c.messages.told

    def close(self, failed: bool) -> None:
        pass
