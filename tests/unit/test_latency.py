"""Latency offsets: the settings file, a mapping route's ``midi_offset_ms``, hits moved
earlier before the conductor (``core.latency``), and frames made ahead of the wall clock
for a display (``run.clock.AheadClock``). The live runs here use a fake port and a clock
stepped by hand (test_run_live.py's); the real ports are in test_calibrate_jack.py."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from manual_time import ManualTime
from test_run_live import SENDS, live_run

from rhycap_live.app import RunOptions, Show, replay
from rhycap_live.core.conductor import HitRecord
from rhycap_live.core.director import Frame
from rhycap_live.core.events import MidiEvent
from rhycap_live.core.latency import InputLatency
from rhycap_live.formats.errors import MappingError
from rhycap_live.formats.mapping import default_mapping, parse_mapping
from rhycap_live.formats.settings import (
    Settings,
    SettingsError,
    default_path,
    load_settings,
    offsets_of,
    write_settings,
)
from rhycap_live.formats.smf import load_midi
from rhycap_live.run.clock import AheadClock, WallClock

# ---------------------------------------------------------------- the settings file


def test_the_default_file_is_under_xdg_config_home_else_home() -> None:
    xdg = {"XDG_CONFIG_HOME": "/x/conf", "HOME": "/home/d"}
    assert default_path(xdg) == Path("/x/conf/rhycap-live/settings.toml")
    assert default_path({"HOME": "/home/d"}) == Path("/home/d/.config/rhycap-live/settings.toml")
    relative = {"XDG_CONFIG_HOME": "conf", "HOME": "/home/d"}  # ignored, as the spec says
    assert default_path(relative) == Path("/home/d/.config/rhycap-live/settings.toml")


def test_settings_round_trip_and_a_missing_default_file_is_empty(tmp_path: Path) -> None:
    path = tmp_path / "deep" / "settings.toml"
    assert load_settings(path, required=False) == Settings()
    write_settings(path, Settings(av_offset_ms=31.46, midi_offset_ms=4.0), ["calibrated"])
    text = path.read_text()
    assert text.startswith("# calibrated\n") and "audio_offset_ms" not in text
    assert load_settings(path, required=True) == Settings(31.5, None, 4.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("# x\nav_offset_ms = 'late'\n", "settings.toml: line 2: av_offset_ms must be a number"),
        ("midi_offset_ms = -3\n", "line 1: midi_offset_ms must be in 0..500 ms, found -3"),
        ("av_offset_ms = 900\n", "line 1: av_offset_ms must be in -500..500 ms, found 900"),
        ("\n\nav_ofset_ms = 3\n", "line 3: unknown key 'av_ofset_ms' (allowed: av_offset_ms"),
        ("av_offset_ms = = 3\n", "line 1 column 16: TOML syntax error"),
    ],
)
def test_a_bad_settings_file_names_the_file_the_line_and_what_is_wrong(
    tmp_path: Path, text: str, message: str
) -> None:
    path = tmp_path / "settings.toml"
    path.write_text(text)
    with pytest.raises(SettingsError) as err:
        load_settings(path, required=False)
    assert message in str(err.value) and str(err.value).startswith(str(path))


def test_a_settings_file_named_on_the_command_line_must_exist(tmp_path: Path) -> None:
    with pytest.raises(SettingsError, match="no such file"):
        load_settings(tmp_path / "nope.toml", required=True)


def test_the_command_line_wins_and_the_default_file_is_read_only_where_it_counts(
    tmp_path: Path,
) -> None:
    env = {"XDG_CONFIG_HOME": str(tmp_path)}
    write_settings(default_path(env), Settings(30.0, 12.0, 8.0), [])
    live = offsets_of(None, True, True, None, None, None, env)
    assert (live.av_s, live.audio_s, live.midi_s) == pytest.approx((0.030, 0.012, 0.008))
    given = offsets_of(None, True, True, 5.0, None, 0.0, env)
    assert (given.av_s, given.audio_s, given.midi_s) == pytest.approx((0.005, 0.012, 0.0))
    window_replay = offsets_of(None, True, False, None, None, None, env)
    assert window_replay.av_s == pytest.approx(0.030) and window_replay.midi_s == 0.0
    headless = offsets_of(None, False, False, None, None, None, env)
    assert (headless.av_s, headless.audio_s, headless.midi_s) == (0.0, None, 0.0)
    other = tmp_path / "other.toml"
    write_settings(other, Settings(midi_offset_ms=20.0), [])
    assert offsets_of(other, False, False, None, None, None, env).midi_s == pytest.approx(0.02)


# ---------------------------------------------------------------- a port's latency

ROUTED = """
[notes]
36 = "step"
[[route]]
port = "slow"
midi_offset_ms = 40
[[route]]
port = "slow"
channel = 2
midi_offset_ms = 0
"""


def note(t: float, port: str, channel: int = 10) -> MidiEvent:
    return MidiEvent(t, port, "note_on", channel, 36, 100)


def test_a_route_gives_its_port_its_own_latency_in_place_of_the_runs() -> None:
    latency = InputLatency(0.010, parse_mapping(ROUTED, "m.toml"))
    assert latency.of(note(1.0, "fast kit")) == 0.010
    assert latency.of(note(1.0, "SLOW kit")) == pytest.approx(0.040)
    assert latency.of(note(1.0, "slow kit", channel=2)) == 0.0  # the most specific route
    got = latency.shift([note(1.0, "fast"), note(1.02, "slow"), note(0.02, "slow")])
    assert [(round(e.t, 6), e.port) for e in got] == [(0.0, "slow"), (0.98, "slow"), (0.99, "fast")]
    assert InputLatency().shift([note(1.0, "x")]) == [note(1.0, "x")]


@pytest.mark.parametrize(
    ("value", "reason"),
    [("-1", "must be in 0..500 ms"), ("'x'", "must be a number of milliseconds, found a string")],
)
def test_a_bad_route_latency_is_named(value: str, reason: str) -> None:
    text = f'[notes]\n36 = "step"\n[[route]]\nport = "kit"\nmidi_offset_ms = {value}\n'
    with pytest.raises(MappingError, match=rf"\[\[route\]\] 1.midi_offset_ms: {reason}"):
        parse_mapping(text, "m.toml")


def lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_hits_count_earlier_by_the_midi_offset_and_the_recording_replays_to_the_show(
    tmp_path: Path,
) -> None:
    trace, record = tmp_path / "live.jsonl", tmp_path / "show.mid"
    options = RunOptions(seconds=4.0, trace=trace, midi_offset_s=0.030)
    live_run(options, record)
    hits = [line for line in lines(trace) if line["type"] == "hit"]
    sent = [t for t, raw in SENDS if raw[0] == 0x99]
    assert [h["t"] for h in hits] == pytest.approx([t - 0.030 for t in sent])
    assert lines(trace)[0]["midi_offset_ms"] == 30.0
    recording = load_midi(record)  # the arrival stamps
    notes = [e.t for e in recording.events if e.type == "note_on"]
    assert notes == pytest.approx(sent, abs=2e-3)
    replayed = tmp_path / "replay.jsonl"
    replay(recording, default_mapping(), RunOptions(seconds=4.0, trace=replayed,
                                                    midi_offset_s=0.030))  # fmt: skip

    def shown(path: Path) -> list[tuple[object, ...]]:
        return [(a["type"], a.get("note"), a.get("code"), round(a.get("t", a.get("t_start")), 3))
                for a in lines(path) if a["type"] in ("hit", "action")]  # fmt: skip

    assert shown(trace) == shown(replayed)


# ---------------------------------------------------------------- frames made ahead


@dataclass
class FakeDisplay:
    """A display that notes the wall time (``clock``, under the run's) of each frame."""

    clock: WallClock
    seen: list[tuple[float, float]] = field(default_factory=list)
    drawn: list[float] = field(default_factory=list)

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        self.seen.append((frame.t, self.clock.now()))

    def close(self, failed: bool) -> None:
        pass

    def pump(self) -> bool:
        return True

    def present(self, now: float) -> bool:
        self.drawn.append(now)
        return True


def test_the_ahead_clock_runs_ahead_of_the_one_under_it() -> None:
    time = ManualTime()
    wall = WallClock(time, time.sleep)
    ahead = AheadClock(wall, 0.05)
    ahead.start()
    assert ahead.now() == pytest.approx(0.05) and wall.now() == 0.0
    ahead.wait(0.30)
    assert wall.now() == pytest.approx(0.25, abs=2e-4)


@pytest.mark.parametrize("ahead", [0.05, -0.02])
def test_a_display_gets_each_frame_its_offset_early_and_hits_keep_their_stamps(
    tmp_path: Path, ahead: float
) -> None:
    displays: list[FakeDisplay] = []

    def view(show: Show) -> FakeDisplay:
        assert show.clock is not None
        displays.append(FakeDisplay(show.clock))  # type: ignore[arg-type]
        return displays[-1]

    trace = tmp_path / "live.jsonl"
    live_run(RunOptions(seconds=3.0, trace=trace, av_offset_s=ahead), view=view)
    seen = displays[0].seen
    late = [wall - t for t, wall in seen if t - ahead > 0.0]  # made before the show began
    assert max(late) <= -ahead + 2e-3 and min(late) >= -ahead - 1e-9
    hits = [line["t"] for line in lines(trace) if line["type"] == "hit"]
    sent = [t for t, raw in SENDS if raw[0] == 0x99 and t <= 3.0]
    assert hits == pytest.approx(sent)


def test_the_documented_settings_file_loads(tmp_path: Path) -> None:
    doc = (Path(__file__).resolve().parents[2] / "docs" / "calibrate.md").read_text()
    example = doc.split("```toml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "settings.toml"
    path.write_text(example)
    assert load_settings(path, required=True) == Settings(31.7, 12.9, 0.0)
