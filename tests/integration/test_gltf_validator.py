"""The glTF export passes Khronos's glTF validator (npm ``gltf-validator``, run by Node.js)
with no errors and no warnings: a real export of a short play danced by two lions."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
from conftest import _missing

from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.director import Director, default_starts
from rhycap_live.formats import gltf
from rhycap_live.formats.play import load_play

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
VALIDATOR = REPO / ".cache" / "node" / "node_modules" / "gltf-validator"
SCRIPT = REPO / "tests" / "gltf_validate.mjs"
PLAY = REPO / "plays" / "sneaking_lion.toml"
FPS = 60.0
SECONDS = 2.0
LIONS = 2


@pytest.fixture(scope="module")
def validate() -> Any:
    """A function running the validator on a file and returning its report (a dict)."""
    node = shutil.which("node")
    if node is None:
        _missing("no Node.js for the glTF validator: `make system` installs it (apt nodejs npm)")
    if not (VALIDATOR / "package.json").is_file():
        _missing(f"no glTF validator at {VALIDATOR}: `make system` installs it (npm)")

    def run(path: Path) -> dict[str, Any]:
        result = subprocess.run(
            [str(node), str(SCRIPT), str(VALIDATOR), str(path)],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert result.returncode == 0, result.stderr
        report: dict[str, Any] = json.loads(result.stdout)
        return report

    return run


def _export(path: Path) -> None:
    director = Director(default_starts(LIONS))
    commands, _ = script_commands([load_play(PLAY)], range(LIONS), PlaySettings())
    director.schedule(commands)
    recorder = gltf.GltfRecorder(director.dancers)
    for k in range(round(SECONDS * FPS) + 1):
        frame = director.advance(k / FPS)
        recorder.add(frame.t, frame.poses)
    gltf.write_glb(path, director.body, director.dancers, recorder.animation())


def _issues(report: dict[str, Any]) -> str:
    return "\n".join(
        f"[{m['severity']}] {m['code']} {m.get('pointer', '')}: {m['message']}"
        for m in report["issues"]["messages"]
    )


def test_export_is_valid_gltf(validate: Any, tmp_path: Path) -> None:
    path = tmp_path / "two_lions.glb"
    _export(path)
    report = validate(path)
    issues = report["issues"]
    assert report["mimeType"] == "model/gltf-binary"
    assert issues["numErrors"] == 0, _issues(report)
    assert issues["numWarnings"] == 0, _issues(report)
    info = report["info"]
    assert info["animationCount"] == 1 and info["hasSkins"] and info["hasDefaultScene"]
