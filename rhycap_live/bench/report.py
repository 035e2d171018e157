"""What every benchmark's command line shares: parsing its options without exiting, the
banner naming the machine, and the JSON file of the numbers."""

from __future__ import annotations

import argparse
import json
import os
import platform
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import rhycap_live


def machine() -> dict[str, Any]:
    """The machine the numbers were measured on."""
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": f"{platform.python_implementation()} {platform.python_version()}",
        "numpy": np.__version__,
        "cpu_count": os.cpu_count(),
    }


def bench_parser(prog: str, description: str, quick: str) -> argparse.ArgumentParser:
    """A benchmark's options: ``--quick`` (``quick`` says what a quick run does) and
    ``--json FILE``, which every benchmark has; it adds its own to the parser."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("--quick", action="store_true", help=quick)
    parser.add_argument("--json", metavar="FILE", type=Path, help="also write the numbers here")
    return parser


def parse(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> argparse.Namespace | int:
    """The parsed options, or the exit status argparse asked for (2 on bad arguments)."""
    try:
        return parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 2


def banner(what: str, quick: bool, m: dict[str, Any]) -> None:
    """Print which benchmark of which version runs on which machine."""
    print(f"rhycap_live {rhycap_live.__version__} {what}{' (quick)' if quick else ''}")
    print(
        f"machine: {m['platform']} ({m['processor']}); {m['python']}; numpy {m['numpy']};"
        f" {m['cpu_count']} CPUs"
    )


def write_json(path: Path | None, data: dict[str, Any]) -> None:
    """Also write the numbers to ``path`` (if given) and say so."""
    if path is not None:
        path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        print(f"\nwrote {path}")


def verdict(ok: bool | None) -> str:
    """A target's verdict: ``PASS``, ``FAIL``, or ``-`` when it was not measured."""
    return "-" if ok is None else ("PASS" if ok else "FAIL")


def spread_ms(ms: Sequence[float] | np.ndarray) -> dict[str, float | int | None]:
    """``n``, p50, p99 and max of durations in milliseconds (NaN and infinities left out;
    None when there is nothing to measure): how every benchmark reports a distribution."""
    a = np.asarray(ms, dtype=np.float64)
    a = a[np.isfinite(a)]
    if not a.size:
        return {"n": 0, "p50": None, "p99": None, "max": None}
    return {
        "n": int(a.size),
        "p50": float(np.percentile(a, 50)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
    }


def spread_text(ms: Mapping[str, Any]) -> str:
    """``p50 …, p99 …, max … ms`` of a :func:`spread_ms` (or any ``p50``/``p99``/``max``
    mapping); ``none`` when nothing was measured."""
    if ms.get("p99") is None:
        return "none"
    return f"p50 {ms['p50']:.2f} ms, p99 {ms['p99']:.2f} ms, max {ms['max']:.2f} ms"
