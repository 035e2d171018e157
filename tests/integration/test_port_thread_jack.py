"""A live port's reading thread over a JACK dummy server: a hit is stamped when it arrives,
also when the frame loop polls it 300 ms later (asleep, or busy in Python holding the GIL),
and the first hit of a run too (RtMidi gives it no delta to go by)."""

from __future__ import annotations

import time

import pytest
from jack_sender import open_sender

pytestmark = pytest.mark.integration

#: How late the loop polls after each hit, seconds.
LATE_S = 0.3


def _busy(seconds: float) -> None:
    """Run Python for ``seconds``, holding the GIL but for the interpreter's switches."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        sum(range(200))


@pytest.mark.parametrize("poller", ["asleep", "busy"])
def test_a_hit_polled_late_keeps_the_time_it_arrived(jack: dict[str, str], poller: str) -> None:
    import rtmidi

    from rhycap_live.live.ports import PortInput
    from rhycap_live.run.clock import WallClock

    late = time.sleep if poller == "asleep" else _busy
    clock = WallClock(started=True)
    name = f"rhy-late-{poller}"
    port = PortInput(rtmidi.API_UNIX_JACK, name, clock, virtual=True)
    out = open_sender(name)
    try:
        port.poll()  # nothing came yet
        sent, polled, stamps = [], [], []
        for k in range(4):
            out.send_message([0x99, 36, 100 + k])
            sent.append(clock.now())
            late(LATE_S)
            polled.append(clock.now())
            got = port.poll()
            assert [e.velocity for e in got] == [100 + k]
            stamps.append(got[0].t)
    finally:
        out.close_port()
        port.close()
    for k, (s, p, t) in enumerate(zip(sent, polled, stamps, strict=True)):
        assert p - s >= LATE_S
        assert s - 0.002 <= t <= s + 0.010, (k, sent, stamps)  # on arrival, not on the poll
