"""Smoke test of the planner benchmark (``rhycap_live.bench.planner``) at a small size: it
runs, reports the keys the report needs, and every peer agrees with our NF1 on the grid
distance from start to goal.

Behaviour only: no timing thresholds here (benchmarks report numbers, tests check behaviour).
"""

from __future__ import annotations

import math

import pytest

from rhycap_live.bench.planner import (
    bench_director,
    bench_grid,
    frame_lines,
    import_csgraph,
    import_pathfinding,
    run,
    troupe_stage,
)

GRID_KEYS = {
    "grid", "size_m", "cell_m", "discs", "seed", "attempts", "blocked_fraction",
    "start_cell", "goal_cell", "ours", "astar", "astar_missing", "csgraph",
    "csgraph_missing", "python_bfs", "agree", "verdicts",
}  # fmt: skip
OURS_KEYS = {
    "repeats", "replan_ms", "cached_query_ms", "nf1_ms", "build_ms", "nf1_start",
    "waypoints", "path_m", "cache_dropped",
}  # fmt: skip
DIRECTOR_KEYS = {
    "lions", "dancers", "grid", "obstacles", "frames", "fps_sim", "seconds", "setup_ms",
    "ms_median", "ms_p95", "ms_p99", "ms_max", "ms_mean", "fps", "plans", "plans_failed",
    "plans_traced", "plan_ms_total", "plan_share", "arrived", "travelled_m_mean", "wall_s",
    "frame_pass", "goal_keys", "ms_max_by_kind", "fields_setup", "fields_in_frames",
    "plans_ahead_used", "ahead", "paced", "ahead_ms", "taken_ahead", "poses_from_worker",
}  # fmt: skip


def _positive(x: object) -> bool:
    return isinstance(x, int | float) and math.isfinite(x) and x > 0


def test_bench_grid_small_agrees_with_the_peers() -> None:
    res = bench_grid(3.0, 3, repeats=2, astar_repeats=1, csgraph_repeats=1, python_repeats=1)
    assert set(res) == GRID_KEYS
    assert res["grid"] == [60, 60]
    ours = res["ours"]
    assert set(ours) == OURS_KEYS
    assert ours["cache_dropped"]
    for key in ("replan_ms", "cached_query_ms", "nf1_ms", "build_ms"):
        assert _positive(ours[key]["median"]) and ours[key]["min"] <= ours[key]["median"]
    steps = ours["nf1_start"]
    assert isinstance(steps, int) and steps > 0
    # The smoothed path is no longer than the 4-connected grid path it was cut from (plus
    # at most a half diagonal from each exact end to its cell centre).
    assert 0 < ours["path_m"] <= (steps + 2) * res["cell_m"]
    assert res["python_bfs"]["steps"] == steps
    assert res["agree"]["agree"], res["agree"]
    if import_csgraph() is None:
        assert res["csgraph"] is None and "pip install rhycap_live[bench]" in res["csgraph_missing"]
    else:
        assert res["csgraph"]["steps"] == steps
        assert _positive(res["csgraph"]["total_ms"]["median"])
        assert _positive(res["verdicts"]["vs_scipy"])
    if import_pathfinding() is None:
        assert res["astar"] is None and "pip install rhycap_live[bench]" in res["astar_missing"]
        pytest.skip("pathfinding not installed (the bench extra): A* peer skipped")
    assert res["astar"]["steps"] == steps
    assert _positive(res["verdicts"]["vs_astar"])


def test_bench_director_small_troupe() -> None:
    stage = troupe_stage(2, width=6.0, depth=12.0, discs=2, capacity=2, goal_keys=(1.0,))
    assert len(stage.lions) == 2 and len(stage.obstacles) == 2
    assert all(len(spec.goal_keys) == 1 for spec in stage.lions)
    res = bench_director(stage, seconds=0.75, warmup=1)
    assert set(res) == DIRECTOR_KEYS
    assert (res["lions"], res["dancers"], res["frames"]) == (2, 4, 45)
    assert res["grid"] == [240, 120]
    assert res["plans_failed"] <= res["plans"]
    assert res["ms_median"] <= res["ms_p95"] <= res["ms_p99"] <= res["ms_max"]
    assert _positive(res["fps"]) and 0.0 <= res["plan_share"] <= 1.0
    # the goal key (beat 1, inside the 0.75 s at 112 bpm) replans both lions, in the frames
    # or ahead by the planning process, on the fields filled when it was scheduled: none is
    # filled in the frames
    assert res["goal_keys"] == 2 and res["plans_traced"] >= 2
    assert res["plans"] + res["plans_ahead_used"] >= 2
    assert res["fields_setup"] == 4 and res["fields_in_frames"] == 0
    assert res["ms_max_by_kind"]["plans"] is not None
    # the frames took over instants started ahead, in the wait after the frame before
    assert res["ahead"] and res["taken_ahead"] > 0 and res["ahead_ms"]["n"] == res["frames"]
    # and the pose process solved the frames' poses while the loop waited
    assert 0 < res["poses_from_worker"] <= res["frames"]
    lines = frame_lines([res])
    assert "frame work, 2 lions" in lines[0] and "(target is for 32 lions)" in lines[0]


def test_run_rejects_bad_arguments() -> None:
    assert run(["--no-such-option"]) == 2
