"""What a real jackd2 leaves in /dev/shm is removed: after a kill, after a failure inside
``dummy_server``, after the process that started it was killed; a running server is never
touched."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from conftest import _missing

from rhycap_live.live import jack_server
from rhycap_live.live.jack_server import (
    dummy_server,
    jack_up,
    registered,
    segments_of,
    server_files,
)

pytestmark = pytest.mark.integration


def _jackd() -> str:
    jackd = shutil.which("jackd")
    if jackd is None:
        _missing("no JACK server: install it with `apt-get install jackd2` (make test does)")
    assert jackd is not None
    if not jack_server.SHM_DIR.is_dir():
        _missing(f"no {jack_server.SHM_DIR}: jackd2 keeps its files elsewhere here")
    return jackd


#: A JACK client with a virtual port that waits until it is killed.
CLIENT = """
import sys, time, rtmidi
client = rtmidi.MidiIn(rtmidi.API_UNIX_JACK, "rhycap-test-client")
client.open_virtual_port("leftover")
print("open", flush=True)
time.sleep(60)
"""


def _dead_pid() -> int:
    """The pid of a process that has just gone (what a killed test run's name carries)."""
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    return gone.pid


def test_a_killed_servers_files_slot_and_segments_are_removed(tmp_path: Path) -> None:
    jackd = _jackd()
    name = f"rhycap-test-{_dead_pid()}"
    with (tmp_path / "jackd.log").open("w") as log:
        server = subprocess.Popen(
            [jackd, "-r", "-n", name, "-d", "dummy", "-r", "48000", "-p", "64"],
            stdout=log,
            stderr=subprocess.STDOUT,
            preexec_fn=jack_server.die_with_parent(),  # no orphan if this test crashes
        )
    client = None
    try:
        assert jack_up(server, name), (tmp_path / "jackd.log").read_text()
        # the client in a child: libjack crashes a process with clients of two servers
        client = subprocess.Popen(
            [sys.executable, "-c", CLIENT],
            env={**os.environ, "JACK_DEFAULT_SERVER": name, "JACK_NO_START_SERVER": "1"},
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            text=True,
        )
        assert client.stdout is not None and client.stdout.readline() == "open\n"
        assert jack_server.remove_server(name) == []  # running: nothing is touched
        assert server_files(name)
    finally:
        server.kill()
        server.wait(timeout=10)
        if client is not None:
            client.kill()
            client.communicate(timeout=10)
    # what kill -9 leaves: socket, semaphores (one per client), its slot, its segments
    left = [p.name for p in server_files(name)]
    assert f"jack_sem.{os.getuid()}_{name}_rhycap-test-client" in left
    assert any(p.startswith(f"jack_{name}_") for p in left)
    assert [s.pid for s in registered() if s.name == name] == [server.pid]
    assert segments_of(server.pid)

    removed = jack_server.remove_stale()

    assert set(left) <= set(removed)
    assert server_files(name) == []
    assert name not in [s.name for s in registered()]
    assert segments_of(server.pid) == []


def test_dummy_server_cleans_up_when_the_code_inside_fails(tmp_path: Path) -> None:
    jackd = _jackd()
    name = f"rhycap-test-{os.getpid()}-fails"
    with (
        (tmp_path / "jackd.log").open("w") as log,
        pytest.raises(RuntimeError, match="inside"),
        dummy_server(jackd, name, log) as server,
    ):
        assert server_files(name)
        raise RuntimeError("a test failed inside")
    assert server.poll() is not None
    assert server_files(name) == []
    assert name not in [s.name for s in registered()]
    assert segments_of(server.pid) == []


def test_a_killed_runs_server_stops_and_leaves_nothing(tmp_path: Path) -> None:
    """The process that started the server is killed (kill -9, no cleanup of its own): the
    server gets SIGTERM from Linux and stops cleanly."""
    jackd = _jackd()
    if not sys.platform.startswith("linux"):
        pytest.skip("the parent-death signal is Linux's")
    script = textwrap.dedent(
        f"""
        import os, signal, sys
        from rhycap_live.live.jack_server import dummy_server
        log = open({str(tmp_path / "jackd.log")!r}, "w")
        with dummy_server({jackd!r}, f"rhycap-test-{{os.getpid()}}", log) as server:
            print(os.getpid(), server.pid, flush=True)
            os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert run.returncode == -signal.SIGKILL, run.stderr
    parent, server = (int(x) for x in run.stdout.split())
    name = f"rhycap-test-{parent}"
    deadline = time.monotonic() + 15
    while jack_server.alive(server) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not jack_server.alive(server), "jackd outlived the run that started it"
    assert server_files(name) == []
    assert name not in [s.name for s in registered()]
    assert segments_of(server) == []
