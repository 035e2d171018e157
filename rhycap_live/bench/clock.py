"""Clock-out benchmark (``rhycap-live bench clock``): the jitter of ``--clock-out``'s MIDI
clock at a receiver, and what the clock out costs the frame loop.

A JACK server with the dummy driver (``-S``, 48 kHz, 64-frame periods: 1.33 ms) is started
for the run, with JACK's own ``jack_midi_dump -a`` as the receiver (it prints each
message's frame). ``rhycap-live live`` runs headless on the troupe stage (8 lions dancing
and planning: the show, its pose and planning processes and the clock sender share the
machine's CPUs) at a fixed ``--bpm`` for ``--seconds``, with ``--profile``, three times:

- **JACK frames**: the clock out as it is on JACK (``live.clock_jack``: each pulse written
  at its frame in JACK's cycle);
- **python-rtmidi**: the same with the sender forced to python-rtmidi
  (``RHYCAP_CLOCK_SENDER=rtmidi``), which sends from a thread at its wall-clock time and so
  lands on the next period boundary;
- **no clock out**: the show alone, for the frame loop's cost.

Jitter is ``|interval - 60 / (24 BPM)|`` of consecutive received clocks (p50/p99/max, ms),
measured on the receiver's frame clock. The sender's own figure (how late it wrote or sent
each pulse, its account) is beside it, and the frame loop's (``--profile``: the clock-out
sink's time a frame, and each frame's whole work). Target: jitter p99 under 1 ms.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .report import banner, bench_parser, machine, parse, spread_ms, verdict, write_json

#: The receiver's client (its input: ``midi-monitor:input``).
RECEIVER = "midi-monitor"
RATE = 48000.0
TARGET_P99_MS = 1.0
#: The JACK server this benchmark starts (``live.jack_server`` clears one a killed run left).
SERVER_PREFIX = "rhycap-bench-"
VARIANTS = (("JACK frames", "jack"), ("python-rtmidi", "rtmidi"), ("no clock out", None))


@contextlib.contextmanager
def _server() -> Iterator[dict[str, str]]:
    from ..live.jack_server import dummy_server

    jackd = shutil.which("jackd")
    if jackd is None:
        raise RuntimeError("no jackd here: install it with `apt-get install jackd2`")
    name = f"{SERVER_PREFIX}{os.getpid()}-clock"
    with tempfile.TemporaryFile("w+") as log, dummy_server(jackd, name, log):
        yield {**os.environ, "JACK_DEFAULT_SERVER": name, "JACK_NO_START_SERVER": "1"}


def received_clocks(text: str) -> np.ndarray:
    """The frames of the timing clocks ``jack_midi_dump -a`` printed, seconds ``(n,)``."""
    frames = []
    for line in text.splitlines():
        frame, sep, data = line.partition(":")
        if sep and frame.strip().isdigit() and data.split() == ["f8"]:
            frames.append(int(frame))
    return np.array(frames, dtype=np.float64) / RATE


def profile_rows(text: str) -> dict[str, dict[str, float]]:
    """``--profile``'s rows: stage -> p50/p99/max ms."""
    rows = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 5 and parts[-4].isdigit():
            with contextlib.suppress(ValueError):
                p50, p99, top = (float(x) for x in parts[-3:])
                rows[" ".join(parts[:-4])] = {"p50": p50, "p99": p99, "max": top}
    return rows


def run_variant(
    env: dict[str, str], sender: str | None, bpm: float, seconds: float
) -> dict[str, Any]:
    """One show of ``seconds`` at ``bpm`` (clock out through ``sender``, or none)."""
    dump = shutil.which("jack_midi_dump")
    if dump is None:
        raise RuntimeError("no jack_midi_dump here: install it with `apt-get install jackd2`")
    with tempfile.TemporaryDirectory(prefix="rhycap-bench-clock-") as folder:
        out = Path(folder) / "dump.txt"
        with out.open("wb") as sink:
            receiver = subprocess.Popen([dump, "-a", RECEIVER], env=env, stdout=sink,
                                        stderr=subprocess.DEVNULL)  # fmt: skip
            try:
                time.sleep(1.0)  # the receiver's port is there before the show looks
                extra = [] if sender is None else ["--clock-out", RECEIVER]
                show_env = dict(env)
                if sender == "rtmidi":
                    show_env["RHYCAP_CLOCK_SENDER"] = "rtmidi"
                show = subprocess.run(
                    [sys.executable, "-m", "rhycap_live", "live", "--headless",
                     "--midi-api", "jack", "--virtual", "rhycap-bench-kit", "--stage",
                     "troupe", "--tempo", f"{bpm:g}", "--seconds", f"{seconds:g}",
                     "--profile", *extra],
                    env=show_env, capture_output=True, text=True, timeout=seconds + 120,
                )  # fmt: skip
            finally:
                receiver.send_signal(signal.SIGTERM)
                receiver.wait(timeout=10)
        if show.returncode != 0:
            raise RuntimeError(f"the show failed: {show.stderr[-400:]}")
        clocks = received_clocks(out.read_text(errors="replace"))
    period = 60.0 / (24.0 * bpm)
    jitter = np.abs(np.diff(clocks) - period) * 1000.0
    rows = profile_rows(show.stdout)
    return {
        "sender": sender,
        "clocks": int(clocks.size),
        "clocks_per_quarter": None
        if clocks.size < 2
        else float((clocks.size - 1) / ((clocks[-1] - clocks[0]) * bpm / 60.0)),
        "jitter_ms": spread_ms(jitter),
        "sink_ms": rows.get("sink clock out"),
        "frame_ms": rows.get("frame"),
    }


def bench_clock(bpm: float, seconds: float) -> dict[str, Any]:
    with _server() as env:
        rows = {name: run_variant(env, sender, bpm, seconds) for name, sender in VARIANTS}
    return {"bpm": bpm, "seconds": seconds, "period_frames": 64, "rate": RATE, "rows": rows}


def _ms(stats: dict[str, Any] | None) -> str:
    if not stats or stats.get("p99") is None:
        return f"{'-':>7} {'-':>7} {'-':>7}"
    return f"{stats['p50']:7.3f} {stats['p99']:7.3f} {stats['max']:7.3f}"


def report_lines(res: dict[str, Any]) -> list[str]:
    out = [
        f"clock out: {res['bpm']:g} BPM for {res['seconds']:g} s on the troupe stage; JACK "
        "dummy server, 48 kHz, 64-frame periods (1.33 ms); receiver jack_midi_dump",
        f"  {'sender':<14} {'clocks':>6} {'/quarter':>8}   jitter p50/p99/max ms"
        f"   sink a frame p50/p99/max ms   frame work p50/p99/max ms   target",
    ]
    for name, row in res["rows"].items():
        per = row["clocks_per_quarter"]
        jitter = row["jitter_ms"] if row["sender"] else None
        ok = None if jitter is None else (jitter["p99"] or 99.0) < TARGET_P99_MS
        target = f"p99 < {TARGET_P99_MS:g} ms: {verdict(ok)}" if row["sender"] else ""
        out.append(
            f"  {name:<14} {row['clocks']:6d} {'-' if per is None else f'{per:8.3f}':>8}"
            f"   {_ms(jitter)}   {_ms(row['sink_ms'])}       {_ms(row['frame_ms'])}"
            f"     {target}"
        )
    return out


def run(argv: Sequence[str] | None = None) -> int:
    """``rhycap-live bench clock [--bpm BPM] [--seconds S] [--quick] [--json FILE]``."""
    parser: argparse.ArgumentParser = bench_parser(
        "rhycap-live bench clock",
        "MIDI clock out: jitter at a JACK receiver, and the frame loop's cost.",
        "a 6 s show per variant instead of 15 s",
    )
    parser.add_argument("--bpm", type=float, default=120.0, help="the tempo (default 120)")
    parser.add_argument("--seconds", type=float, default=15.0, help="each show's length")
    args = parse(parser, argv)
    if isinstance(args, int):
        return args
    if not (20.0 <= args.bpm <= 400.0 and 2.0 <= args.seconds <= 3600.0):
        print("rhycap-live bench clock: --bpm must be 20..400, --seconds 2..3600",
              file=sys.stderr)  # fmt: skip
        return 2
    out: dict[str, Any] = {"machine": machine(), "quick": args.quick}
    banner("clock-out benchmark", args.quick, out["machine"])
    try:
        res = bench_clock(args.bpm, 6.0 if args.quick else args.seconds)
    except RuntimeError as err:
        print(f"rhycap-live bench clock: {err}", file=sys.stderr)
        return 1
    out["clock"] = res
    print()
    print("\n".join(report_lines(res)))
    write_json(args.json, out)
    return 0
