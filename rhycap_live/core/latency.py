"""Input latency: how late each port's messages arrive, taken off their arrival stamps.

A slow USB kit (or any MIDI path) delivers a hit some milliseconds after the stick struck.
The run's ``--midi-offset`` (or the settings file's ``midi_offset_ms``) says how late every
port is; a mapping's route may say its own (``midi_offset_ms``: it replaces the run's for
the events it matches, the most specific route first). The conductor sees each event
stamped that much earlier; the frame an event is handed over in stays the one it arrived
for, so a recording (which keeps the arrival stamps) replayed with the same offsets gives
the show's trace.

Times are seconds. Pure: no clock is read here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from .mapping import Mapping
from .remote import InputEvent, RemoteCommand


@dataclass(frozen=True)
class InputLatency:
    """Moves events earlier by their port's latency.

    Attributes:
        offset_s: every event's latency, seconds (``--midi-offset``), >= 0.
        mapping: the routes that may give their events their own (``Route.midi_offset_s``).
    """

    offset_s: float = 0.0
    mapping: Mapping | None = None

    def of(self, event: InputEvent) -> float:
        """``event``'s latency, seconds: its route's, else the run's (a remote command's
        is not MIDI's: 0)."""
        if isinstance(event, RemoteCommand):
            return 0.0
        own = self.mapping.midi_offset(event) if self.mapping is not None else None
        return self.offset_s if own is None else own

    @property
    def active(self) -> bool:
        """Whether any event may be moved (else ``shift`` hands its events back as they are)."""
        routes = self.mapping.routes if self.mapping is not None else ()
        return self.offset_s > 0.0 or any(r.midi_offset_s for r in routes)

    def shift(self, events: Sequence[InputEvent]) -> list[InputEvent]:
        """``events`` (in time order) each stamped its latency earlier (never before 0), in
        time order again (stable: two ports' different latencies may swap their events)."""
        if not self.active:
            return list(events)
        moved = [replace(e, t=max(0.0, e.t - self.of(e))) for e in events]
        moved.sort(key=lambda e: e.t)
        return moved
