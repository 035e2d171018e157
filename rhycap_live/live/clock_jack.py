"""The clock out's JACK sender: pulses written at their frame in JACK's own process cycle.

python-rtmidi writes every message sent from a thread at frame 0 of the next JACK cycle,
so on JACK its pulses fall on period boundaries (64 frames at 48 kHz: 1.33 ms); measured at
a receiver, intervals then err by up to a period, tempo for tempo (p99 0.83 ms at 120 BPM,
1.0 ms at 100 BPM on the dummy server). This sender is a JACK client of its own (the
JACK-Client package): each process cycle it writes the messages due in it at their frame
offset, one period ahead (what is due in the period being played is written into the next
buffer), from the cycle's times (``jack_get_cycle_times``, JACK's filtered clock). Measured
the same way, intervals err by a frame (0.02 ms).

The process callback runs in JACK's thread of the sender process (never in the show's);
the sender's main thread only takes new pulse maps from the pipe and swaps them in whole.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import threading
import time
from array import array
from collections.abc import Callable
from multiprocessing.connection import Connection

import jack

from ..core.clock_out import STOP, ClockOutPlan, PulseMap
from .ports import find_port

#: How often the main thread looks for a vanished port and re-measures JACK's clock
#: against ``time.monotonic``, seconds.
WATCH_PERIOD = 0.5


def _libjack() -> ctypes.CDLL:
    lib = ctypes.CDLL(ctypes.util.find_library("jack") or "libjack.so.0")
    lib.jack_get_time.restype = ctypes.c_uint64
    lib.jack_get_cycle_times.argtypes = [
        ctypes.c_void_p,
        ctypes.POINTER(ctypes.c_uint32),
        ctypes.POINTER(ctypes.c_uint64),
        ctypes.POINTER(ctypes.c_uint64),
        ctypes.POINTER(ctypes.c_float),
    ]
    return lib


class JackClock:
    """A JACK client ``rhycap-live clock`` with one MIDI output, connected to the input
    whose name contains ``port`` (else itself named ``port``, for others to connect to:
    ``rhycap-live clock:PORT``, the name a virtual port of python-rtmidi gets).

    Attributes:
        pulses: ``(PulseMap, origin)``: origin is run time 0 on ``time.monotonic``; swapped
            whole by the main thread, read once a cycle by the callback.
        late: per pulse, how late it was written, seconds (0: at its frame).
        xruns: the cycles JACK reported late.
    """

    def __init__(self, port: str, tell: Callable[[str], None]) -> None:
        self.tell = tell
        self.client = jack.Client("rhycap-live clock", no_start_server=True)
        self._lib = _libjack()
        self._ptr = ctypes.c_void_p(int(jack._ffi.cast("uintptr_t", self.client._ptr)))
        self._cycle = (ctypes.c_uint32(), ctypes.c_uint64(), ctypes.c_uint64(), ctypes.c_float())
        targets = self._inputs()
        index = find_port(targets, port)
        self.target = None if index is None else targets[index]
        self.out = self.client.midi_outports.register("clock out" if self.target else port)
        self.plan = ClockOutPlan()
        self.pulses: tuple[PulseMap, float] | None = None
        self.offset = self._measure_offset()
        self.late = array("d")
        self.connected = True
        self._restart = False
        self._stopping = False
        self._stopped = threading.Event()
        #: Cycles JACK reported late (xruns): a cycle too late for this client loses what
        #: it wrote (a pulse missing), one late for the server delays it.
        self.xruns = 0
        self.client.set_process_callback(self._process)
        self.client.set_xrun_callback(self._xrun)
        self.client.activate()
        if self.target is not None:
            self.client.connect(self.out, self.target)
        tell("connected" if self.target else "connected (a virtual output)")

    def _inputs(self) -> list[str]:
        return [p.name for p in self.client.get_ports(is_midi=True, is_input=True)]

    def _measure_offset(self) -> float:
        """JACK's clock less ``time.monotonic``, seconds (the closest of a few reads)."""
        best = (float("inf"), 0.0)
        for _ in range(5):
            a = time.monotonic()
            j = self._lib.jack_get_time() * 1e-6
            b = time.monotonic()
            best = min(best, (b - a, j - 0.5 * (a + b)))
        return best[1]

    def _xrun(self, delay: float) -> None:
        self.xruns += 1

    def _process(self, frames: int) -> None:
        out = self.out
        out.clear_buffer()
        if self._stopping:
            if self.plan.running:
                out.write_midi_event(0, bytes((STOP,)))
                self.plan.sent(self.plan.stop(0.0))
            self._stopped.set()
            return
        got = self.pulses
        if got is None:
            return
        pulses, origin = got
        cf, cu, nu, pu = self._cycle
        self._lib.jack_get_cycle_times(
            self._ptr, ctypes.byref(cf), ctypes.byref(cu), ctypes.byref(nu), ctypes.byref(pu)
        )
        u0, u1 = cu.value * 1e-6, nu.value * 1e-6
        span = u1 - u0
        if span <= 0.0:
            return
        # this buffer plays one period on: its frame 0 is run time `start`
        shift = origin + self.offset
        start = u0 - shift - span
        if self._restart:
            self._restart = False
            if self.plan.running:
                out.write_midi_event(0, bytes((STOP,)))
                self.plan.sent(self.plan.stop(start))
        while True:
            send = self.plan.next(pulses, start)
            at = round((send.t - start) / span * frames)
            if at >= frames:
                break
            if send.pulse is not None:
                self.late.append(max(0.0, start - send.t))
            for message in send.messages:
                out.write_midi_event(max(at, 0), bytes(message))
            self.plan.sent(send, start + max(at, 0) / frames * span)

    def watch(self) -> None:
        """Re-measure JACK's clock; a named port that went is told once, and reconnected
        when it is back (the transport then starts again with a position)."""
        self.offset = self._measure_offset()
        if self.target is None:
            return
        present = self.target in self._inputs()
        if present == self.connected:
            return
        self.connected = present
        if present:
            self.client.connect(self.out, self.target)
            self._restart = True
            self.tell("connected again")
        else:
            self.tell("disconnected")

    def serve(self, conn: Connection) -> None:
        """Take maps from ``conn`` until ``None`` or EOF, watching between them."""
        watched = time.monotonic()
        try:
            while True:
                if conn.poll(WATCH_PERIOD):
                    got = conn.recv()
                    if got is None:
                        return
                    self.pulses = got
                if time.monotonic() - watched >= WATCH_PERIOD:
                    watched = time.monotonic()
                    self.watch()
        except (EOFError, OSError):
            return

    def close(self) -> None:
        """Stop (the next cycle sends Stop if the transport runs), then leave JACK."""
        self._stopping = True
        self._stopped.wait(0.5)
        time.sleep(0.01)  # the Stop's cycle reaches the receivers
        self.client.deactivate()
        self.client.close()
