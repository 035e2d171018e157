"""Soak benchmark (``rhycap-live bench soak``): does a long show keep its memory flat?

A three-hour drum session is generated (a rock groove at 120 BPM on the General MIDI kit:
kick, snare, eighth hi-hats, an open hat every other bar, a crash and a tom fill every eight
bars, a few milliseconds of human timing and velocity spread; about 6 notes a second, with
their note-offs) and written to a temporary Standard MIDI File, then replayed through the
default mapping as ``replay`` does (no trace, no export) at ``--fps`` (60 by default). A probe
sink watches the run as the window's HUD would (the ``Watch`` that feeds the lane and the
messages) and reads the process's resident memory (RSS, after a garbage collection) at
minute 10 and at the end, and the size of every bounded history (the conductor's messages,
the director's skipped commands, the HUD's hits, actions and messages).

Target: RSS grows by at most 5 MB between minute 10 and the end. Missing it is reported
(FAIL), not an error.
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import resource
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..app import RunOptions, Show, View, replay
from ..core.conductor import HitRecord
from ..core.director import Frame
from ..formats.mapping import default_mapping
from ..formats.smf import Recording, load_midi, write_midi
from ..show.watch import Watch
from .report import banner, bench_parser, machine, parse, verdict, write_json

HOURS = 3.0
#: When the first reading is taken, seconds of show (minute 10), and the allowed growth, MB.
PROBE_AT, TARGET_MB = 600.0, 5.0
BPM = 120.0
#: ``--quick``: a 15-minute session at 4 fps (a smoke run: the numbers mean little).
QUICK_SECONDS, QUICK_FPS = 900.0, 4.0
SEED = 10


def groove(
    seconds: float, bpm: float = BPM, seed: int = SEED
) -> list[tuple[float, tuple[int, ...]]]:
    """The session's channel messages ``(t seconds, bytes)`` in time order (channel 10)."""
    rng = np.random.default_rng(seed)
    six = 60.0 / bpm / 4.0
    out: list[tuple[float, tuple[int, ...]]] = []
    bars = int(seconds / (16 * six))
    for bar in range(bars):
        fill = bar % 8 == 7
        for k in range(16):
            notes: list[tuple[int, int]] = []
            if k in (0, 8) or (k == 10 and bar % 2):
                notes.append((36, 100))
            if k in (4, 12) and not (fill and k == 12):
                notes.append((38, 95))
            if k % 2 == 0:
                notes.append((46 if k == 14 and bar % 2 else 42, 70))
            if k == 0 and bar % 8 == 0:
                notes.append((49, 110))
            if fill and k >= 12:
                notes.append(((48, 47, 45, 43)[k - 12], 90))
            for note, velocity in notes:
                t = (16 * bar + k) * six + rng.normal(0.0, 0.004)
                v = int(np.clip(velocity + rng.normal(0.0, 8.0), 1, 127))
                out.append((max(t, 0.0), (0x99, note, v)))
                out.append((max(t, 0.0) + 0.03, (0x89, note, 0)))
    out.sort(key=lambda m: m[0])
    return out


def session(seconds: float, folder: Path) -> Recording:
    """The generated session, written to ``folder/soak.mid`` and read back as ``replay``
    reads a file."""
    path = folder / "soak.mid"
    write_midi(path, groove(seconds), [(0.0, BPM)])
    return load_midi(path)


def rss_mb() -> float:
    """The process's resident memory now, MB (Linux ``/proc``; else the peak so far)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class Probe:
    """A sink that watches the run as the HUD does and reads the memory at ``at`` seconds of
    show and at the end (``readings``: ``(t, rss MB, sizes)``)."""

    name = "probe"

    def __init__(self, show: Show, at: float, rss: Callable[[], float] = rss_mb) -> None:
        self.show = show
        self.watch = Watch(show.director, show.conductor)
        self.at = at
        self.rss = rss
        self.readings: list[tuple[float, float, dict[str, int]]] = []
        self.frames = 0

    def sizes(self) -> dict[str, int]:
        """The length of every history a long show appends to."""
        d, c, w = self.show.director, self.show.conductor, self.watch
        return {
            "conductor messages": len(c.messages),
            "director skipped": len(d.skipped),
            "director queue": d.pending,
            "hud hits": len(w.hits),
            "hud actions": len(w.actions),
            "hud messages": len(w.messages),
        }

    def read(self, t: float) -> None:
        gc.collect()
        self.readings.append((t, self.rss(), self.sizes()))

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        self.watch.observe(frame, hits)
        self.watch.lane()  # what the HUD reads each draw
        self.frames += 1
        if not self.readings and frame.t >= self.at:
            self.read(frame.t)

    def close(self, failed: bool) -> None:
        self.read(self.watch.t)


def bench_soak(
    seconds: float = HOURS * 3600.0,
    fps: float = 60.0,
    at: float = PROBE_AT,
    rss: Callable[[], float] = rss_mb,
) -> dict[str, Any]:
    """Replay a generated session of ``seconds`` at ``fps`` and read the memory (``rss()``,
    MB) at ``at`` seconds and at the end."""
    probes: list[Probe] = []

    def probe(show: Show) -> View:
        probes.append(Probe(show, at, rss))
        return probes[0]

    with tempfile.TemporaryDirectory() as folder:
        recording = session(seconds, Path(folder))
        notes = sum(1 for e in recording.events if e.type == "note_on")
        start = time.perf_counter()
        summary = replay(recording, default_mapping(), RunOptions(fps=fps, seconds=seconds), probe)
        wall = time.perf_counter() - start
    (p,) = probes
    (t0, rss0, sizes0), (t1, rss1, sizes1) = p.readings[0], p.readings[-1]
    growth = rss1 - rss0
    return {
        "seconds": seconds,
        "fps": fps,
        "notes": notes,
        "hits": summary.hits,
        "frames": summary.frames,
        "wall_s": wall,
        "first": {"t": t0, "rss_mb": rss0, "sizes": sizes0},
        "end": {"t": t1, "rss_mb": rss1, "sizes": sizes1},
        "growth_mb": growth,
        "target": {"growth_mb": TARGET_MB, "pass": growth <= TARGET_MB},
    }


def report_lines(res: dict[str, Any]) -> list[str]:
    """The human-readable report."""
    first, end = res["first"], res["end"]
    lines = [
        f"soak: replay of a generated {res['seconds'] / 3600:.2f} h session "
        f"({res['notes']} notes, {res['hits']} hits) at {res['fps']:g} fps, no trace: "
        f"{res['frames']} frames in {res['wall_s']:.0f} s",
        f"  RSS at {first['t'] / 60:5.1f} min: {first['rss_mb']:7.1f} MB",
        f"  RSS at {end['t'] / 60:5.1f} min: {end['rss_mb']:7.1f} MB",
        "  histories (at the first reading -> at the end): "
        + ", ".join(f"{k} {first['sizes'][k]} -> {v}" for k, v in end["sizes"].items()),
    ]
    t = res["target"]
    lines.append(
        f"  target: growth <= {t['growth_mb']:g} MB: {res['growth_mb']:+.1f} MB: "
        + verdict(t["pass"])
    )
    return lines


def _parser() -> argparse.ArgumentParser:
    parser = bench_parser(
        "rhycap-live bench soak", __doc__.split("\n")[0], "15 minutes at 4 fps (a smoke run)"
    )
    parser.add_argument("--hours", type=float, default=HOURS, help="the session's length")
    parser.add_argument("--fps", type=float, default=60.0, help="the replay's frames a second")
    return parser


def run(argv: Sequence[str] | None = None) -> int:
    """``rhycap-live bench soak [--hours H] [--fps F] [--quick] [--json FILE]``; 0 when it
    ran (whatever the verdict), 2 on bad arguments."""
    args = parse(_parser(), argv)
    if isinstance(args, int):
        return args
    if not (math.isfinite(args.hours) and args.hours > 0 and args.fps > 0):
        print("rhycap-live bench soak: --hours and --fps must be positive", file=sys.stderr)
        return 2
    m = machine()
    banner("soak benchmark", args.quick, m)
    if args.quick:
        res = bench_soak(QUICK_SECONDS, QUICK_FPS, at=QUICK_SECONDS / 3)
    else:
        res = bench_soak(args.hours * 3600.0, args.fps, at=min(PROBE_AT, args.hours * 1200.0))
    print("\n".join(report_lines(res)))
    write_json(args.json, {"machine": m, "quick": args.quick, "soak": res})
    return 0
