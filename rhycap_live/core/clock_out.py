"""MIDI clock out: when each timing clock, Start, Stop, Song Position Pointer and Continue
goes out, from the run's sixteenth grid (``--clock-out``; the sender is ``live.clock_out``).

Pulses are MIDI timing clocks, 24 a quarter: pulse ``n`` is at grid position ``n / 6``
(sixteenth line ``i`` is pulse ``6 i``). The grid is read only through the ``Grid`` protocol
(``nearest_line``, ``sixteenth``), so a free grid, a followed clock or any other grid gives
the pulses the same way.

The sender runs apart from the frame loop, so the loop hands it a ``PulseMap`` (a few
numbers: the next line's time and the pulse period before and after it), made from the grid
each frame (``pulse_map``); ``ClockOutPlan`` then says what goes out next and when.
Continuity: a new map (a tapped tempo) takes over from the next pulse not yet sent, so the
pulse train bends, it never jumps; a pulse is never sent sooner than ``MIN_GAP`` periods
after the one before (a tempo change learnt a frame late cannot make a burst).

Pure: times are seconds of run time, passed in; nothing here reads a clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from .tempo import TICKS_PER_SIXTEENTH

#: MIDI system real-time and common messages (MIDI 1.0).
CLOCK = 0xF8
START = 0xFA
CONTINUE = 0xFB
STOP = 0xFC
SONG_POSITION = 0xF2
#: Sixteenth lines a bar (4/4): the transport starts on a bar line.
LINES_PER_BAR = 16
#: A Song Position Pointer counts MIDI beats (sixteenths) in 14 bits.
SPP_RANGE = 1 << 14
#: Start (or SPP and Continue) go out this long before the first pulse, seconds.
TRANSPORT_LEAD = 0.001
#: The first bar line must be at least this far ahead when the transport starts, seconds
#: (the receiver gets the Song Position before the pulses; a late start skips to a bar).
START_LEAD = 0.1
#: No pulse goes out sooner than this many (new) periods after the last one.
MIN_GAP = 0.5
#: A map that puts the next pulse further than this many sixteenths from where the pulse
#: train would put it (a tempo learnt only after a long stall of the show) is not caught
#: up: the transport stops and starts again on its next bar.
RESYNC_SIXTEENTHS = 1.0


class GridLines(Protocol):
    """What the pulse map reads of a grid (``core.tempo.Grid``)."""

    def nearest_line(self, t: float) -> tuple[int, float]: ...

    def sixteenth(self, t: float) -> float: ...


@dataclass(frozen=True)
class PulseMap:
    """Pulse ``n`` at ``t + (n - anchor) * (before if n < anchor else after)`` seconds.

    ``anchor`` is a line's pulse (``6 * line``), ``t`` its time; ``before`` and ``after``
    are pulse periods (seconds) on either side of it: the tempo now, and the tempo from the
    line on (they differ when the grid changes tempo at that line, as a tempo map does).
    ``song`` counts the grids the run has had: a new one (a clock in started or stopped)
    numbers its lines anew, so the transport stops and starts again on it."""

    anchor: int
    t: float
    before: float
    after: float
    song: int = 0

    def time(self, n: int) -> float:
        """When pulse ``n`` is due, seconds."""
        return self.t + (n - self.anchor) * (self.before if n < self.anchor else self.after)

    def period(self, n: int) -> float:
        """The pulse period around pulse ``n``, seconds."""
        return self.before if n < self.anchor else self.after

    def first_at(self, t: float) -> int:
        """The first pulse due at or after ``t`` seconds."""
        if t < self.t:
            return self.anchor - math.floor((self.t - t) / self.before)
        return self.anchor + math.ceil((t - self.t) / self.after - 1e-9)

    def same_as(self, other: PulseMap | None, tol: float = 1e-7) -> bool:
        """Whether ``other`` gives the same pulses (to ``tol`` seconds) from this anchor on:
        a new map only goes to the sender when it changes the pulses."""
        if other is None or other.song != self.song:
            return False
        return (
            abs(other.time(self.anchor) - self.t) <= tol
            and abs(other.period(self.anchor) - self.after) <= tol
            and abs(other.period(self.anchor - 1) - self.before) <= tol
        )


def pulse_map(grid: GridLines, t: float, song: int = 0) -> PulseMap:
    """The pulses of ``grid`` (the run's ``song``-th grid) as seen at ``t`` seconds:
    anchored on the first line at or after ``t``, the tempo at ``t`` before it and the
    line's tempo after it."""
    line, line_t = grid.nearest_line(t)
    if line_t < t:
        line, line_t = line + 1, _next_line_time(grid, line, line_t)
    before = grid.sixteenth(t) / TICKS_PER_SIXTEENTH
    after = grid.sixteenth(line_t) / TICKS_PER_SIXTEENTH
    return PulseMap(TICKS_PER_SIXTEENTH * line, line_t, before, after, song)


def _next_line_time(grid: GridLines, line: int, line_t: float) -> float:
    """The time of line ``line + 1`` (the grid's own, asked half a sixteenth before it)."""
    step = grid.sixteenth(line_t)
    index, time = grid.nearest_line(line_t + 0.5 * step)
    if index == line + 1:
        return time
    index, time = grid.nearest_line(line_t + step)
    return time if index == line + 1 else line_t + step


@dataclass(frozen=True)
class Send:
    """Messages (raw bytes, each a tuple) to send back to back at ``t`` seconds; ``pulse`` is
    the pulse index of a clock (None for transport messages)."""

    t: float
    messages: tuple[tuple[int, ...], ...]
    pulse: int | None = None


def song_position(line: int) -> tuple[int, int, int]:
    """The Song Position Pointer of sixteenth line ``line`` (wrapped to 14 bits; the wrap
    is a multiple of a bar, so bars stay aligned)."""
    beats = line % SPP_RANGE
    return (SONG_POSITION, beats & 0x7F, beats >> 7)


class ClockOutPlan:
    """What the clock out sends next, given the latest pulse map.

    Before the first pulse the transport is stopped: it starts on the first bar line at
    least ``START_LEAD`` after ``now``: Start when that bar is the grid's origin (line 0),
    else a Song Position Pointer of that line and Continue (``TRANSPORT_LEAD`` before the
    bar's pulse). Running, each pulse follows the map, at least ``MIN_GAP`` periods after
    the last (a tempo learnt a little late catches up at most twice as fast); a map of a
    new song (another grid), or one further than ``RESYNC_SIXTEENTHS`` from the pulse
    train (learnt after a long stall), stops the transport and starts it again on its
    next bar. ``stop`` is the Stop at the end.
    """

    def __init__(self) -> None:
        #: The next pulse to send (None: the transport is stopped).
        self.next_pulse: int | None = None
        #: When the last pulse went out, seconds (its plan's time, or later if overdue).
        self.last_t: float | None = None
        self._started: int | None = None  # the bar's pulse the transport starts on
        self.running = False
        self._song: int | None = None  # the song the transport runs in

    def next(self, m: PulseMap, now: float) -> Send:
        """What goes out next under map ``m`` seen at ``now`` seconds (call ``sent`` once
        it went out; a new map may change it before then)."""
        if not self.running:
            return self._start(m, now)
        n = self.next_pulse
        assert n is not None
        if m.song != self._song:
            return Send(now, ((STOP,),))
        t = m.time(n)
        if self.last_t is None:  # the first pulse after Start / Continue
            return Send(t, ((CLOCK,),), n)
        period = m.period(n)
        if abs(t - self.last_t - period) > RESYNC_SIXTEENTHS * TICKS_PER_SIXTEENTH * period:
            return Send(now, ((STOP,),))
        return Send(max(t, self.last_t + MIN_GAP * period), ((CLOCK,),), n)

    def _start(self, m: PulseMap, now: float) -> Send:
        n = self._started
        self._song = m.song
        if n is None or m.time(n) - TRANSPORT_LEAD < now:  # none planned, or missed
            bar = LINES_PER_BAR * TICKS_PER_SIXTEENTH
            n = -(-m.first_at(now + START_LEAD) // bar) * bar
            self._started = n
        line = n // TICKS_PER_SIXTEENTH
        if line == 0:
            return Send(m.time(n) - TRANSPORT_LEAD, ((START,),))
        return Send(m.time(n) - TRANSPORT_LEAD, (song_position(line), (CONTINUE,)))

    def sent(self, send: Send, at: float | None = None) -> None:
        """``send`` went out, at ``at`` seconds if that was later than it was due (an
        overdue pulse: the next keeps ``MIN_GAP`` from when this one really went)."""
        if send.pulse is not None:
            self.last_t = send.t if at is None else max(send.t, at)
            self.next_pulse = send.pulse + 1
        elif send.messages[-1] in ((START,), (CONTINUE,)):
            self.running = True
            self.next_pulse = self._started
            self.last_t = None  # the bar's pulse follows TRANSPORT_LEAD later
        elif send.messages[-1] == (STOP,):
            self.running = False
            self.next_pulse = None
            self.last_t = None
            self._started = None

    @staticmethod
    def stop(now: float) -> Send:
        """Stop, at ``now`` seconds (the end of the run)."""
        return Send(now, ((STOP,),))
