"""How smooth the limbs move on the bundled plays (a part of ``rhycap-live bench engine``;
the measure is ``core.smoothness``'s, ``docs/smoothness.md``).

Each bundled play is run alone, headless, with a trace in a temporary folder, at each of
:data:`FPS`; for every action line (one per action per dancer) the peak joint acceleration
and jerk over its span are taken by finite differences at that frame rate. The report: per
action kind, how many, the median and the largest of those peaks, at each frame rate; the
worst action (play, dancer, code, time, joint); and the ratio of the median jerk at the
highest frame rate to that at the lowest. A curve whose acceleration is continuous keeps
its jerk as the frame rate grows; the key-pose timelines are C1 cubics, whose acceleration
jumps at every key, so the jerk grows with the frame rate (a ratio near ``120 / 30 = 4``
says the jumps dominate it). A quick run takes the first 2 s of each play at 30 and 60 fps.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ..app import RunOptions, load_plays, run_plays
from ..core import smoothness
from ..formats.trace_reader import read_run
from .engine import plays_dir

FPS = (30.0, 60.0, 120.0)
QUICK_FPS = (30.0, 60.0)
QUICK_SECONDS = 2.0
KINDS = ("stance", "gesture")


def bench_smoothness(quick: bool = False) -> dict[str, Any]:
    """The peak acceleration and jerk of every action of the bundled plays at each frame
    rate, summarised per kind (see the module's doc)."""
    rates = QUICK_FPS if quick else FPS
    seconds = QUICK_SECONDS if quick else None
    out: dict[str, Any] = {"fps": list(rates), "rates": []}
    with tempfile.TemporaryDirectory(prefix="rhycap-smooth-") as tmp:
        for fps in rates:
            rows: list[dict[str, Any]] = []
            for path in sorted(plays_dir().glob("*.toml")):
                trace = Path(tmp) / f"{path.stem}-{fps:g}.jsonl"
                run_plays(load_plays([path]), RunOptions(fps=fps, seconds=seconds, trace=trace))
                run = read_run(trace)
                if run.times.size < 4 or not run.actions:
                    continue
                d = smoothness.derivatives(run.times, run.joints)
                acts = run.actions
                peaks = smoothness.span_peaks(
                    d, [a.dancer for a in acts], [a.t_start for a in acts], [a.t_end for a in acts]
                )
                for i, a in enumerate(acts):
                    if math.isnan(peaks.jerk[i]):
                        continue
                    rows.append(
                        {
                            "play": path.stem,
                            "kind": a.kind,
                            "code": a.code,
                            "dancer": a.dancer,
                            "accel": float(peaks.accel[i]),
                            "jerk": float(peaks.jerk[i]),
                            "jerk_t": float(peaks.jerk_t[i]),
                            "jerk_joint": run.joint_names[int(peaks.jerk_joint[i])],
                        }
                    )
            out["rates"].append({"fps": fps, **_summary(rows)})
    first, last = out["rates"][0], out["rates"][-1]
    out["jerk_growth"] = {
        kind: _ratio(last["kinds"].get(kind), first["kinds"].get(kind)) for kind in KINDS
    }
    return out


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    kinds: dict[str, Any] = {}
    for kind in KINDS:
        mine = [r for r in rows if r["kind"] == kind]
        if not mine:
            continue
        accel = np.array([r["accel"] for r in mine])
        jerk = np.array([r["jerk"] for r in mine])
        kinds[kind] = {
            "actions": len(mine),
            "accel_median": float(np.median(accel)),
            "accel_max": float(accel.max()),
            "jerk_median": float(np.median(jerk)),
            "jerk_max": float(jerk.max()),
        }
    worst = max(rows, key=lambda r: r["jerk"]) if rows else None
    return {"kinds": kinds, "worst": worst}


def _ratio(high: dict[str, Any] | None, low: dict[str, Any] | None) -> float | None:
    if high is None or low is None or low["jerk_median"] <= 0.0:
        return None
    return float(high["jerk_median"] / low["jerk_median"])


def report_lines(res: dict[str, Any]) -> list[str]:
    """One row per frame rate and action kind; the worst action at each frame rate; how the
    median jerk grows with the frame rate."""
    rates = ", ".join(f"{f:g}" for f in res["fps"])
    lines = [
        f"smoothness: each bundled play alone, headless at {rates} fps; per action, the peak"
        " joint acceleration and jerk over its span (finite differences; docs/smoothness.md)",
        f"  {'fps':>5}  {'kind':<8} {'actions':>7}  {'accel m/s2 median':>17} {'max':>7}"
        f"  {'jerk m/s3 median':>16} {'max':>8}",
    ]
    for rate in res["rates"]:
        for kind, k in rate["kinds"].items():
            lines.append(
                f"  {rate['fps']:>5g}  {kind:<8} {k['actions']:>7}  {k['accel_median']:>17.0f}"
                f" {k['accel_max']:>7.0f}  {k['jerk_median']:>16.0f} {k['jerk_max']:>8.0f}"
            )
    for rate in res["rates"]:
        w = rate["worst"]
        if w is not None:
            lines.append(
                f"  worst at {rate['fps']:g} fps: {w['play']} dancer {w['dancer']} {w['kind']}"
                f" {w['code']}, {w['jerk']:.0f} m/s3 at {w['jerk_t']:.3f} s ({w['jerk_joint']})"
            )
    growth = ", ".join(
        f"{kind} {g:.1f}x" for kind, g in res["jerk_growth"].items() if g is not None
    )
    ratio = res["fps"][-1] / res["fps"][0]
    lines.append(
        f"  median jerk at {res['fps'][-1]:g} / {res['fps'][0]:g} fps: {growth}"
        f" (1x: continuous acceleration; {ratio:g}x: it jumps at the keys)"
    )
    return lines
