"""`rhycap-live replay` from the command line: damaged files, determinism, every valid file."""

from __future__ import annotations

from pathlib import Path

import mido
import pytest
from smf_corpus import FEATURES, Built, whole_song
from test_cli_play import read_lines, run_cli

from rhycap_live.formats.smf import load_midi

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A short drum session written with mido: kick, snare, a crash, the hi-hat pedal."""
    path = tmp_path_factory.mktemp("session") / "session.mid"
    midi = mido.MidiFile(ticks_per_beat=480)
    track = mido.MidiTrack([mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(110))])
    for beat in range(16):
        note = (36, 38, 49, 38)[beat % 4]
        track.append(
            mido.Message("note_on", channel=9, note=note, velocity=90, time=0 if beat == 0 else 470)
        )
        track.append(mido.Message("note_off", channel=9, note=note, velocity=0, time=10))
        track.append(mido.Message("control_change", channel=9, control=4, value=beat * 8, time=0))
    midi.tracks.append(track)
    midi.save(path)
    return path


def test_replay_is_deterministic(session: Path, tmp_path: Path) -> None:
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    for trace in (a, b):
        result = run_cli("replay", session, "--headless", "--trace", trace)
        assert result.returncode == 0, result.stderr
    assert a.read_bytes() == b.read_bytes()
    lines = read_lines(a)
    assert sum(1 for line in lines if line["type"] == "hit") == 16
    assert lines[0]["mapping"]["name"] == "General MIDI drums"


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"", "not a readable Standard MIDI File"),
        (
            b"MThd\x00\x00\x00\x06\x00\x00\x00\x01\x01\xe0MTrk\x00\x00\x00\x20\x00\x90",
            "not a readable",
        ),
        (b"RIFF....WAVEfmt ", "not a readable"),
        (bytes(range(256)) * 4, "not a readable"),
    ],
)
def test_damaged_files_are_one_line_exit_2(tmp_path: Path, content: bytes, expected: str) -> None:
    bad = tmp_path / "bad.mid"
    bad.write_bytes(content)
    result = run_cli("replay", bad, "--headless")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert lines[0].startswith(f"rhycap-live: error: {bad}: ") and expected in lines[0]


def test_a_truncated_recording_is_reported(session: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mid"
    cut.write_bytes(session.read_bytes()[:60])
    result = run_cli("replay", cut, "--headless")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert "ends mid-chunk after 60 bytes (cut off" in result.stderr


def test_missing_file_and_bad_mapping(session: Path, tmp_path: Path) -> None:
    assert run_cli("replay", tmp_path / "none.mid").returncode == 2
    bad_map = tmp_path / "map.toml"
    bad_map.write_text("[notes]\n36 = 'jump'\n")
    result = run_cli("replay", session, "--mapping", bad_map, "--headless")
    assert result.returncode == 2 and "[notes].36" in result.stderr


def test_the_stage_goal_keys_fall_on_the_files_beats(session: Path, tmp_path: Path) -> None:
    """The courtyard's butterfly flies on at beats 16 and 32: at 110 BPM, 8.73 s and 17.45 s
    of the file (the session is 16 beats long; --seconds lets the run reach beat 32)."""
    trace = tmp_path / "court.jsonl"
    stage = Path(__file__).resolve().parents[2] / "plays" / "stages" / "courtyard.toml"
    result = run_cli("replay", session, "--headless", "--stage", stage, "--seconds", "18",
                     "--trace", trace)  # fmt: skip
    assert result.returncode == 0, result.stderr
    plans = [line for line in read_lines(trace) if line["type"] == "plan"]
    times = [p["t"] for p in plans]
    beat = 60.0 / 110.0
    assert times[0] == 0.0
    assert any(abs(t - 16 * beat) < 1e-4 for t in times), times
    assert any(abs(t - 32 * beat) < 1e-4 for t in times), times
    keyed = [p for p in plans if abs(p["t"] - 16 * beat) < 1e-4]
    assert keyed[0]["goal"] == [3.5, 4.2]


# -- every valid file replays (the corpus of tests/smf_corpus.py) --------------------------

#: Frames per second of the corpus replays: the hits are fed before each frame, whatever
#: the rate, and few frames keep the runs quick.
CORPUS_FPS = "4"


def _replayed(built: Built, tmp_path: Path) -> tuple[str, list[dict]]:
    trace = tmp_path / "t.jsonl"
    result = run_cli("replay", built.path, "--headless", "--trace", trace, "--fps", CORPUS_FPS)
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    hits = [line for line in read_lines(trace) if line["type"] == "hit"]
    assert [h["t"] for h in hits] == pytest.approx(built.note_ons, abs=1e-6)  # one each
    assert f"{len(built.note_ons)} hits" in result.stdout
    return result.stdout, read_lines(trace)


@pytest.mark.parametrize("name", sorted(FEATURES))
def test_every_valid_file_replays_with_a_hit_line_per_note_on(name: str, tmp_path: Path) -> None:
    _replayed(FEATURES[name](tmp_path / f"{name}.mid"), tmp_path)


def test_a_whole_song_replays_on_its_tempo_map_and_its_taps_are_hits(tmp_path: Path) -> None:
    """pretty-midi's ``example.mid`` crashed replay: type 0, 420 tempo changes and a cowbell
    (a tap in the General MIDI mapping) on channel 10. Its taps are hits that do not move
    the file's grid (said once); its hi-hat pedal still sets the timing."""
    built = whole_song(tmp_path / "song.mid")
    stdout, lines = _replayed(built, tmp_path)
    assert stdout.count("tap tempo ignored: the file's tempo map sets the grid") == 1
    hits = [line for line in lines if line["type"] == "hit"]
    assert sum(h["command"] == "tap" for h in hits) == 120  # a cowbell on every beat
    assert {h["channel"] for h in hits} == set(range(1, 17))
    tempos = {round(bpm, 6) for _, bpm in load_midi(built.path).tempos}
    actions = [line for line in lines if line["type"] == "action" and line["source"] == "midi"]
    assert actions and all(round(a["tempo_bpm"], 6) in tempos for a in actions)
    assert len({a["timing"] for a in actions}) > 10  # CC4 moved it


def test_with_tempo_the_songs_taps_move_a_free_grid(tmp_path: Path) -> None:
    """``--tempo`` replaces the file's map by a free grid, which the taps move (as live
    without a clock): the cowbell on every beat of a 100-140 BPM song leaves 90 behind."""
    built = whole_song(tmp_path / "song.mid", seconds=20.0)
    trace = tmp_path / "t.jsonl"
    result = run_cli("replay", built.path, "--headless", "--trace", trace, "--fps", CORPUS_FPS,
                     "--tempo", "90")  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "ignored" not in result.stdout
    actions = [line for line in read_lines(trace) if line["type"] == "action"]
    tempos = [a["tempo_bpm"] for a in actions]
    assert tempos[0] == 90.0 and all(100.0 <= bpm <= 141.0 for bpm in tempos[-10:])


def test_accents_change_the_poses_not_the_actions_and_stay_deterministic(
    session: Path, tmp_path: Path
) -> None:
    traces = {}
    for name, level in (("full", "1"), ("again", "1"), ("off", "0")):
        traces[name] = tmp_path / f"{name}.jsonl"
        result = run_cli(
            "replay", session, "--headless", "--accent", level, "--trace", traces[name]
        )
        assert result.returncode == 0, result.stderr
    assert traces["full"].read_bytes() == traces["again"].read_bytes()
    full, off = read_lines(traces["full"]), read_lines(traces["off"])
    assert [x for x in full if x["type"] == "action"] == [x for x in off if x["type"] == "action"]
    frames_full = [x["joints"] for x in full if x["type"] == "frame"]
    frames_off = [x["joints"] for x in off if x["type"] == "frame"]
    assert len(frames_full) == len(frames_off)
    differ = sum(a != b for a, b in zip(frames_full, frames_off, strict=True))
    assert differ >= 16 * 4  # each of the 16 hits marks the next few frames (a sixteenth)
    ankles = (11, 14)
    for a, b in zip(frames_full, frames_off, strict=True):
        assert [[d[j] for j in ankles] for d in a] == [[d[j] for j in ankles] for d in b]


@pytest.mark.parametrize("level", ["1.5", "-0.1", "loud"])
def test_a_bad_accent_level_is_one_line_exit_2(session: Path, level: str) -> None:
    result = run_cli("replay", session, "--headless", "--accent", level)
    assert result.returncode == 2
    assert "--accent" in result.stderr and "Traceback" not in result.stderr
