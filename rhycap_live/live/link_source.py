"""A live source that follows an Ableton Link session (``--link``).

Before each frame's commands (``Source.ahead``, once per frame time) it reads the session at
the frame's time and feeds the sample to the conductor (``Conductor.follow_link``), so the
frame's hits are quantised to the session's beat. The tempos the conductor proposed (a tap,
the tempo keys, OSC) go to the session in the frame that took them (after its hits:
``due``), or before the next sample (a key pressed between frames).

Determinism: everything the run takes from Link is the ``LinkSample`` of each frame time,
fed before that frame's events; given the same samples and events, the frames are the
same. The trace keeps a ``link`` line whenever the session's tempo, transport or peer count
changes, and for each tempo we hand to the session (``trace_lines``, in the frame that
handed it over), which tells a reader of the trace where the grid came from;
it does not keep the beat of every frame, so a trace is not a recording of the session.
"""

from __future__ import annotations

import math

from ..core.commands import Command
from ..core.conductor import Conductor, HitRecord
from ..core.latency import InputLatency
from ..core.link_grid import SAME_TEMPO_BPM, LinkSample
from ..core.play_cursor import PlayCursor
from ..formats import trace
from ..run.source import Events, Source
from .link_session import LinkSession


class LinkedSource(Source):
    """A ``Source`` whose grid is ``session``'s (``conductor.link`` must be set)."""

    def __init__(
        self,
        conductor: Conductor,
        events: Events,
        cursor: PlayCursor | None,
        session: LinkSession,
        latency: InputLatency | None = None,
    ) -> None:
        if conductor.link is None:
            raise ValueError("a LinkedSource needs Conductor.link")
        super().__init__(conductor, events, cursor, latency)
        self.session = session
        self.grid = conductor.link
        self._sampled = -math.inf
        self._noted: LinkSample | None = None  # the last sample the trace was told of
        self._lines: list[str] = []

    def ahead(self, t: float) -> list[Command]:
        if t > self._sampled:
            self._sampled = t
            self._hand_over()
            sample = self.session.sample(t)
            self.conductor.follow_link(sample)
            self._note(sample)
        return super().ahead(t)

    def due(self, t: float) -> tuple[list[HitRecord], list[Command]]:
        out = super().due(t)
        self._hand_over()  # a tap's tempo reaches the session a frame sooner
        return out

    def _hand_over(self) -> None:
        """Commit the tempos proposed since the last hand-over to the session."""
        for when, bpm in self.grid.take_proposals():
            self.session.propose(when, bpm)
            self._note(self.grid.at(when))

    def _note(self, sample: LinkSample) -> None:
        """A ``link`` trace line for ``sample`` if the trace has not heard of it."""
        if _changed(self._noted, sample):
            self._noted = sample
            self._lines.append(trace.link_line(sample))

    def trace_lines(self) -> list[str]:
        """The ``link`` trace lines since the last call."""
        out, self._lines = self._lines, []
        return out


def _changed(old: LinkSample | None, new: LinkSample) -> bool:
    """Whether the trace should hear of ``new``: the first sample, or a new tempo,
    transport state or peer count."""
    if old is None or abs(new.bpm - old.bpm) > SAME_TEMPO_BPM:
        return True
    if (new.playing, new.peers) != (old.playing, old.peers):
        return True
    a, b = old.start_beat, new.start_beat
    return (a is None) != (b is None) or (a is not None and b is not None and abs(a - b) > 1e-4)
