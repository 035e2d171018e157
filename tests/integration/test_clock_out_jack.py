"""``rhycap-live live --clock-out`` on a JACK dummy server (``-p 64`` at 48 kHz), received
by JACK's own ``jack_midi_dump``, which prints each message's frame time: the show in a
subprocess, the drummer's taps sent from the test through python-rtmidi."""

from __future__ import annotations

import contextlib
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from conftest import _missing
from jack_sender import open_sender

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
RATE = 48000.0
#: The receiver's client name (its port: ``midi-monitor:input``).
RECEIVER = "midi-monitor"
#: The tap pad of the default (General MIDI) mapping: the cowbell.
COWBELL = 56


@dataclass
class Received:
    """What ``jack_midi_dump -a`` printed: each message's frame and bytes."""

    frames: np.ndarray
    messages: list[tuple[int, ...]]

    def clocks(self) -> np.ndarray:
        """The frames of the timing clocks, in seconds."""
        return (
            np.array([f for f, m in zip(self.frames, self.messages, strict=True) if m == (0xF8,)])
            / RATE
        )


def parse_dump(text: str) -> Received:
    frames, messages = [], []
    for line in text.splitlines():
        frame, sep, data = line.partition(":")
        if not sep or not frame.strip().isdigit():
            continue
        frames.append(int(frame))
        messages.append(tuple(int(b, 16) for b in data.split()))
    return Received(np.array(frames, dtype=np.int64), messages)


@contextlib.contextmanager
def receiver(env: dict[str, str], out: Path) -> Iterator[subprocess.Popen[bytes]]:
    """``jack_midi_dump -a`` (absolute frame times) writing to ``out`` while it runs."""
    dump = shutil.which("jack_midi_dump")
    if dump is None:
        _missing("no jack_midi_dump: install it with `apt-get install jackd2`")
    with out.open("wb") as sink:
        proc = subprocess.Popen([dump, "-a", RECEIVER], env=env, stdout=sink,
                                stderr=subprocess.STDOUT)  # fmt: skip
        try:
            deadline = time.monotonic() + 10
            while RECEIVER not in _ports(env):
                assert time.monotonic() < deadline, "jack_midi_dump did not start"
                time.sleep(0.1)
            yield proc
        finally:
            proc.terminate()
            proc.wait(timeout=10)


def _ports(env: dict[str, str]) -> str:
    return subprocess.run(["jack_lsp"], env=env, capture_output=True, text=True,
                          timeout=30).stdout  # fmt: skip


def start_show(env: dict[str, str], kit: str, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "live", "--headless", "--midi-api", "jack",
         "--virtual", kit, *extra],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def wait_for(path: Path, what: bytes, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while what not in path.read_bytes():
        assert time.monotonic() < deadline, f"{what!r} never came: {path.read_text()[-300:]}"
        time.sleep(0.05)


def jitter_ms(clocks: np.ndarray, period: float) -> np.ndarray:
    """|interval - period| of consecutive clocks, milliseconds."""
    return np.abs(np.diff(clocks) - period) * 1000.0


def test_clock_follows_the_tempo_and_a_tap_with_jitter_under_a_millisecond(
    jack: dict[str, str], tmp_path: Path
) -> None:
    dump = tmp_path / "dump.txt"
    with receiver(jack, dump):
        show = start_show(jack, "rhy-ck-kit", "--tempo", "100", "--clock-out", RECEIVER)
        kit = open_sender("rhy-ck-kit")
        wait_for(dump, b": fb")  # Continue: the clock runs
        time.sleep(2.5)  # at 100 BPM
        taps = []
        for _ in range(6):  # taps at 150 BPM
            taps.append(time.monotonic())
            kit.send_message([0x99, COWBELL, 100])
            time.sleep(0.4)
        time.sleep(2.5)  # at the tapped tempo
        show.send_signal(signal.SIGINT)  # Ctrl-C
        _, stderr = show.communicate(timeout=60)
        kit.close_port()
        time.sleep(0.2)
    assert show.returncode == 0, stderr
    assert f"clock out {RECEIVER}: connected" in stderr
    got = parse_dump(dump.read_text())

    # the transport: a song position on a bar line, Continue, the clocks, Stop at Ctrl-C
    assert got.messages[0][0] == 0xF2 and got.messages[1] == (0xFB,), got.messages[:3]
    position = got.messages[0][1] + 128 * got.messages[0][2]
    assert position > 0 and position % 16 == 0
    assert got.messages[2] == (0xF8,)
    assert got.messages[-1] == (0xFC,)
    assert set(got.messages[2:-1]) == {(0xF8,)}

    clocks = got.clocks()
    gaps = np.diff(clocks)
    slow, fast = 60.0 / (24 * 100.0), float(np.mean(np.diff(taps))) / 24
    # no burst and no gap anywhere, the tap included: the tempo learnt a frame after the
    # tap, the pulses sent at the old tempo meanwhile are caught up at most twice as fast
    assert gaps.min() > 0.5 * 0.98 * fast and gaps.max() < 1.5 * slow
    # the tap: the first clearly faster interval; before it the set tempo, after the
    # last tap the tapped one
    change = int(np.argmax(gaps < 0.5 * (slow + fast)))
    assert change > 48
    before = clocks[: change - 2]
    after = clocks[clocks > clocks[change] + 1.2]
    assert len(before) > 48 and len(after) > 48
    # 24 clocks a quarter, at each tempo
    assert np.mean(np.diff(before)) == pytest.approx(slow, rel=1e-3)
    assert np.mean(np.diff(after)) == pytest.approx(fast, rel=5e-3)
    # jitter at the receiver, against the ideal period
    for segment, period in ((before, slow), (after, fast)):
        jitter = jitter_ms(segment, period)
        assert np.percentile(jitter, 99) < 1.0, (period, np.percentile(jitter, [50, 99, 100]))


def test_a_receiver_that_goes_away_is_reported_and_clocked_again(
    jack: dict[str, str], tmp_path: Path
) -> None:
    first, second = tmp_path / "first.txt", tmp_path / "second.txt"
    with receiver(jack, first):
        show = start_show(jack, "rhy-ck-kit2", "--tempo", "120", "--clock-out", RECEIVER)
        wait_for(first, b": f8")
    time.sleep(1.5)  # the receiver is gone
    with receiver(jack, second):
        wait_for(second, b": fb")  # a position and Continue for the new receiver
        wait_for(second, b": f8")
        time.sleep(1.0)
        show.send_signal(signal.SIGINT)
        _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    states = [line.split(": ")[-1] for line in stderr.splitlines() if "clock out" in line]
    assert states == ["connected", "disconnected", "connected again"], stderr
    again = parse_dump(second.read_text())
    # Stop (the receiver may have run on), then a position and Continue
    assert again.messages[0] == (0xFC,), again.messages[:4]
    assert again.messages[1][0] == 0xF2 and again.messages[2] == (0xFB,)
    assert again.messages[-1] == (0xFC,)
    clocks = again.clocks()
    assert len(clocks) > 24
    assert np.percentile(jitter_ms(clocks, 60.0 / (24 * 120.0)), 99) < 1.0
    assert "Traceback" not in stderr
