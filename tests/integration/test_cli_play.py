"""`rhycap-live play` end to end: real play files in, trace and BVH files out, in a subprocess."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from bvh import Bvh
from bvh_reference import parsed_fk

from rhycap_live.core.body import JOINTS
from rhycap_live.core.rhythm import sixteenth_seconds
from rhycap_live.formats.play import load_play

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
PLAYS = REPO / "plays"
SNEAKING = PLAYS / "sneaking_lion.toml"
AWAKES = PLAYS / "lion_awakes.toml"


def run_cli(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rhycap_live", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd or REPO,
        timeout=300,
    )


def read_lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


@pytest.fixture(scope="module")
def sneaking_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    out = tmp_path_factory.mktemp("sneaking")
    trace = out / "run.jsonl"
    result = run_cli("play", SNEAKING, "--headless", "--trace", trace, "--export", out / "s.bvh")
    assert result.returncode == 0, result.stderr
    assert f"trace: {trace}" in result.stdout
    return trace, out


def test_trace_header_frames_and_actions(sneaking_run: tuple[Path, Path]) -> None:
    trace, _ = sneaking_run
    lines = read_lines(trace)
    header = lines[0]
    assert header["type"] == "header"
    assert header["format"] == "rhycap-trace" and header["version"] == 1
    assert header["fps"] == 60
    assert header["joints"] == list(JOINTS)
    assert header["dancers"] == [
        {"id": 0, "lion": 0, "role": "head"},
        {"id": 1, "lion": 0, "role": "tail"},
    ]
    play = load_play(SNEAKING)
    seconds = play.columns * sixteenth_seconds(play.tempo_bpm)
    frames = [line for line in lines if line["type"] == "frame"]
    assert len(frames) == math.floor(seconds * 60 + 1e-9) + 1
    for k, frame in enumerate(frames):
        assert frame["t"] == pytest.approx(k / 60, abs=1e-6)
        assert np.array(frame["joints"]).shape == (2, 15, 3)
        assert np.allclose(np.linalg.norm(np.array(frame["facing"]), axis=1), 1, atol=1e-4)
    actions = [line for line in lines if line["type"] == "action"]
    # every stance action drives both dancers, every gesture the head dancer only
    assert len(actions) == 2 * len(play.stance) + len(play.gesture)
    keys = {"dancer", "kind", "code", "t_start", "t_split", "t_end", "ex", "timing", "tempo_bpm",
            "posers", "source"}  # fmt: skip
    for a in actions:
        assert keys <= set(a)
        assert a["t_start"] <= a["t_split"] <= a["t_end"]
        assert a["source"] == "play"
        if a["kind"] == "stance":
            assert a["posers"][0] == a["posers"][-1] == "PT1"
    first = next(a for a in actions if a["kind"] == "gesture")
    code = play.gesture[0]
    assert first["code"] == code.code.text
    assert first["t_start"] == pytest.approx(code.column * sixteenth_seconds(play.tempo_bpm))


def test_action_lines_come_before_their_frame(sneaking_run: tuple[Path, Path]) -> None:
    trace, _ = sneaking_run
    t_frame = -1.0
    for line in read_lines(trace)[1:]:
        if line["type"] == "frame":
            t_frame = line["t"]
        else:
            assert line["t_start"] > t_frame - 1e-9  # started after the previous frame


def test_bvh_reproduces_trace_positions(sneaking_run: tuple[Path, Path]) -> None:
    trace, out = sneaking_run
    frames = [line for line in read_lines(trace) if line["type"] == "frame"]
    joints = np.array([f["joints"] for f in frames])  # (F, N, J, 3) metres
    for dancer, role in enumerate(("head", "tail")):
        path = out / f"s-0-{role}.bvh"
        assert path.exists()
        mocap = Bvh(path.read_text())
        assert mocap.get_joints_names() == list(JOINTS)
        assert mocap.nframes == len(frames)
        assert mocap.frame_time == pytest.approx(1 / 60, abs=1e-8)
        positions, _ = parsed_fk(mocap)
        for j, name in enumerate(JOINTS):
            error = np.abs(positions[name] / 100.0 - joints[:, dancer, j]).max()
            assert error < 1e-3, f"{role} {name}: {error * 1000:.3f} mm"


def test_every_export_is_written(tmp_path: Path) -> None:
    """--export is repeatable: one run writes the glTF and the BVHs, each once."""
    glb, stem = tmp_path / "run.glb", tmp_path / "bvh" / "run.bvh"
    result = run_cli("play", AWAKES, "--headless", "--seconds", "0.5",
                     "--export", glb, "--export", stem)  # fmt: skip
    assert result.returncode == 0, result.stderr
    bvhs = [tmp_path / "bvh" / f"run-0-{role}.bvh" for role in ("head", "tail")]
    listed = [line for line in result.stdout.splitlines() if line.startswith(("glb:", "bvh:"))]
    assert listed == [f"bvh: {bvhs[0]}", f"bvh: {bvhs[1]}", f"glb: {glb}"]
    assert glb.read_bytes()[:4] == b"glTF"
    for path in bvhs:
        assert Bvh(path.read_text()).nframes == 31
    # the same bytes as runs that export one file each
    alone = tmp_path / "alone"
    for export, written in ((alone / "run.glb", [glb]), (alone / "run.bvh", bvhs)):
        result = run_cli("play", AWAKES, "--headless", "--seconds", "0.5", "--export", export)
        assert result.returncode == 0, result.stderr
        for path in written:
            assert (alone / path.name).read_bytes() == path.read_bytes(), path.name


def test_same_input_gives_byte_identical_trace(tmp_path: Path) -> None:
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    for path in (a, b):
        assert run_cli("play", AWAKES, "--headless", "--trace", path).returncode == 0
    assert a.read_bytes() == b.read_bytes()


def test_plays_run_one_after_another(tmp_path: Path) -> None:
    trace = tmp_path / "two.jsonl"
    result = run_cli("play", SNEAKING, AWAKES, "--headless", "--trace", trace, "--fps", "30",
                     "--tempo", "120", "--ex", "0.8", "--timing", "0.2")  # fmt: skip
    assert result.returncode == 0, result.stderr
    lines = read_lines(trace)
    first = load_play(SNEAKING)
    boundary = first.columns * sixteenth_seconds(120)
    actions = [line for line in lines if line["type"] == "action"]
    second = [a for a in actions if a["t_start"] >= boundary - 1e-9]
    assert second, "the second play never started"
    assert min(a["t_start"] for a in second) == pytest.approx(boundary, abs=1e-6)
    assert all(a["tempo_bpm"] == 120 and a["timing"] == 0.2 for a in actions)
    frames = [line for line in lines if line["type"] == "frame"]
    assert frames[1]["t"] == pytest.approx(1 / 30, abs=1e-6)
    assert lines[0]["fps"] == 30


def test_seconds_stops_early(tmp_path: Path) -> None:
    trace = tmp_path / "short.jsonl"
    result = run_cli("play", SNEAKING, "--headless", "--seconds", "1.5", "--trace", trace)
    assert result.returncode == 0, result.stderr
    frames = [line for line in read_lines(trace) if line["type"] == "frame"]
    assert len(frames) == 91
    assert frames[-1]["t"] == pytest.approx(1.5)


BAD_PLAY = """title = "Bad"
[action]
stance = "1124 - - 4164 - - - ."
"""


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["play", "missing.toml", "--headless"], "missing.toml"),
        (["play", "BAD", "--headless"], "[action].stance column 4"),
        (["play", SNEAKING, "--tempo", "0"], "--tempo"),
        (["play", SNEAKING, "--ex", "1.5"], "--ex"),
        (["play", SNEAKING, "--fps", "abc"], "--fps"),
        (["play", SNEAKING, "--export", "o/a.bvh", "--export", "o/a"], "o/a is exported twice"),
        (["play"], "FILE"),
        (["dance"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, args: list, expected: str) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(BAD_PLAY)
    args = [bad if a == "BAD" else a for a in args]
    result = run_cli(*args)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("rhycap-live: error: ")
    assert expected in lines[0]


def test_console_script_and_help() -> None:
    exe = Path(sys.executable).with_name("rhycap-live")
    result = subprocess.run([exe, "play", "--help"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0
    for flag in ("--tempo", "--ex", "--timing", "--fps", "--headless", "--seconds", "--trace",
                 "--export"):  # fmt: skip
        assert flag in result.stdout
