"""`rhycap-live score`: the measures of a real run of a bundled play, and of a Groove session."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from test_cli_play import SNEAKING, run_cli

from rhycap_live.core.rhythm import sixteenth_seconds
from rhycap_live.formats.play import load_play
from rhycap_live.formats.trace_reader import read_run
from rhycap_live.scoring import header_plays, run_settings

pytestmark = pytest.mark.integration

GROOVE = Path(__file__).resolve().parents[3] / "shared" / "data" / "groove"


def _clamped(stdout: str) -> int:
    found = re.search(r"note: (\d+) frames had a limb target out of reach", stdout)
    return int(found.group(1)) if found else 0


def test_score_a_bundled_play(tmp_path: Path) -> None:
    trace, out = tmp_path / "sneak.jsonl", tmp_path / "score.json"
    played = run_cli("play", SNEAKING, "--headless", "--trace", trace)
    assert played.returncode == 0, played.stderr
    result = run_cli("score", trace, "--json", out)
    assert result.returncode == 0, result.stderr
    assert "beat alignment" in result.stdout and "foot skating" in result.stdout
    score = json.loads(out.read_text())
    play = load_play(SNEAKING)
    # the music: every column where a beat track strikes (tracks together are one beat)
    columns = {hit.column for hits in play.beats.values() for hit in hits}
    assert score["music"] == "plays" and score["music_beats"] == len(columns)
    # the run reported its clamped frames; the trace keeps them
    assert score["clamped_frames"] == _clamped(played.stdout)
    assert score["frames"] == len([1 for line in trace.read_text().splitlines()
                                   if '"type":"frame"' in line])  # fmt: skip
    # the dance is on the music more than motion beats at random would be
    assert score["beat_alignment_chance"] < score["beat_alignment"] <= 1.0
    assert 0 < score["actions_on_grid"] <= score["actions"]
    assert score["foot_skate_mean_mps"] >= 0.0 and 0.0 < score["planted_share"] < 1.0


def test_a_tempo_override_is_read_from_the_actions(tmp_path: Path) -> None:
    trace = tmp_path / "fast.jsonl"
    played = run_cli("play", SNEAKING, "--headless", "--tempo", "120", "--seconds", "3",
                     "--trace", trace)  # fmt: skip
    assert played.returncode == 0, played.stderr
    run = read_run(trace)
    plays = header_plays(run)
    assert run_settings(run, plays).tempo_bpm == 120.0
    result = run_cli("score", trace)
    assert result.returncode == 0, result.stderr
    step = sixteenth_seconds(120.0)
    columns = {h.column for hits in plays[0].beats.values() for h in hits if h.column * step <= 3}
    assert f"music: the plays' beat tracks, {len(columns)} beats" in result.stdout


def test_score_refuses_what_is_not_a_trace(tmp_path: Path) -> None:
    bad = tmp_path / "x.jsonl"
    header = '{"type":"header","format":"rhycap-trace","fps":60,"joints":["a"],"dancers":[{}]}'
    bad.write_text(header + '\n{"type":"frame","t":0,"joints":[[[0,0]]]}\n')
    result = run_cli("score", bad)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip() == (
        f"rhycap-live: error: {bad}: line 2: a frame's joints must be (1, 1, 3), got (1, 1, 2)"
    )
    missing = run_cli("score", tmp_path / "none.jsonl")
    assert missing.returncode == 2 and "no such file" in missing.stderr


def test_score_a_groove_session(tmp_path: Path) -> None:
    sessions = sorted(GROOVE.glob("*/*/*.mid")) if GROOVE.exists() else []
    if not sessions:
        pytest.skip(f"the Groove MIDI excerpt is not beside the checkout ({GROOVE})")
    trace, out = tmp_path / "groove.jsonl", tmp_path / "score.json"
    played = run_cli("replay", sessions[0], "--headless", "--seconds", "12", "--trace", trace)
    assert played.returncode == 0, played.stderr
    result = run_cli("score", trace, "--json", out)
    assert result.returncode == 0, result.stderr
    score = json.loads(out.read_text())
    mapped = [h for h in read_run(trace).hits if h.command is not None]
    assert score["music"] == "hits"
    assert score["music_beats"] == len({round(h.t, 6) for h in mapped})
    assert score["beat_alignment_chance"] < score["beat_alignment"] <= 1.0
    assert score["clamped_frames"] == _clamped(played.stdout)
