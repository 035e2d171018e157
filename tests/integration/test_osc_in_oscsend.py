"""``--osc-in``: commands sent by liblo's ``oscsend`` (a program we did not write) reach the
live show through the conductor and quantiser (source ``osc`` in the trace, started on the
grid); bad OSC is counted and shown, and the show goes on."""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_osc_out import free_udp_port

from rhycap_live.core.rhythm import effective_exaggeration, sixteenth_seconds

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]


def wait_for(proc: subprocess.Popen[str], text: str, timeout: float = 60.0) -> list[str]:
    """stderr lines of ``proc`` up to the first holding ``text``."""
    assert proc.stderr is not None
    lines: list[str] = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if text in line:
            return lines
    raise AssertionError(f"no {text!r} on stderr: {''.join(lines)}")


def test_oscsend_drives_the_live_show(tmp_path: Path) -> None:
    oscsend = shutil.which("oscsend")
    if oscsend is None:
        pytest.skip("no oscsend: install liblo-tools (make test does)")
    port = free_udp_port()
    trace, record = tmp_path / "t.jsonl", tmp_path / "show.mid"
    show = subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "live", "--osc-in", str(port), "--headless",
         "--tempo", "120", "--seconds", "6", "--trace", str(trace), "--record", str(record)],
        cwd=REPO, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        wait_for(show, f"OSC in 127.0.0.1:{port}: listening")

        def send(address: str, types: str = "", *args: str) -> None:
            cmd = [oscsend, "127.0.0.1", str(port), address, types, *args]
            subprocess.run([c for c in cmd if c], check=True, timeout=10)

        send("/rhycap/nope", "i", "1")  # unknown address
        send("/rhycap/step", "s", "x")  # a word where a duration goes
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as raw:
            raw.sendto(b"/rhycap/step\x00\x00\x00\x00,i\x00", ("127.0.0.1", port))  # cut off
        send("/rhycap/exaggeration", "f", "0.9")
        send("/rhycap/stance", "i", "3")
        send("/rhycap/step", "i", "4")
        time.sleep(0.6)  # the step waits for its line and lasts 4 sixteenths (0.5 s)
        send("/rhycap/gesture", "isi", "2", "left", "2")
        send("/rhycap/step", "f", "0.0")  # a button's release: nothing
        send("/rhycap/tempo", "f", "150")
        time.sleep(1.5)  # the bad count is shown within a second
        _out, err = show.communicate(timeout=60)
    finally:
        if show.poll() is None:
            show.kill()
            show.wait()
    assert show.returncode == 0, err
    assert "3 bad OSC" in err, err
    lines = [json.loads(line) for line in trace.read_text().splitlines()]
    commands = [(c["command"], c["lion"], c["source"]) for c in lines if c["type"] == "command"]
    assert commands == [
        ("exaggeration 0.9", 0, "osc"),
        ("stance 3", 0, "osc"),
        ("step 4", 0, "osc"),
        ("gesture 2 left 2", 0, "osc"),
        ("tempo 150", 0, "osc"),
    ]
    actions = [a for a in lines if a["type"] == "action" and a["dancer"] == 0]
    assert [(a["kind"], a["code"][0], a["code"][3], a["source"]) for a in actions] == [
        ("stance", "3", "4", "osc"),
        ("gesture", "2", "2", "osc"),
    ]
    for a in actions:  # the run-time R of 0.9 on the code's own exaggeration digit
        script_ex = int(a["code"][2]) / 10.0  # ActionCode.default_ex
        assert a["ex"] == pytest.approx(float(effective_exaggeration(script_ex, 0.9)), abs=1e-6)
    assert actions[1]["code"][1] == "2"  # facing left
    # quantised like a pad: each ends on a sixteenth line of the 120 BPM grid (a hit just
    # after a line starts at once, shortened to end on its line)
    six = sixteenth_seconds(120.0)
    for a in actions:
        assert a["t_end"] / six == pytest.approx(round(a["t_end"] / six), abs=1e-4)
    sent = {c["command"]: c for c in lines if c["type"] == "command"}
    assert actions[0]["t_start"] >= sent["step 4"]["t"]
    assert "tempo 150 BPM (osc)" in err

    # the recording keeps the commands: its replay is given them again, on file time
    replayed = tmp_path / "replay.jsonl"
    run = subprocess.run(
        [sys.executable, "-m", "rhycap_live", "replay", str(record), "--headless",
         "--tempo", "120", "--trace", str(replayed)],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    again = [json.loads(line) for line in replayed.read_text().splitlines()]
    assert [(c["command"], c["lion"], c["source"]) for c in again if c["type"] == "command"] == (
        commands
    )
    redone = [a for a in again if a["type"] == "action" and a["dancer"] == 0]
    assert [(a["kind"], a["code"], a["source"]) for a in redone] == [
        (a["kind"], a["code"], a["source"]) for a in actions
    ]
    for a, b in zip(redone, actions, strict=True):
        assert a["t_start"] == pytest.approx(b["t_start"], abs=1e-3)
