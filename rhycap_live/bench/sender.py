"""The live benchmarks' MIDI sender, in a process of its own (``python -m
rhycap_live.bench.sender API PORT N OUT``): a drum kit is another device, and a sender thread
in the benchmark's process would wait for the GIL that the frame loop holds, which delays
its sends in the measurement (by up to the interpreter's switch interval, 5 ms, and more).

The child connects to the input ``PORT`` (waiting for it to appear), says ``connected`` on
stdout, reads the send times (``time.monotonic()`` seconds, one JSON list on stdin: the clock
is the machine's, shared by both processes), sends kick ``i`` at time ``i``, and writes the
time of each send as a JSON list to the file ``OUT``. The send index is carried in the
channel and velocity (:func:`note_on`), so the receiver matches every message to its send.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import IO

import numpy as np
import rtmidi

from ..live.ports import find_port

#: The kick: ``step`` in the default (General MIDI) mapping.
KICK = 36
#: Messages a channel-and-velocity index tells apart (16 channels x velocities 1-127).
INDEX_SPACE = 16 * 127
#: Seconds to wait for a virtual port to appear in the port list.
CONNECT_TIMEOUT = 5.0
#: Seconds to let JACK make a new connection before the first send.
CONNECTED = 0.2


def note_on(index: int) -> list[int]:
    """The kick note-on that carries send ``index`` (channel and velocity, cyclic)."""
    code = index % INDEX_SPACE
    return [0x90 | (code // 127), KICK, 1 + code % 127]


def connect(api: int, port: str, timeout: float = CONNECT_TIMEOUT) -> rtmidi.MidiOut:
    """A sender connected to the virtual input ``port`` (waits ``timeout`` s for it)."""
    out = rtmidi.MidiOut(api, "rhycap-live bench sender")
    deadline = time.monotonic() + timeout
    while True:
        index = find_port(out.get_ports(), port)
        if index is not None:
            out.open_port(index, "out")
            return out
        if time.monotonic() > deadline:
            out.delete()
            raise RuntimeError(f"the virtual port {port!r} did not appear")
        time.sleep(0.01)


def close_out(out: rtmidi.MidiOut) -> None:
    out.close_port()
    out.delete()


def send(out: rtmidi.MidiOut, targets: Sequence[float]) -> list[float]:
    """Send kick ``i`` at ``targets[i]`` (``time.monotonic()``); the times they went out. A
    sleep that overshoots is caught up in a small burst, so the rate holds on average."""
    clock = time.monotonic
    sent = []
    for i, target in enumerate(targets):
        wait = target - clock()
        if wait > 0:
            time.sleep(wait)
        sent.append(clock())
        out.send_message(note_on(i))
    return sent


class SenderProcess:
    """A child process that sends kicks into the input ``port`` of MIDI API ``api``.

    ``SenderProcess(...)`` returns once the child is connected (``timeout``: how long the
    port may take to appear); :meth:`start` hands it the send times; :meth:`finished` says
    when the last is ``tail`` seconds past and the child has gone; :meth:`join` reads the
    send times (``sent``, ``(n,)`` seconds, NaN where none was sent).
    """

    def __init__(self, api: int, port: str, timeout: float = CONNECT_TIMEOUT) -> None:
        fd, name = tempfile.mkstemp(prefix="rhycap-bench-sent-", suffix=".json")
        os.close(fd)
        self._out = Path(name)
        self.targets: list[float] = []
        self.sent = np.empty(0)
        self.tail = 0.0
        self.child = subprocess.Popen(
            [sys.executable, "-m", __name__, str(api), port, str(timeout), str(self._out)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        stdout: IO[str] | None = self.child.stdout
        line = stdout.readline() if stdout is not None else ""
        if line.strip() != "connected":
            self.child.kill()
            _, err = self.child.communicate()
            self._out.unlink(missing_ok=True)
            raise RuntimeError(f"the MIDI sender did not connect to {port!r}: {err[-400:]}")

    def start(self, targets: Sequence[float], tail: float) -> None:
        self.targets = list(targets)
        self.tail = tail
        assert self.child.stdin is not None
        self.child.stdin.write(json.dumps(self.targets) + "\n")
        self.child.stdin.close()
        self.child.stdin = None  # (communicate would flush it)

    def finished(self) -> bool:
        """The last send is due ``tail`` seconds ago and the child has exited."""
        late = not self.targets or time.monotonic() > self.targets[-1] + self.tail
        return late and self.child.poll() is not None

    def join(self) -> None:
        _, err = self.child.communicate(timeout=60)
        try:
            if self.child.returncode != 0:
                raise RuntimeError(f"the MIDI sender failed: {err[-400:]}")
            sent = json.loads(self._out.read_text(encoding="utf-8"))
        finally:
            self._out.unlink(missing_ok=True)
        self.sent = np.full(len(self.targets), np.nan)
        self.sent[: len(sent)] = sent


def main(argv: Sequence[str] | None = None) -> int:
    """The child: ``API PORT TIMEOUT OUT`` (see the module's doc)."""
    api, port, timeout, out_file = argv if argv is not None else sys.argv[1:]
    out = connect(int(api), port, float(timeout))
    try:
        time.sleep(CONNECTED)  # JACK makes the connection in its own time
        print("connected", flush=True)
        targets = json.loads(sys.stdin.readline())
        sent = send(out, targets)
        time.sleep(0.05)  # let the last messages leave before the port closes
    finally:
        close_out(out)
    Path(out_file).write_text(json.dumps(sent), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
