"""Latency calibration as numbers: when the flashes and clicks come, and how the drummer's
hits fall against them (``rhycap-live calibrate``).

A calibration is two phases one after the other: flashes only (what the drummer sees), then
clicks only (what they hear), each ``count_in`` beats to lock in and ``beats`` beats that
count. Apart, so that each mean says one thing: with both at once a drummer follows
whichever reaches them first and the other is never measured. A hit counts against the
nearest beat of its phase that counts; one further than a quarter beat from it, or a second
hit on a beat (the nearer one counts), is ignored and counted as such.

What a mean holds: the display's (or the sound's) lag, the kit's MIDI latency and the
drummer's own habit of playing ahead or behind: one number, which no measurement by hits
alone can split (a MIDI offset known for the kit is taken off the hits first).

Times are seconds of the calibration's clock (0 at its start). Pure: no clock is read here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

#: The phases, in the order they run: flashes (the picture), then clicks (the sound).
PHASES = ("flash", "click")
#: A hit further than this share of a beat from its nearest beat is ignored.
OUTLIER_BEATS = 0.25
#: Silence before the first phase and between the phases, beats.
GAP_BEATS = 4


@dataclass(frozen=True)
class Phase:
    """One phase: ``kind`` (``flash`` or ``click``) on ``times`` (every beat shown or
    sounded, seconds); the first ``count_in`` do not count."""

    kind: str
    times: tuple[float, ...]
    count_in: int
    period_s: float

    @property
    def counted(self) -> tuple[float, ...]:
        """The beats the hits are scored against, seconds."""
        return self.times[self.count_in :]

    @property
    def span(self) -> tuple[float, float]:
        """The hits of ``[start, end)`` seconds belong to this phase: half a beat round the
        beats that count."""
        return self.counted[0] - self.period_s / 2, self.counted[-1] + self.period_s / 2


def schedule(
    bpm: float, beats: int, count_in: int, kinds: Sequence[str] = PHASES
) -> tuple[Phase, ...]:
    """The phases of a calibration at ``bpm`` (quarter notes a minute): each of ``kinds``
    in turn, ``count_in + beats`` beats, after ``GAP_BEATS`` of silence."""
    if bpm <= 0 or beats < 1 or count_in < 0:
        raise ValueError(f"a schedule needs bpm > 0, beats >= 1, count_in >= 0: {bpm}, {beats}")
    period = 60.0 / bpm
    phases, start = [], GAP_BEATS * period
    for kind in kinds:
        n = count_in + beats
        phases.append(Phase(kind, tuple(start + k * period for k in range(n)), count_in, period))
        start += (n + GAP_BEATS) * period
    return tuple(phases)


def end_of(phases: Sequence[Phase]) -> float:
    """When the calibration is over, seconds: half a beat after the last beat."""
    last = phases[-1]
    return last.times[-1] + last.period_s / 2


@dataclass(frozen=True)
class PhaseResult:
    """How the hits fell against one phase's beats.

    Attributes:
        kind: ``flash`` or ``click``.
        offsets_s: each counted hit less its beat, seconds (positive: late), in beat order.
        beats: how many beats counted.
        ignored: hits in the phase's span left out (a quarter beat off, or a second hit).
    """

    kind: str
    offsets_s: tuple[float, ...]
    beats: int
    ignored: int

    @property
    def count(self) -> int:
        return len(self.offsets_s)

    @property
    def mean_s(self) -> float | None:
        """The mean offset, seconds (None without a hit)."""
        return sum(self.offsets_s) / self.count if self.offsets_s else None

    @property
    def sd_s(self) -> float | None:
        """The spread: the sample standard deviation, seconds (None under two hits)."""
        if self.count < 2:
            return None
        mean = sum(self.offsets_s) / self.count
        return math.sqrt(sum((x - mean) ** 2 for x in self.offsets_s) / (self.count - 1))


def score(phase: Phase, hits: Sequence[float]) -> PhaseResult:
    """The hits (seconds, any order; those outside the phase's span are not its) against
    ``phase``'s counted beats."""
    beats = phase.counted
    start, end = phase.span
    period = phase.period_s
    nearest: dict[int, float] = {}
    ignored = 0
    for t in hits:
        if not start <= t < end:
            continue
        k = min(max(round((t - beats[0]) / period), 0), len(beats) - 1)
        offset = t - beats[k]
        if abs(offset) > OUTLIER_BEATS * period:
            ignored += 1
        elif k in nearest:
            ignored += 1
            if abs(offset) < abs(nearest[k]):
                nearest[k] = offset
        else:
            nearest[k] = offset
    offsets = tuple(nearest[k] for k in sorted(nearest))
    return PhaseResult(phase.kind, offsets, len(beats), ignored)
