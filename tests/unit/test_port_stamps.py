"""How a live port stamps what it reads from RtMidi's queue (``live.ports.PortInput.poll``):
each message's delta to the one before, the newest arrived by the poll. Unit tests over a
fake queue (the JACK tests drive the real one)."""

from __future__ import annotations

import pytest

pytest.importorskip("rtmidi")

from rhycap_live.live.ports import PortInput, PortStatus


class FakeQueue:
    """What ``rtmidi.MidiIn.get_message`` hands over: ``(bytes, delta seconds)``."""

    def __init__(self) -> None:
        self.queued: list[tuple[list[int], float]] = []

    def get_message(self) -> tuple[list[int], float] | None:
        return self.queued.pop(0) if self.queued else None


def port(now: list[float]) -> tuple[PortInput, FakeQueue]:
    """A virtual port reading ``FakeQueue``, on the clock ``now[0]``."""
    p = object.__new__(PortInput)
    queue = FakeQueue()
    p.api, p.name, p.virtual, p.now = 0, "kit", True, lambda: now[0]
    p._midi, p._last_t, p._watched = queue, None, -1e9  # type: ignore[assignment]
    p.port_name, p.status = "kit", PortStatus("kit", "connected")
    return p, queue


def kick(velocity: int, delta: float) -> tuple[list[int], float]:
    return [0x99, 36, velocity], delta


def test_the_newest_message_arrived_by_the_poll_and_the_deltas_space_the_rest() -> None:
    now = [1.0]
    p, queue = port(now)
    queue.queued = [kick(1, 0.0), kick(2, 0.010), kick(3, 0.005)]
    assert [e.t for e in p.poll()] == pytest.approx([0.985, 0.995, 1.0])


def test_stamps_never_go_back_across_polls_when_the_deltas_add_up_to_more_than_the_wait() -> None:
    """JACK's deltas jitter: here they add up to 30 ms in a poll 10 ms after the last one.
    A message stamped before the last poll's newest would be merged (and traced) before it,
    out of the order it came in; so each is stamped no earlier than that."""
    now = [1.0]
    p, queue = port(now)
    queue.queued = [kick(1, 0.0), kick(2, 0.004)]
    first = p.poll()
    now[0] = 1.010
    queue.queued = [kick(3, 0.010), kick(4, 0.010), kick(5, 0.010), kick(6, 0.010)]
    second = p.poll()
    stamps = [e.t for e in first + second]
    assert stamps == sorted(stamps)
    assert [e.velocity for e in first + second] == [1, 2, 3, 4, 5, 6]
    assert max(stamps) <= now[0]  # never one from the future
    assert second[-1].t == pytest.approx(1.010)


def test_listening_while_the_loop_waits_stamps_a_message_when_it_came() -> None:
    """The first message of a run has no delta to stamp it by: a poll stamps it when it
    polls. ``PortEvents.listen`` (the loop calls it every ``LISTEN_S`` while it waits)
    polls soon after it came, and the frame hands it over with that stamp."""
    from rhycap_live.run.source import PortEvents

    now = [1.001]
    p, queue = port(now)
    events = PortEvents([p])
    queue.queued = [kick(1, 0.0)]  # came at 1.000
    events.listen()  # 1 ms later, in the wait
    now[0] = 1.0167  # the frame's poll
    (got,) = events(1.0167)
    assert got.t == pytest.approx(1.001)
    unheard = PortEvents([port(now)[0]])
    unheard.ports[0]._midi.queued = [kick(2, 0.0)]  # type: ignore[attr-defined]
    assert unheard(1.0167)[0].t == pytest.approx(1.0167)  # stamped only at the frame
