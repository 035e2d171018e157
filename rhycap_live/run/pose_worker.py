"""Poses solved in a second process: the wall-clock loop's ``PoseService``.

Solving a troupe's poses (``core.pose_solver``) is a few hundred small numpy operations, a
couple of milliseconds of the show's interpreter every frame, whatever the troupe's size.
The worker is a second process with a solver built as the director's: ``Director.prepare``
asks it for the frame's poses in the wait before the frame, and the frame takes its answer.
The same code on the same inputs gives the same poses bit for bit in either process, so
the frames do not depend on the worker: when its answer is not there by the frame's time
(the worker runs only on a CPU the show leaves idle), the director solves that frame in
the show's own process, as without a worker; a worker that dies or cannot start is
reported once, and the show goes on solving its poses itself.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from multiprocessing.connection import Connection

from ..core.pose_solver import PoseBatch, PoseSolver, SolveInputs
from .worker_process import WorkerProcess, serve_main


def _serve(conn: Connection) -> None:
    """The worker process: build the solver sent first, then solve each ``(seq, inputs)``
    received until ``None`` (or the pipe closes)."""
    body, postures, leaders, hold_distance = conn.recv()
    solver = PoseSolver(body, postures, leaders, hold_distance)
    conn.send(None)  # ready
    while True:
        try:
            got = conn.recv()
        except (EOFError, OSError):
            return
        if got is None:
            return
        seq, inputs = got
        conn.send((seq, solver.solve(*inputs)))


class PoseWorker:
    """A second process (``python -m rhycap_live.run.pose_worker``) solving with a copy of
    ``solver`` (its body, postures, leaders and hold distance).

    Attributes:
        failed: why the worker stopped answering (None while it works); the loop tells it.
        answered: poses it solved that a frame took.
        late: answers that came after their frame had solved its poses itself (a busy
            machine: the worker runs only on a CPU the show leaves idle).
        ready: it has built its solver (asked before, it would keep a frame waiting while
            it starts: the loop gives it the director once it is ready).
        skipped: asks not sent because it had ``MAX_PENDING`` unanswered already (a machine
            that never leaves it a CPU: the asks would fill the pipe, and the show would
            block sending the next).
    """

    #: The most asks it may have unanswered; beyond, the frames solve their own poses.
    MAX_PENDING = 4

    def __init__(self, solver: PoseSolver) -> None:
        setup = (solver.body, solver.postures, solver.leaders.tolist(), solver.hold_distance)
        self._worker = WorkerProcess(__name__, setup)
        self._conn = self._worker.conn
        self._seq = 0
        self._pending = 0  # asks sent that it has not answered yet
        self.answered = 0
        self.late = 0
        self.skipped = 0
        self.ready = False
        self.failed: str | None = None
        if self._worker.failed is not None:
            self._fail(self._worker.failed)

    def poll_ready(self) -> bool:
        """Whether it is :attr:`ready` (never waits)."""
        try:
            if not self.ready and self.failed is None and self._conn.poll():
                self.ready = self._conn.recv() is None
        except (EOFError, OSError) as err:
            self._fail(f"stopped ({type(err).__name__})")
        return self.ready and self.failed is None

    def ask(self, inputs: SolveInputs) -> Callable[[float], PoseBatch | None]:
        """Send ``inputs`` to be solved; returns what takes their poses, waiting up to so
        many seconds for them (None when they have not come by then, or the worker
        failed: the director solves them itself, and the answer is dropped when it comes)."""
        self._seq += 1
        seq = self._seq
        if self.failed is None and self._pending >= self.MAX_PENDING:
            self._drain()
        if self.failed is None and self._pending >= self.MAX_PENDING:
            self.skipped += 1
            return lambda wait: None
        if self.failed is None:
            try:
                self._conn.send((seq, inputs))
                self._pending += 1
            except (OSError, ValueError) as err:
                self._fail(f"stopped ({type(err).__name__})")
        return lambda wait: self._answer(seq, wait)

    def _drain(self) -> None:
        """Take the answers that have come (never waits): old asks' that no frame took."""
        try:
            while self.failed is None and self._conn.poll():
                self._conn.recv()
                self._pending -= 1
                self.late += 1
        except (EOFError, OSError) as err:
            self._fail(f"stopped ({type(err).__name__})")

    def _answer(self, seq: int, wait: float) -> PoseBatch | None:
        """The poses of ask number ``seq``, if they come within ``wait`` seconds (older
        answers that no frame took go)."""
        try:
            while self.failed is None and self._conn.poll(wait):
                got, poses = self._conn.recv()
                self._pending -= 1
                if got == seq:
                    self.answered += 1
                    return poses  # type: ignore[no-any-return]
                self.late += 1  # an older ask's, which its frame solved itself
        except (EOFError, OSError) as err:
            self._fail(f"stopped ({type(err).__name__})")
        return None

    def _fail(self, why: str) -> None:
        if self.failed is None:
            self.failed = f"the pose solving process {why}; solving in the show"

    def close(self) -> None:
        """Stop the worker (at once if it does not stop within a second)."""
        self._worker.close()


def main(fd: int) -> int:
    """The worker's entry point: serve on the socket ``fd``."""
    return serve_main(_serve, fd)


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1])))
