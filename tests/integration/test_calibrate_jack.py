"""`rhycap-live calibrate` and the offsets it writes, over real virtual MIDI ports (a JACK
server with the dummy driver): a test rig plays the pad against the calibration's schedule
with known offsets and jitter and the report must find them; `live --settings` then moves
every hit by the file's MIDI offset (and a route's own, for a slow kit).

HOME and XDG_CONFIG_HOME point into tmp_path: nothing here reads or writes the real
home's config."""

from __future__ import annotations

import itertools
import json
import re
import shutil
import subprocess
import sys
import time
import wave
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from conftest import _missing
from jack_sender import open_sender

from rhycap_live.core.calibration import Phase, schedule
from rhycap_live.formats.settings import load_settings

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]
BPM, BEATS, COUNT_IN = 120.0, 16, 2
#: The rig's offsets against the flashes and the clicks (mean, sd), seconds.
FLASH, CLICK = (0.030, 0.005), (0.012, 0.003)
#: How far the means found may be from those played, and the spreads, seconds: a JACK
#: period (64 frames at 48 kHz, 1.3 ms) from the rig's port to the show's, and the stamps.
MEAN_TOLERANCE, SD_TOLERANCE = 0.003, 0.002


def home_env(jack: dict[str, str], tmp_path: Path) -> dict[str, str]:
    home = tmp_path / "home"
    home.mkdir(exist_ok=True)
    return {**jack, "HOME": str(home), "XDG_CONFIG_HOME": str(home / ".config")}


def sleep_until(monotonic: float) -> None:
    """Sleep, then spin the last 2 ms (a sleep on a busy machine wakes late)."""
    while (left := monotonic - time.monotonic()) > 0.002:
        time.sleep(left - 0.002)
    while time.monotonic() < monotonic:
        pass


def start_calibrate(
    env: dict[str, str], *args: str, prefix: Sequence[str] = ()
) -> tuple[subprocess.Popen[str], float, str]:
    """``calibrate ARGS`` on the virtual port rhy-pad: the process, its clock's origin
    (monotonic seconds) and what it said up to it."""
    show = subprocess.Popen(
        [*prefix, sys.executable, "-m", "rhycap_live", "calibrate", "--midi-api", "jack",
         "--virtual", "rhy-pad", *args],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert show.stdout is not None
    said = ""
    while "origin is monotonic" not in said:
        line = show.stdout.readline()
        assert line, said + (show.stderr.read() if show.stderr else "")
        said += line
    found = re.search(r"origin is monotonic ([0-9.]+) s", said)
    assert found, said
    return show, float(found.group(1)), said


def play_along(
    origin: float,
    phases: Sequence[Phase],
    offsets: dict[str, tuple[float, float]],
    extra: Sequence[float] = (),
) -> dict[str, list[float]]:
    """Hit the pad on every beat of ``phases`` at its phase's (mean, sd) offset, seeded, and
    at the ``extra`` times; returns each counted hit's offset as it was sent."""
    out = open_sender("rhy-pad")
    rng = np.random.default_rng(11)
    sends: list[tuple[float, str | None, float]] = []  # (when, phase counted, its beat)
    for phase in phases:
        mean, sd = offsets[phase.kind]
        for k, beat in enumerate(phase.times):
            counted = phase.kind if k >= phase.count_in else None
            sends.append((beat + float(mean + sd * rng.standard_normal()), counted, beat))
    sends += [(t, None, 0.0) for t in extra]
    # what was played: each note's offset as sent (a busy machine may wake the rig late)
    played: dict[str, list[float]] = {p.kind: [] for p in phases}
    for at, counted, beat in sorted(sends):
        sleep_until(origin + at)
        out.send_message([0x99, 38, 100])
        if counted is not None:
            played[counted].append(time.monotonic() - origin - beat)
    out.close_port()
    return played


def test_calibrate_finds_the_offsets_played_and_writes_them(
    jack: dict[str, str], tmp_path: Path
) -> None:
    env = home_env(jack, tmp_path)
    wav = tmp_path / "clicks.wav"
    show, origin, first = start_calibrate(
        env, "--headless", "--tempo", str(BPM), "--beats", str(BEATS),
        "--count-in", str(COUNT_IN), "--click-wav", str(wav),
    )  # fmt: skip
    flashes, clicks = schedule(BPM, BEATS, COUNT_IN)
    outlier = clicks.counted[5] + 0.4 * clicks.period_s  # well off any click: ignored
    played = play_along(origin, (flashes, clicks), {"flash": FLASH, "click": CLICK}, [outlier])
    stdout, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    report = first + stdout
    print(report)

    def line(kind: str) -> tuple[float, float, int, int, int]:
        got = re.search(rf"{kind}: mean ([-+0-9.]+) ms, spread \(sd\) ([0-9.]+) ms, (\d+) of "
                        rf"(\d+) beats hit, (\d+) hits ignored", report)  # fmt: skip
        assert got, report
        mean, sd, count, beats, ignored = got.groups()
        return float(mean) / 1000, float(sd) / 1000, int(count), int(beats), int(ignored)

    for kind, name, ignored in (("flash", "flashes", 0), ("click", "clicks", 1)):
        mean, sd, count, beats, dropped = line(name)
        print(f"{name} played: mean {1000 * np.mean(played[kind]):+.1f} ms, sd "
              f"{1000 * np.std(played[kind], ddof=1):.1f} ms; found {1000 * mean:+.1f}, "
              f"{1000 * sd:.1f}")  # fmt: skip
        assert (count, beats, dropped) == (BEATS, BEATS, ignored)
        assert mean == pytest.approx(np.mean(played[kind]), abs=MEAN_TOLERANCE)
        assert sd == pytest.approx(np.std(played[kind], ddof=1), abs=SD_TOLERANCE)
    settings = load_settings(tmp_path / "home" / ".config" / "rhycap-live" / "settings.toml", True)
    assert settings.av_offset_ms == pytest.approx(1000 * line("flashes")[0], abs=0.06)
    assert settings.audio_offset_ms == pytest.approx(1000 * line("clicks")[0], abs=0.06)
    assert settings.midi_offset_ms is None
    # the WAV sounds each click on its beat, from the clock's origin
    with wave.open(str(wav), "rb") as w:
        rate = w.getframerate()
        samples = np.frombuffer(w.readframes(w.getnframes()), "<i2").astype(float)
    loud = np.flatnonzero(np.abs(samples) > 1000)
    onsets = loud[np.concatenate(([True], np.diff(loud) > rate // 10))] / rate
    assert onsets == pytest.approx(list(clicks.times), abs=1e-3)


SLOW_KIT = """
[notes]
38 = "gesture 1"
[[route]]
port = "rhy-slow"
midi_offset_ms = 70
"""


def test_live_with_settings_moves_each_hit_by_its_ports_offset(
    jack: dict[str, str], tmp_path: Path
) -> None:
    env = home_env(jack, tmp_path)
    settings = tmp_path / "settings.toml"
    settings.write_text("# a kit 40 ms late\nmidi_offset_ms = 40\n")
    mapping = tmp_path / "kits.toml"
    mapping.write_text(SLOW_KIT)
    trace = tmp_path / "live.jsonl"
    show = subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "live", "--headless", "--midi-api", "jack",
         "--virtual", "rhy-fast", "--virtual", "rhy-slow", "--mapping", str(mapping),
         "--settings", str(settings), "--seconds", "5", "--trace", str(trace)],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    fast, slow = open_sender("rhy-fast", client="rhy-fast-pad"), open_sender("rhy-slow")
    for _ in range(6):
        fast.send_message([0x99, 38, 100])
        slow.send_message([0x99, 38, 100])  # the same instant: 70 - 40 ms apart once moved
        time.sleep(0.3)
    fast.close_port()
    slow.close_port()
    _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    lines = [json.loads(x) for x in trace.read_text().splitlines()]
    assert lines[0]["midi_offset_ms"] == 40.0
    hits = [x for x in lines if x["type"] == "hit"]
    by_port = {p: [h["t"] for h in hits if p in h["port"]] for p in ("rhy-fast", "rhy-slow")}
    assert len(by_port["rhy-fast"]) == len(by_port["rhy-slow"]) == 6
    apart = [a - b for a, b in zip(by_port["rhy-fast"], by_port["rhy-slow"], strict=True)]
    print("fast - slow, ms:", [round(1000 * d, 2) for d in apart])
    # each port stamps a message within a poll (2 ms) of its arrival, on a busy machine later
    assert np.median(apart) == pytest.approx(0.030, abs=0.003)
    assert apart == pytest.approx([0.030] * 6, abs=0.008)
    gaps = [b - a for a, b in itertools.pairwise(by_port["rhy-fast"])]
    assert gaps == pytest.approx([0.3] * 5, abs=0.02)


def test_calibrate_in_a_window_on_xvfb(jack: dict[str, str], tmp_path: Path) -> None:
    """The window's way (flashes drawn on a real X server by llvmpipe): the report and the
    file as headless; ``--settings`` names the file, made where it was not."""
    if shutil.which("xvfb-run") is None or shutil.which("Xvfb") is None:
        _missing("no Xvfb: install it with `apt-get install xvfb xauth` (make test does)")
    xvfb = ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24"]
    settings = tmp_path / "made" / "settings.toml"
    show, origin, _ = start_calibrate(
        home_env(jack, tmp_path), "--only", "flash", "--tempo", "200", "--beats", "8",
        "--count-in", "1", "--settings", str(settings), "--size", "320x180", prefix=xvfb,
    )  # fmt: skip
    (flashes,) = schedule(200.0, 8, 1, ("flash",))
    played = play_along(origin, (flashes,), {"flash": FLASH})
    stdout, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    assert "clicks:" not in stdout
    written = load_settings(settings, True)
    assert written.av_offset_ms == pytest.approx(1000 * np.mean(played["flash"]), abs=3.0)
    assert written.audio_offset_ms is None
