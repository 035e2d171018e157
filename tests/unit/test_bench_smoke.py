"""Smoke test of the benchmarks (``rhycap_live.bench``): they run and report sane numbers.

Behaviour only: no timing thresholds here (benchmarks report numbers, tests check behaviour).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from rhycap_live.bench.engine import bench_engine, bench_ik, import_ikpy, run

ENGINE_KEYS = {
    "lions", "dancers", "frames", "fps", "seconds", "warmup_frames",
    "ms_median", "ms_mean", "ms_p95", "ms_p99", "ms_max", "dancer_frames_per_s", "wall_s",
    "ahead", "taken_ahead",
}  # fmt: skip
SOLVER_KEYS = {"solves_per_s", "pos_err_mean_m", "pos_err_max_m", "rot_err_mean_deg"}


def _positive(d: dict[str, object], keys: list[str]) -> None:
    for key in keys:
        value = d[key]
        assert isinstance(value, int | float) and math.isfinite(value) and value > 0, key


def test_bench_engine_reports_frame_times() -> None:
    res = bench_engine(lions=2, seconds=0.5)
    assert set(res) == ENGINE_KEYS
    assert (res["lions"], res["dancers"], res["frames"]) == (2, 4, 30)
    _positive(res, ["ms_median", "ms_mean", "ms_p95", "ms_max", "dancer_frames_per_s", "wall_s"])
    assert res["ms_median"] <= res["ms_p95"] <= res["ms_max"]
    assert not res["ahead"] and res["taken_ahead"] == 0
    ahead = bench_engine(lions=2, seconds=2.0, ahead=True)
    assert ahead["ahead"] and ahead["taken_ahead"] > 0  # the plays' first steps and more


def test_bench_ik_reports_ours_and_the_peer() -> None:
    res = bench_ik(limbs=16, repeats=3, peer_targets=2)
    ours = res["ours"]
    assert set(ours) >= SOLVER_KEYS
    _positive(ours, ["solves_per_s", "ms_per_batch_median"])
    # The targets are reachable and the pole picks the sampled knee: exact solutions.
    assert ours["clamped"] == 0
    assert ours["pos_err_max_m"] < 1e-9 and ours["rot_err_mean_deg"] < 1e-6
    if import_ikpy() is None:
        assert res["ikpy"] is None and "pip install rhycap_live[bench]" in res["ikpy_missing"]
        pytest.skip("ikpy not installed (the bench extra): peer part of the IK benchmark skipped")
    peer = res["ikpy"]
    assert peer["targets"] == 2
    for mode in ("pos_orient", "pos_only"):
        assert set(peer[mode]) >= SOLVER_KEYS
        _positive(peer[mode], ["solves_per_s", "ms_per_solve_median"])
        assert peer[mode]["pos_err_mean_m"] < 1e-3  # reachable: ikpy converges too
        _positive(res, [f"ratio_{mode}"])


def test_run_writes_json_and_rejects_bad_arguments(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "bench.json"
    assert run(["engine", "--quick", "--json", str(out)]) == 0
    report = capsys.readouterr().out
    assert "machine:" in report and "ms/frame median" in report
    data = json.loads(out.read_text(encoding="utf-8"))
    assert [row["lions"] for row in data["engine"]] == [1, 10, 100]
    assert "ik" not in data
    smooth = data["smoothness"]  # the limbs' peak acceleration and jerk per action kind
    assert [rate["fps"] for rate in smooth["rates"]] == [30.0, 60.0]
    for rate in smooth["rates"]:
        stance = rate["kinds"]["stance"]
        assert stance["actions"] > 0 and 0.0 < stance["accel_median"] <= stance["accel_max"]
        assert rate["worst"]["jerk"] == max(k["jerk_max"] for k in rate["kinds"].values())
    assert "smoothness:" in report and "worst at 30 fps:" in report
    assert run(["--no-such-option"]) == 2


def test_bench_hands_its_words_over_in_their_order(monkeypatch: pytest.MonkeyPatch) -> None:
    """``bench --quick --json F`` (no benchmark named): F stays the value of --json."""
    from rhycap_live import cli
    from rhycap_live.bench import engine

    seen: list[list[str]] = []
    monkeypatch.setattr(engine, "run", lambda words: seen.append(list(words)) or 0)
    assert cli.main(["bench", "--quick", "--json", "out.json"]) == 0
    assert cli.main(["bench", "planner", "--quick"]) == 0
    assert seen == [["--quick", "--json", "out.json"], ["planner", "--quick"]]
