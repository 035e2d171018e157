"""The Ableton Link edge: joins a session, reads it at each frame's time, hands it our tempo.

``LinkSession`` owns the ``link.Link`` object (LinkPython-extern, an optional extra:
``pip install 'rhycap_live[link]'``; Ableton's Link is GPL-2.0-or-later). It is the only
place that talks to Link: the core sees its reads as ``core.link_grid.LinkSample`` stamped
with run times, and its tempo changes as ``LinkGrid.proposals``.

**One clock.** Link's host time is its own clock (``Link.clock().micros()``: on Linux
``CLOCK_MONOTONIC_RAW``, not the ``CLOCK_MONOTONIC`` of ``time.monotonic``, which NTP slews:
here they were 178 ms apart). The show's run clock counts on Link's clock
(``host_seconds``, the ``time`` of the run's ``WallClock``), so the ports stamp hits on it
and run time ``t`` is host time ``origin + t`` exactly, with no offset to measure.

Link is read on the frame loop's thread: capturing the app session state is lock-free and
a sample costs a few microseconds. Link's own threads do the network.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from ..core.link_grid import LinkSample
from ..formats.errors import UserInputError

#: The one line ``--link`` says when the binding is not installed.
MISSING = (
    "Ableton Link is not installed: pip install 'rhycap_live[link]' "
    "(LinkPython-extern; Link is GPL-2.0-or-later)"
)


@dataclass(frozen=True)
class LinkOptions:
    """``--link``: the quantum (``--link-quantum``, beats in a bar) and start/stop sync
    (``--link-start-stop``)."""

    quantum: float = 4.0
    start_stop: bool = False


class LinkError(UserInputError):
    """``--link`` cannot be used here (the optional binding is missing)."""

    kind = "link"


def load_link() -> Any:
    """The ``link`` module of LinkPython-extern; ``LinkError`` with ``MISSING`` without it."""
    try:
        return importlib.import_module("link")
    except ImportError:
        raise LinkError("--link", "", MISSING) from None


class LinkSession:
    """A peer in the Link session on this network.

    Args:
        bpm: our tempo, the session's when we are alone in it.
        quantum: beats in a Link bar (the phase every peer shares).
        start_stop: take part in start/stop sync (the transport of the session).
        module: the ``link`` module (tests may pass ``load_link()``'s; default: loaded).
    """

    def __init__(
        self, bpm: float, quantum: float = 4.0, start_stop: bool = False, module: Any = None
    ) -> None:
        link = module if module is not None else load_link()
        self.quantum = quantum
        self.link = link.Link(bpm)
        self.link.startStopSyncEnabled = start_stop
        self._clock = self.link.clock()
        self.origin = self.host_seconds()  # replaced by the run clock's origin (``at_origin``)
        self.link.enabled = True

    def host_seconds(self) -> float:
        """Link's host time now, seconds (the run clock's ``time``)."""
        return float(self._clock.micros()) * 1e-6

    def at_origin(self, origin: float) -> None:
        """Run time 0 is host time ``origin`` seconds (the run clock's origin). Asks Link for
        beat 0 there (Link's quantised launch): alone in a session we get it, so the grid's
        line 0 is the show's start, as without Link; with peers the session's phase is kept
        and beat 0 falls on its next bar."""
        self.origin = origin
        state = self.link.captureAppSessionState()
        state.requestBeatAtTime(0.0, self.host_micros(0.0), self.quantum)
        self.link.commitAppSessionState(state)

    def host_micros(self, t: float) -> int:
        """Host time of run time ``t``, microseconds (Link's unit)."""
        return round((self.origin + t) * 1e6)

    def sample(self, t: float) -> LinkSample:
        """The session at run time ``t``: its beat for our quantum, tempo, transport and peer
        count (the beat is Link's answer for ``t``, which may be a little ahead of now)."""
        state = self.link.captureAppSessionState()
        host, q = self.host_micros(t), self.quantum
        playing = bool(state.isPlaying())
        start = state.beatAtTime(state.timeForIsPlaying(), q) if playing else None
        return LinkSample(
            t, state.beatAtTime(host, q), state.tempo(), playing, start, self.link.numPeers()
        )

    def propose(self, t: float, bpm: float) -> None:
        """Set the session's tempo to ``bpm`` from run time ``t`` (the beat at ``t`` kept)."""
        state = self.link.captureAppSessionState()
        state.setTempo(bpm, self.host_micros(t))
        self.link.commitAppSessionState(state)

    def close(self) -> None:
        """Leave the session."""
        self.link.enabled = False
