"""A progress line on the terminal while a video renders.

On a terminal (the stream is a TTY) one line is redrawn in place with ``\\r``: the label, a
bar, frames done of the total, the percentage, frames per second and the time left, at most
``REDRAWS_PER_S`` times a second. Into a file or a pipe (a CI log) a plain line is written
each time another ``LOG_STEP`` of the work is done, and one at the end, so logs stay short.
Times are seconds of ``clock`` (``time.monotonic`` unless a test passes its own).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from types import TracebackType
from typing import TextIO

#: A TTY line is redrawn at most this often, per second.
REDRAWS_PER_S = 10.0
#: Without a TTY a line is written each time this share of the total is done.
LOG_STEP = 0.1
BAR_WIDTH = 24


class Progress:
    """Reports ``done`` of ``total`` frames under ``label`` on ``stream``.

    Use as a context manager (or call ``close()``): ``update(done)`` after each frame or
    batch, with the count of frames done so far (it never goes back).
    """

    def __init__(
        self,
        total: int,
        label: str,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.total = max(0, int(total))
        self.label = label
        self.stream: TextIO = sys.stderr if stream is None else stream
        self.clock = clock
        self.done = 0
        self.closed = False
        self._start = clock()
        self._last_draw: float | None = None
        self._width = 0
        self._drawn: str | None = None  # the line on the terminal now
        self._logged_step = 0  # how many LOG_STEPs the plain lines have reported
        self._logged_done: int | None = None  # frames done at the last plain line
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self.tty = False

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def update(self, done: int) -> None:
        """``done`` frames of ``total`` are finished (clamped to 0..total)."""
        if self.closed:
            return
        self.done = min(max(self.done, int(done)), self.total)
        now = self.clock()
        if self.tty:
            if self._last_draw is None or now - self._last_draw >= 1.0 / REDRAWS_PER_S:
                self._draw(now)
        else:
            step = self._steps()
            if step > self._logged_step:
                self._logged_step = step
                self._log(now)

    def close(self) -> None:
        """Draw the final state and end the line (idempotent)."""
        if self.closed:
            return
        self.closed = True
        now = self.clock()
        if self.tty:
            if self.line(now) != self._drawn:
                self._draw(now)
            self.stream.write("\n")
        elif self._logged_done != self.done:
            self._log(now)
        self.stream.flush()

    # -------------------------------------------------------------- the line

    def _steps(self) -> int:
        if not self.total:
            return 0
        return int(self.done / self.total / LOG_STEP + 1e-9)

    def line(self, now: float) -> str:
        """The progress line (no ``\\r`` or newline) at clock time ``now``."""
        fraction = self.done / self.total if self.total else 1.0
        elapsed = max(now - self._start, 0.0)
        rate = self.done / elapsed if elapsed > 0.0 else 0.0
        if self.done >= self.total:
            eta = "done"
        elif rate > 0.0:
            eta = "ETA " + _clock((self.total - self.done) / rate)
        else:
            eta = "ETA --:--"
        digits = len(str(self.total))
        counts = f"{self.done:>{digits}}/{self.total}"
        percent = int(fraction * 100.0 + 1e-9)  # 100% only when all is done
        text = f"{counts} {percent:3}% {rate:5.1f} fps {eta}"
        if self.tty:
            filled = int(fraction * BAR_WIDTH + 1e-9)
            bar = "#" * filled + "-" * (BAR_WIDTH - filled)
            return f"{self.label} [{bar}] {text}"
        return f"{self.label}: {text}"

    def _draw(self, now: float) -> None:
        text = self.line(now)
        pad = " " * max(0, self._width - len(text))  # wipe what a longer line left
        self._width = len(text)
        self.stream.write(f"\r{text}{pad}")
        self._drawn = text
        self.stream.flush()
        self._last_draw = now

    def _log(self, now: float) -> None:
        self._logged_done = self.done
        self.stream.write(self.line(now) + "\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    """``m:ss`` (or ``h:mm:ss``) of a duration in seconds."""
    whole = round(seconds)
    hours, rest = divmod(whole, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02}:{secs:02}" if hours else f"{minutes}:{secs:02}"
