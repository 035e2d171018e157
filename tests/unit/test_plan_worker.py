"""The planning process of the wall-clock loop (``run.plan_worker``): a real second process
with its own planner of the stage gives the plans this process's planner gives, bit for
bit; a worker that dies is reported, not raised."""

from __future__ import annotations

import time

from rhycap_live.bench.planner import troupe_stage
from rhycap_live.core.navigation import PlanKey, PlanLike
from rhycap_live.core.planner import Planner
from rhycap_live.run.plan_worker import PlanWorker

R = 0.45


def collect(worker: PlanWorker, n: int, timeout: float = 60.0) -> list[tuple[PlanKey, PlanLike]]:
    """Answers until ``n`` came (the worker builds its planner first)."""
    got: list[tuple[PlanKey, PlanLike]] = []
    end = time.monotonic() + timeout
    while len(got) < n and worker.failed is None and time.monotonic() < end:
        got += worker.answers()
        time.sleep(0.01)
    return got


def test_the_worker_plans_what_this_process_plans_bit_for_bit() -> None:
    stage = troupe_stage(4, width=10.0, depth=14.0, discs=3, capacity=4, goal_keys=(4.0,))
    planner = Planner(stage, R)
    keys: list[PlanKey] = [
        (lion, spec.start[:2], spec.goal, ()) for lion, spec in enumerate(stage.lions) if spec.goal
    ]
    # a detour: the first lion planned round the other lions' starts
    first = keys[0]
    others = tuple((s.start[0], s.start[1], 0.15) for s in stage.lions[1:])
    keys.append((first[0], first[1], first[2], others))
    keys.append((9, (0.0, 0.0), (99.0, 99.0), ()))  # off the stage: a plan with a reason
    worker = PlanWorker(planner, [spec.goal for spec in stage.lions if spec.goal])
    try:
        assert worker.wait_ready(60.0)
        worker.ask(keys)
        worker.ask(keys[:2])  # asked already: not planned again
        got = dict(collect(worker, len(keys)))
        time.sleep(0.2)
        assert worker.answers() == []  # nothing twice
    finally:
        worker.close()
    assert worker.failed is None
    assert set(got) == set(keys)
    for key in keys:
        here = planner.plan(*key[1:])
        there = got[key]
        assert (there.path, there.reason) == (here.path, here.reason)
    assert got[keys[-1]].path is None and "off the stage" in str(got[keys[-1]].reason)


def test_a_worker_that_dies_is_reported_and_asks_go_nowhere() -> None:
    stage = troupe_stage(2, width=6.0, depth=12.0, discs=2, capacity=2, goal_keys=(1.0,))
    worker = PlanWorker(Planner(stage, R))
    assert worker._worker.process is not None
    worker._worker.process.kill()
    worker._worker.process.wait()
    for _ in range(50):
        worker.ask([(0, (0.0, 0.0), (1.0, 1.0), ())])
        worker.answers()
        if worker.failed is not None:
            break
        time.sleep(0.02)
    worker.close()
    assert worker.failed is not None and "planning in the show" in worker.failed


def test_ctrl_c_in_the_shows_terminal_leaves_the_worker_to_the_show() -> None:
    """SIGINT reaches the whole process group; the worker goes on planning, and stops when
    the show closes it."""
    import signal

    stage = troupe_stage(2, width=6.0, depth=12.0, discs=2, capacity=2, goal_keys=(1.0,))
    spec = stage.lions[0]
    assert spec.goal is not None
    worker = PlanWorker(Planner(stage, R), [spec.goal])
    try:
        assert worker.wait_ready(60.0)
        assert worker._worker.process is not None
        worker._worker.process.send_signal(signal.SIGINT)
        key: PlanKey = (0, spec.start[:2], spec.goal, ())
        worker.ask([key])
        assert [k for k, _ in collect(worker, 1)] == [key]
    finally:
        worker.close()
    assert worker.failed is None and worker._worker.process.returncode == 0
