"""Shared fixtures: a real JACK server for the MIDI port tests, headless OpenGL for the show.

Tests that need a system part (a JACK server) skip with a reason that says how to install it
where it is missing; with ``RHYCAP_REQUIRE_SYSTEM=1`` (CI, which can always install it) such
a skip is a failure instead.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator

import pytest

REQUIRE = os.environ.get("RHYCAP_REQUIRE_SYSTEM") == "1"


def _missing(reason: str) -> None:
    if REQUIRE:
        pytest.fail(f"{reason} (RHYCAP_REQUIRE_SYSTEM=1: CI must have it)")
    pytest.skip(reason)


@pytest.fixture(scope="session", autouse=True)
def config_home(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """No test reads or writes the real home's settings file (docs/calibrate.md):
    XDG_CONFIG_HOME points into the session's temporary folder, for this process and the
    commands it runs."""
    saved = os.environ.get("XDG_CONFIG_HOME")
    os.environ["XDG_CONFIG_HOME"] = str(tmp_path_factory.mktemp("config"))
    yield os.environ["XDG_CONFIG_HOME"]
    if saved is None:
        del os.environ["XDG_CONFIG_HOME"]
    else:
        os.environ["XDG_CONFIG_HOME"] = saved


@pytest.fixture(scope="session")
def jack(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A JACK server with the dummy driver; yields the environment that selects it. It leaves
    none of its files in /dev/shm, also when a test fails or the run is killed, and clears
    what killed runs left before it starts (``dummy_server``)."""
    from rhycap_live.live.jack_server import JackStartError, dummy_server

    jackd = shutil.which("jackd")
    if jackd is None:
        _missing("no JACK server: install it with `apt-get install jackd2` (make test does)")
    name = f"rhycap-test-{os.getpid()}"
    log = tmp_path_factory.mktemp("jack") / "jackd.log"
    with log.open("w") as log_file, contextlib.ExitStack() as stack:
        try:
            stack.enter_context(dummy_server(jackd, name, log_file))
        except JackStartError as err:
            _missing(str(err))
        os.environ["JACK_DEFAULT_SERVER"] = name  # the test process's own clients
        yield {**os.environ, "JACK_DEFAULT_SERVER": name, "JACK_NO_START_SERVER": "1"}


def server_trouble(factory: pytest.TempPathFactory) -> int:
    """The late cycles and missed deadlines the ``jack`` fixture's server has logged so far:
    where it rose during a measurement, the server did not keep real time (a loaded
    machine) and MIDI it carried may have come late or been dropped."""
    log = factory.getbasetemp() / "jack0" / "jackd.log"
    text = log.read_text(errors="replace") if log.exists() else ""
    return sum(1 for line in text.splitlines() if "XRun" in line or "error" in line)


def xfail_if_jack_ran_late(
    factory: pytest.TempPathFactory, before: int, failed: bool, during: str, numbers: str
) -> None:
    """Mark the test xfail, with its ``numbers``, where its measurement ``failed`` while the
    ``jack`` fixture's server logged late cycles since it had logged ``before``
    (:func:`server_trouble`): what such a server carries comes late or is dropped, which is
    the loaded machine's doing, said, not hidden. A failure with a quiet server still fails."""
    late = server_trouble(factory) - before
    if late and failed:
        pytest.xfail(f"the JACK server logged {late} late cycles {during}: {numbers}")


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
