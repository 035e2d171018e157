"""`rhycap-live recover` on damaged journals: every undamaged line comes back, the damaged
ones are counted and named, and only a journal with nothing left to save fails (exit 2)."""

from __future__ import annotations

from pathlib import Path

import mido
import pytest
from test_cli_play import run_cli

from rhycap_live.core.events import MidiEvent
from rhycap_live.live.recorder import Recorder, journal_path

pytestmark = pytest.mark.integration

#: Messages in the journal: line 1 is the header, line 2 the first tempo, then message k
#: (velocity 20 + k) on line 3 + k, a tempo change after message 30.
COUNT = 60


def _journal(tmp_path: Path) -> tuple[Path, list[bytes]]:
    """A recording made by the show's own recorder; returns it and its journal's lines."""
    path = tmp_path / "show.mid"
    recorder = Recorder(path, 100.0)
    for k in range(COUNT):
        recorder.record(MidiEvent(0.25 * k, "kit", "note_on", 10, 36, 20 + k,
                                  raw=(0x99, 36, 20 + k)))  # fmt: skip
        if k == 30:
            recorder.tempo(0.25 * k, 120.0)
    recorder.close()
    return path, journal_path(path).read_bytes().split(b"\n")[:-1]


def _line_of(k: int) -> int:
    """The journal line (from 1) of message ``k``."""
    return 3 + k + (1 if k > 30 else 0)


def _write(path: Path, lines: list[bytes], end: bytes = b"\n") -> None:
    journal_path(path).write_bytes(b"\n".join(lines) + end)


def _velocities(path: Path) -> list[int]:
    return [m.velocity for m in mido.MidiFile(path) if m.type == "note_on"]


def _damage(line: bytes, how: str) -> bytes:
    i = len(line) // 2
    if how == "utf8":  # a byte no UTF-8 text has
        return line[:i] + b"\xff" + line[i + 1 :]
    if how == "json":  # a flipped bit that leaves ASCII but breaks the JSON
        return line.replace(b":", b";", 1)
    return line.replace(b'"raw":[1', b'"raw":[9', 1)  # valid JSON: status byte 953


@pytest.mark.parametrize("how", ["utf8", "json", "value"])
def test_a_damaged_line_mid_file_loses_that_line_only(tmp_path: Path, how: str) -> None:
    path, lines = _journal(tmp_path)
    for k in (9, 37):
        lines[_line_of(k) - 1] = _damage(lines[_line_of(k) - 1], how)
    _write(path, lines)
    result = run_cli("recover", path)
    assert result.returncode == 0 and result.stderr == "", result.stderr
    assert f"recovered {COUNT - 2} messages" in result.stdout
    assert f"skipped 2 lines (lines {_line_of(9)}, {_line_of(37)}) damaged" in result.stdout
    assert _velocities(path) == [20 + k for k in range(COUNT) if k not in (9, 37)]
    assert [m.tempo for m in mido.MidiFile(path) if m.type == "set_tempo"] == [
        mido.bpm2tempo(100.0),
        mido.bpm2tempo(120.0),
    ]


def test_a_damaged_header_line_is_skipped(tmp_path: Path) -> None:
    path, lines = _journal(tmp_path)
    lines[0] = _damage(lines[0], "utf8")
    _write(path, lines)
    result = run_cli("recover", path)
    assert result.returncode == 0, result.stderr
    assert "skipped 1 line (line 1) damaged" in result.stdout
    assert _velocities(path) == [20 + k for k in range(COUNT)]


def test_a_cut_off_last_line_is_dropped_and_said(tmp_path: Path) -> None:
    path, lines = _journal(tmp_path)
    lines[-1] = lines[-1][:7]
    _write(path, lines, end=b"")
    result = run_cli("recover", path)
    assert result.returncode == 0, result.stderr
    assert f"recovered {COUNT - 1} messages" in result.stdout
    assert "dropped the last line, cut off by the crash" in result.stdout
    assert "damaged" not in result.stdout
    assert _velocities(path) == [20 + k for k in range(COUNT - 1)]


def test_a_journal_with_nothing_left_fails_and_leaves_the_recording(tmp_path: Path) -> None:
    path, lines = _journal(tmp_path)
    before = path.read_bytes()
    _write(path, [_damage(line, "utf8") for line in lines])
    result = run_cli("recover", path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip() == (
        f"rhycap-live: error: {journal_path(path)}: no message could be recovered "
        f"({len(lines)} lines (lines 1, 2, 3, 4, 5, 6, 7, 8, 9, 10 and {len(lines) - 10} more)"
        " damaged)"
    )
    assert path.read_bytes() == before
