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
from conftest import _missing, server_trouble, xfail_if_jack_ran_late
from jack_sender import open_sender

from rhycap_live.formats.smf import load_midi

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

    def intervals(self) -> tuple[np.ndarray, np.ndarray]:
        """Each interval between consecutive clocks while the transport runs (not across a
        Stop ... Continue): its start and its length, seconds."""
        starts, lengths = [], []
        last = None
        for frame, message in zip(self.frames, self.messages, strict=True):
            if message != (0xF8,):
                last = None
                continue
            if last is not None:
                starts.append(last / RATE)
                lengths.append((frame - last) / RATE)
            last = frame
        return np.array(starts), np.array(lengths)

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


@contextlib.contextmanager
def live_show(env: dict[str, str], kit: str, *extra: str) -> Iterator[subprocess.Popen[str]]:
    """``rhycap-live live`` on the virtual input ``kit``, until stopped (killed if a test
    fails before it stops it)."""
    show = subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "live", "--headless", "--midi-api", "jack",
         "--virtual", kit, *extra],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        yield show
    finally:
        if show.poll() is None:
            show.kill()
            show.communicate(timeout=30)


def wait_for(path: Path, what: bytes, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while what not in path.read_bytes():
        assert time.monotonic() < deadline, f"{what!r} never came: {path.read_text()[-300:]}"
        time.sleep(0.05)


def test_clock_follows_the_tempo_and_a_tap_with_jitter_under_a_millisecond(
    jack: dict[str, str], tmp_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> None:
    dump = tmp_path / "dump.txt"
    trouble = server_trouble(tmp_path_factory)
    record = tmp_path / "show.mid"
    with (
        receiver(jack, dump),
        live_show(jack, "rhy-ck-tapper", "--tempo", "100", "--clock-out", RECEIVER,
                  "--record", str(record)) as show,
    ):  # fmt: skip
        kit = open_sender("rhy-ck-tapper")
        wait_for(dump, b": fb")  # Continue: the clock runs
        time.sleep(3.5)  # at 100 BPM
        taps = []
        for _ in range(6):  # taps at 125 BPM
            taps.append(time.monotonic())
            kit.send_message([0x99, COWBELL, 100])
            time.sleep(0.48)
        time.sleep(4.0)  # at the tapped tempo
        show.send_signal(signal.SIGINT)  # Ctrl-C
        _, stderr = show.communicate(timeout=60)
        kit.close_port()
        time.sleep(0.2)
    assert show.returncode == 0, stderr
    assert f"clock out {RECEIVER}: connected" in stderr
    got = parse_dump(dump.read_text())
    tapped = load_midi(record).tempos[-1][1]  # the tempo the show took from the taps
    assert tapped == pytest.approx(60.0 / np.mean(np.diff(taps)), rel=0.03)

    # the transport: a song position on a bar line and Continue, the clocks, Stop at
    # Ctrl-C. On a loaded machine a show that stalled so long that it learnt the tap more
    # than a sixteenth late starts again on a bar (Stop, position, Continue): once at most
    transport = [m for m in got.messages if m != (0xF8,)]
    assert transport[-1] == (0xFC,) and got.messages[-1] == (0xFC,)
    starts = transport[:-1]
    assert len(starts) in (2, 5), transport
    for k in range(0, len(starts), 3):
        spp, cont = starts[k], starts[k + 1]
        assert spp[0] == 0xF2 and cont == (0xFB,), transport
        position = spp[1] + 128 * spp[2]
        assert position > 0 and position % 16 == 0
        if k + 2 < len(starts):
            assert starts[k + 2] == (0xFC,), transport
    assert got.messages[2] == (0xF8,)

    slow, fast = 60.0 / (24 * 100.0), 60.0 / (24 * tapped)
    t, dt = got.intervals()
    # no burst and no gap while the clock runs, the tap included: the tempo learnt a frame
    # after the tap, the pulses sent at the old tempo meanwhile are caught up at most twice
    # as fast. A cycle the server ran without waiting for the sender (logged: a loaded
    # machine) loses its pulse: a gap of two periods, one for each such cycle at most
    assert dt.min() > 0.5 * 0.99 * fast
    gaps = dt[dt > 1.5 * slow]
    lost = np.round(gaps / np.where(t[dt > 1.5 * slow] < t[-1] - 3.0, slow, fast)) - 1
    assert lost.sum() <= server_trouble(tmp_path_factory) - trouble, gaps
    # the tap: where the clock turns clearly faster for a quarter; before it the set tempo,
    # in the last 3 s (from 1.5 s after the last tap) the tapped one
    change = tempo_change(t, dt, 0.5 * (slow + fast))
    before, after = dt[t < change - 2 * slow], dt[t > t[-1] - 3.0]
    assert len(before) > 100 and len(after) > 100
    # 24 clocks a quarter at each tempo, and the jitter at the receiver against the ideal
    # period, measured on the receiver's frame clock
    check_clock(before, slow, tmp_path_factory, trouble)
    check_clock(after, fast, tmp_path_factory, trouble)


def tempo_change(t: np.ndarray, dt: np.ndarray, threshold: float) -> float:
    """The start (seconds) of the first quarter of clocks (24 intervals ``dt`` starting at
    ``t``) whose median is shorter than ``threshold``: at most a quarter before the tempo
    turned faster, never after it.

    Not the first short interval: a show that stalled (a loaded machine, its first frames)
    catches its late pulses up at most twice as fast, a few short intervals at the old tempo
    (CI once saw them open the clock, so the set tempo's intervals read as none)."""
    quarters = np.lib.stride_tricks.sliding_window_view(dt, 24)
    faster = np.median(quarters, axis=1) < threshold
    assert faster.any(), "the clock never turned faster"
    return float(t[int(np.argmax(faster))])


def check_clock(
    intervals: np.ndarray,
    period: float,
    factory: pytest.TempPathFactory,
    trouble: int,
    p99_ms: float | None = 1.0,
) -> None:
    """24 clocks a quarter (``intervals`` average ``period`` within 1%, measured in the
    receiver's frames) and the jitter p99 (|interval - period|) under ``p99_ms``.

    Where the dummy server logged late cycles since ``trouble`` (XRun, missed deadlines: a
    loaded machine) and a bound is missed, its frame clock did not keep real time, so what
    the receiver measured on it is not the clock out's (``xfail_if_jack_ran_late``)."""
    jitter = np.abs(intervals - period) * 1000.0
    rate = float(np.mean(intervals) / period)
    p50, p99, top = np.percentile(jitter, [50, 99, 100])
    ok = abs(rate - 1.0) < 1e-2 and (p99_ms is None or p99 < p99_ms)
    xfail_if_jack_ran_late(
        factory, trouble, not ok, "during the measurement",
        f"its frame clock is not real time (interval / ideal {rate:.4f}, jitter p50 "
        f"{p50:.3f} p99 {p99:.3f} max {top:.3f} ms)",
    )  # fmt: skip
    assert rate == pytest.approx(1.0, abs=1e-2), (rate, p50, p99, top)
    assert p99_ms is None or p99 < p99_ms, (rate, p50, p99, top)


def test_a_receiver_that_goes_away_is_reported_and_clocked_again(
    jack: dict[str, str], tmp_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> None:
    trouble = server_trouble(tmp_path_factory)
    first, second = tmp_path / "first.txt", tmp_path / "second.txt"
    with contextlib.ExitStack() as first_receiver:
        first_receiver.enter_context(receiver(jack, first))
        with live_show(jack, "rhy-ck-pulled", "--tempo", "120", "--clock-out",
                       RECEIVER) as show:  # fmt: skip
            wait_for(first, b": f8")
            first_receiver.close()  # the receiver goes, the show dances on
            time.sleep(1.5)
            with receiver(jack, second):
                wait_for(second, b": fb")  # a position and Continue for the new receiver
                wait_for(second, b": f8")
                time.sleep(1.0)
                show.send_signal(signal.SIGINT)
                _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    states = [line.split(": ")[-1] for line in stderr.splitlines()
              if "clock out" in line and "xruns" not in line]  # fmt: skip
    assert states == ["connected", "disconnected", "connected again"], stderr
    again = parse_dump(second.read_text())
    # Stop (the receiver may have run on), then a position and Continue
    assert again.messages[0] == (0xFC,), again.messages[:4]
    assert again.messages[1][0] == 0xF2 and again.messages[2] == (0xFB,)
    assert again.messages[-1] == (0xFC,)
    _, dt = again.intervals()
    assert len(dt) > 24
    check_clock(dt, 60.0 / (24 * 120.0), tmp_path_factory, trouble)


def test_the_python_rtmidi_sender_clocks_on_jack_periods(
    jack: dict[str, str], tmp_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> None:
    """The sender used where JACK-Client is not (ALSA, CoreMIDI), here forced on JACK: the
    same transport and 24 clocks a quarter; each clock lands on a JACK period boundary, so
    an interval errs by less than a period (1.33 ms), not less than a millisecond."""
    dump = tmp_path / "dump.txt"
    trouble = server_trouble(tmp_path_factory)
    env = {**jack, "RHYCAP_CLOCK_SENDER": "rtmidi"}
    with (
        receiver(jack, dump),
        live_show(env, "rhy-ck-rtmidi", "--tempo", "120", "--clock-out", RECEIVER) as show,
    ):
        wait_for(dump, b": fb")
        time.sleep(3.0)
        show.send_signal(signal.SIGINT)
        _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    got = parse_dump(dump.read_text())
    assert got.messages[0][0] == 0xF2 and got.messages[1] == (0xFB,)
    assert got.messages[-1] == (0xFC,)
    _, dt = got.intervals()
    period = 60.0 / (24 * 120.0)
    assert len(dt) > 100
    on_periods = np.round(dt * RATE) % 64
    assert np.mean(on_periods == 0) > 0.9  # whole periods apart: quantised by JACK
    # under a period, not under a millisecond: the period quantises it
    check_clock(dt, period, tmp_path_factory, trouble, 1000.0 * 64 / RATE)


def test_a_replay_in_the_window_clocks_the_recordings_tempo(
    jack: dict[str, str], tmp_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> None:
    """``replay --clock-out`` in a window (on Xvfb): the bundled session's tempo map (96 BPM)
    as clock, from a position on a bar to the Stop at the end."""
    if shutil.which("xvfb-run") is None:
        _missing("no Xvfb: install it with `apt-get install xvfb xauth` (make test does)")
    from rhycap_live.formats.bundled import SESSION, resolve

    bpm = load_midi(resolve(SESSION, "courtyard_jam")).tempos[0][1]
    dump = tmp_path / "dump.txt"
    trouble = server_trouble(tmp_path_factory)
    with receiver(jack, dump):
        result = subprocess.run(
            ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24", sys.executable, "-m",
             "rhycap_live", "replay", "courtyard_jam", "--clock-out", RECEIVER,
             "--seconds", "10", "--size", "320x180"],
            cwd=REPO, env=jack, capture_output=True, text=True, timeout=180,
        )  # fmt: skip
        time.sleep(0.2)
    assert result.returncode == 0, result.stderr
    got = parse_dump(dump.read_text())
    assert got.messages[0][0] == 0xF2 and got.messages[1] == (0xFB,), got.messages[:3]
    assert (got.messages[0][1] + 128 * got.messages[0][2]) % 16 == 0
    assert got.messages[-1] == (0xFC,)
    _, dt = got.intervals()
    assert len(dt) > 96  # a bar at least: the window takes a while to start here
    check_clock(dt, 60.0 / (24 * bpm), tmp_path_factory, trouble)


def test_a_headless_replay_refuses_a_clock(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "rhycap_live", "replay", "courtyard_jam", "--headless",
         "--clock-out", "x"],
        cwd=REPO, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert result.returncode == 2
    assert "--clock-out" in result.stderr and "wall clock" in result.stderr
    assert "Traceback" not in result.stderr
