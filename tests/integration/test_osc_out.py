"""``--osc-out``: what the show sends, received by liblo's ``oscdump`` (a program we did not
write): every action start of the trace, the grid's beats and bars at their own times, the
tempo and the lions' places, each bundle time-tagged for the moment it happened (a file-time
run sends them at once; liblo holds each until its time tag, as a desk would)."""

from __future__ import annotations

import itertools
import json
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def dumped(lines: list[str]) -> list[tuple[float, str, list[str]]]:
    """oscdump's lines ``SECONDS.FRACTION /address types args...`` (NTP time tags, hex) as
    (Unix-free seconds, address, args)."""
    out = []
    for line in lines:
        stamp, address, _types, *args = line.split()
        whole, frac = stamp.split(".")
        out.append((int(whole, 16) + int(frac, 16) / 2**32, address, args))
    return out


def test_oscdump_receives_the_shows_actions_beats_and_places(tmp_path: Path) -> None:
    oscdump = shutil.which("oscdump")
    if oscdump is None:
        pytest.skip("no oscdump: install liblo-tools (make test does)")
    port = free_udp_port()
    received = tmp_path / "oscdump.txt"
    with received.open("w") as sink:  # a file, not a pipe: oscdump never waits on us
        dump = subprocess.Popen([oscdump, "-L", str(port)], stdout=sink,
                                stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        time.sleep(0.5)  # it listens
        trace = tmp_path / "t.jsonl"
        run = subprocess.run(
            [sys.executable, "-m", "rhycap_live", "play", "sneaking_lion", "--headless",
             "--seconds", "4", "--trace", str(trace), "--osc-out", f"127.0.0.1:{port}",
             "--osc-rate", "5"],
            cwd=REPO, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert run.returncode == 0, run.stderr
        # liblo dispatches a bundle at its time tag, counted from the first frame sent (after
        # the run's start-up, which a loaded machine makes long): every tag falls within the
        # run's 4 s after the run returned
        time.sleep(4.0 + 1.5)
    finally:
        dump.terminate()
        dump.wait(timeout=10)
    got = dumped([line for line in received.read_text().splitlines() if line.strip()])
    lines = [json.loads(line) for line in trace.read_text().splitlines()]
    actions = [a for a in lines if a["type"] == "action"]
    sent = [(int(args[1]), args[2].strip('"'), args[3].strip('"')) for _, a, args in got
            if a == "/rhycap/action"]  # fmt: skip
    assert sent == [(a["dancer"], a["kind"], a["code"]) for a in actions]
    # beats in order, each bundle tagged for its own line: 92 BPM in sneaking_lion
    beats = [(tag, int(args[0]), float(args[1])) for tag, a, args in got if a == "/rhycap/beat"]
    assert [b for _, b, _ in beats] == list(range(1, len(beats) + 1)) and len(beats) >= 5
    for (tag0, _, t0), (tag1, _, t1) in itertools.pairwise(beats):
        assert t1 - t0 == pytest.approx(60.0 / 92.0, abs=1e-4)
        assert tag1 - tag0 == pytest.approx(t1 - t0, abs=1e-4)
    bars = [int(args[0]) for _, a, args in got if a == "/rhycap/bar"]
    assert bars == [2]  # beat 4 opens bar 2 (bar 1 opens at the start)
    tempo = [args for _, a, args in got if a == "/rhycap/tempo"]
    assert tempo == [["92.000000", '"play"']]
    places = [args for _, a, args in got if a == "/rhycap/lion"]
    assert 19 <= len(places) <= 21  # 5 a second for 4 s, one lion


def test_a_bad_osc_target_is_a_clear_error() -> None:
    run = subprocess.run(
        [sys.executable, "-m", "rhycap_live", "play", "sneaking_lion", "--headless",
         "--osc-out", "nowhere"],
        cwd=REPO, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert run.returncode == 2
    assert "--osc-out: 'nowhere': expected HOST:PORT" in run.stderr
    assert "Traceback" not in run.stderr
