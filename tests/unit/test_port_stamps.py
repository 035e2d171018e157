"""How a live port stamps what it reads from RtMidi's queue: ``live.ports.ArrivalStamps``
(each message's delta to the one before, the newest arrived by the drain) and the reading
thread of ``live.ports.PortInput`` over a fake RtMidi input (the JACK tests drive the real
one: test_live_jack.py, test_port_thread_jack.py)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import ClassVar

import pytest

pytest.importorskip("rtmidi")

from rhycap_live.live import ports
from rhycap_live.live.ports import ArrivalStamps, PortInput, Queued


def kick(velocity: int, delta: float) -> Queued:
    return [0x99, 36, velocity], delta


def test_the_newest_message_arrived_by_the_drain_and_the_deltas_space_the_rest() -> None:
    stamps = ArrivalStamps().stamp([kick(1, 0.0), kick(2, 0.010), kick(3, 0.005)], 1.0)
    assert stamps == pytest.approx([0.985, 0.995, 1.0])


def test_stamps_never_go_back_across_drains_when_the_deltas_add_up_to_more_than_the_gap() -> None:
    """JACK's deltas jitter: here they add up to 30 ms in a drain 10 ms after the last one.
    A message stamped before the last drain's newest would be merged (and traced) before
    it, out of the order it came in; so each is stamped no earlier than that."""
    arrivals = ArrivalStamps()
    first = arrivals.stamp([kick(1, 0.0), kick(2, 0.004)], 1.0)
    second = arrivals.stamp([kick(3, 0.010), kick(4, 0.010), kick(5, 0.010), kick(6, 0.010)], 1.01)
    assert first + second == sorted(first + second)
    assert max(first + second) <= 1.010  # never one from the future
    assert second[-1] == pytest.approx(1.010)


def test_a_late_drain_keeps_the_chain_of_deltas_and_a_new_connection_restarts_it() -> None:
    arrivals = ArrivalStamps()
    assert arrivals.stamp([kick(1, 0.0)], 1.0) == [1.0]
    # 250 ms later by RtMidi's delta, drained 40 ms after that
    assert arrivals.stamp([kick(2, 0.25)], 1.29) == pytest.approx([1.25])
    arrivals.restart()
    assert arrivals.stamp([kick(3, 0.25)], 2.0) == [2.0]


class FakeMidiIn:
    """What ``PortInput`` asks of ``rtmidi.MidiIn``; ``queued`` is RtMidi's queue
    (``(bytes, delta)``), ``ports`` the port list, ``fail`` makes the next read raise."""

    made: ClassVar[list[FakeMidiIn]] = []

    def __init__(self, api: int, client: str, queue_size_limit: int) -> None:
        self.queued: list[Queued] = []
        self.ports = ["kit"]
        self.fail = False
        self.open = True
        self.deleted = False
        self.reads = 0
        FakeMidiIn.made.append(self)

    def ignore_types(self, sysex: bool, timing: bool, active_sense: bool) -> None:
        pass

    def open_virtual_port(self, name: str) -> None:
        pass

    def open_port(self, index: int, name: str) -> None:
        pass

    def get_ports(self) -> list[str]:
        return list(self.ports)

    def get_message(self) -> Queued | None:
        self.reads += 1
        if self.fail:
            self.fail = False
            raise SystemError("the port went away")
        return self.queued.pop(0) if self.queued else None

    def close_port(self) -> None:
        self.open = False

    def delete(self) -> None:
        self.deleted = True


@pytest.fixture
def fake_rtmidi(monkeypatch: pytest.MonkeyPatch) -> list[FakeMidiIn]:
    FakeMidiIn.made = []
    monkeypatch.setattr(ports.rtmidi, "MidiIn", FakeMidiIn)
    return FakeMidiIn.made


def until(condition: Callable[[], bool], timeout: float = 5.0) -> None:
    """Wait for the reading thread to do what ``condition`` checks."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "the reading thread never did it"
        time.sleep(0.001)


def test_a_message_is_stamped_when_it_came_though_the_loop_polls_it_late(
    fake_rtmidi: list[FakeMidiIn],
) -> None:
    now = [1.0]
    port = PortInput(0, "kit", lambda: now[0], virtual=True)
    try:
        (midi,) = fake_rtmidi
        midi.queued = [kick(100, 0.0)]  # came at 1.0 (a run's first: no delta to go by)
        until(lambda: not midi.queued)
        now[0] = 1.3  # the loop polls 300 ms late
        (event,) = port.poll()
        assert (event.t, event.type, event.velocity, event.port) == (1.0, "note_on", 100, "kit")
        assert port.poll() == []  # handed over once
    finally:
        port.close()


def test_closing_stops_the_thread_and_it_closes_the_port(fake_rtmidi: list[FakeMidiIn]) -> None:
    port = PortInput(0, "kit", lambda: 0.0, virtual=True)
    (midi,) = fake_rtmidi
    until(lambda: midi.reads > 0)
    port.close()
    assert not any(t.name == "midi in kit" for t in threading.enumerate())
    assert not midi.open and midi.deleted
    reads = midi.reads
    time.sleep(0.01)
    assert midi.reads == reads  # nothing reads a closed port
    port.close()  # twice does no harm


def test_a_port_failing_under_the_thread_is_shown_then_reopened(
    fake_rtmidi: list[FakeMidiIn],
) -> None:
    now = [0.0]
    port = PortInput(0, "kit", lambda: now[0])
    try:
        assert port.status.state == "connected"
        first = fake_rtmidi[0]
        first.fail = True
        until(lambda: port.status.state == "disconnected")
        assert first.deleted
        now[0] = 1.0  # the port is listed again, but no poll has followed the pull yet:
        time.sleep(0.05)  # the state waits for the frame loop to show it
        assert port.status.state == "disconnected" and len(fake_rtmidi) == 1
        port.poll()  # the loop shows it; WATCH_PERIOD later the watch reopens the port
        now[0] = 1.0 + ports.WATCH_PERIOD
        until(lambda: port.status.state == "connected")
        again = fake_rtmidi[-1]
        again.queued = [kick(7, 0.0)]
        until(lambda: not again.queued)
        assert [e.velocity for e in port.poll()] == [7]
    finally:
        port.close()


def test_the_frame_loop_holds_at_most_the_queue_limit_and_the_rest_waits_in_rtmidi(
    fake_rtmidi: list[FakeMidiIn], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(ports, "QUEUE_LIMIT", 5)
    port = PortInput(0, "kit", lambda: 2.0, virtual=True)
    try:
        (midi,) = fake_rtmidi
        midi.queued = [kick(v, 0.001) for v in range(1, 13)]
        until(lambda: len(midi.queued) == 7)
        time.sleep(0.01)
        assert len(midi.queued) == 7  # held back while the loop has not polled
        got = [e.velocity for e in port.poll()]
        until(lambda: len(midi.queued) == 2)
        got += [e.velocity for e in port.poll()]
        until(lambda: not midi.queued)
        got += [e.velocity for e in port.poll()]
        assert got == list(range(1, 13))  # nothing lost, in order
    finally:
        port.close()


def test_listening_while_the_loop_waits_hands_over_what_the_thread_stamped() -> None:
    """``PortEvents.listen`` (the loop calls it every ``LISTEN_S`` while it waits) takes
    what came with its stamp, and the frame hands it over with that stamp."""
    from rhycap_live.core.events import MidiEvent
    from rhycap_live.run.source import PortEvents, PortState

    class Stamped:
        status: PortState

        def __init__(self) -> None:
            self.came = [MidiEvent(1.001, "kit", "note_on", 10, 36, 90)]

        def poll(self) -> list[MidiEvent]:
            came, self.came = self.came, []
            return came

        def close(self) -> None:
            pass

    events = PortEvents([Stamped()])
    assert events.listen()
    (got,) = events(1.0167)
    assert got.t == pytest.approx(1.001)
