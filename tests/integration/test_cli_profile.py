"""``--profile``: a run prints every stage of its frame loop with sane numbers."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]


def test_a_run_prints_every_stage_of_its_frame_loop(tmp_path: Path) -> None:
    trace = tmp_path / "t.jsonl"
    result = subprocess.run(
        [sys.executable, "-m", "rhycap_live", "play", "sneaking_lion", "--headless",
         "--seconds", "2", "--trace", str(trace), "--export", str(tmp_path / "m.glb"),
         "--profile"],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    start = lines.index("profile (wall clock, ms):")
    rows = {}
    for line in lines[start + 2 :]:
        *name, count, p50, p99, top = line.split()
        rows[" ".join(name)] = (int(count), float(p50), float(p99), float(top))
    stages = ["prepare", "poll/feed", "schedule", "advance", "sink trace", "sink glTF", "frame"]
    assert list(rows) == stages
    for name, (count, p50, p99, top) in rows.items():
        assert count == 121, name  # every frame of 2 s at 60 fps
        assert 0.0 <= p50 <= p99 <= top < 2000.0, name
    assert rows["frame"][1] >= rows["prepare"][1]  # the whole frame holds its stages
    assert rows["prepare"][1] > rows["advance"][1] > 0.0  # no hits: the poses were prepared
