"""``--profile``: where a frame's time goes, per stage of the frame loop, on the wall clock.

Each stage's durations go into a histogram of log-spaced bins (1 % wide, 1 us to 100 s), so a
three-hour show keeps a few kilobytes per stage; p50 and p99 are read from the bins (to 1 %),
the maximum is exact. Times are measured at the edge (``time.perf_counter`` in the loop),
never in the core.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The histogram's range, seconds, and the ratio of one bin's edges.
LOW, HIGH, RATIO = 1e-6, 100.0, 1.01
BINS = math.ceil(math.log(HIGH / LOW) / math.log(RATIO)) + 1


@dataclass(frozen=True)
class StageTimes:
    """One stage's numbers, milliseconds."""

    stage: str
    count: int
    p50_ms: float
    p99_ms: float
    max_ms: float


class _Histogram:
    def __init__(self) -> None:
        self.counts = np.zeros(BINS, np.int64)
        self.count = 0
        self.max = 0.0

    def add(self, seconds: float) -> None:
        index = 0 if seconds <= LOW else math.ceil(math.log(seconds / LOW) / math.log(RATIO))
        self.counts[min(index, BINS - 1)] += 1
        self.count += 1
        self.max = max(self.max, seconds)

    def quantile(self, q: float) -> float:
        """The ``q`` quantile, seconds (the upper edge of its bin, at most the maximum)."""
        index = int(np.searchsorted(np.cumsum(self.counts), q * self.count))
        return min(LOW * RATIO**index, self.max)


class Profile:
    """Durations per stage, in the order the stages were first seen."""

    def __init__(self) -> None:
        self._stages: dict[str, _Histogram] = {}

    def add(self, stage: str, seconds: float) -> None:
        """One duration of ``stage``, seconds."""
        histogram = self._stages.get(stage)
        if histogram is None:
            histogram = self._stages[stage] = _Histogram()
        histogram.add(seconds)

    def stages(self) -> list[StageTimes]:
        return [
            StageTimes(name, h.count, 1e3 * h.quantile(0.5), 1e3 * h.quantile(0.99), 1e3 * h.max)
            for name, h in self._stages.items()
        ]

    def lines(self) -> list[str]:
        """The summary printed at the end of a run: one row per stage."""
        rows = self.stages()
        width = max([len(r.stage) for r in rows] + [5])
        out = ["profile (wall clock, ms):", f"  {'stage':<{width}}  {'count':>8}  "
               f"{'p50':>7}  {'p99':>7}  {'max':>7}"]  # fmt: skip
        for r in rows:
            out.append(
                f"  {r.stage:<{width}}  {r.count:8d}  {r.p50_ms:7.3f}  {r.p99_ms:7.3f}  "
                f"{r.max_ms:7.3f}"
            )
        return out
