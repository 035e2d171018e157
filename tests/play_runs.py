"""The bundled plays run alone, headless, with a trace, at the frame rates the engine must
handle (the foot-skating and smoothness tests share them): each (play, fps) is run once per
test session and its trace read back."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from tempfile import TemporaryDirectory

from rhycap_live.app import RunOptions, load_plays, run_plays
from rhycap_live.bench.engine import plays_dir
from rhycap_live.formats.trace_reader import RunTrace, read_run

PLAYS = sorted(p.stem for p in plays_dir().glob("*.toml"))
FPS = (30.0, 60.0, 120.0)


@cache
def play_run(name: str, fps: float) -> RunTrace:
    """The bundled play ``name`` run alone at ``fps``, as its trace (read back)."""
    with TemporaryDirectory(prefix="rhycap-play-") as tmp:
        trace = Path(tmp) / f"{name}.jsonl"
        run_plays(load_plays([plays_dir() / f"{name}.toml"]), RunOptions(fps=fps, trace=trace))
        return read_run(trace)
