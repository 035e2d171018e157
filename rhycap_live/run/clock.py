"""The run's clock: file time (every frame is due at once, as fast as the CPU allows) or the
wall clock (a frame is due once its time has come). Both are injectable: tests step a wall
clock by hand through its ``time`` and ``sleep``.

Times are seconds of run time (0 at the start).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from typing import Protocol


class Clock(Protocol):
    """What the frame loop asks of a clock."""

    #: True for the wall clock: the loop paces the frames and the display draws.
    wall: bool

    def start(self) -> None:
        """Start counting (a no-op once started)."""
        ...

    def now(self) -> float:
        """Seconds of run time now (file time: ``inf``, every frame is due)."""
        ...

    def wait(self, t: float) -> None:
        """Return once ``now() >= t`` (file time: at once)."""
        ...


class FileClock:
    """File time: frames run back to back as fast as the CPU allows."""

    wall = False

    def start(self) -> None:
        pass

    def now(self) -> float:
        return math.inf

    def wait(self, t: float) -> None:
        pass


class WallClock:
    """The wall clock, counted from ``start()`` (0 before it).

    Args:
        time: seconds of some monotonic clock (default ``time.monotonic``).
        sleep: waits that many seconds (default ``time.sleep``).
        started: start now (live: the ports stamp arrivals on this clock from the start).
    """

    wall = True

    def __init__(
        self,
        time: Callable[[], float] = _time.monotonic,
        sleep: Callable[[float], None] = _time.sleep,
        started: bool = False,
    ) -> None:
        self.time = time
        self.sleep = sleep
        self._origin: float | None = None
        if started:
            self.start()

    def start(self) -> None:
        if self._origin is None:
            self._origin = self.time()

    @property
    def origin(self) -> float:
        """The ``time()`` it started at (run time 0)."""
        if self._origin is None:
            raise RuntimeError("the clock has not started")
        return self._origin

    def now(self) -> float:
        return 0.0 if self._origin is None else self.time() - self._origin

    def __call__(self) -> float:
        """The clock as a plain function of no arguments (``PortInput``'s ``now``)."""
        return self.now()

    def wait(self, t: float) -> None:
        wait = t - self.now()
        if wait > 0:
            self.sleep(wait)


class AheadClock:
    """Run time ``ahead_s`` seconds ahead of another wall clock (``--av-offset``): the loop
    makes each frame ``ahead_s`` before its time, so the window shows (and sounds) it that
    much early and it reaches the drummer, through a display that lags by as much, on
    time. The ports keep stamping on the clock underneath: a hit keeps its time, and the
    frame it is handed over in is the first made after it came. A negative ``ahead_s``
    makes the frames that much late (a hit then waits for its frame, as in a replay)."""

    wall = True

    def __init__(self, clock: Clock, ahead_s: float) -> None:
        self.clock = clock
        self.ahead_s = ahead_s

    def start(self) -> None:
        self.clock.start()

    def now(self) -> float:
        return self.clock.now() + self.ahead_s

    def wait(self, t: float) -> None:
        self.clock.wait(t - self.ahead_s)
