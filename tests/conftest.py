"""Shared fixtures: a real JACK server for the MIDI port tests, headless OpenGL for the show.

Tests that need a system part (a JACK server) skip with a reason that says how to install it
where it is missing; with ``RHYCAP_REQUIRE_SYSTEM=1`` (CI, which can always install it) such
a skip is a failure instead.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator

import pytest

REQUIRE = os.environ.get("RHYCAP_REQUIRE_SYSTEM") == "1"


def _missing(reason: str) -> None:
    if REQUIRE:
        pytest.fail(f"{reason} (RHYCAP_REQUIRE_SYSTEM=1: CI must have it)")
    pytest.skip(reason)


def _jack_up(server: subprocess.Popen[bytes]) -> bool:
    """Whether a client can reach the server within 10 s (while it runs)."""
    import rtmidi

    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and server.poll() is None:
        try:
            rtmidi.MidiOut(rtmidi.API_UNIX_JACK, "probe").delete()
            return True
        except Exception:
            time.sleep(0.2)
    return False


@pytest.fixture(scope="session")
def jack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A JACK server with the dummy driver; yields the environment that selects it."""
    jackd = shutil.which("jackd")
    if jackd is None:
        _missing("no JACK server: install it with `apt-get install jackd2` (make test does)")
    name = f"rhycap-test-{os.getpid()}"
    log = tmp_path_factory.mktemp("jack") / "jackd.log"
    log_file = log.open("w")
    env = {**os.environ, "JACK_DEFAULT_SERVER": name, "JACK_NO_START_SERVER": "1"}
    os.environ["JACK_DEFAULT_SERVER"] = name
    server = None
    try:
        # realtime first; a container that refuses realtime scheduling gets "-r" (no RT)
        for realtime in ([], ["-r"]):
            server = subprocess.Popen([jackd, *realtime, "-n", name, "-d", "dummy",
                                       "-r", "48000", "-p", "64"],
                                      stdout=log_file, stderr=subprocess.STDOUT)  # fmt: skip
            if _jack_up(server):
                break
            server.terminate()
            server.wait(timeout=10)
        else:
            _missing(f"the JACK server did not start: {log.read_text()[-300:]}")
        yield env
    finally:
        if server is not None and server.poll() is None:
            server.terminate()
            server.wait(timeout=10)
        log_file.close()


_GL_PROBE = (
    "import pyglet; pyglet.options['headless'] = True; import pyglet.window; "
    "pyglet.window.Window(16, 16, visible=False).close()"
)


@pytest.fixture(scope="session")
def headless_gl() -> None:
    """Headless OpenGL (pyglet's EGL mode on Mesa), selected for this test process."""
    probe = subprocess.run(
        [sys.executable, "-c", _GL_PROBE], capture_output=True, text=True, timeout=120
    )
    if probe.returncode != 0:
        _missing(
            "no headless OpenGL (EGL on Mesa): install it with `apt-get install libegl1 "
            f"libgl1-mesa-dri` (make test does): {probe.stderr.strip()[-200:]}"
        )
    from rhycap_live.show.gl_setup import use_headless

    use_headless(True)
