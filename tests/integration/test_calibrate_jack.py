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
import subprocess
import sys
import time
import wave
from pathlib import Path

import numpy as np
import pytest
from jack_sender import open_sender

from rhycap_live.core.calibration import schedule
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


def test_calibrate_finds_the_offsets_played_and_writes_them(
    jack: dict[str, str], tmp_path: Path
) -> None:
    env = home_env(jack, tmp_path)
    wav = tmp_path / "clicks.wav"
    show = subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "calibrate", "--headless", "--midi-api", "jack",
         "--virtual", "rhy-pad", "--tempo", str(BPM), "--beats", str(BEATS),
         "--count-in", str(COUNT_IN), "--click-wav", str(wav)],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert show.stdout is not None
    first = show.stdout.readline()
    found = re.search(r"origin is monotonic ([0-9.]+) s", first)
    assert found, first + show.stderr.read() if show.stderr else first
    origin = float(found.group(1))
    out = open_sender("rhy-pad")
    rng = np.random.default_rng(11)
    flashes, clicks = schedule(BPM, BEATS, COUNT_IN)
    sends: list[tuple[float, str | None, float]] = []  # (when, phase counted, its beat)
    for phase, (mean, sd) in ((flashes, FLASH), (clicks, CLICK)):
        for k, beat in enumerate(phase.times):
            counted = phase.kind if k >= COUNT_IN else None
            sends.append((beat + float(mean + sd * rng.standard_normal()), counted, beat))
    outlier = clicks.counted[5] + 0.4 * clicks.period_s  # well off any click: ignored
    sends.append((outlier, None, 0.0))
    # what was played: each note's offset as sent (a busy machine may wake the rig late)
    played: dict[str, list[float]] = {"flash": [], "click": []}
    for at, counted, beat in sorted(sends):
        sleep_until(origin + at)
        out.send_message([0x99, 38, 100])
        if counted is not None:
            played[counted].append(time.monotonic() - origin - beat)
    out.close_port()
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
