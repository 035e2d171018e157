"""Blender imports what we export: one CLI run of a troupe of three lions writes the trace,
the glTF and the BVHs (``--export`` twice); Blender 4.5 itself (``bpy`` in ``.cache/blender``,
its own importers, factory settings, an empty scene per file) imports each file with the
options the README gives, and every bone's world position, at frames spread over the run, is
within 1 mm of the trace's joint. Blender is z up: a trace point ``(x, y, z)`` (y up) is
Blender's ``(x, -z, y)``, for the BVH importer's axes Forward -Z, Up Y and for glTF alike."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bvh import Bvh
from bvh_reference import end_site_offset, parsed_fk
from conftest import _missing

from rhycap_live.core.body import JOINTS

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
BLENDER_PYTHON = REPO / ".cache" / "blender" / "bin" / "python"
BPY = "4.5"  # the Blender the README promises (the Makefile pins bpy 4.5.17)
SCRIPT = REPO / "tests" / "blender_bones.py"
PLAY = REPO / "plays" / "procession.toml"
STAGE = REPO / "plays" / "stages" / "troupe.toml"
LIONS = 3
SECONDS = 5.0  # 301 frames: longer than the factory scene's 250, so the duration must grow
FPS = 60
LAST = round(SECONDS * FPS)
#: The trace frames compared: every 20th, 0 .. 300 (multiples of 5 so that glTF keys land
#: on whole frames of Blender's 24 fps scene).
FRAMES = list(range(0, LAST + 1, 20))
TOLERANCE = 1e-3  # metres

#: File > Import > Motion Capture (.bvh), as the README gives them (Forward, Up and Rotation
#: are the importer's defaults, spelt out).
BVH_OPTIONS = {
    "global_scale": 0.01,
    "axis_forward": "-Z",
    "axis_up": "Y",
    "rotate_mode": "NATIVE",
    "frame_start": 1,
    "update_scene_fps": True,
    "update_scene_duration": True,
}
#: File > Import > glTF 2.0: the defaults. Keys are at ``t * scene fps`` (factory 24 fps).
GLTF_OPTIONS: dict[str, Any] = {}
GLTF_FPS = 24


def _z_up(points: np.ndarray) -> np.ndarray:
    """``(..., 3)`` y-up points as Blender sees them (z up, -z of ours is Blender's +y)."""
    return np.stack([points[..., 0], -points[..., 2], points[..., 1]], axis=-1)


@pytest.fixture(scope="module")
def imported(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The run (trace header, ``(F, N, J, 3)`` joints, its files) and Blender's bones."""
    install = f"`make system` installs bpy {BPY} into .cache/blender"
    if not BLENDER_PYTHON.is_file():
        _missing(f"no Blender (bpy) at {BLENDER_PYTHON}: {install}")
    probe = subprocess.run([str(BLENDER_PYTHON), "-c", "import bpy; print(bpy.app.version_string)"],
                           capture_output=True, text=True, timeout=120)  # fmt: skip
    if probe.returncode != 0:
        _missing(f"Blender's bpy does not load: {probe.stderr.strip()[-300:]}; {install}")
    assert probe.stdout.startswith(BPY), probe.stdout
    out = tmp_path_factory.mktemp("blender")
    trace, glb, stem = out / "run.jsonl", out / "run.glb", out / "run.bvh"
    run = subprocess.run(
        [sys.executable, "-m", "rhycap_live", "play", str(PLAY), "--headless",
         "--stage", str(STAGE), "--seconds", str(SECONDS), "--trace", str(trace),
         "--export", str(glb), "--export", str(stem)],
        capture_output=True, text=True, cwd=REPO, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    lines = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines()]
    header = lines[0]
    assert header["fps"] == FPS and header["joints"] == list(JOINTS)
    assert len(header["dancers"]) == 2 * LIONS
    joints = np.array([line["joints"] for line in lines if line["type"] == "frame"])
    assert joints.shape == (LAST + 1, 2 * LIONS, len(JOINTS), 3)
    bvhs = {d["id"]: out / f"run-{d['lion']}-{d['role']}.bvh" for d in header["dancers"]}

    requests = [
        {"path": str(path), "importer": "bvh", "options": BVH_OPTIONS,
         "frames": [BVH_OPTIONS["frame_start"] + k for k in FRAMES]}
        for path in bvhs.values()
    ] + [{"path": str(glb), "importer": "gltf", "options": GLTF_OPTIONS,
          "frames": [k * GLTF_FPS / FPS for k in FRAMES]}]  # fmt: skip
    request, result = out / "request.json", out / "result.json"
    request.write_text(json.dumps(requests), encoding="utf-8")
    blender = subprocess.run(
        [str(BLENDER_PYTHON), str(SCRIPT), str(request), str(result)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert blender.returncode == 0, blender.stderr[-3000:]
    results = json.loads(result.read_text(encoding="utf-8"))
    return {"header": header, "joints": joints, "bvh": dict(zip(bvhs, results[:-1], strict=True)),
            "bvh_paths": bvhs, "gltf": results[-1]}  # fmt: skip


def _assert_heads(bones: dict[str, Any], names: dict[str, int], expected: np.ndarray) -> None:
    """Every bone of ``names`` (bone -> joint index) has its head within the tolerance of
    ``expected``'s ``(frames, J, 3)`` at every frame; the message names the worst."""
    worst, where = 0.0, ""
    for bone, j in names.items():
        error = np.abs(np.array(bones[bone]["head"]) - expected[:, j]).max()
        if error > worst:
            worst, where = error, bone
    assert worst < TOLERANCE, f"{where}: {worst * 1000:.3f} mm from the trace"


def test_blender_imports_every_bvh_and_its_bones_follow_the_trace(imported: dict) -> None:
    expected = _z_up(imported["joints"][FRAMES])  # (frames, N, J, 3)
    for dancer, result in imported["bvh"].items():
        assert sorted(result["bones"]) == sorted(JOINTS)
        # Update Scene FPS and Duration: the scene plays the file at its rate, to its end
        assert result["fps"] == FPS
        assert result["frame_end"] >= BVH_OPTIONS["frame_start"] + LAST
        names = {name: j for j, name in enumerate(JOINTS)}
        _assert_heads(result["bones"], names, expected[:, dancer])


def test_bvh_end_sites_are_the_leaf_bones_tails(imported: dict) -> None:
    """The End Sites (crown, fingertips, toe tips) are no bones in Blender but the tails of
    the head, wrist and ankle bones: they follow the rotations of those joints, which no
    bone head shows. Compared with the file read by an independent parser."""
    for dancer, result in imported["bvh"].items():
        mocap = Bvh(imported["bvh_paths"][dancer].read_text())
        positions, world = parsed_fk(mocap, FRAMES)
        for name in ("head", "l_wrist", "r_wrist", "l_ankle", "r_ankle"):
            offset = np.array(end_site_offset(mocap, name))
            tip_cm = positions[name] + world[name] @ offset
            tail = np.array(result["bones"][name]["tail"])
            error = np.abs(tail - _z_up(tip_cm / 100.0)).max()
            assert error < TOLERANCE, f"dancer {dancer} {name}: {error * 1000:.3f} mm"


def test_blender_imports_the_gltf_and_its_joints_follow_the_trace(imported: dict) -> None:
    result = imported["gltf"]
    assert result["fps"] == GLTF_FPS
    expected = _z_up(imported["joints"][FRAMES])
    for d in imported["header"]["dancers"]:
        prefix = f"lion{d['lion']}_{d['role']}."
        names = {prefix + name: j for j, name in enumerate(JOINTS)}
        assert set(names) <= set(result["bones"]), sorted(set(names) - set(result["bones"]))
        _assert_heads(result["bones"], names, expected[:, d["id"]])
