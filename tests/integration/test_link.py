"""`rhycap-live live --link` against a second, real Ableton Link peer in the test process.

The show runs in a subprocess (its pads a virtual MIDI port over a JACK dummy server); the
peer is a ``link.Link`` of LinkPython-extern here. Both discover each other over the
loopback interface. The trace's header gives the Link host time of the show's run time 0,
so every action the trace lists is put on the peer's own beat grid.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from conftest import server_trouble, xfail_if_jack_ran_late
from jack_sender import open_sender

from rhycap_live.formats.play import load_play

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
#: How far an action may land from the peer's sixteenth line, seconds (the issue's bound).
ON_GRID_S = 0.002
QUANTUM = 4.0


@pytest.fixture(scope="module")
def link() -> Any:
    try:
        import link as module
    except ImportError:
        if os.environ.get("RHYCAP_REQUIRE_SYSTEM") == "1":
            pytest.fail("no Ableton Link binding (RHYCAP_REQUIRE_SYSTEM=1: CI must have it)")
        pytest.skip("no Ableton Link binding: pip install -e '.[link]' (make test does)")
    return module


@pytest.fixture
def new_peer(link: Any) -> Iterator[Any]:
    """Makes a Link peer in the test process (``new_peer(bpm)``, enabled); each leaves the
    session when the test ends."""
    made: list[Any] = []

    def make(bpm: float, start_stop: bool = False) -> Any:
        peer = link.Link(bpm)
        peer.startStopSyncEnabled = start_stop
        peer.enabled = True
        made.append(peer)
        return peer

    yield make
    for peer in made:
        peer.enabled = False


class Lines:
    """The show's stderr, read as it comes (a thread), so the test can wait for a line."""

    def __init__(self, stream: Any) -> None:
        self.seen: list[str] = []
        self._q: queue.Queue[str] = queue.Queue()
        self._stream = stream
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream: Any) -> None:
        for line in stream:
            self._q.put(line)

    def wait_for(self, text: str, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while not any(text in line for line in self.seen):
            left = deadline - time.monotonic()
            if left <= 0:
                raise AssertionError(f"the show never said {text!r}: {self.seen}")
            with contextlib.suppress(queue.Empty):
                self.seen.append(self._q.get(timeout=left))

    def rest(self) -> str:
        """Everything said, once the show has ended (the stream is closed here)."""
        self._thread.join(timeout=10)
        self._stream.close()
        while not self._q.empty():
            self.seen.append(self._q.get())
        return "".join(self.seen)


@contextlib.contextmanager
def linked_show(env: dict[str, str], port: str, trace: Path, *extra: str) -> Iterator[Lines]:
    """``live --link`` with the virtual port ``port`` and ``trace`` (and ``extra``) in a
    subprocess until the block ends (then SIGINT, as Ctrl-C); yields its stderr."""
    show = subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "live", "--headless", "--midi-api", "jack",
         "--virtual", port, "--trace", str(trace), "--seconds", "40", "--fps", "30",
         "--play", "sneaking_lion", "--link", *extra],
        cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    err = Lines(show.stderr)
    try:
        yield err
    finally:
        show.send_signal(signal.SIGINT)
        show.wait(timeout=30)
        said = err.rest()
    assert show.returncode == 0, said


def read_trace(trace: Path) -> tuple[list[dict[str, Any]], float]:
    """The trace's lines and the Link host time of its run time 0, microseconds."""
    lines = [json.loads(x) for x in trace.read_text().splitlines()]
    return lines, lines[0]["link"]["host_origin_us"]


#: How close to now (seconds) the show's newest traced frame must be for it to have caught
#: up: its start on a loaded machine can leave it seconds behind, and a frame run late reads
#: the session as it is when read, not as it was at the frame's time.
CAUGHT_UP_S = 0.25


def wait_caught_up(trace: Path, peer: Any, timeout: float = 120) -> None:
    """Wait until the show's trace has a frame within ``CAUGHT_UP_S`` of the peer's now (the
    trace's buffer holds a few frames back); reads only the trace's first line and tail."""
    deadline = time.monotonic() + timeout
    lag = math.inf
    while time.monotonic() < deadline:
        with contextlib.suppress(FileNotFoundError, ValueError, IndexError), trace.open() as f:
            origin_us = json.loads(f.readline())["link"]["host_origin_us"]
            f.seek(max(0, trace.stat().st_size - 16384))
            tail = f.read().split("\n")[1:-1]  # whole lines only
            t = json.loads(next(x for x in reversed(tail) if x.startswith('{"type":"frame"')))["t"]
            lag = (peer.clock().micros() - origin_us) * 1e-6 - t
            if lag < CAUGHT_UP_S:
                return
        time.sleep(0.05)
    raise AssertionError(f"the show never caught up with the wall clock: {lag:.3f} s behind")


def off_grid(state: Any, host_us: float) -> float:
    """How far (seconds) host time ``host_us`` is from the peer's nearest sixteenth line."""
    lines = 4.0 * state.beatAtTime(round(host_us), QUANTUM)
    return (lines - round(lines)) * 60.0 / (4.0 * state.tempo())


def poll_until(check: Any, deadline: float) -> float | None:
    """Poll ``check()`` every millisecond until it is true (then ``time.monotonic()``) or
    ``deadline`` (``time.monotonic()`` seconds; then None)."""
    while time.monotonic() < deadline:
        if check():
            return time.monotonic()
        time.sleep(0.001)
    return None


def pads(peer: Any, kit: Any, state: Any, n: int) -> None:
    """``n`` kicks and snares, each 30 ms before a line of the peer's grid ``state``: they
    wait for their line (or for the dancer's step to end, on a line too)."""
    for k in range(n):
        line = math.ceil(4 * state.beatAtTime(peer.clock().micros(), QUANTUM)) + 2
        at = state.timeAtBeat(line / 4, QUANTUM) - 30_000
        time.sleep(max(0.0, (at - peer.clock().micros()) * 1e-6))
        kit.send_message([0x99, 36 if k % 2 == 0 else 38, 100])
        time.sleep(0.3)


def test_the_show_dances_on_a_link_peers_grid_and_shares_its_tempo(
    jack: dict[str, str], new_peer: Any, tmp_path: Path
) -> None:
    peer = new_peer(120.0)
    trace = tmp_path / "link.jsonl"
    with linked_show(jack, "rhy-link-kit", trace) as err:
        err.wait_for("link: 1 peer", 20)
        assert poll_until(lambda: peer.numPeers() == 1, time.monotonic() + 5) is not None
        wait_caught_up(trace, peer)
        time.sleep(0.5)  # the show takes the session's timeline (its first bar comes)
        kit = open_sender("rhy-link-kit", "jack")
        before = peer.captureAppSessionState()  # the peer's grid until it changes tempo
        pads(peer, kit, before, 6)
        # the peer changes the tempo: our grid follows
        wait_caught_up(trace, peer)
        state = peer.captureAppSessionState()
        changed_us = peer.clock().micros()
        state.setTempo(90.0, changed_us)
        peer.commitAppSessionState(state)
        after = peer.captureAppSessionState()
        time.sleep(1.0)  # within which our grid follows
        pads(peer, kit, after, 6)
        wait_caught_up(trace, peer)
        # our taps (the General MIDI cowbell, 150 BPM) reach the peer
        taps: list[float] = []
        seen: float | None = None  # when the peer first had another tempo than 90

        def moved() -> bool:
            return abs(peer.captureAppSessionState().tempo() - 90.0) > 1

        for _ in range(6):
            kit.send_message([0x99, 56, 100])
            taps.append(time.monotonic())
            seen = seen or poll_until(moved, taps[-1] + 0.4)
            time.sleep(max(0.0, taps[-1] + 0.4 - time.monotonic()))
        # the show may run behind on a loaded machine (its start): give it time
        seen = seen or poll_until(moved, time.monotonic() + 10)
        time.sleep(1.0)
        peer_bpm = peer.captureAppSessionState().tempo()
        kit.close_port()
    lines, origin_us = read_trace(trace)

    def host(t: float) -> float:
        return origin_us + 1e6 * t

    links = [x for x in lines if x["type"] == "link"]
    joined = next(x["t"] for x in links if x["peers"] == 1)
    changed_t = (changed_us - origin_us) * 1e-6
    actions = [x for x in lines if x["type"] == "action" and x["dancer"] == 0]
    on_before = [a for a in actions if joined + 0.5 < a["t_start"] and a["t_end"] < changed_t]
    assert {a["source"] for a in on_before} == {"play", "midi"}, on_before
    offsets = [off_grid(before, host(a[k])) for a in on_before for k in ("t_start", "t_end")]
    # after the peer's change, until our taps change the tempo again
    first_tap_t = next(x["t"] for x in lines if x["type"] == "hit" and x["command"] == "tap")
    on_after = [a for a in actions if changed_t + 1.0 < a["t_start"] and a["t_end"] < first_tap_t]
    assert on_after, "no action between the peer's tempo change and our taps"
    offsets += [off_grid(after, host(a[k])) for a in on_after for k in ("t_start", "t_end")]
    worst = max(abs(x) for x in offsets)
    print(
        f"\n{len(offsets)} action starts and ends, worst {1e3 * worst:.3f} ms off the peer's grid"
    )
    assert worst < ON_GRID_S
    # the peer's tempo reached our grid within a second
    followed = next(x for x in links if abs(x["tempo_bpm"] - 90.0) < 0.01)
    delay = host(followed["t"]) * 1e-6 - changed_us * 1e-6
    print(f"peer's tempo on our grid after {1e3 * delay:.1f} ms")
    # (a frame the show ran late, behind a stall of the machine, reads the session as it
    # is when read: its stamp may come before the change)
    assert delay < 1.0
    # ours reached the peer: the tapped tempo, the one our grid has
    ours = links[-1]["tempo_bpm"]
    assert seen is not None, "the peer never heard our taps' tempo"
    print(f"tapped {ours:.3f} BPM; the peer has {peer_bpm:.3f}, "
          f"{1e3 * (seen - taps[3]):.1f} ms after the 4th tap was sent")  # fmt: skip
    assert ours == pytest.approx(150.0, abs=2.0)
    assert peer_bpm == pytest.approx(ours, abs=0.01)


def test_with_start_stop_sync_the_play_starts_on_the_bar_the_session_starts_on(
    jack: dict[str, str], new_peer: Any, tmp_path: Path
) -> None:
    peer = new_peer(110.0, start_stop=True)
    trace = tmp_path / "start.jsonl"
    with linked_show(jack, "rhy-link-start", trace, "--link-start-stop") as err:
        err.wait_for("link: 1 peer, stopped", 20)
        wait_caught_up(trace, peer)
        time.sleep(1.5)  # stopped: the play waits
        state = peer.captureAppSessionState()
        asked_us = peer.clock().micros()
        state.setIsPlayingAndRequestBeatAtTime(True, asked_us, 0.0, QUANTUM)  # as a DAW does
        peer.commitAppSessionState(state)
        started = peer.captureAppSessionState()
        err.wait_for("link: 1 peer\n", 30)
        time.sleep(3.0)
        wait_caught_up(trace, peer)
    lines, origin_us = read_trace(trace)
    plays = [x for x in lines if x["type"] == "action" and x["source"] == "play"]
    assert plays, "the play never started"
    first = origin_us + 1e6 * plays[0]["t_start"]
    assert first > asked_us  # nothing of the play while the session was stopped
    bar_us = started.timeAtBeat(0.0, QUANTUM)  # where the peer put beat 0: its bar
    column = round(4 * started.beatAtTime(round(first), QUANTUM))
    want_us = started.timeAtBeat(column / 4, QUANTUM)
    print(f"\nstart asked {1e-3 * (bar_us - asked_us):.1f} ms before the bar; the play's first "
          f"action (column {column}) {1e-3 * (first - want_us):+.3f} ms off its line")  # fmt: skip
    assert abs(first - want_us) < 1e6 * ON_GRID_S  # microseconds
    play = load_play(REPO / "plays" / "sneaking_lion.toml")
    assert column == min(a.column for a in [*play.stance, *play.gesture])  # from the top


def test_clock_out_sends_the_sessions_beat_as_midi_clock(
    jack: dict[str, str],
    new_peer: Any,
    tmp_path: Path,
    tmp_path_factory: pytest.TempPathFactory,
) -> None:
    """``--link --clock-out``: the pulses (24 a quarter) fall on the peer's beat grid. They
    are stamped here on arrival (an RtMidi callback, on Link's clock), so a little late."""
    import rtmidi

    peer = new_peer(120.0)
    listener = rtmidi.MidiIn(rtmidi.API_UNIX_JACK, "rhycap-test-clock-listener")
    listener.ignore_types(timing=False)
    clocks: list[float] = []
    transport: list[tuple[int, float]] = []  # (status, when) of Start, Continue, Stop

    def heard(message: Any, data: Any) -> None:
        now = time.clock_gettime(time.CLOCK_MONOTONIC_RAW)
        if message[0][0] == 0xF8:
            clocks.append(now)
        elif message[0][0] in (0xFA, 0xFB, 0xFC):
            transport.append((message[0][0], now))

    listener.set_callback(heard)
    trace = tmp_path / "clock.jsonl"
    name = "rhy-clock-from-link"
    with linked_show(jack, "rhy-link-clock-kit", trace, "--clock-out", name) as err:
        err.wait_for("link: 1 peer", 20)
        ports = listener.get_ports
        assert poll_until(lambda: any(name in p for p in ports()), time.monotonic() + 20)
        listener.open_port(next(i for i, p in enumerate(ports()) if name in p))
        wait_caught_up(trace, peer)
        clocks.clear()  # from here on: the show keeps time, on the session's timeline
        trouble = server_trouble(tmp_path_factory)
        time.sleep(4.0)
        heard_now = list(clocks)
    listener.close_port()
    state = peer.captureAppSessionState()
    offsets = sorted(
        (p - round(p)) * 60.0 / (24.0 * state.tempo())
        for p in (24.0 * state.beatAtTime(round(1e6 * t), QUANTUM) for t in heard_now)
    )
    # 24 a quarter at the session's tempo (the peer's 120 BPM; once on CI the session ran
    # at the play's 92, the pulses 27 ms apart and on the peer's grid), none lost, from when
    # the transport ran (it starts on a bar after the show's first frame, which a loaded
    # machine makes late)
    rate = 24.0 * state.tempo() / 60.0
    began = max((when for status, when in transport if status != 0xFC), default=heard_now[0])
    ran = heard_now[-1] - max(began, heard_now[0])
    assert len(offsets) > rate and len([t for t in heard_now if t >= began]) >= rate * ran - 2
    median = offsets[len(offsets) // 2]
    within = sum(abs(x) < 0.003 for x in offsets) / len(offsets)
    print(f"\n{len(offsets)} pulses: {1e3 * offsets[0]:.3f} .. {1e3 * offsets[-1]:.3f} ms off the "
          f"peer's grid, median {1e3 * median:.3f}, {100 * within:.0f}% within 3 ms")  # fmt: skip
    # a loaded machine: the dummy server ran cycles late, and the pulses were stamped in a
    # callback it ran late (the clock out's own jitter: test_clock_out_jack.py)
    xfail_if_jack_ran_late(
        tmp_path_factory, trouble, not (0.0 <= median < 0.002 and within >= 0.9),
        "while the pulses were heard",
        f"median {1e3 * median:.3f} ms off, {100 * within:.0f}% within 3 ms",
    )  # fmt: skip
    assert 0.0 <= median < 0.002 and within >= 0.9
