"""The targets table (``rhycap_live.bench.targets``): verdicts, formatting, the rows made of a
live benchmark's result, and a quick run of ``bench targets``.

Behaviour only: no timing thresholds here (benchmarks report numbers, tests check behaviour).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("rtmidi")

from rhycap_live.bench import targets
from rhycap_live.bench.engine import run
from rhycap_live.bench.targets import Limit, Row, live_rows, table_lines

BUDGET = (Limit("p99", 4.0), Limit("max", 12.0))


def test_a_row_passes_only_when_every_limit_holds() -> None:
    assert Row("a", BUDGET, {"p50": 1.0, "p99": 4.0, "max": 12.0}).verdict == "PASS"
    assert Row("b", BUDGET, {"p50": 1.0, "p99": 4.01, "max": 5.0}).verdict == "FAIL"
    assert Row("c", BUDGET, {"p50": 1.0, "p99": 3.0, "max": 30.0}).verdict == "FAIL"
    assert Row("d", BUDGET, {"p50": 1.0, "p99": None, "max": 5.0}).verdict == "FAIL"
    assert Row("e", BUDGET, {"p99": float("nan"), "max": 5.0}).verdict == "FAIL"
    assert Row("f", BUDGET, None, "no MIDI").verdict == "n/a"
    lost = (Limit("lost", 0),)
    assert Row("g", lost, {"lost": 0.0, "sent": 50_000.0}).verdict == "PASS"
    assert Row("h", lost, {"lost": 1.0, "sent": 50_000.0}).verdict == "FAIL"


def test_the_table_shows_measures_targets_verdicts_and_numbered_notes() -> None:
    rows = [
        Row("frame work", BUDGET, {"p50": 1.234, "p99": 5.0, "max": 9.0}, "advance only"),
        Row("loss", (Limit("lost", 0),), {"lost": 0.0, "sent": 50_000.0}, "into the show"),
        Row("hit -> shown", (Limit("p99", 19.67),), None),
    ]
    lines = table_lines(rows)
    assert "1 of 3 pass" in lines[0]
    assert lines[1].split() == ["what", "p50", "p99", "max", "target", "verdict"]
    work, loss, hit = lines[2:5]
    assert work.split() == "frame work [1] 1.23 5.00 9.00 p99 <= 4 ms, max <= 12 ms FAIL".split()
    assert "lost 0 of 50,000" in loss and loss.endswith("PASS") and "[2]" in loss
    assert "not measured" in hit and hit.endswith("n/a") and "[" not in hit
    assert lines[5:] == ["  [1] advance only", "  [2] into the show"]
    # one column each: the targets and the verdicts line up under their headers
    assert {line.index("p99 <=") for line in (work, hit)} == {lines[1].index("target")}
    verdicts = {line.rindex(v) for line, v in ((work, "FAIL"), (loss, "PASS"), (hit, "n/a"))}
    assert verdicts == {lines[1].index("verdict")}


def _stats(p50: float, p99: float, top: float) -> dict[str, Any]:
    return {"n": 10, "p50": p50, "p99": p99, "max": top}


def _run(fps: float, shown_p99: float) -> dict[str, Any]:
    return {
        "fps": fps, "hits": 10, "shown": 10, "at_once": 4, "effect": "its action starts",
        "frames_planned": 3, "accents_ahead": 6, "frame_work_ms": _stats(1.0, 2.0, 3.0),
        "prepare_ms": _stats(2.0, 4.0, 5.0),
        "send_to_shown_ms": _stats(9.0, shown_p99, shown_p99 + 1),
        "send_to_frame_ms": _stats(8.0, 12.0, 13.0),
    }  # fmt: skip


def test_live_rows_judge_each_frame_rate_against_its_own_period() -> None:
    res = {
        "available": True,
        "lions": 8,
        "latency": [_run(60.0, 19.0), _run(120.0, 12.0)],
        "show_loss": {"sent": 50_000, "seconds": 5.0, "rate_sent": 9_998.0, "lost": 0,
                      "hits_in_trace": 50_000},
    }  # fmt: skip
    rows = live_rows(res)
    assert [r.verdict for r in rows] == ["PASS", "PASS", "FAIL", "FAIL", "PASS"]
    assert [r.limits[0].at_most for r in rows[:4]] == pytest.approx(
        [1e3 / 60 + 3, 1e3 / 60 + 3, 1e3 / 120 + 3, 1e3 / 120 + 3]
    )
    assert rows[0].measured == {"p50": 9.0, "p99": 19.0, "max": 20.0}
    assert rows[1].measured == {"p50": 8.0, "p99": 12.0, "max": 13.0}
    assert rows[4].measured == {"lost": 0.0, "sent": 50_000.0}


def test_live_rows_without_a_midi_system_say_why() -> None:
    rows = live_rows({"available": False, "note": "no MIDI system works here"})
    assert [r.verdict for r in rows] == ["n/a", "n/a", "n/a"]
    assert all("no MIDI system" in r.note for r in rows)


def test_no_midi_system_and_no_jackd_is_a_note(monkeypatch: pytest.MonkeyPatch) -> None:
    from rhycap_live.bench import live

    monkeypatch.setattr(live, "find_api", lambda: None)
    monkeypatch.setattr(targets.shutil, "which", lambda name: None)
    with targets.midi_system() as server:
        assert server == "none"


def test_bench_targets_quick(
    jack: dict[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "targets.json"
    assert run(["targets", "--quick", "--json", str(out)]) == 0
    report = capsys.readouterr().out
    assert "targets (issue 10, one frame budget)" in report
    data = json.loads(out.read_text(encoding="utf-8"))
    rows = data["targets"]
    assert len(rows) == 7
    assert all(r["verdict"] in ("PASS", "FAIL") for r in rows), rows  # all measured
    for r in rows[:6]:
        m = r["measured"]
        assert 0 < m["p50"] <= m["p99"] <= m["max"], r
    assert rows[6]["measured"]["sent"] == 10_000
    assert data["targets_live"]["jack_server_started"] is None  # the fixture's server
    for line in report.splitlines():
        if line.startswith("  ") and line.rstrip().endswith(("PASS", "FAIL")):
            assert any(r["what"] in line for r in rows)
