"""The sixteenth grid of an Ableton Link session, from what the edge read of it.

The edge (``live.link_session``) samples the session at each frame's time and hands the
sample over as plain data (``LinkSample``); ``LinkGrid`` turns the samples into the same
``Grid`` a MIDI clock follower or a free grid is (``core.tempo``), so the quantiser, the
play under the pads and the HUD do not care where the beat comes from. Pure: time comes in
with the samples, nothing here reads a clock or touches the network.

**Lines.** Link counts beats (quarter notes) on a timeline whose phase within a *quantum*
(``quantum`` beats, 4 = a bar of 4/4) every peer shares. Sixteenth line ``i`` is at beat
``origin + i / 4``, where ``origin`` is a Link bar (a multiple of the quantum):

* without start/stop sync: the first bar at or after the first sample (the show's start),
  so a play under the pads starts on the session's next bar; and again the first bar after
  the session's timeline jumps (``JUMP_BEATS``: joining a session takes its timeline,
  which moves our beat), so the play starts again on the session's next bar;
* with start/stop sync: the first bar at or after the beat at which the session's transport
  last started playing; while the session is stopped the grid still runs (hits are still
  quantised to the session's beat) but ``waiting`` is True and the play under the pads
  waits. A new start moves the origin, so the play starts again from its top on that bar.

Between samples the grid runs on from the newest sample at its tempo (the beat advances
``bpm / 60`` a second). A tempo we set (``propose``) re-anchors the grid at once, keeping
the beat continuous at its time (as Link's ``setTempo`` does), and waits in ``proposals``
until the edge has handed it to the session.

Times are seconds of run time; tempo in BPM (quarter notes a minute); beats in quarters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .rhythm import sixteenth_seconds

#: Sixteenth lines per Link beat (a quarter note).
LINES_PER_BEAT = 4
#: A start beat this close below a bar counts as on it (Link's start is on a bar, up to the
#: rounding of its microsecond clock).
BAR_SLACK_BEATS = 1e-6
#: A tempo that moved by less than this (BPM) is the same tempo (Link's drift compensation
#: moves a peer's reported tempo by a few millionths).
SAME_TEMPO_BPM = 1e-3
#: A sample whose beat is further than this (beats) from the grid's run-on beat at its time
#: is a new timeline (we joined a session), not a tempo change: a change of tempo between
#: two frames moves the beat by (change / 60) x (frame period), 0.03 beats for 100 BPM at
#: 60 fps.
JUMP_BEATS = 0.125
#: The tempos a Link session takes, BPM (Link clamps to them; ``propose`` does so first, so
#: the grid and the session agree).
LINK_BPM_RANGE = (20.0, 999.0)


@dataclass(frozen=True)
class LinkSample:
    """What the edge read of the session for the time ``t``.

    Attributes:
        t: run seconds the sample is of.
        beat: Link's beat at ``t`` for the grid's quantum (its phase is the session's).
        bpm: the session's tempo, BPM.
        playing: whether the session's transport plays (start/stop sync).
        start_beat: the beat at which the transport last started (None while stopped).
        peers: other peers in the session.
    """

    t: float
    beat: float
    bpm: float
    playing: bool = False
    start_beat: float | None = None
    peers: int = 0


class LinkGrid:
    """The grid of a Link session (see the module's doc).

    Args:
        bpm: the tempo before the first sample.
        quantum: beats in a Link bar (the phase every peer shares), > 0.
        start_stop: whether the grid follows the session's transport (start/stop sync).
    """

    def __init__(self, bpm: float, quantum: float = 4.0, start_stop: bool = False) -> None:
        if not (math.isfinite(quantum) and quantum > 0.0):
            raise ValueError(f"Link quantum must be positive, got {quantum}")
        _check_bpm(bpm)
        self.quantum = quantum
        self.start_stop = start_stop
        #: The newest sample (None before the first).
        self.sample: LinkSample | None = None
        #: Tempos we set, ``(t, bpm)``, not yet handed to the session (``take_proposals``).
        self.proposals: list[tuple[float, float]] = []
        self._t, self._beat, self._bpm = 0.0, 0.0, bpm
        self._origin = 0.0
        self._changed_at = 0.0
        self._started: float | None = None  # the start beat the origin was taken from

    # -- input ---------------------------------------------------------------------------

    def feed(self, sample: LinkSample) -> None:
        """Take a sample (samples come in time order)."""
        _check_bpm(sample.bpm)
        first = self.sample is None
        if first or abs(sample.bpm - self._bpm) > SAME_TEMPO_BPM:
            self._changed_at = sample.t
        jumped = not first and abs(sample.beat - self.beat_at(sample.t)) > JUMP_BEATS
        self.sample = sample
        self._t, self._beat, self._bpm = sample.t, sample.beat, sample.bpm
        if self.start_stop:
            start = sample.start_beat if sample.playing else None
            if start is not None and start != self._started:
                self._origin = self._bar_at_or_after(start)
            self._started = start
        elif first or jumped:
            self._origin = self._bar_at_or_after(sample.beat)

    def propose(self, t: float, bpm: float) -> None:
        """Our tempo ``bpm`` from ``t`` seconds (a tap, the tempo keys, OSC): the grid takes
        it at once (the beat at ``t`` is kept) and keeps it for the session; clamped to
        ``LINK_BPM_RANGE`` as Link clamps it."""
        _check_bpm(bpm)
        bpm = min(max(bpm, LINK_BPM_RANGE[0]), LINK_BPM_RANGE[1])
        self._beat = self.beat_at(t)
        self._t, self._bpm, self._changed_at = t, bpm, t
        self.proposals.append((t, bpm))

    def take_proposals(self) -> list[tuple[float, float]]:
        """The tempos proposed since the last call, oldest first (for the edge to commit)."""
        out, self.proposals = self.proposals, []
        return out

    # -- state ---------------------------------------------------------------------------

    @property
    def waiting(self) -> bool:
        """With start/stop sync: the session's transport is stopped (a play waits)."""
        return self.start_stop and self._started is None

    @property
    def peers(self) -> int:
        """Other peers in the session at the newest sample."""
        return 0 if self.sample is None else self.sample.peers

    def beat_at(self, t: float) -> float:
        """Link's beat at ``t`` seconds, run on from the newest sample."""
        return self._beat + (t - self._t) * self._bpm / 60.0

    def at(self, t: float) -> LinkSample:
        """The grid's idea of the session at ``t`` seconds, as a sample: its beat and tempo
        there, the newest sample's transport and peers (what we told the session, for the
        trace)."""
        s = self.sample if self.sample is not None else LinkSample(t, 0.0, self._bpm)
        return LinkSample(t, self.beat_at(t), self._bpm, s.playing, s.start_beat, s.peers)

    def changed_at(self, t: float) -> float:
        """When the tempo now in force was set or first read, seconds (``t`` is accepted
        for symmetry with ``FreeGrid.changed_at``)."""
        return self._changed_at

    # -- grid ----------------------------------------------------------------------------

    def position(self, t: float) -> float:
        """The fractional line position at ``t`` seconds (line ``i`` is at position ``i``)."""
        return (self.beat_at(t) - self._origin) * LINES_PER_BEAT

    def line_time(self, index: int) -> float:
        """Time of sixteenth line ``index``, seconds."""
        beat = self._origin + index / LINES_PER_BEAT
        return self._t + (beat - self._beat) * 60.0 / self._bpm

    def nearest_line(self, t: float) -> tuple[int, float]:
        """Index and time of the line nearest to ``t`` (ties go to the later one)."""
        i = math.floor(self.position(t))
        t_lo, t_hi = self.line_time(i), self.line_time(i + 1)
        return (i, t_lo) if t - t_lo < t_hi - t else (i + 1, t_hi)

    def bpm(self, t: float) -> float:
        """The tempo, BPM (the newest sample's, or the last one proposed since)."""
        return self._bpm

    def sixteenth(self, t: float) -> float:
        """Length of a sixteenth at the tempo, seconds."""
        return sixteenth_seconds(self._bpm)

    def status(self) -> str:
        """For the screen: ``link: N peers`` (and ``stopped`` while a synced transport
        is)."""
        n = self.peers
        text = f"link: {n} peer" + ("" if n == 1 else "s")
        return text + (", stopped" if self.waiting else "")

    def _bar_at_or_after(self, beat: float) -> float:
        return math.ceil(beat / self.quantum - BAR_SLACK_BEATS) * self.quantum


def _check_bpm(bpm: float) -> None:
    if not (math.isfinite(bpm) and bpm > 0.0):
        raise ValueError(f"tempo must be positive, got {bpm}")
