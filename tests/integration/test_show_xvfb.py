"""The window on a real X server (Xvfb) drawn by Mesa's llvmpipe at 1280x720, a renderer
slower than a frame: ``play`` and ``live`` keep the wall clock (8 s of show in at most 8.5 s
and the draw of the last frame, which can take a few hundred ms here on a loaded machine;
before the show's pacing dropped draws they took 43 s and 35 s here), and the window leaves
the trace as a headless run writes it."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import _missing

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
SECONDS = 8.0


@pytest.fixture(scope="module")
def xvfb() -> list[str]:
    """The command prefix that runs a program on a fresh Xvfb screen."""
    if shutil.which("xvfb-run") is None or shutil.which("Xvfb") is None:
        _missing("no Xvfb: install it with `apt-get install xvfb xauth` (make test does)")
    return ["xvfb-run", "-a", "-s", "-screen 0 1920x1080x24"]


def windowed(prefix: list[str], *args: str, env: dict[str, str] | None = None) -> float:
    """Run ``rhycap-live ARGS`` in the window at 1280x720; returns the run's wall time less
    its longest draw (``--profile``), seconds."""
    result = subprocess.run(
        [*prefix, sys.executable, "-m", "rhycap_live", *args, "--size", "1280x720",
         "--seconds", str(SECONDS), "--profile"],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=180,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    match = re.search(r"window: (\d+) draws in ([\d.]+) s of wall time", result.stdout)
    assert match, result.stdout
    assert int(match[1]) >= 2  # it did draw
    draw = re.search(r"^  draw +\d+ +[\d.]+ +[\d.]+ +([\d.]+)$", result.stdout, re.MULTILINE)
    assert draw, result.stdout
    return float(match[2]) - float(draw[1]) / 1e3


def test_play_in_a_window_on_llvmpipe_keeps_the_wall_clock(xvfb: list[str], tmp_path: Path) -> None:
    trace = tmp_path / "window.jsonl"
    wall = windowed(xvfb, "play", "sneaking_lion", "--stage", "courtyard", "--trace", str(trace))
    assert wall <= SECONDS + 0.5
    headless = tmp_path / "headless.jsonl"
    subprocess.run(
        [sys.executable, "-m", "rhycap_live", "play", "sneaking_lion", "--stage", "courtyard",
         "--headless", "--seconds", str(SECONDS), "--trace", str(headless)],
        cwd=REPO, check=True, capture_output=True, timeout=120,
    )  # fmt: skip
    assert trace.read_bytes() == headless.read_bytes()


def test_live_in_a_window_on_llvmpipe_keeps_the_wall_clock(
    xvfb: list[str], jack: dict[str, str]
) -> None:
    wall = windowed(xvfb, "live", "--virtual", "rhy-xvfb-kit", "--midi-api", "jack", "--stage",
                    "courtyard", env=jack)  # fmt: skip
    assert wall <= SECONDS + 0.5
