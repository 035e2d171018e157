"""Recorder benchmark (``rhycap-live bench record``): what ``--record`` costs a frame late in
a long show.

A generated groove (``bench soak``'s rock groove at 120 BPM, about 12 messages a second) is
fed to a ``Recorder`` for ``--hours`` of show as fast as it takes it (the show already
recorded), then ``--seconds`` more of show are run frame by frame at 60 fps as the recorder
sink runs them (each frame's messages, the tempo, the save tick on the show's time), and
each frame's recorder work is timed (wall clock, milliseconds; the file writes of a save
run in the recorder's writer thread, which this does not time).

Target: the worst frame's recorder work stays under 2 ms.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..core.events import MidiEvent
from ..live.recorder import Recorder
from .report import banner, bench_parser, machine, parse, spread_ms, verdict, write_json
from .soak import BPM, groove

FPS = 60.0
#: The worst frame's recorder work must stay under this, milliseconds.
TARGET_MS = 2.0


def _event(t: float, raw: tuple[int, ...]) -> MidiEvent:
    return MidiEvent(t, "kit", "other", raw=raw)


def bench_record(hours: float, seconds: float, folder: Path) -> dict[str, Any]:
    """Record ``hours`` of groove, then time ``seconds`` of frames; returns the numbers."""
    before = hours * 3600.0
    messages = groove(before + seconds + 1.0)
    recorder = Recorder(folder / "bench.mid", BPM)
    k = 0
    while k < len(messages) and messages[k][0] < before:
        recorder.record(_event(*messages[k]))
        k += 1
    recorder.save(before)
    costs: list[float] = []
    for n in range(int(seconds * FPS)):
        t = before + n / FPS
        start = time.perf_counter()
        while k < len(messages) and messages[k][0] < t:
            recorder.record(_event(*messages[k]))
            k += 1
        recorder.tempo(t, BPM)
        recorder.tick(t)
        costs.append((time.perf_counter() - start) * 1e3)
    start = time.perf_counter()
    recorder.close()
    close_s = time.perf_counter() - start
    ms = spread_ms(costs)
    worst = float(ms["max"] or 0.0)
    return {
        "hours": hours,
        "seconds": seconds,
        "messages": k,
        "frames": len(costs),
        "p50_ms": ms["p50"],
        "p99_ms": ms["p99"],
        "max_ms": worst,
        "close_s": close_s,
        "file_bytes": (folder / "bench.mid").stat().st_size,
        "target": {"max_ms": TARGET_MS, "pass": worst <= TARGET_MS},
    }


def report_lines(res: dict[str, Any]) -> list[str]:
    t = res["target"]
    return [
        f"record: {res['frames']} frames at {FPS:g} fps after {res['hours']:g} h recorded "
        f"({res['messages']} messages, file {res['file_bytes'] / 1e3:.0f} kB)",
        f"  recorder work a frame: p50 {res['p50_ms']:.3f} ms, p99 {res['p99_ms']:.3f} ms, "
        f"max {res['max_ms']:.3f} ms; close {res['close_s'] * 1e3:.0f} ms",
        f"  target: max <= {t['max_ms']:g} ms: " + verdict(t["pass"]),
    ]


def _parser() -> argparse.ArgumentParser:
    parser = bench_parser(
        "rhycap-live bench record", __doc__.split("\n")[0], "5 minutes, then 3 s timed"
    )
    parser.add_argument("--hours", type=float, default=1.0, help="show recorded before timing")
    parser.add_argument("--seconds", type=float, default=20.0, help="show timed, seconds")
    return parser


def run(argv: Sequence[str] | None = None) -> int:
    """``rhycap-live bench record [--hours H] [--seconds S] [--quick] [--json FILE]``; 0 when
    it ran (whatever the verdict), 2 on bad arguments."""
    args = parse(_parser(), argv)
    if isinstance(args, int):
        return args
    if not (math.isfinite(args.hours) and args.hours >= 0 and args.seconds > 0):
        print(
            "rhycap-live bench record: --hours must be >= 0 and --seconds positive", file=sys.stderr
        )
        return 2
    m = machine()
    banner("record benchmark", args.quick, m)
    hours, seconds = (5 / 60, 3.0) if args.quick else (args.hours, args.seconds)
    with tempfile.TemporaryDirectory() as folder:
        res = bench_record(hours, seconds, Path(folder))
    print("\n".join(report_lines(res)))
    write_json(args.json, {"machine": m, "quick": args.quick, "record": res})
    return 0
