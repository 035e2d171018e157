"""The calibration's numbers (``core.calibration``) and what it writes (``live.calibrate``):
the schedule, the hits scored against it, and the settings file."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rhycap_live.core.calibration import GAP_BEATS, end_of, schedule, score
from rhycap_live.formats.settings import Settings, load_settings
from rhycap_live.live.calibrate import conclude


def test_flashes_then_clicks_each_after_a_gap() -> None:
    flash, click = schedule(120.0, 8, 2)
    assert (flash.kind, click.kind) == ("flash", "click")
    assert flash.times[0] == pytest.approx(GAP_BEATS * 0.5)
    assert len(flash.times) == 10 and flash.counted == flash.times[2:]
    assert click.times[0] == pytest.approx(flash.times[-1] + (1 + GAP_BEATS) * 0.5)
    assert end_of((flash, click)) == pytest.approx(click.times[-1] + 0.25)


@given(
    st.lists(st.floats(-0.12, 0.12), min_size=8, max_size=8),
    st.floats(60.0, 200.0),
)
def test_each_hit_counts_against_its_beat_within_a_quarter_beat(
    offsets: list[float], bpm: float
) -> None:
    (phase,) = schedule(bpm, 8, 1, ("flash",))
    quarter = phase.period_s / 4
    hits = [t + o for t, o in zip(phase.counted, offsets, strict=True)]
    result = score(phase, hits)
    kept = [o for o in offsets if abs(o) <= quarter]
    assert result.offsets_s == pytest.approx(kept)
    assert result.ignored == len(offsets) - len(kept) and result.beats == 8


def test_a_second_hit_on_a_beat_is_ignored_and_the_nearer_one_counts() -> None:
    (phase,) = schedule(100.0, 4, 0, ("click",))
    beats = phase.counted
    hits = [beats[0] + 0.03, beats[0] + 0.01, beats[1] - 0.02, beats[3] + 0.02, 0.0, 99.0]
    result = score(phase, hits)
    assert result.offsets_s == pytest.approx((0.01, -0.02, 0.02))
    assert result.ignored == 1  # 0.0 and 99.0 are outside the phase: not its hits
    assert result.mean_s == pytest.approx(0.01 / 3)
    assert result.sd_s == pytest.approx(0.02081666, rel=1e-6)


def test_the_means_are_written_and_a_phase_short_of_hits_is_not(tmp_path: Path) -> None:
    flash, click = schedule(120.0, 8, 0)
    hits = [t + 0.030 for t in flash.counted] + [click.counted[0] + 0.01]
    path = tmp_path / "settings.toml"
    outcome = conclude((flash, click), hits, Settings(midi_offset_ms=5.0), path)
    assert load_settings(path, True) == Settings(av_offset_ms=30.0, midi_offset_ms=5.0)
    assert outcome.lines[0].startswith("flashes: mean +30.0 ms, spread (sd) 0.0 ms, 8 of 8")
    assert "audio_offset_ms: not written (1 hits; 4 needed)" in outcome.lines
    assert outcome.lines[-1] == f"settings: {path}: av_offset_ms = 30.0, midi_offset_ms = 5.0"
    assert path.read_text().startswith("# written by rhycap-live calibrate on ")


def test_nothing_is_written_without_hits_or_when_asked_not_to(tmp_path: Path) -> None:
    phases = schedule(120.0, 8, 0)
    path = tmp_path / "settings.toml"
    assert conclude(phases, [], Settings(), path).lines[-1] == "settings: unchanged"
    hits = [t + 0.02 for t in phases[0].counted]
    assert conclude(phases, hits, Settings(), None).lines[-1] == "settings: nothing written"
    assert not path.exists()


def test_a_file_that_cannot_be_written_is_said_and_the_means_are_still_reported(
    tmp_path: Path,
) -> None:
    phases = schedule(120.0, 8, 0)
    hits = [t + 0.02 for t in phases[0].counted]
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    outcome = conclude(phases, hits, Settings(), blocker / "settings.toml")
    assert outcome.settings is None and outcome.lines[0].startswith("flashes: mean +20.0 ms")
    assert outcome.write_error is not None
    assert outcome.lines[-1].startswith(f"settings: cannot write {blocker / 'settings.toml'}: ")
