"""Poses solved in a second process (``run.pose_worker``): the same frames bit for bit as
the show's own solver, and a worker that dies is reported while the director solves the
frames itself."""

from __future__ import annotations

import signal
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


def frames(
    director: Director, n: int, kill_at: int | None = None, first: int = 0, wait: float = 5.0
) -> list[Frame]:
    """Frames ``first .. n - 1`` of ``director`` with an accent every 17 (a frame solved
    with accents running, and one solved again for its hit), each prepared before its frame
    as the live loop does, waiting up to ``wait`` seconds for the worker's poses;
    ``kill_at``: the worker is killed before that frame's prepare."""
    out = []
    for k in range(first, n):
        if kill_at == k and isinstance(director.pose_service, PoseWorker):
            director.pose_service._worker.kill()
        director.prepare(k / FPS)
        director.await_poses(wait)  # as the loop does in the wait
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


def test_a_worker_that_never_gets_a_cpu_never_blocks_the_show() -> None:
    """A worker stopped (as one at idle priority on a machine that never leaves a CPU
    idle): the asks stop at ``MAX_PENDING`` unanswered instead of filling the pipe until
    the show blocks sending, the frames solve their own poses, and once it runs again the
    old answers are taken and it is asked again."""
    plain = frames(troupe(), 90)
    director = troupe()
    worker = ready(PoseWorker(director.solver))
    director.pose_service = worker
    assert worker._worker.process is not None
    try:
        worker._worker.process.send_signal(signal.SIGSTOP)
        # every ask past MAX_PENDING would pile up in the pipe (enough of them fill it and
        # block the show); each frame waits 1 ms for its poses
        out = frames(director, 60, wait=0.001)
        assert worker.skipped >= 60 - PoseWorker.MAX_PENDING - 1
        worker._worker.process.send_signal(signal.SIGCONT)
        # at idle priority it runs once a CPU is free: on a busy machine that can take a
        # while, and every frame meanwhile skips its ask; so wait (at most 60 s) until it
        # has answered what it was asked
        deadline = time.monotonic() + 60.0
        while worker._pending and time.monotonic() < deadline:
            worker._drain()
            time.sleep(0.01)
        rest = frames(director, 90, first=60)
    finally:
        worker._worker.process.send_signal(signal.SIGCONT)
        worker.close()
    assert worker.failed is None and worker.answered > 0
    assert_same(out + rest, plain)
