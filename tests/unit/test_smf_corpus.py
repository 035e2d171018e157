"""The SMF reader on a corpus of valid files (``tests/smf_corpus.py``): every note-on with a
velocity above 0 becomes one event at the second the standard says, whatever the format,
time division, running status, meta events and silence around it."""

from __future__ import annotations

import struct
from pathlib import Path

import mido
import pytest
import smf_corpus
from smf_corpus import FEATURES, TPB, Built

from rhycap_live.formats.errors import MidiFileError
from rhycap_live.formats.smf import load_midi

CASES = {**FEATURES, "whole_song": smf_corpus.whole_song}
#: The files mido can play itself (formats 0 and 1 in metrical time, no alien chunks, no
#: SysEx escapes).
MIDO_PLAYS = sorted(
    set(CASES) - {"format_2", "alien_chunks", "sysex_escapes"} - {n for n in CASES if "smpte" in n}
)


@pytest.fixture(params=sorted(CASES))
def built(request: pytest.FixtureRequest, tmp_path: Path) -> Built:
    return CASES[request.param](tmp_path / f"{request.param}.mid")


def test_every_note_on_is_one_event_at_its_second(built: Built) -> None:
    recording = load_midi(built.path)
    times = [e.t for e in recording.events if e.type == "note_on"]
    assert len(times) == len(built.note_ons)
    assert times == pytest.approx(built.note_ons, abs=1e-9)
    assert all(e.velocity > 0 for e in recording.events if e.type == "note_on")
    assert recording.length == pytest.approx(built.length, abs=1e-9)
    assert recording.tempos[0][0] == 0.0
    assert all(a[0] < b[0] for a, b in zip(recording.tempos, recording.tempos[1:], strict=False))


@pytest.mark.parametrize("name", MIDO_PLAYS)
def test_the_reader_agrees_with_midos_own_playback(name: str, tmp_path: Path) -> None:
    """mido plays formats 0 and 1 of metrical time itself: the same messages in the same
    order at the same seconds (channel messages, note-offs, SysEx and all; mido sums
    rounded deltas, hence the nanosecond)."""
    built = CASES[name](tmp_path / f"{name}.mid")
    t, theirs = 0.0, []
    for msg in mido.MidiFile(built.path):
        t += msg.time
        if not msg.is_meta:
            theirs.append((t, msg.bytes()))
    ours = load_midi(built.path).events
    assert [list(e.raw) for e in ours] == [raw for _, raw in theirs]
    assert [e.t for e in ours] == pytest.approx([t for t, _ in theirs], abs=1e-8)


def test_format_2_sequences_play_one_after_another_on_their_own_tempo(tmp_path: Path) -> None:
    built = smf_corpus.format_2(tmp_path / "f2.mid")
    recording = load_midi(built.path)
    one = 8 * 60.0 / 90.0  # eight beats at 90 BPM, then eight at 150, then at 120
    assert [bpm for _, bpm in recording.tempos] == pytest.approx([90.0, 150.0, 120.0])
    assert [t for t, _ in recording.tempos] == pytest.approx([0.0, one, one + 8 * 0.4])
    assert recording.length == pytest.approx(one + 8 * 0.4 + 8 * 0.5)


def test_smpte_time_ignores_tempo_for_time_but_keeps_it_for_the_grid(tmp_path: Path) -> None:
    built = smf_corpus.smpte(tmp_path / "smpte.mid", 25, 40)
    assert mido.MidiFile(built.path).ticks_per_beat < 0  # mido keeps SMPTE as negative
    recording = load_midi(built.path)
    assert recording.tempos == ((0.0, 60.0), (pytest.approx(0.7), 200.0))
    assert recording.length == pytest.approx(10.0)  # 10 000 ticks of 1 ms


def test_running_status_is_read_from_bytes_written_by_hand(tmp_path: Path) -> None:
    built = smf_corpus.running_status(tmp_path / "rs.mid")
    data = built.path.read_bytes()
    assert data.count(bytes([0x99])) == 2  # two status bytes for 41 notes and 39 offs
    events = load_midi(built.path).events
    assert sum(e.type == "note_off" for e in events) == 41


@pytest.mark.parametrize(
    ("header", "reason"),
    [
        (struct.pack(">hhh", 0, 1, 0), "time division is 0"),
        (struct.pack(">hhh", 0, 1, struct.unpack(">h", bytes([256 - 20, 40]))[0]), "SMPTE"),
        (struct.pack(">hhh", 0, 1, struct.unpack(">h", bytes([256 - 25, 0]))[0]), "SMPTE"),
        (struct.pack(">hhh", 3, 1, TPB), "unknown format 3"),
    ],
)
def test_an_impossible_header_is_one_clear_error(
    tmp_path: Path, header: bytes, reason: str
) -> None:
    path = tmp_path / "bad.mid"
    track = bytes([0, 0x99, 36, 100, 0, 0xFF, 0x2F, 0])
    path.write_bytes(b"MThd" + struct.pack(">I", 6) + header + b"MTrk"
                     + struct.pack(">I", len(track)) + track)  # fmt: skip
    with pytest.raises(MidiFileError, match=reason):
        load_midi(path)


def test_a_tempo_of_zero_is_one_clear_error(tmp_path: Path) -> None:
    path = tmp_path / "zero.mid"
    track = bytes([0, 0x99, 36, 100, 0x60, 0xFF, 0x51, 3, 0, 0, 0, 0, 0xFF, 0x2F, 0])
    path.write_bytes(b"MThd" + struct.pack(">Ihhh", 6, 0, 1, TPB) + b"MTrk"
                     + struct.pack(">I", len(track)) + track)  # fmt: skip
    with pytest.raises(MidiFileError, match=r"tempo event of 0 microseconds per beat at 0\.100 s"):
        load_midi(path)
