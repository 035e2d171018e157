"""A MIDI sender for the tests: an RtMidi output connected to the show's port by name."""

from __future__ import annotations

import time
from typing import Any

#: Our ``--midi-api`` names -> RtMidi's API constants (``rtmidi.API_<name>``).
API_NAMES = {"jack": "UNIX_JACK", "alsa": "LINUX_ALSA"}


def open_sender(port: str, api: str = "jack", client: str = "rhycap-test-sender") -> Any:
    """An ``rtmidi.MidiOut`` named ``client`` connected to the first port whose name holds
    ``port``, once the show has made it (within 15 s; else an AssertionError)."""
    import rtmidi

    out = rtmidi.MidiOut(getattr(rtmidi, f"API_{API_NAMES[api]}"), client)
    deadline = time.monotonic() + 15
    while True:
        ports = out.get_ports()
        hits = [i for i, p in enumerate(ports) if port in p]
        if hits:
            out.open_port(hits[0])
            time.sleep(0.2)  # JACK makes the connection in its own time: a note sent at
            return out  # once may find no port at the other end yet
        if time.monotonic() > deadline:
            raise AssertionError(f"the show's port {port} never appeared: {ports}")
        time.sleep(0.1)
