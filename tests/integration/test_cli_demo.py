"""`rhycap-live demo` without a display (the video it renders and says where it is), and
`rhycap-live bench render`."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import pytest
from video_probe import probe

from rhycap_live.run.loop import frame_count

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("headless_gl")]

REPO = Path(__file__).resolve().parents[2]


def run_cli(*args: str | Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    command = [sys.executable, "-m", "rhycap_live", *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, cwd=REPO, env=env, timeout=600)


def test_the_demo_without_a_display_renders_the_bundled_session(tmp_path: Path) -> None:
    result = run_cli("demo", "--out", tmp_path, "--seconds", "1.5", "--size", "320x180")
    assert result.returncode == 0, result.stderr
    assert "courtyard_jam.mid" in result.stdout and "no display" in result.stdout
    video = tmp_path / "demo.mp4"
    assert f"video: {video}" in result.stdout
    count, _ = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert count == frame_count(1.5, 30.0)
    assert "Audio: aac" in probe(video)
    assert (tmp_path / "demo.glb").read_bytes()[:4] == b"glTF"
    assert (tmp_path / "demo.jsonl").exists()


def test_bench_render_reports_both_troupes(tmp_path: Path) -> None:
    out = tmp_path / "render.json"
    result = run_cli("bench", "render", "--quick", "--json", out)
    assert result.returncode == 0, result.stderr
    assert "cpu outside GL" in result.stdout
    res = json.loads(out.read_text())["render"]
    assert [r["lions"] for r in res["rows"]] == [1, 8]
    for row in res["rows"]:
        assert row["fps"] > 0 and not row["blank"] and row["size"] == [1280, 720]
        assert 0 < row["cpu_outside_gl_ms_median"] <= row["cpu_outside_gl_ms_p95"]
    assert isinstance(res["target"]["pass"], bool)
    # the cloth: the quick play and the sharp turn, measured
    assert "dancers through the costume" in result.stdout
    cloth = res["cloth"]["rows"]
    assert cloth[0]["name"] == "sneaking_lion" and cloth[0]["frames"] > 10
    assert cloth[-1]["name"].startswith("sharp turn") and cloth[-1]["frames"] == 26
    assert all(r["worst_cm"] >= 0.0 and r["folded_triangles"] >= 0 for r in cloth)
