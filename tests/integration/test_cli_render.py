"""Offline rendering from the command line: ``--frames`` and ``--video`` on a real play, read
back independently (ffmpeg), and the one-line refusal where a window cannot open."""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image
from video_probe import onsets, probe, soundtrack_of

from rhycap_live.run.loop import frame_count

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("headless_gl")]

REPO = Path(__file__).resolve().parents[2]
TEMPO = 120.0
SIXTEENTH = 60.0 / TEMPO / 4.0
FPS = 24
PLAY = """\
title = "Render test"
tempo = 120

[action]
stance  = "3134 - - - 3234 - - - 1134 - - - 2244 - - - 1134 - - - . . . ."
gesture = ". . . . 1124 - - - . . . . 2134 - - - . . . . . . . ."

[beat]
drum    = "B - - - M - - - B - - - M - - - B - - - M - . ."
"""
B_COLUMNS = (0, 8, 16)


def run_cli(
    *args: str | Path, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rhycap_live", *map(str, args)],
        capture_output=True, text=True, cwd=REPO, timeout=600, env=env,
    )  # fmt: skip


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("render")
    play = out / "render_test.toml"
    play.write_text(PLAY)
    files = {"play": play, "video": out / "lion.mp4", "frames": out / "frames",
             "trace": out / "rendered.jsonl", "headless": out / "headless.jsonl"}  # fmt: skip
    result = run_cli("play", play, "--video", files["video"], "--frames", files["frames"],
                     "--size", "320x180", "--fps", FPS, "--trace", files["trace"])  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert f"video: {files['video']}" in result.stdout
    assert "100%" in result.stderr  # the progress bar reached the end
    result = run_cli("play", play, "--headless", "--fps", FPS, "--trace", files["headless"])
    assert result.returncode == 0, result.stderr
    return files


def test_rendering_leaves_the_trace_byte_identical(rendered: dict[str, Path]) -> None:
    assert rendered["trace"].read_bytes() == rendered["headless"].read_bytes()


def test_every_frame_is_a_png_that_is_not_blank_and_they_change(rendered: dict[str, Path]) -> None:
    pngs = sorted(rendered["frames"].glob("frame_*.png"))
    assert len(pngs) == frame_count(24 * SIXTEENTH, FPS)
    images = [np.asarray(Image.open(p).convert("RGB"), dtype=np.int16) for p in pngs[::12]]
    for image in images:
        assert image.shape == (180, 320, 3)
        assert image.std() > 20  # a stage, dancers and a HUD, not one flat colour
    changes = [np.abs(a - b).mean() for a, b in itertools.pairwise(images)]
    assert min(changes) > 0.5


def test_the_video_has_the_trace_frames_and_an_aac_drum_track(rendered: dict[str, Path]) -> None:
    frames = [json.loads(line) for line in rendered["trace"].read_text().splitlines()
              if '"frame"' in line]  # fmt: skip
    count, _ = imageio_ffmpeg.count_frames_and_secs(str(rendered["video"]))
    assert count == len(frames) == frame_count(24 * SIXTEENTH, FPS)
    info = probe(rendered["video"])
    assert "Video: h264" in info and f"{FPS} fps" in info and "320x180" in info, info
    assert "Audio: aac" in info, info


def test_the_soundtrack_onsets_fall_on_the_b_columns(
    rendered: dict[str, Path], tmp_path: Path
) -> None:
    rate, _, samples = soundtrack_of(rendered["video"], tmp_path / "sound.wav")
    found = onsets(samples, rate, floor=0.5)  # the quieter M strokes stay under the floor
    expected = [c * SIXTEENTH for c in B_COLUMNS]
    assert len(found) == len(expected), (found, expected)
    assert np.max(np.abs(np.array(found) - expected)) < 0.015


def test_without_a_display_a_window_is_refused_in_one_line(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = run_cli("play", REPO / "plays" / "sneaking_lion.toml", "--seconds", "1", env=env)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display" in lines[0] and "--headless" in lines[0], lines


def test_bad_render_options_are_one_line_errors(tmp_path: Path) -> None:
    play = REPO / "plays" / "sneaking_lion.toml"
    for args, word in (
        (["--video", tmp_path / "x.avi"], "--video"),
        (["--size", "12x8", "--video", tmp_path / "x.mp4"], "--size"),
        (["--size", "wide", "--frames", tmp_path / "f"], "--size"),
    ):
        result = run_cli("play", play, "--seconds", "0.5", *args)
        assert result.returncode == 2, result.stderr
        assert word in result.stderr and "Traceback" not in result.stderr
