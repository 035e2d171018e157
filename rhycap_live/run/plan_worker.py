"""Plans ahead made in a second process: the wall-clock loop's ``PlanService``.

A plan is a pure function of the stage, its start, its goal and the discs it plans round
(``core.planner``: a goal's plan, or a stuck lion's detour round the others), and the
planner's loops run in Python, so in the show's own process a plan holds the interpreter
for milliseconds. The worker is a second process with its own planner of the same stage:
the loop asks it for the plans the director wants ahead (``Director.work_ahead``), it
answers through a pipe, and the director keeps the answers until the goal commands use
them. The same code on the same stage gives the same plan bit for bit in either process, so
the frames do not depend on whether the worker answered in time (a goal whose plan has not
come is planned in its frame, as without a worker). A worker that dies or cannot start is
reported once and the show plans in its own process; it never stops the show.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from multiprocessing.connection import Connection

from ..core.navigation import PlanKey, PlanLike
from ..core.planner import Planner
from .worker_process import WorkerProcess, serve_main


def _serve(conn: Connection) -> None:
    """The worker process: build the planner sent first and fill the fields of the goals
    sent with it, then plan each key received until ``None`` (or the pipe closes)."""
    stage, radius, smoothing, cache_bytes, narrow, edge, goals = conn.recv()
    planner = Planner(stage, radius, smoothing, cache_bytes, narrow, edge)
    for goal in goals:
        planner.prefetch(goal)
    conn.send(None)  # ready
    while True:
        try:
            key = conn.recv()
        except (EOFError, OSError):
            return
        if key is None:
            return
        _, start, goal, discs = key
        conn.send((key, planner.plan(start, goal, discs)))


class PlanWorker:
    """A second process (``python -m rhycap_live.run.plan_worker``, not a fork of the show,
    which runs threads) planning on a copy of ``planner`` (its stage, radius, smoothing),
    with the fields of ``goals`` (the goals known before the show) filled before it plans.

    Attributes:
        failed: why the worker stopped answering (None while it works); the loop tells it.
        ready: its planner is built and the goals' fields filled (it answers at once).
    """

    def __init__(self, planner: Planner, goals: Sequence[tuple[float, float]] = ()) -> None:
        self._asked: set[PlanKey] = set()
        self.ready = False
        setup = (
            planner.stage,
            planner.radius,
            planner.smoothing,
            planner.cache_bytes,
            planner.narrow,
            planner.edge,
            list(goals),
        )
        self._worker = WorkerProcess(__name__, setup)
        self._conn = self._worker.conn
        self.failed: str | None = None
        if self._worker.failed is not None:
            self.failed = f"the planning process {self._worker.failed}; planning in the show"

    def ask(self, keys: Sequence[PlanKey]) -> None:
        """Send the keys not asked yet."""
        for key in keys:
            if self.failed is not None:
                return
            if key in self._asked:
                continue
            try:
                self._conn.send(key)
            except (OSError, ValueError) as err:
                self._fail(err)
                return
            self._asked.add(key)

    def answers(self) -> list[tuple[PlanKey, PlanLike]]:
        """The plans that came since the last call (never waits)."""
        out: list[tuple[PlanKey, PlanLike]] = []
        try:
            while self.failed is None and self._conn.poll():
                got = self._conn.recv()
                if got is None:
                    self.ready = True
                    continue
                key, plan = got
                self._asked.discard(key)
                out.append((key, plan))
        except (EOFError, OSError) as err:
            self._fail(err)
        return out

    def wait_ready(self, timeout: float) -> bool:
        """Wait up to ``timeout`` seconds for :attr:`ready` (before anything is asked)."""
        try:
            if not self.ready and self.failed is None and self._conn.poll(timeout):
                self.answers()
        except (EOFError, OSError) as err:
            self._fail(err)
        return self.ready

    def _fail(self, err: BaseException) -> None:
        self.failed = f"the planning process stopped ({type(err).__name__}); planning in the show"

    def close(self) -> None:
        """Stop the worker (at once if it does not stop within a second)."""
        self._worker.close()


def main(fd: int) -> int:
    """The worker's entry point: serve on the socket ``fd``."""
    return serve_main(_serve, fd)


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1])))
