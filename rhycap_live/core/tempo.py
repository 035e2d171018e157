"""Tempo and grid: following MIDI clock, tap tempo, and a free-running sixteenth grid.

A *grid* is the set of sixteenth lines a drummer's hits are quantised to (``quantiser``).
With MIDI clock present the grid is the clock itself (24 clocks per quarter, so a line every
6 clocks); without it the grid runs free from a tempo (a tapped one, a play's, ``--tempo``).
Both implement ``Grid``, so the quantiser does not care which it has.

Everything here is pure: time always comes in as an argument (seconds from the start of the
run, as on ``MidiEvent.t``), nothing reads a clock. Tempo is in quarter notes per minute
(BPM), lengths in seconds. Times fed to a clock follower or a tap tempo must not decrease
(a free grid takes any).
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections import deque
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from .events import MidiEvent
from .rhythm import sixteenth_seconds

Array = NDArray[np.float64]

#: MIDI clocks per quarter note (the MIDI 1.0 timing clock).
TICKS_PER_QUARTER = 24
#: MIDI clocks per sixteenth line; also the clocks per MIDI beat of the Song Position Pointer.
TICKS_PER_SIXTEENTH = 6

#: The clock counts as lost when no clock came for more than this many seconds...
LOST_MIN_S = 0.25
#: ... or for more than this many expected clock periods, whichever is longer (the periods
#: only matter below 30 BPM, where 3 periods exceed 250 ms).
LOST_PERIODS = 3.0

#: Window sizes (clocks) the tempo estimator tries, longest first; see ``ClockFollower``.
FIT_WINDOWS = (96, 48, 24, 12)
#: A window is accepted when the curvature of its clock times is below this many standard
#: errors (a steady tempo gives |t| ~ 1; the ramp of the spec gives t ~ 10-1000).
CURVATURE_T = 5.0
#: Floor of the jitter estimate, seconds (so a perfect clock is not "curved" by rounding).
SIGMA_FLOOR_S = 1e-4
#: Clocks a run of clocks needs before its estimate replaces a held one (one beat)...
MIN_TICKS = 24
#: ... unless, after this many clocks, it differs from the held one by more than
#: ``YOUNG_CHANGE`` (relative): a new tempo after a restart shows within half a beat.
YOUNG_MIN_TICKS = 12
YOUNG_CHANGE = 0.03

#: Tap tempo: slowest and fastest tempo a tap estimate may give, BPM.
TAP_MIN_BPM = 30.0
TAP_MAX_BPM = 300.0
#: Tap tempo: a pause longer than this (seconds) starts a new count.
TAP_RESET_S = 2.0
#: Tap tempo: a tap closer than this (seconds) to the previous one is a flam or a retrigger
#: of the pad and is ignored.
TAP_DEBOUNCE_S = 0.06
#: Tap tempo: taps kept (the estimate uses up to ``TAP_WINDOW - 1`` intervals).
TAP_WINDOW = 8
#: Tap tempo: taps needed for a first estimate (3 intervals).
TAP_MIN_TAPS = 4
#: Tap tempo: an interval within this fraction of 2x or 0.5x the reference period is folded
#: onto it (half time / double time).
TAP_FOLD_TOL = 0.15
#: Tap tempo: an interval further than this fraction from the median is an outlier.
TAP_OUTLIER_TOL = 0.2


def _period_s(bpm: float) -> float:
    """Seconds between two MIDI clocks at ``bpm``."""
    return 60.0 / (TICKS_PER_QUARTER * bpm)


class Grid(Protocol):
    """A sixteenth grid the quantiser can snap hits to.

    Line ``i`` is the ``i``-th sixteenth from the grid's origin (a clock's song start, a free
    grid's origin); indices may be negative.
    """

    def nearest_line(self, t: float) -> tuple[int, float]:
        """The index and time (seconds) of the sixteenth line nearest to ``t`` seconds."""
        ...

    def bpm(self, t: float) -> float:
        """The tempo at ``t`` seconds, BPM."""
        ...

    def sixteenth(self, t: float) -> float:
        """The length of a sixteenth at ``t`` seconds, seconds."""
        ...


# -- MIDI clock ----------------------------------------------------------------------------


class ClockFollower:
    """Follows a MIDI clock and its transport (Start, Stop, Continue, Song Position Pointer).

    Feed it events in time order (``feed``, or the methods ``clock``, ``start``, ``stop``,
    ``resume``, ``song_position`` with their times). It keeps:

    * ``running``: whether the transport plays (Start / Continue until Stop).
    * ``tick``: the song position in clocks, i.e. clocks since song start: the position the
      *next* clock marks. Start sets it to 0 (the first clock after Start is the downbeat,
      line 0); each clock while running adds 1; Stop freezes it; Continue resumes from it;
      a Song Position Pointer (in MIDI beats = sixteenths = 6 clocks) sets it while stopped
      (it is ignored while running, as MIDI 1.0 asks).
    * a smoothed tempo, ``bpm(t)``; ``estimate`` is None until there is one.

    **The grid.** Line ``i`` is the clock at song position ``6 i``. While running, lines
    already played are the recorded arrival times of their clocks (the grid *is* the clock);
    later ones are predicted from the last clock with the tempo estimate (``line_time``).
    While stopped, or before the first clock after Start / Continue, the grid is frozen: the
    nearest line to ``t`` is the current position's line *at* ``t``, so a hit plays at once.

    **The tempo estimator: adaptive-window least squares.** The clock times of the current
    run of clocks (consecutive clocks, up to 96 = 4 beats) are fitted with a line
    ``t = a + p k``; ``p`` is the clock period and ``bpm = 60 / (24 p)``. Jitter averages
    out over a long window, but a long window lags when the tempo moves, so the estimator
    also fits a parabola to the same window and tests its curvature against the jitter
    measured by the parabola's residuals: a window whose curvature exceeds ``CURVATURE_T``
    standard errors holds a tempo change and is shortened (to 48, 24, 12 clocks) until one is
    straight; if none is, the 12-clock fit is used. Steady clocks thus get a 4-beat fit and
    a ramp a half-beat one, whose estimate lags by a quarter beat. Measured with ``±1 ms``
    uniform jitter, 1000 seeded runs per case: from two beats into a run the worst error is
    0.03 / 0.08 / 0.16 / 0.32 BPM at 60 / 100 / 140 / 200 BPM (0.5 required), from four
    beats 0.15 BPM at 200 (the first beat at 200 BPM can be 0.8 off). A ramp 100 -> 140 BPM
    over 4 beats: at worst 1.7 BPM from the tempo a quarter beat earlier (3.4 from the
    current one); one beat after its end within 0.7 BPM of 140, two beats after within 0.2.

    A run of clocks begins at Start, at Continue and after the clock was lost. A young run
    (under ``MIN_TICKS`` clocks) does not replace a held estimate unless it has
    ``YOUNG_MIN_TICKS`` clocks and differs by more than ``YOUNG_CHANGE``; with nothing held,
    it is used from its third clock. Dropped clocks are not detected (they shift the count).

    **Losing the clock.** ``lost(t)`` is true when the last clock (or Start / Continue, if
    later) is more than ``max(LOST_MIN_S, LOST_PERIODS clock periods)`` old: 250 ms at 30 BPM
    and faster. The estimate then holds its last value, the running grid goes on from the
    last clock at that tempo, and ``status(t)`` says ``"clock lost"``.

    Args:
        default_bpm: the tempo reported before any estimate.
        assume_running: treat clocks as a running transport from position 0 at the first
            clock when no transport message has been seen (a source that sends clock only,
            or joining a song already playing). Off by default: clock without Start only
            measures the tempo.
    """

    def __init__(self, default_bpm: float = 120.0, assume_running: bool = False) -> None:
        if not (math.isfinite(default_bpm) and default_bpm > 0.0):
            raise ValueError(f"default tempo must be positive, got {default_bpm}")
        self.running = False
        self.tick = 0
        #: Clocks in the fit behind the current estimate (0 before any).
        self.window = 0
        self._default = default_bpm
        self._assume = assume_running
        self._bpm: float | None = None
        self._run: deque[float] = deque(maxlen=FIT_WINDOWS[0])
        self._run_len = 0
        self._from_run = False
        self._last_clock: float | None = None
        self._last_signal: float | None = None
        self._anchor: tuple[int, float] | None = None
        self._lines: deque[tuple[int, float]] = deque(maxlen=16)
        self._transport_seen = False
        self._t = -math.inf

    # -- input ---------------------------------------------------------------------------

    def feed(self, event: MidiEvent) -> None:
        """Take one event: clock, start, stop, continue and songpos count; others are ignored."""
        if event.type == "clock":
            self.clock(event.t)
        elif event.type == "start":
            self.start(event.t)
        elif event.type == "stop":
            self.stop(event.t)
        elif event.type == "continue":
            self.resume(event.t)
        elif event.type == "songpos":
            self.song_position(event.t, event.position)

    def clock(self, t: float) -> None:
        """A timing clock arrived at ``t`` seconds."""
        self._advance(t)
        if self._last_clock is not None and t - self._last_clock > self._lost_after():
            self._new_run()
        self._run.append(t)
        self._run_len += 1
        self._last_clock = t
        self._last_signal = t
        self._update_estimate()
        if not self.running and self._assume and not self._transport_seen:
            self.running = True
        if self.running:
            self._anchor = (self.tick, t)
            if self.tick % TICKS_PER_SIXTEENTH == 0:
                self._lines.append((self.tick // TICKS_PER_SIXTEENTH, t))
            self.tick += 1

    def start(self, t: float) -> None:
        """Start at ``t`` seconds: song position 0, running; the next clock is line 0."""
        self._advance(t)
        self._transport_seen = True
        self.running = True
        self.tick = 0
        self._restart(t)

    def stop(self, t: float) -> None:
        """Stop at ``t`` seconds: the position and the grid freeze."""
        self._advance(t)
        self._transport_seen = True
        self.running = False
        self._anchor = None
        self._lines.clear()

    def resume(self, t: float) -> None:
        """Continue at ``t`` seconds: run on from the stopped position (no-op while running)."""
        self._advance(t)
        self._transport_seen = True
        if self.running:
            return
        self.running = True
        self._restart(t)

    def song_position(self, t: float, beats: int) -> None:
        """Song Position Pointer at ``t`` seconds: ``beats`` MIDI beats (sixteenths) from song
        start. Moves the position while stopped; ignored while running."""
        self._advance(t)
        if beats < 0:
            raise ValueError(f"song position must be >= 0, got {beats}")
        if not self.running:
            self.tick = TICKS_PER_SIXTEENTH * beats

    # -- state ---------------------------------------------------------------------------

    @property
    def estimate(self) -> float | None:
        """The smoothed tempo estimate, BPM, or None before the first one."""
        return self._bpm

    @property
    def line(self) -> int:
        """The sixteenth line of the song position (nearest; halves round up)."""
        return (self.tick + TICKS_PER_SIXTEENTH // 2) // TICKS_PER_SIXTEENTH

    def bpm(self, t: float) -> float:
        """The tempo, BPM: the estimate (held while the clock is lost), else ``default_bpm``.

        ``t`` is accepted for the ``Grid`` protocol; the estimate changes only with clocks.
        """
        return self._default if self._bpm is None else self._bpm

    def sixteenth(self, t: float) -> float:
        """Length of a sixteenth (6 clocks) at the estimated tempo, seconds."""
        return sixteenth_seconds(self.bpm(t))

    def lost(self, t: float) -> bool:
        """Whether the clock is missing at ``t`` seconds (see the class notes)."""
        if self._last_signal is None:
            return False
        return t - self._last_signal > self._lost_after()

    def status(self, t: float) -> str:
        """One of ``"no clock"`` (nothing seen yet), ``"stopped"``, ``"running"`` and
        ``"clock lost"`` (running, but no clock for longer than the threshold)."""
        if self._last_signal is None and not self.running:
            return "no clock"
        if not self.running:
            return "stopped"
        return "clock lost" if self.lost(t) else "running"

    # -- grid ----------------------------------------------------------------------------

    def line_time(self, index: int) -> float | None:
        """Time of sixteenth line ``index``, seconds: the recorded clock for a recent line,
        else predicted from the last clock at the estimated tempo. None while frozen."""
        if not self.running or self._anchor is None:
            return None
        for i, t_line in self._lines:
            if i == index:
                return t_line
        pos, t_last = self._anchor
        return t_last + (TICKS_PER_SIXTEENTH * index - pos) * _period_s(self.bpm(t_last))

    def nearest_line(self, t: float) -> tuple[int, float]:
        """Index and time of the sixteenth line nearest to ``t`` (ties go to the later one).

        While frozen: ``(line, t)``, the current position's line at ``t`` itself.
        """
        if not self.running or self._anchor is None:
            return self.line, t
        pos, t_last = self._anchor
        u = (pos + (t - t_last) / _period_s(self.bpm(t_last))) / TICKS_PER_SIXTEENTH
        base = math.floor(u)
        best: tuple[int, float] | None = None
        for i in range(base - 1, base + 3):
            t_line = self.line_time(i)
            assert t_line is not None
            if best is None or abs(t_line - t) <= abs(best[1] - t):
                best = (i, t_line)
        assert best is not None
        return best

    def grid_time(self, t: float) -> float:
        """Time of the sixteenth line nearest to ``t``, seconds (``nearest_line(t)[1]``)."""
        return self.nearest_line(t)[1]

    # -- internals -----------------------------------------------------------------------

    def _advance(self, t: float) -> None:
        if t < self._t:
            raise ValueError(f"time went backwards: {t} after {self._t}")
        self._t = t

    def _lost_after(self) -> float:
        return max(LOST_MIN_S, LOST_PERIODS * _period_s(self.bpm(0.0)))

    def _new_run(self) -> None:
        self._run.clear()
        self._run_len = 0
        self._from_run = False

    def _restart(self, t: float) -> None:
        self._new_run()
        self._anchor = None
        self._lines.clear()
        self._last_signal = t

    def _update_estimate(self) -> None:
        n = self._run_len
        if n < 3:
            return
        young = n < MIN_TICKS
        if young and self._bpm is not None and not self._from_run:
            if n < YOUNG_MIN_TICKS:
                return
            fit = estimate_period(np.fromiter(self._run, dtype=np.float64))
            if fit is None or abs(_bpm_of(fit[0]) / self._bpm - 1.0) <= YOUNG_CHANGE:
                return
        else:
            fit = estimate_period(np.fromiter(self._run, dtype=np.float64))
            if fit is None:
                return
        self._bpm = _bpm_of(fit[0])
        self.window = fit[1]
        self._from_run = True


def _bpm_of(period_s: float) -> float:
    return 60.0 / (TICKS_PER_QUARTER * period_s)


_BASIS: dict[int, tuple[Array, Array, float, float]] = {}


def _basis(n: int) -> tuple[Array, Array, float, float]:
    """Centred clock indices ``x``, the orthogonal quadratic ``z`` and their square sums."""
    if n not in _BASIS:
        x = np.arange(n, dtype=np.float64) - 0.5 * (n - 1)
        z = x * x - float(np.mean(x * x))
        _BASIS[n] = (x, z, float(x @ x), float(z @ z))
    return _BASIS[n]


def estimate_period(times: Array) -> tuple[float, int] | None:
    """The clock period (seconds) of the consecutive clock times ``times (n,)`` seconds, and
    the number of clocks it was fitted over; None for fewer than 2 clocks or no progress.

    The adaptive-window least squares of ``ClockFollower``: the longest of
    ``min(n, 96), 48, 24, 12`` newest clocks whose parabolic curvature is below
    ``CURVATURE_T`` standard errors (windows under 5 clocks are not tested).
    """
    n = min(len(times), FIT_WINDOWS[0])
    if n < 2:
        return None
    sizes = [n] + [w for w in FIT_WINDOWS if w < n]
    slope = 0.0
    size = n
    for size in sizes:
        y = times[-size:]
        x, z, sxx, szz = _basis(size)
        yc = y - float(np.mean(y))
        slope = float(x @ yc) / sxx
        if size < 5:
            break
        curve = float(z @ yc) / szz
        resid = yc - slope * x - curve * z
        sigma = max(math.sqrt(float(resid @ resid) / (size - 3)), SIGMA_FLOOR_S)
        if abs(curve) * math.sqrt(szz) / sigma <= CURVATURE_T:
            break
    if not slope > 0.0:
        return None
    return slope, size


# -- tap tempo -----------------------------------------------------------------------------


class TapTempo:
    """Tempo from taps on a mapped pad, one tap per beat.

    ``tap(t)`` returns the tempo (BPM) from the fourth tap of a count on, else None. The
    estimate: the intervals between the last ``TAP_WINDOW`` taps are first folded onto the
    reference period (the current estimate, or for a count's first estimate the median
    interval): an interval within ``TAP_FOLD_TOL`` of twice the reference is halved (tapping
    half time, or a missed tap) and one near half of it is doubled (tapping double time), so
    tapping half or double time *keeps* the tempo. Intervals further than
    ``TAP_OUTLIER_TOL`` from the median of the folded intervals are outliers (a stray tap
    spoils the two intervals around it); the period is the mean of the rest.

    A pause of more than ``TAP_RESET_S`` starts a new count (the reference is forgotten, so
    that is how to halve or double the tempo on purpose); a tap within ``TAP_DEBOUNCE_S`` of
    the previous one is ignored; an estimate outside ``[min_bpm, max_bpm]`` is refused.
    ``bpm`` keeps the last estimate across counts.
    """

    def __init__(self, min_bpm: float = TAP_MIN_BPM, max_bpm: float = TAP_MAX_BPM) -> None:
        if not 0.0 < min_bpm < max_bpm:
            raise ValueError(f"need 0 < min_bpm < max_bpm, got {min_bpm}, {max_bpm}")
        self.min_bpm = min_bpm
        self.max_bpm = max_bpm
        self._taps: deque[float] = deque(maxlen=TAP_WINDOW)
        self._ref: float | None = None
        self._bpm: float | None = None

    @property
    def bpm(self) -> float | None:
        """The last tapped tempo, BPM, or None before the first estimate."""
        return self._bpm

    @property
    def count(self) -> int:
        """Taps in the current count (at most ``TAP_WINDOW``)."""
        return len(self._taps)

    def reset(self) -> None:
        """Forget the current count (``bpm`` stays)."""
        self._taps.clear()
        self._ref = None

    def tap(self, t: float) -> float | None:
        """A tap at ``t`` seconds; the new tempo (BPM), or None when there is none yet or
        the tap was ignored or refused."""
        if self._taps:
            gap = t - self._taps[-1]
            if gap < 0.0:
                raise ValueError(f"time went backwards: {t} after {self._taps[-1]}")
            if gap < TAP_DEBOUNCE_S:
                return None
            if gap > TAP_RESET_S:
                self.reset()
        self._taps.append(t)
        if len(self._taps) < TAP_MIN_TAPS:
            return None
        intervals = np.diff(np.fromiter(self._taps, dtype=np.float64))
        ref = self._ref if self._ref is not None else float(np.median(intervals))
        folded = fold_intervals(intervals, ref)
        median = float(np.median(folded))
        inliers = folded[np.abs(folded - median) <= TAP_OUTLIER_TOL * median]
        period = float(np.mean(inliers))
        bpm = 60.0 / period
        if not self.min_bpm <= bpm <= self.max_bpm:
            return None
        self._ref = period
        self._bpm = bpm
        return bpm


def fold_intervals(intervals: Array, ref: float) -> Array:
    """``intervals`` seconds with those near ``2 ref`` halved and those near ``ref / 2``
    doubled (within ``TAP_FOLD_TOL``, relative)."""
    ratio = intervals / ref
    out = intervals.copy()
    out[np.abs(ratio - 2.0) <= 2.0 * TAP_FOLD_TOL] *= 0.5
    out[np.abs(ratio - 0.5) <= 0.5 * TAP_FOLD_TOL] *= 2.0
    return out


# -- free grid -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Segment:
    """From ``t0`` seconds (fractional line ``u0`` there) lines come every ``step`` s."""

    t0: float
    u0: float
    step: float
    bpm: float


class FreeGrid:
    """A sixteenth grid without clock: line 0 at ``origin`` seconds (a play's start, the first
    hit), a line every ``sixteenth_seconds(bpm)``, lines before the origin too.

    ``set_tempo(t, bpm)`` changes the tempo from ``t`` on and keeps the phase continuous: the
    fractional line position at ``t`` is the same under the old and the new tempo (the grid
    is re-anchored there). Earlier tempos are kept, so queries about the past stay right; a
    change before the last one replaces the map from there on (it never refuses a time).
    """

    def __init__(self, bpm: float, origin: float = 0.0) -> None:
        self._segments = [_Segment(origin, 0.0, _sixteenth_checked(bpm), bpm)]
        self._t0s = [origin]
        self._u0s = [0.0]

    def set_tempo(self, t: float, bpm: float) -> None:
        """Tempo ``bpm`` from ``t`` seconds on. Changes at or after ``t`` are replaced (the
        new tempo holds from ``t`` until the next ``set_tempo``), earlier ones kept; the
        phase at ``t`` is the old grid's. Any ``t`` is accepted, in any order."""
        step = _sixteenth_checked(bpm)
        u = self.position(t)
        keep = bisect_left(self._t0s, t)  # segments that start before t
        del self._segments[keep:], self._t0s[keep:], self._u0s[keep:]
        self._segments.append(_Segment(t, u, step, bpm))
        self._t0s.append(t)
        self._u0s.append(u)

    def _at_time(self, t: float) -> _Segment:
        return self._segments[max(bisect_right(self._t0s, t) - 1, 0)]

    def position(self, t: float) -> float:
        """The fractional line position at ``t`` seconds (line ``i`` is at position ``i``)."""
        s = self._at_time(t)
        return s.u0 + (t - s.t0) / s.step

    def line_time(self, index: int) -> float:
        """Time of line ``index``, seconds."""
        s = self._segments[max(bisect_right(self._u0s, index) - 1, 0)]
        return s.t0 + (index - s.u0) * s.step

    def nearest_line(self, t: float) -> tuple[int, float]:
        """Index and time of the line nearest to ``t`` (ties go to the later one)."""
        i = math.floor(self.position(t))
        t_lo, t_hi = self.line_time(i), self.line_time(i + 1)
        return (i, t_lo) if t - t_lo < t_hi - t else (i + 1, t_hi)

    def bpm(self, t: float) -> float:
        """The tempo at ``t`` seconds, BPM."""
        return self._at_time(t).bpm

    def changed_at(self, t: float) -> float:
        """When the tempo in force at ``t`` seconds was set, seconds (the origin for the
        first)."""
        return self._at_time(t).t0

    def sixteenth(self, t: float) -> float:
        """Length of a sixteenth at ``t`` seconds, seconds."""
        return self._at_time(t).step


def _sixteenth_checked(bpm: float) -> float:
    if not (math.isfinite(bpm) and bpm > 0.0):
        raise ValueError(f"tempo must be positive, got {bpm}")
    return sixteenth_seconds(bpm)
