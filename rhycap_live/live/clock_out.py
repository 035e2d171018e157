"""``--clock-out PORT``: MIDI clock, Start/Stop and Song Position from the run's grid.

A frame loop at 60 fps cannot send 24 pulses a quarter on time (at 120 BPM one every
20.8 ms), and a thread in the show's process would wait for the interpreter lock the frame
loop holds (up to its 5 ms switch interval). So the pulses go out from a process of their
own (``python -m rhycap_live.live.clock_out FD``, started through ``run.worker_process``):
it opens the output (a port whose name contains ``PORT``, else a virtual output ``PORT``,
as ``--drums-out`` does), sleeps until each message's wall-clock time, spins its last
``SPIN_S`` and sends it. The sink in the frame loop (``ClockOutSink``) reads the grid each
frame in the loop's own thread (so the sender never reads a grid the loop is changing) and
sends the sender a new ``core.clock_out.PulseMap`` only when the pulses change (a tap, a
clock in); what goes out when is ``core.clock_out.ClockOutPlan``.

The sender watches a named port: one that goes away is reported once (``disconnected``,
through the conductor's messages: the terminal and the window say it) and reconnected when
it comes back, where the transport starts again with a Song Position and Continue; the show
goes on either way. At the end of the run (``--seconds``, Ctrl-C, the window closing) or if
the show dies, the sender sends Stop.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from array import array
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import TYPE_CHECKING

import rtmidi

from ..core.clock_out import STOP, ClockOutPlan, PulseMap, Send, pulse_map
from ..core.conductor import Conductor, HitRecord
from ..core.director import Frame
from ..run.clock import WallClock
from ..run.worker_process import WorkerProcess
from .ports import find_port

if TYPE_CHECKING:
    from .clock_jack import JackClock

#: The sender sleeps until this long before a message is due, then spins, seconds (a
#: sleep wakes up to a few hundred microseconds late on a loaded machine).
SPIN_S = 0.0015
#: How often a named port is looked for (a pulled cable), seconds; only while the next
#: message is more than ``WATCH_QUIET_S`` away.
WATCH_PERIOD = 0.5
WATCH_QUIET_S = 0.004
#: How long closing waits for the sender's Stop and its figures, seconds.
CLOSE_WAIT_S = 2.0


#: Set to ``rtmidi``, the sender uses python-rtmidi on JACK too (``bench clock`` compares).
SENDER_ENV = "RHYCAP_CLOCK_SENDER"


@dataclass(frozen=True)
class SenderSetup:
    """What the sender process is told first: the MIDI ``api``, the ``port`` (a name or a
    part of one; a virtual output of that name when none matches), and on JACK whether to
    write each pulse at its frame (``frames``) or send through python-rtmidi."""

    api: int
    port: str
    frames: bool = True


class _Output:
    """The sender's output port: a named one (watched, reopened) or a virtual one."""

    def __init__(self, setup: SenderSetup, tell: Callable[[str], None]) -> None:
        self.setup = setup
        self.tell = tell
        self.midi = rtmidi.MidiOut(setup.api, "rhycap-live clock")
        index = find_port(self.midi.get_ports(), setup.port)
        self.virtual = index is None
        self.connected = True
        if index is None:
            self.midi.open_virtual_port(setup.port)
            self.name = setup.port
        else:
            self.name = self.midi.get_ports()[index]
            self.midi.open_port(index, "rhycap-live clock out")
        tell("connected" + (" (a virtual output)" if self.virtual else ""))

    def send(self, messages: Sequence[Sequence[int]]) -> None:
        for message in messages:
            self.midi.send_message(list(message))

    def watch(self) -> bool:
        """Whether the port came back (named ports only); tells a change once."""
        if self.virtual:
            return False
        present = find_port(self.midi.get_ports(), self.name) is not None
        if present == self.connected:
            return False
        self.connected = present
        if not present:
            self.tell("disconnected")
            self.midi.close_port()
            return False
        index = find_port(self.midi.get_ports(), self.name)
        if index is None:
            return False
        self.midi.open_port(index, "rhycap-live clock out")
        self.tell("connected again")
        return True

    def close(self) -> None:
        self.midi.close_port()
        self.midi.delete()


def _serve(conn: Connection) -> None:
    """The sender process: set up, then send at their times what ``ClockOutPlan`` says of
    each new ``(PulseMap, origin)`` that comes (origin: the run's time 0 on
    ``time.monotonic``), until ``None`` or the pipe closes; then Stop, and report how late
    each pulse went out."""
    setup: SenderSetup = conn.recv()

    def tell(state: str) -> None:
        conn.send(("state", state))

    late = array("d")
    xruns = 0
    try:
        on_jack = setup.api == rtmidi.API_UNIX_JACK and setup.frames
        jack_clock = _jack_clock(setup, tell) if on_jack else None
        if jack_clock is not None:
            try:
                jack_clock.serve(conn)
            finally:
                jack_clock.close()
                late, xruns = jack_clock.late, jack_clock.xruns
        else:
            _serve_rtmidi(conn, setup, tell, late)
    finally:
        with contextlib.suppress(OSError):
            conn.send(("done", (late.tobytes(), xruns)))


def _jack_clock(setup: SenderSetup, tell: Callable[[str], None]) -> JackClock | None:
    """A JACK client writing each pulse at its frame (``live.clock_jack``), or None (told)
    where the JACK-Client package or libjack is missing: python-rtmidi sends then."""
    try:
        from .clock_jack import JackClock
    except (ImportError, OSError) as err:
        tell(f"sending through python-rtmidi, on JACK's periods ({err})")
        return None
    try:
        return JackClock(setup.port, tell)
    except Exception as err:  # jack.JackError and what libjack raises on a missing server
        tell(f"sending through python-rtmidi ({type(err).__name__}: {err})")
        return None


def _serve_rtmidi(
    conn: Connection, setup: SenderSetup, tell: Callable[[str], None], late: array[float]
) -> None:
    """The python-rtmidi sender: sleep until each message's time, spin the last
    ``SPIN_S``, send; ``late`` gets how late each pulse went out, seconds."""
    with contextlib.suppress(OSError, AttributeError, PermissionError):  # Linux, if allowed
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
    try:
        out = _Output(setup, tell)
    except (rtmidi.RtMidiError, SystemError, RuntimeError) as err:
        tell(f"does not open ({err or type(err).__name__})")
        return
    plan = ClockOutPlan()
    pulses: PulseMap | None = None
    origin = 0.0
    watched = time.monotonic()
    try:
        while True:
            now = time.monotonic()
            send: Send | None = None
            timeout: float | None = None
            if pulses is not None:
                send = plan.next(pulses, now - origin)
                timeout = max(0.0, origin + send.t - now - SPIN_S)
            if now - watched > WATCH_PERIOD and (timeout is None or timeout > WATCH_QUIET_S):
                watched = now
                if out.watch() and plan.running:  # back: start again with a position
                    out.send([(STOP,)])
                    plan.sent(plan.stop(now - origin))
                continue
            if conn.poll(WATCH_PERIOD if timeout is None else min(timeout, WATCH_PERIOD)):
                got = conn.recv()
                if got is None:
                    break
                pulses, origin = got
                continue
            if send is None or time.monotonic() < origin + send.t - SPIN_S:
                continue  # woken to watch the port, or early
            due = origin + send.t
            while time.monotonic() < due:
                pass
            if out.connected:
                out.send(send.messages)
            went = time.monotonic()
            if send.pulse is not None:
                late.append(went - due)
            plan.sent(send, went - origin)
    except (EOFError, OSError):
        pass  # the show has gone: Stop all the same
    finally:
        if plan.running and out.connected:
            out.send([(STOP,)])
        time.sleep(0.05)  # let the Stop leave before the port closes
        out.close()


class ClockOutSink:
    """The ``--clock-out`` sink: each frame, the pulses of ``conductor.grid`` as seen at the
    frame go to the sender process when they changed; the sender's reports (the port
    connected, gone, back) go to the conductor's messages.

    Args:
        api: the RtMidi API of the port.
        port: the output port's name (or a part of it), else a virtual output's.
        conductor: the run's conductor (its grid, its messages).
        origin: the run's time 0 on ``time.monotonic``, once the run's clock has started
            (None before: no pulses are planned until it has).

    Attributes:
        lateness: after ``close``: how late each pulse went out of the sender (seconds,
            its own account: the receiver's is what counts).
        xruns: after ``close``: the late cycles JACK reported to the JACK sender.
    """

    name = "clock out"

    def __init__(
        self, api: int, port: str, conductor: Conductor, origin: Callable[[], float | None]
    ) -> None:
        self.port, self.conductor, self.origin = port, conductor, origin
        self.lateness: list[float] = []
        self.xruns = 0
        self.maps_sent = 0
        self._last: PulseMap | None = None
        self._grid: object = None
        self._song = -1
        self._failed = False
        frames = os.environ.get(SENDER_ENV) != "rtmidi"
        self._worker = WorkerProcess(__name__, SenderSetup(api, port, frames))
        if self._worker.failed is not None:
            self._fail(self._worker.failed)

    def _fail(self, why: str) -> None:
        if not self._failed:
            self._failed = True
            self.conductor.messages.append(f"clock out {self.port}: sender {why}")

    def _reports(self, wait: float = 0.0) -> bool:
        """Take what the sender said; True once it said it is done."""
        conn = self._worker.conn
        try:
            while conn.poll(wait):
                kind, value = conn.recv()
                if kind == "state":
                    self.conductor.messages.append(f"clock out {self.port}: {value}")
                elif kind == "done":
                    late, self.xruns = value
                    self.lateness = array("d", late).tolist()
                    return True
        except (EOFError, OSError):
            self._fail("stopped")
            return True
        return False

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        if self._failed:
            return
        self._reports()
        origin = self.origin()
        if origin is None:
            return
        grid = self.conductor.grid
        if grid is not self._grid:  # a clock in started or stopped: a new song position
            self._grid, self._song = grid, self._song + 1
        pulses = pulse_map(grid, frame.t, self._song)
        if pulses.same_as(self._last):
            return
        self._last = pulses
        try:
            self._worker.conn.send((pulses, origin))
            self.maps_sent += 1
        except OSError:
            self._fail("stopped")

    def close(self, failed: bool) -> None:
        if not self._failed:
            with contextlib.suppress(OSError):
                self._worker.conn.send(None)
            deadline = time.monotonic() + CLOSE_WAIT_S
            while time.monotonic() < deadline and not self._reports(0.05):
                pass
        self._worker.close()
        if self.xruns:  # after the show, as the recorder says its trouble
            print(f"rhycap-live: clock out {self.port}: JACK reported {self.xruns} late "
                  "cycles (xruns): a pulse in one may have come late or been lost",
                  file=sys.stderr, flush=True)  # fmt: skip


def wall_origin(clock: object) -> float | None:
    """Run time 0 of ``clock`` on ``time.monotonic``: a started ``WallClock``'s origin,
    else None (not started yet, or not the wall clock). A clock on another time base (a
    ``--link`` show counts on Link's clock, ``CLOCK_MONOTONIC_RAW`` on Linux) is moved onto
    ``time.monotonic`` by the offset between the two now."""
    if isinstance(clock, WallClock):
        with contextlib.suppress(RuntimeError):  # not started yet
            if clock.time is time.monotonic:
                return clock.origin
            return clock.origin + time.monotonic() - clock.time()
    return None


def clock_out_sink(
    api: int, port: str, conductor: Conductor, clock: WallClock
) -> Callable[[], ClockOutSink]:
    """The maker of a ``--clock-out`` sink on the run's wall ``clock`` (its pulses are
    planned from the first frame after the clock has started)."""
    return lambda: ClockOutSink(api, port, conductor, lambda: wall_origin(clock))


def main(argv: Sequence[str] | None = None) -> int:
    """The sender process: ``python -m rhycap_live.live.clock_out FD``."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the show stops it through the pipe
    fd = int((sys.argv[1:] if argv is None else argv)[0])
    try:
        _serve(Connection(fd))
    except Exception:  # the show sees the pipe close and tells it
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
