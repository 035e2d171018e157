"""Sources: what becomes due by ``t`` (the hits to trace and the commands to schedule).

Every source is a conductor (mapping and quantising pad hits and keys) fed by an event
stream: none for play scripts (their commands are scheduled up front; the window's keys go
through the conductor), a recorded file's events on file time, or live ports polled on the
wall clock. A play under the pads (``live --play``) adds its cursor's commands.

Times are seconds of run time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Protocol

from ..core.commands import AccentCommand, Command
from ..core.conductor import Conductor, HitRecord
from ..core.director import Director
from ..core.latency import InputLatency
from ..core.mapping import Mapping
from ..core.play_cursor import PlayCursor
from ..core.remote import InputEvent
from ..core.script import Play
from ..formats.smf import Recording


class PortState(Protocol):
    """What the screen and the terminal say of a port: its name and ``connected`` /
    ``disconnected`` / ``waiting``."""

    @property
    def name(self) -> str: ...

    @property
    def state(self) -> str: ...


class EventSource(Protocol):
    """The live edge: a port (or a fake one in tests) handing over what arrived since the
    last poll, each event stamped with its arrival time on the run's clock (``PortInput``)."""

    @property
    def status(self) -> PortState: ...

    def poll(self) -> Sequence[InputEvent]: ...

    def close(self) -> None: ...


#: Events due by ``t`` seconds, in time order.
Events = Callable[[float], Sequence[InputEvent]]


def no_events(t: float) -> list[InputEvent]:
    return []


class FileEvents:
    """A recording's events on file time: ``(t)`` gives those not handed over yet up to
    ``t`` seconds."""

    def __init__(self, recording: Recording) -> None:
        events: list[InputEvent] = [*recording.events, *recording.commands]
        self.events = sorted(events, key=lambda e: e.t)  # stable: MIDI first at one time
        self.cursor = 0

    def __call__(self, t: float) -> Sequence[InputEvent]:
        start = self.cursor
        while self.cursor < len(self.events) and self.events[self.cursor].t <= t:
            self.cursor += 1
        return list(self.events[start : self.cursor])


#: How far after a frame's time a message polled for the frame may have arrived and still
#: count for it, seconds: the loop wakes a fraction of a millisecond late.
POLLED_LATE_S = 0.002


class PortEvents:
    """Live ports: every port polled, merged in time order.

    The ports stamp arrivals on the run's wall clock. The frame of time ``t`` polls them a
    little after ``t`` (the loop wakes late by a fraction of a millisecond), so a message may
    be stamped just after ``t``: up to ``POLLED_LATE_S`` after, it is stamped ``t`` and
    counts for that frame (so that frame shows it, not the next one). Later ones (the loop
    catching up after a stall polls long after ``t``) wait, with their stamps, for the
    frame they belong to. The recorder and the trace keep the stamps handed over, so a
    replay sees what the show saw."""

    def __init__(self, ports: Sequence[EventSource]) -> None:
        self.ports = list(ports)
        self._held: list[InputEvent] = []  # polled, but for a later frame

    def listen(self) -> bool:
        """Poll every port now and keep what came for its frame: called while the loop
        waits, so a port stamps a message a millisecond or two after it arrived rather
        than at the next frame's poll (a port stamps the first message of a run, and any
        whose RtMidi deltas add up to more than the time since, on the poll). Whether
        anything came."""
        held = len(self._held)
        for port in self.ports:
            self._held += port.poll()
        return len(self._held) > held

    def coming(self, t: float) -> list[InputEvent]:
        """What the frame of ``t`` would hand over of the events polled so far (it may
        poll more), leaving them held."""
        return self._hand_over(sorted(self._held, key=lambda e: e.t), t)[0]

    def __call__(self, t: float) -> Sequence[InputEvent]:
        events = self._held
        for port in self.ports:
            events += port.poll()
        events.sort(key=lambda e: e.t)  # stable: a port's own order is kept
        now, self._held = self._hand_over(events, t)
        return now

    @staticmethod
    def _hand_over(events: list[InputEvent], t: float) -> tuple[list[InputEvent], list[InputEvent]]:
        """``events`` (in time order) split into those for the frame of ``t`` (stamped
        ``t`` at the latest) and those held for a later one."""
        now = [e for e in events if e.t <= t + POLLED_LATE_S]
        return [e if e.t <= t else replace(e, t=t) for e in now], events[len(now) :]


def conductor_for(
    director: Director,
    mapping: Mapping,
    bpm: float,
    tempo_source: str,
    phrases: dict[str, Play | str] | None = None,
    accent: float | None = None,
) -> Conductor:
    """A conductor for ``director``'s troupe, wired to it: a hit waits while the dancer is
    busy with an action of its kind (``Conductor.busy``); ``accent`` is the run's accent
    level (None: the default)."""
    conductor = Conductor(mapping, director.lions, bpm, tempo_source, phrases, accent)
    conductor.busy = director.busy_until
    return conductor


class Source:
    """A conductor fed by ``events``, plus a play under the pads (``cursor``); ``latency``
    moves each event earlier by its port's latency before the conductor sees it (the frame
    it is handed over in stays the one it came for).

    Attributes:
        polled: the events handed over for the last frame, with their arrival stamps (what a
            recorder keeps: replayed with the same latency, the recording gives the same
            frames).
    """

    def __init__(
        self,
        conductor: Conductor,
        events: Events = no_events,
        cursor: PlayCursor | None = None,
        latency: InputLatency | None = None,
    ) -> None:
        self.conductor = conductor
        self.events = events
        self.cursor = cursor
        self.latency = latency or InputLatency()
        self.polled: Sequence[InputEvent] = []

    def ahead(self, t: float) -> list[Command]:
        """The commands due by ``t`` from what came before the frame of ``t``: the hits
        waiting for a grid line by ``t`` (committed now: a hit that frame polls no longer
        replaces them) and the play under the pads. The loop schedules them before
        ``Director.prepare(t)``, so they start in that frame."""
        commands = self.conductor.due(t)
        if self.cursor is not None:
            commands += self.cursor.due(self.conductor.grid, t)
        return commands

    def trace_lines(self) -> list[str]:
        """Trace lines of what the source read besides events, since the last call (a Link
        session's changes: ``live.link_source``); none here."""
        return []

    def listen(self) -> bool:
        """While the loop waits: let live ports stamp what arrives (``PortEvents.listen``);
        whether anything came."""
        return isinstance(self.events, PortEvents) and self.events.listen()

    def accents_coming(self, t: float) -> list[AccentCommand]:
        """The accents the frame of ``t`` will hand over for the hits polled so far, as
        far as they can be told before it (``Conductor.accents_coming``): for
        ``Director.accents_ahead``."""
        if not isinstance(self.events, PortEvents):
            return []
        return self.conductor.accents_coming(self.latency.shift(self.events.coming(t)))

    def due(self, t: float) -> tuple[list[HitRecord], list[Command]]:
        """The hits that came by ``t`` (in arrival order) and the commands they bring due by
        ``t`` (their accents; the actions they start at once wait for the next frame's
        ``Director.prepare``), with what else came due since :meth:`ahead`."""
        conductor = self.conductor
        self.polled = self.events(t)
        fed = self.latency.shift(self.polled)
        hits = [h for h in (conductor.feed(e) for e in fed) if h is not None]
        return hits, self.ahead(t)
