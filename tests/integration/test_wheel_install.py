"""A real install works: the sdist and a wheel built from it (``python -m build``), installed
with its dependencies into a fresh virtual environment, runs ``replay``, ``play`` and
``demo`` from an empty folder, finding the bundled mappings, plays, stages and demo session
inside the installed package (nothing of the source tree on its path)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import imageio_ffmpeg
import mido
import pytest
from conftest import _missing
from video_probe import probe

from rhycap_live.formats import bundled
from rhycap_live.formats.mapping import default_mapping, load_mapping, shipped_mapping
from rhycap_live.formats.stage import load_stage
from rhycap_live.run.loop import frame_count

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
KINDS = (bundled.MAPPING, bundled.PLAY, bundled.STAGE, bundled.SESSION)
IGNORE = shutil.ignore_patterns(".*", "build", "dist", "out", "*.egg-info", "__pycache__")
#: What pip or build print when the package index cannot be reached.
OFFLINE = ("No matching distribution found", "Could not find a version", "NewConnectionError")


@dataclass(frozen=True)
class Install:
    """The built files and the fresh environment they were installed into."""

    sdist: Path
    wheel: Path
    venv: Path

    def cli(
        self, *args: str | Path, cwd: Path, timeout: float = 300
    ) -> subprocess.CompletedProcess[str]:
        return _run([self.venv / "bin" / "rhycap-live", *args], cwd=cwd, timeout=timeout)


def _env() -> dict[str, str]:
    """This environment less a display and anything that would point Python at the checkout."""
    drop = ("DISPLAY", "WAYLAND_DISPLAY", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")
    return {k: v for k, v in os.environ.items() if k not in drop}


def _run(
    command: list[str | Path], cwd: Path, timeout: float = 600
) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(c) for c in command], capture_output=True, text=True, cwd=cwd,
                          env=_env(), timeout=timeout)  # fmt: skip


def _step(what: str, result: subprocess.CompletedProcess[str]) -> None:
    """Fail on a failed build or install step; skip when the package index is out of reach."""
    if result.returncode == 0:
        return
    tail = (result.stderr or result.stdout).strip()[-600:]
    if any(sign in tail for sign in OFFLINE):
        _missing(f"{what}: the package index is out of reach: {tail[-200:]}")
    pytest.fail(f"{what} failed ({result.returncode}): {tail}")


@pytest.fixture(scope="module")
def install(tmp_path_factory: pytest.TempPathFactory) -> Install:
    work = tmp_path_factory.mktemp("wheel")
    source, dist, venv = work / "source", work / "dist", work / "venv"
    # a copy without what earlier builds left (an old egg-info's SOURCES.txt would fill in
    # for a broken MANIFEST.in), hidden folders (.venv, .git) and outputs
    shutil.copytree(REPO, source, ignore=IGNORE)
    # the sdist, then the wheel built from the unpacked sdist: MANIFEST.in and setup.py at once
    _step("python -m build", _run([sys.executable, "-m", "build", "--outdir", dist, source], work))
    (sdist,) = dist.glob("rhycap_live-*.tar.gz")
    (wheel,) = dist.glob("rhycap_live-*.whl")
    _step("python -m venv", _run([sys.executable, "-m", "venv", venv], work))
    _step("pip install", _run([venv / "bin" / "python", "-m", "pip", "install", "-q", wheel], work))
    return Install(sdist, wheel, venv)


@pytest.fixture
def empty(tmp_path: Path) -> Path:
    folder = tmp_path / "empty"
    folder.mkdir()
    return folder


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def test_the_sdist_and_the_wheel_carry_every_bundled_file(install: Install) -> None:
    with tarfile.open(install.sdist) as sdist:
        in_sdist = {name.split("/", 1)[1] for name in sdist.getnames() if "/" in name}
    with zipfile.ZipFile(install.wheel) as wheel:
        in_wheel = set(wheel.namelist())
    for kind in KINDS:
        names = bundled.bundled_names(kind)  # the source tree's
        assert names
        for name in names:
            file = f"{kind.folder}/{name}{kind.suffix}"
            assert file in in_sdist
            assert f"rhycap_live/{bundled.DATA_DIR}/{file}" in in_wheel
    # inside the package only: nothing at the top of site-packages
    assert not any(n.startswith(("mappings/", "plays/", "sessions/")) for n in in_wheel)


def test_the_installed_package_finds_its_bundled_files(install: Install, empty: Path) -> None:
    script = (
        "import json; from rhycap_live.formats import bundled as b; "
        "from rhycap_live.app import load_phrases; from rhycap_live.formats.mapping import "
        "default_mapping; m = default_mapping(); "
        "print(json.dumps({'root': str(b.root()), 'mapping': m.source, "
        "'names': [b.bundled_names(k) for k in (b.MAPPING, b.PLAY, b.STAGE, b.SESSION)], "
        "'phrases': {k: isinstance(v, str) and v for k, v in load_phrases(m).items()}}))"
    )
    result = _run([install.venv / "bin" / "python", "-c", script], cwd=empty)
    assert result.returncode == 0, result.stderr
    found = json.loads(result.stdout)
    root = Path(found["root"])
    assert root.is_relative_to(install.venv) and root.parts[-2:] == ("rhycap_live", "bundled")
    assert found["mapping"] == str(root / "mappings" / "general_midi.toml")
    assert found["names"] == [list(bundled.bundled_names(k)) for k in KINDS]
    # every phrase pad of the default mapping found its bundled play (False: loaded)
    assert found["phrases"] and not any(found["phrases"].values()), found["phrases"]


def _session(path: Path) -> list[int]:
    """A short drum take (channel 10) at ``path``; its note-ons' notes, in order."""
    notes = [36, 42, 38, 42, 36, 36, 38, 46, 49]
    track = mido.MidiTrack([mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(100), time=0)])
    for note in notes:
        track.append(mido.Message("note_on", channel=9, note=note, velocity=90, time=240))
        track.append(mido.Message("note_off", channel=9, note=note, velocity=0, time=120))
    midi = mido.MidiFile(type=0, ticks_per_beat=480)
    midi.tracks.append(track)
    midi.save(path)
    return notes


def test_replay_a_file_with_the_default_mapping(install: Install, empty: Path) -> None:
    notes = _session(empty / "x.mid")
    result = install.cli("replay", "x.mid", "--headless", "--trace", "t.jsonl", cwd=empty)
    assert result.returncode == 0, result.stderr
    assert f"replayed x.mid: {len(notes)} hits" in result.stdout
    lines = _lines(empty / "t.jsonl")
    assert lines[0]["mapping"]["name"] == default_mapping().name
    assert [h["note"] for h in lines if h["type"] == "hit"] == notes
    assert any(line["type"] == "action" for line in lines)


def test_play_a_bundled_play_by_name(install: Install, empty: Path) -> None:
    result = install.cli("play", "sneaking_lion", "--headless", "--seconds", "2",
                         "--trace", "t2.jsonl", cwd=empty)  # fmt: skip
    assert result.returncode == 0, result.stderr
    lines = _lines(empty / "t2.jsonl")
    assert sum(line["type"] == "frame" for line in lines) == frame_count(2.0, 60.0)
    assert any(line["type"] == "action" for line in lines)
    assert sorted(p.name for p in empty.iterdir()) == ["t2.jsonl"]


def test_a_bundled_mapping_and_stage_by_name(install: Install, empty: Path) -> None:
    _session(empty / "x.mid")
    result = install.cli("replay", "x.mid", "--headless", "--mapping", "roland_td17",
                         "--stage", "courtyard", "--trace", "t3.jsonl", cwd=empty)  # fmt: skip
    assert result.returncode == 0, result.stderr
    header = _lines(empty / "t3.jsonl")[0]
    assert header["mapping"]["name"] == load_mapping(shipped_mapping("roland_td17")).name
    assert Path(header["mapping"]["source"]).is_relative_to(install.venv)
    courtyard = load_stage(REPO / "plays" / "stages" / "courtyard.toml")
    assert header["stage"]["bounds"] == list(courtyard.bounds)
    assert len(header["stage"]["obstacles"]) == len(courtyard.obstacles) > 0


def test_a_name_that_matches_nothing_lists_what_is_bundled(install: Install, empty: Path) -> None:
    result = install.cli("play", "sneaking_lyon", "--headless", cwd=empty)
    assert result.returncode == 2 and result.stdout == ""
    plays = ", ".join(bundled.bundled_names(bundled.PLAY))
    assert result.stderr == (
        "rhycap-live: error: sneaking_lyon: no such file, nor a bundled play of that name "
        f"(bundled plays: {plays})\n"
    )


@pytest.mark.usefixtures("headless_gl")
def test_the_demo_renders_a_short_video(install: Install, empty: Path) -> None:
    result = install.cli("demo", "--seconds", "2", "--size", "320x180", cwd=empty)
    assert result.returncode == 0, result.stderr
    assert "courtyard_jam.mid" in result.stdout and "no display" in result.stdout
    video = Path("out/demo/demo.mp4")
    assert f"video: {video}" in result.stdout
    count, _ = imageio_ffmpeg.count_frames_and_secs(str(empty / video))
    assert count == frame_count(2.0, 30.0)
    assert "Audio: aac" in probe(empty / video)
    assert (empty / "out/demo/demo.glb").read_bytes()[:4] == b"glTF"


def test_link_without_the_extra_says_how_to_install_it(install: Install, empty: Path) -> None:
    result = install.cli("live", "--link", "--virtual", "kit", "--headless", cwd=empty)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1
    assert "--link: Ableton Link is not installed: pip install 'rhycap_live[link]'" in (
        result.stderr
    )
