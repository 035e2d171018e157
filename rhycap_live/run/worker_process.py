"""A second Python process of ours that answers through a pipe (the planning and the pose
workers): ``python -m <module> FD`` over a socket pair, not a fork of the show (which runs
threads) and not multiprocessing's spawn (which would import the caller's main module).
Its stderr goes nowhere: a worker's failure is told by the show, never as a traceback.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
from collections.abc import Callable
from multiprocessing.connection import Connection


class WorkerProcess:
    """``python -m module FD`` started now, sent ``setup`` first.

    Attributes:
        conn: the show's end of the pipe.
        failed: why it did not start, or None.
    """

    def __init__(self, module: str, setup: object) -> None:
        ours, theirs = socket.socketpair()
        self.failed: str | None = None
        self.process: subprocess.Popen[bytes] | None = None
        try:
            self.process = subprocess.Popen(
                [sys.executable, "-m", module, str(theirs.fileno())],
                pass_fds=[theirs.fileno()],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        except OSError as err:
            self.failed = f"did not start ({err})"
        finally:
            theirs.close()
        self.conn = Connection(ours.detach())
        if self.process is not None:
            try:
                self.conn.send(setup)
            except OSError as err:
                self.failed = f"stopped ({type(err).__name__})"

    def kill(self) -> None:
        """Kill the process at once (tests: a worker that dies in a show)."""
        if self.process is not None:
            self.process.kill()
            self.process.wait()

    def close(self) -> None:
        """Stop the worker (at once if it does not stop within a second)."""
        with contextlib.suppress(OSError, ValueError):
            self.conn.send(None)
        self.conn.close()
        if self.process is not None:
            try:
                self.process.wait(timeout=1.0)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


def serve_main(serve: Callable[[Connection], None], fd: int) -> int:
    """A worker's entry point: ``serve`` on the socket ``fd``. Ctrl-C in the show's
    terminal reaches the whole process group; the show stops the worker through the pipe."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # it runs when the show leaves a CPU idle: woken by a message, it must not take the
    # CPU from the show (measured: a pose ask then held the show up to 4 ms at p99)
    with contextlib.suppress(OSError, AttributeError):  # Linux only; elsewhere level
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    try:
        serve(Connection(fd))
    except Exception:  # the show sees the pipe close and tells it
        return 1
    return 0
