"""How musical the dance is on the bundled plays and the Groove sessions (a part of
``rhycap-live bench engine``; the measures are ``rhycap-live score``'s, ``docs/score.md``).

Each bundled play is run alone, headless at 60 fps, with a trace in a temporary folder; each
Groove MIDI Dataset session under ``../shared/data/groove`` (beside a source checkout; skipped
with the reason where it is absent) is replayed whole through the default mapping; then each
trace is scored. A quick run scores the first 2 s of each play and no sessions.

Targets (issue 12): beat alignment >= 0.9 on the Groove sessions (their mean), and no foot
skating (a mean planted ankle speed under 1 mm/s) on every run.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

from ..app import RunOptions, load_plays, replay, run_plays
from ..formats.mapping import default_mapping
from ..formats.smf import load_midi
from ..scoring import score_trace
from .accent import default_groove, groove_sessions
from .engine import plays_dir
from .report import verdict

FPS = 60.0
QUICK_SECONDS = 2.0
#: Targets: the Groove sessions' mean beat alignment, at least; the mean planted ankle
#: speed of every run, below (m/s).
TARGET_ALIGNMENT = 0.9
TARGET_SKATE_MPS = 1e-3


def bench_score(quick: bool = False, groove: Path | None = None) -> dict[str, Any]:
    """The scores of the bundled plays (each run alone) and of the Groove sessions under
    ``groove`` (default: ``bench.accent.default_groove()``); ``groove_skipped`` says why
    there are none."""
    folder = default_groove() if groove is None else groove
    seconds = QUICK_SECONDS if quick else None
    out: dict[str, Any] = {"fps": FPS, "plays": [], "groove": [], "groove_skipped": None}
    with tempfile.TemporaryDirectory(prefix="rhycap-score-") as tmp:
        for path in sorted(plays_dir().glob("*.toml")):
            trace = Path(tmp) / f"{path.stem}.jsonl"
            run_plays(load_plays([path]), RunOptions(fps=FPS, seconds=seconds, trace=trace))
            out["plays"].append({"name": path.stem, **score_trace(trace).as_json()})
        sessions = groove_sessions(folder)
        if quick:
            out["groove_skipped"] = "a quick run scores no sessions"
        elif not sessions:
            out["groove_skipped"] = (
                f"no Groove MIDI sessions at {folder or '../shared/data/groove'}"
            )
        else:
            out["groove"] = [groove_row(path, Path(tmp)) for path in sessions]
    out["groove_alignment_mean"] = alignment_mean(out["groove"])
    return out


def groove_row(path: Path, folder: Path) -> dict[str, Any]:
    """The score of the Groove session ``path`` replayed whole through the default mapping
    at ``FPS`` (its trace written in ``folder``), as a report row named
    ``drummer/session``."""
    trace = folder / f"{path.stem}.jsonl"
    replay(load_midi(path), default_mapping(), RunOptions(fps=FPS, trace=trace))
    return {"name": f"{path.parent.parent.name}/{path.stem}", **score_trace(trace).as_json()}


def alignment_mean(rows: list[dict[str, Any]]) -> float | None:
    """The mean beat alignment of report ``rows`` (None without any)."""
    bas = [r["beat_alignment"] for r in rows if r["beat_alignment"] is not None]
    return sum(bas) / len(bas) if bas else None


def _f(x: float | None, digits: int = 3) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def report_lines(res: dict[str, Any]) -> list[str]:
    """One row per run: beat alignment (and its chance level), accents on the grid, foot
    skating, clamped frames; then the targets' verdicts."""
    lines = [
        f"score: each bundled play alone and each Groove session, headless at {res['fps']:g} fps"
        " (rhycap-live score; docs/score.md)",
        f"  {'run':<42} {'music':>5} {'beats':>5}  {'BAS':>5} {'chance':>6}  {'on grid':>7}"
        f"  {'skate m/s':>9} {'worst':>6}  {'clamped':>7}",
    ]
    rows = res["plays"] + res["groove"]
    for r in rows:
        lines.append(
            f"  {r['name']:<42} {r['music']:>5} {r['music_beats']:>5}  {_f(r['beat_alignment'])}"
            f" {_f(r['beat_alignment_chance']):>6}  {_f(r['on_grid_share']):>7}"
            f"  {_f(r['foot_skate_mean_mps']):>9} {_f(r['foot_skate_max_mps'], 2):>6}"
            f"  {_f(r['clamped_share']):>7}"
        )
    if res["groove_skipped"]:
        lines.append(f"  groove: skipped, {res['groove_skipped']}")
    mean = res["groove_alignment_mean"]
    ok_bas = None if mean is None else mean >= TARGET_ALIGNMENT
    skates = [r["foot_skate_mean_mps"] for r in rows if r["foot_skate_mean_mps"] is not None]
    ok_skate = all(s < TARGET_SKATE_MPS for s in skates) if skates else None
    lines.append(
        f"  target: Groove beat alignment (mean) >= {TARGET_ALIGNMENT:g}: {_f(mean)}"
        f" {verdict(ok_bas)}; foot skating < {TARGET_SKATE_MPS * 1e3:g} mm/s on every run:"
        f" {verdict(ok_skate)}"
    )
    return lines
