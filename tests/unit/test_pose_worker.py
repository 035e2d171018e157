"""Poses solved in a second process (``run.pose_worker``): the same frames bit for bit as
the show's own solver, and a worker that dies is reported while the director solves the
frames itself."""

from __future__ import annotations

import time

from test_director_ahead import FPS, assert_same, troupe

from rhycap_live.core.commands import AccentCommand
from rhycap_live.core.director import Director, Frame
from rhycap_live.run.pose_worker import PoseWorker


def ready(worker: PoseWorker) -> PoseWorker:
    deadline = time.monotonic() + 60.0
    while not worker.poll_ready():
        assert worker.failed is None and time.monotonic() < deadline, worker.failed
        time.sleep(0.01)
    return worker


def frames(director: Director, n: int, kill_at: int | None = None) -> list[Frame]:
    """``n`` frames of ``director`` with an accent every 17 (a frame solved with accents
    running, and one solved again for its hit), each prepared before its frame as the
    live loop does; ``kill_at``: the worker is killed before that frame's prepare."""
    out = []
    for k in range(n):
        if kill_at == k and isinstance(director.pose_service, PoseWorker):
            director.pose_service._worker.kill()
        director.prepare(k / FPS)
        director.await_poses(5.0)  # as the loop does in the wait
        if k % 17 == 0:
            director.schedule([AccentCommand(k / FPS, k % 4, k % 4, 0.7, 0.15)])
        out.append(director.advance(k / FPS))
    return out


def test_the_workers_poses_are_the_shows_bit_for_bit() -> None:
    plain = frames(troupe(), 120)
    director = troupe()
    worker = ready(PoseWorker(director.solver))
    director.pose_service = worker
    try:
        got = frames(director, 120)
    finally:
        worker.close()
    assert worker.failed is None and worker.answered == 120 and worker.late == 0
    assert_same(got, plain)


def test_a_worker_that_dies_is_reported_and_the_director_solves_the_frames() -> None:
    plain = frames(troupe(), 60)
    director = troupe()
    worker = ready(PoseWorker(director.solver))
    director.pose_service = worker
    try:
        got = frames(director, 60, kill_at=30)
    finally:
        worker.close()
    assert worker.answered == 30
    assert worker.failed is not None and "solving in the show" in worker.failed
    assert_same(got, plain)
