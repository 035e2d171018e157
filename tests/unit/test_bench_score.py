"""Smoke test of the score rows of ``bench engine`` (``rhycap_live.bench.score``)."""

from __future__ import annotations

from pathlib import Path

from rhycap_live.bench.engine import plays_dir
from rhycap_live.bench.score import QUICK_SECONDS, bench_score, report_lines


def test_quick_scores_every_bundled_play_and_says_why_no_sessions(tmp_path: Path) -> None:
    res = bench_score(quick=True, groove=tmp_path)
    names = sorted(p.stem for p in plays_dir().glob("*.toml"))
    assert [row["name"] for row in res["plays"]] == names
    for row in res["plays"]:
        assert row["music"] == "plays" and row["seconds"] <= QUICK_SECONDS + 1e-6
        assert 0.0 <= row["beat_alignment"] <= 1.0
    assert res["groove"] == [] and res["groove_skipped"] == "a quick run scores no sessions"
    lines = report_lines(res)
    assert any(line.strip().startswith(names[0]) for line in lines)
    assert "groove: skipped, a quick run scores no sessions" in "\n".join(lines)
    assert lines[-1].startswith("  target: Groove beat alignment (mean) >= 0.9: - -;")
