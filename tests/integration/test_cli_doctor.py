"""``rhycap-live doctor`` in a subprocess on this machine: with the test JACK server running
(our virtual port seen), with a server name that runs nowhere, and with a server that hangs."""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rhycap_live.live.jack_server import dummy_server, registered, server_files

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]


def doctor(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rhycap_live", "doctor", *args],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip


def line(out: str, name: str) -> str:
    """The line of check ``name`` (status, name, detail, fix)."""
    hits = [x for x in out.splitlines() if x[8:].startswith(name + " ")]
    assert len(hits) == 1, out
    return hits[0]


def test_doctor_with_jack_running_sees_our_port(jack: dict[str, str]) -> None:
    import rtmidi

    kit = rtmidi.MidiOut(rtmidi.API_UNIX_JACK, "rhycap-doctor-kit")
    kit.open_virtual_port("pads")  # a kit's output is an input for the show
    try:
        run = doctor(jack)
        forced = doctor(jack, "--midi-api", "jack")
    finally:
        kit.delete()
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stderr == ""
    server = jack["JACK_DEFAULT_SERVER"]
    assert line(run.stdout, "MIDI jack") == f'ok      MIDI jack        JACK server "{server}" runs'
    ports = line(run.stdout, "MIDI ports")
    assert ports.startswith("ok      MIDI ports       jack: inputs: ")
    assert "rhycap-doctor-kit:pads" in ports.split("; outputs:")[0]
    assert line(run.stdout, "mappings").startswith("ok")
    assert run.stdout.splitlines()[-1].startswith("the live show can run here")
    assert forced.returncode == 0, forced.stdout


def test_doctor_with_no_jack_server_says_how_to_start_one(jack: dict[str, str]) -> None:
    name = f"rhycap-test-{os.getpid()}-absent"
    env = {**jack, "JACK_DEFAULT_SERVER": name}
    env.pop("JACK_NO_START_SERVER")  # the doctor must not start one even when JACK may
    run = doctor(env)
    forced = doctor(env, "--midi-api", "jack")
    jack_line = line(run.stdout, "MIDI jack")
    assert jack_line.startswith(f'warn    MIDI jack        no JACK server "{name}" runs')
    assert f"jackd -S -n {name} -d dummy -r 48000 -p 64 &" in jack_line
    # the fixture's server runs beside it (maybe others' too), so the doctor offers them
    running = jack_line.split("running here: ", 1)[1].split(";", 1)[0].split(", ")
    assert jack["JACK_DEFAULT_SERVER"] in running
    fix = f"fix: export JACK_DEFAULT_SERVER={running[0]}  (or start yours: jackd -S -n"
    assert fix in jack_line
    assert name not in [s.name for s in registered()] and server_files(name) == []
    # whether the show can run depends on another MIDI system: ALSA needs a sequencer, and
    # this machine (a container) has none, so nothing opens and the exit status is 1
    alsa = line(run.stdout, "MIDI alsa")
    if alsa.startswith("ok"):
        assert run.returncode == 0, run.stdout
    else:
        assert run.returncode == 1, run.stdout
        assert line(run.stdout, "MIDI ports").startswith("missing MIDI ports       no MIDI system")
        assert "cannot run here" in run.stdout.splitlines()[-1]
    assert forced.returncode == 1, forced.stdout  # --midi-api jack: JACK is what it needs
    assert "--midi-api jack does not open" in line(forced.stdout, "MIDI ports")


def test_doctor_does_not_hang_on_a_hung_jack_server(jack: dict[str, str], tmp_path: Path) -> None:
    jackd = shutil.which("jackd")
    assert jackd is not None  # the jack fixture found it
    name = f"rhycap-test-{os.getpid()}-stopped"
    with (tmp_path / "jackd.log").open("w") as log, dummy_server(jackd, name, log) as server:
        server.send_signal(signal.SIGSTOP)
        try:
            start = time.monotonic()
            run = doctor({**jack, "JACK_DEFAULT_SERVER": name}, "--timeout", "3")
            took = time.monotonic() - start
        finally:
            server.send_signal(signal.SIGCONT)
    assert took < 3 + 15, took
    assert run.returncode == 1, run.stdout
    ports = line(run.stdout, "MIDI ports")
    assert ports.startswith("missing") and "no answer within 3 s" in ports
    assert "stop that jackd" in ports
    assert line(run.stdout, "mappings").startswith("ok")  # the other checks still ran


def test_doctor_reports_headless_opengl_and_no_display(headless_gl: None) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    run = doctor(env)
    gl = line(run.stdout, "OpenGL headless")
    assert re.fullmatch(r"ok      OpenGL headless  OpenGL \d+\.\d+\S* .*, \S.*", gl), gl
    window = line(run.stdout, "OpenGL window")
    assert window.startswith("warn    OpenGL window    no display (DISPLAY and WAYLAND_DISPLAY")
    assert "--headless" in window
    # a display named but not there: the window probe runs and fails, and says so
    gone = doctor({**env, "DISPLAY": ":87"})
    window = line(gone.stdout, "OpenGL window")
    assert window.startswith("warn    OpenGL window    no display at DISPLAY=:87 (Cannot ")
    assert "no window; fix: " in window
