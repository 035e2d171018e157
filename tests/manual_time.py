"""A wall clock for tests of the live paths: seconds that move only when the run sleeps
(``WallClock(time, time.sleep)``), so a run on the wall clock is deterministic."""

from __future__ import annotations


class ManualTime:
    """Seconds (from ``start``) that move only when ``sleep`` is called, by at least
    0.1 ms (a real sleep never returns at once)."""

    def __init__(self, start: float = 50.0) -> None:
        self.now = start

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += max(seconds, 1e-4)
