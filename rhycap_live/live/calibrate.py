"""``rhycap-live calibrate``: flashes, then clicks, on a beat; the drummer hits a pad along;
the mean and spread of the hits against each, and the offsets written to the settings file.

The pad is read from a port as ``live`` reads it (``PortInput``: every message stamped as
it arrived, on the calibration's wall clock); a known MIDI offset (``--midi-offset``, the
settings file's) is taken off the hits first. The flashes and clicks come from a window
(``show.calibrate_view``) or, ``--headless``, from nowhere but the schedule (a test rig
plays the pad against it: the clock's origin is printed).

What is written (``formats.settings``): ``av_offset_ms`` = the mean against the flashes (the
picture's lag as the drummer plays to it), ``audio_offset_ms`` = the mean against the
clicks (the window's sound's); ``midi_offset_ms`` is kept as it was: the kit's latency is
inside both means and cannot be told apart from the drummer's habit by hits alone.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Protocol

from ..core.calibration import Phase, PhaseResult, end_of, score
from ..core.events import MidiEvent
from ..formats.settings import KEYS, Settings, write_settings
from ..run.clock import WallClock
from ..run.source import EventSource

#: How often the pad is read and the window updated, seconds.
POLL_S = 0.001
#: A phase needs this many counted hits before its offset is written.
MIN_HITS = 4
#: Settings key of each phase's mean.
WRITES = {"flash": "av_offset_ms", "click": "audio_offset_ms"}


class Presenter(Protocol):
    """What flashes and clicks (the window)."""

    def show(self, now: float) -> bool:
        """Present what is due by ``now``; False once closed."""
        ...


def listen(
    port: EventSource,
    clock: WallClock,
    phases: Sequence[Phase],
    presenter: Presenter | None = None,
    midi_offset_s: float = 0.0,
    stop: Callable[[], bool] = lambda: False,
) -> list[float]:
    """Run the calibration to its end (or ``stop``, or the window's closing): the times of
    the pad's note-ons, seconds of ``clock``, less ``midi_offset_s``."""
    hits: list[float] = []
    end = end_of(phases)

    def read() -> None:
        hits.extend(
            e.t - midi_offset_s
            for e in port.poll()
            if isinstance(e, MidiEvent) and e.type == "note_on" and e.velocity > 0
        )

    while clock.now() < end and not stop():
        read()
        if presenter is not None and not presenter.show(clock.now()):
            break
        clock.wait(clock.now() + POLL_S)
    read()
    return hits


@dataclass(frozen=True)
class Outcome:
    """What a calibration found and wrote: a result per phase, the settings as written
    (None when nothing was written), the lines reported, and why the file could not be
    written (None when it was, or was not to be)."""

    results: tuple[PhaseResult, ...]
    settings: Settings | None
    lines: tuple[str, ...]
    write_error: str | None = None


def _ms(seconds: float | None) -> str:
    return "-" if seconds is None else f"{1000.0 * seconds:+.1f} ms"


def result_line(r: PhaseResult) -> str:
    """One line for one phase: mean, spread, hits counted, hits ignored."""
    against = {"flash": "flashes", "click": "clicks"}[r.kind]
    spread = "-" if r.sd_s is None else f"{1000.0 * r.sd_s:.1f} ms"
    return (
        f"{against}: mean {_ms(r.mean_s)}, spread (sd) {spread}, {r.count} of {r.beats} beats "
        f"hit, {r.ignored} hits ignored (over a quarter beat off, or a second hit on a beat)"
    )


def conclude(
    phases: Sequence[Phase], hits: Sequence[float], old: Settings, path: Path | None
) -> Outcome:
    """Score ``hits`` against each phase and, unless ``path`` is None, write the phases'
    means into the settings file at ``path`` over ``old`` (its other keys kept). A phase
    with fewer than ``MIN_HITS`` counted, or a mean beyond the file's range, is not
    written (and the lines say why)."""
    results = tuple(score(p, hits) for p in phases)
    lines = [result_line(r) for r in results]
    new = old
    for r in results:
        key = WRITES[r.kind]
        low, high = KEYS[key]
        mean_ms = None if r.mean_s is None else 1000.0 * r.mean_s
        if r.count < MIN_HITS or mean_ms is None:
            lines.append(f"{key}: not written ({r.count} hits; {MIN_HITS} needed)")
        elif not low <= mean_ms <= high:
            lines.append(f"{key}: not written ({mean_ms:+.1f} ms is beyond {low:g}..{high:g})")
        else:
            new = replace(new, **{key: round(mean_ms, 1)})
    if path is None or new == old:
        lines.append("settings: nothing written" if path is None else "settings: unchanged")
        return Outcome(results, None, tuple(lines))
    comments = [
        f"written by rhycap-live calibrate on {time.strftime('%Y-%m-%d %H:%M')}",
        *(result_line(r) for r in results),
        "av_offset_ms: the mean against the flashes; audio_offset_ms: against the clicks",
        "(the kit's MIDI latency and the drummer's habit are inside both: docs/calibrate.md)",
    ]
    try:
        write_settings(path, new, comments)
    except OSError as err:  # the measurement is still said
        error = f"cannot write {path}: {err.strerror or err}"
        return Outcome(results, None, (*lines, f"settings: {error}"), error)
    written = ", ".join(f"{k} = {getattr(new, k)}" for k in KEYS if getattr(new, k) is not None)
    lines.append(f"settings: {path}: {written}")
    return Outcome(results, new, tuple(lines))
