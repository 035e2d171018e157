"""``--record``: every received channel message kept, crash-safe.

Each message is appended to a journal as it comes (``FILE.mid.journal``, JSON Lines, written
line by line, so a ``kill -9`` loses at most the line being written), and the Standard MIDI
File itself is rewritten atomically (temporary file, then rename) at least every second and
at the end, by a thread of its own (the track encoded as messages come, so a save costs
the frame loop only the messages since the last one). After a crash the SMF on disk is
valid and holds everything up to a second before it; ``rhycap-live recover FILE.mid``
rebuilds the rest from the journal (a damaged line is skipped and reported, the rest
recovered).

Journal lines: a header ``{"format":"rhycap-journal","version":1}``, then
``{"t":s,"port":name,"raw":[bytes]}`` per message, ``{"t":s,"port":name,"command":text}``
per remote command (OSC in; the text of its SMF text event) and ``{"t":s,"bpm":b}`` per
tempo change.
"""

from __future__ import annotations

import contextlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any, TypeGuard

from ..core.remote import InputEvent, RemoteCommand
from ..formats.errors import MidiFileError
from ..formats.smf import (
    COMMAND_PREFIX,
    TrackEncoder,
    command_bytes,
    command_payload,
    replace_file,
    write_midi,
)
from .file_writer import FileWriter

#: The SMF on disk is rewritten at least this often, seconds.
SAVE_EVERY = 1.0
JOURNAL_FORMAT = "rhycap-journal"


def journal_path(path: Path) -> Path:
    return path.with_name(path.name + ".journal")


class Recorder:
    """Records a show to ``path`` (a ``.mid``) with its journal beside it.

    The SMF's track is encoded as messages come (``TrackEncoder``: a save costs the
    messages since the last one) and written by a ``FileWriter`` thread, so recording
    costs a frame next to nothing however long the show. Trouble saving or journaling is
    not raised (the show goes on, the journal or the SMF still holds the rest): it is
    kept for ``problems``."""

    def __init__(self, path: Path, bpm: float) -> None:
        self.path = path
        self.tempos: list[tuple[float, float]] = [(0.0, bpm)]
        self._new: list[tuple[float, tuple[int, ...]]] = []  # not encoded yet
        self._new_tempos: list[tuple[float, float]] = []
        self._encoder = TrackEncoder(self.tempos)
        self._saved = -math.inf
        self._journal_failing = False
        self._problems: list[str] = []
        path.parent.mkdir(parents=True, exist_ok=True)
        self._journal: IO[str] = journal_path(path).open("w", encoding="utf-8", buffering=1)
        self._line({"format": JOURNAL_FORMAT, "version": 1})
        self._line({"t": 0.0, "bpm": bpm})
        try:  # at once: a path that cannot be saved fails the run, leaving nothing open
            replace_file(path, self._encoder.file())
        except OSError:
            self._journal.close()
            raise
        self._writer = FileWriter(path)

    def _line(self, obj: dict[str, object]) -> None:
        try:
            self._journal.write(json.dumps(obj, separators=(",", ":")) + "\n")
        except OSError as err:
            if not self._journal_failing:
                reason = err.strerror or str(err)
                self._problems.append(f"cannot write {journal_path(self.path)}: {reason}")
            self._journal_failing = True
        else:
            self._journal_failing = False

    def record(self, event: InputEvent) -> None:
        """Keep a channel message (notes, controllers, program changes, ...) or a remote
        command (as a text event: ``formats.smf.command_payload``)."""
        if isinstance(event, RemoteCommand):
            payload = command_payload(event)
            self._new.append((event.t, command_bytes(payload)))
            self._line({"t": round(event.t, 6), "port": event.port, "command": payload})
        elif event.raw and 0x80 <= event.raw[0] < 0xF0:
            self._new.append((event.t, event.raw))
            self._line({"t": round(event.t, 6), "port": event.port, "raw": list(event.raw)})

    def tempo(self, t: float, bpm: float) -> None:
        """Note the grid's tempo from ``t`` on (kept when it moved by more than 0.01 BPM; a
        ``t`` before the last change counts from that change)."""
        t = max(t, self.tempos[-1][0])
        if abs(bpm - self.tempos[-1][1]) > 0.01:
            self.tempos.append((t, bpm))
            self._new_tempos.append((t, bpm))
            self._line({"t": round(t, 6), "bpm": bpm})

    def tick(self, now: float) -> bool:
        """Save the SMF if the last save is ``SAVE_EVERY`` old; True if it saved."""
        if now - self._saved < SAVE_EVERY:
            return False
        self.save(now)
        return True

    def save(self, now: float = 0.0) -> None:
        """Encode what came since the last save and hand the file to the writer thread."""
        self._encoder.add(self._new, self._new_tempos)
        self._new, self._new_tempos = [], []
        self._writer.submit(self._encoder.file())
        self._saved = now

    def problems(self) -> list[str]:
        """Trouble saving the SMF or writing the journal since the last call, one line
        each (said once, and again when it changes)."""
        out, self._problems = self._problems + self._writer.problems(), []
        return out

    def close(self) -> None:
        """Save everything and wait for the file to be written; then close the journal."""
        self.save()
        self._writer.close()
        with contextlib.suppress(OSError):  # the rest of a failing write: said (``_line``)
            self._journal.close()


@dataclass(frozen=True)
class Recovery:
    """What ``recover`` rebuilt: the messages written, the numbers (from 1) of the damaged
    lines it skipped, and whether the last line was cut off (the crash; dropped too)."""

    messages: int
    damaged: tuple[int, ...]
    cut: bool


#: The tempos a Standard MIDI File can hold, BPM (1 to 2^24 - 1 microseconds per beat).
SMF_BPM = (60e6 / 0xFFFFFF, 60e6)


def recover(path: Path) -> Recovery:
    """Rebuild ``path`` from its journal: every line that reads (UTF-8, JSON, a message or a
    tempo with sound values) is kept, every other one skipped and counted, so one damaged
    byte (a crash, a bad disk) loses one line. Raises ``MidiFileError`` when the journal is
    not ours or when lines were damaged and no message survived (``path`` is then left as
    it was)."""
    journal = journal_path(path)
    try:
        data = journal.read_bytes()
    except OSError as err:
        raise MidiFileError(str(journal), "", f"cannot read the journal: {err.strerror}") from None
    lines = data.split(b"\n")
    last_whole = data.endswith(b"\n")
    if last_whole:
        lines.pop()  # the empty rest after the final line end
    messages: list[tuple[float, tuple[int, ...]]] = []
    tempos: list[tuple[float, float]] = []
    damaged: list[int] = []
    cut = False
    for n, line in enumerate(lines, 1):
        obj = _json(line)
        if n == 1 and obj is not None and obj.get("format") != JOURNAL_FORMAT:
            raise MidiFileError(str(journal), "line 1", "not a rhycap-live journal")
        message, tempo = (None, None) if obj is None else (_message(obj), _tempo(obj))
        if message is not None:
            messages.append(message)
        elif tempo is not None:
            tempos.append(tempo)
        elif n == len(lines) and not last_whole:
            cut = True  # the line the crash cut
        elif obj is None or n > 1:
            damaged.append(n)
    if damaged and not messages:
        raise MidiFileError(
            str(journal), "", f"no message could be recovered ({describe_lines(damaged)} damaged)"
        )
    write_midi(path, messages, tempos or [(0.0, 120.0)])
    return Recovery(len(messages), tuple(damaged), cut)


def describe_lines(numbers: list[int], shown: int = 10) -> str:
    """``1 line (line 4)``, ``3 lines (lines 4, 9, 12)``, at most ``shown`` numbers."""
    listed = ", ".join(str(n) for n in numbers[:shown])
    more = f" and {len(numbers) - shown} more" if len(numbers) > shown else ""
    if len(numbers) == 1:
        return f"1 line (line {listed})"
    return f"{len(numbers)} lines (lines {listed}{more})"


def _json(line: bytes) -> dict[str, Any] | None:
    """The JSON object of a journal line, or None when it is not one (bad UTF-8 included)."""
    try:
        obj = json.loads(line.decode("utf-8"))
    except ValueError:  # UnicodeDecodeError and JSONDecodeError both are
        return None
    return obj if isinstance(obj, dict) else None


def _number(x: object) -> TypeGuard[float]:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _message(obj: dict[str, Any]) -> tuple[float, tuple[int, ...]] | None:
    t, command = obj.get("t"), obj.get("command")
    if isinstance(command, str):  # a remote command
        if not (_number(t) and t >= 0 and command.startswith(COMMAND_PREFIX)):
            return None
        return float(t), command_bytes(command)
    raw = obj.get("raw")
    if not (_number(t) and t >= 0 and isinstance(raw, list) and raw):
        return None
    if not all(isinstance(b, int) and 0 <= b <= 0xFF for b in raw) or not 0x80 <= raw[0] < 0xF0:
        return None
    return float(t), tuple(raw)


def _tempo(obj: dict[str, Any]) -> tuple[float, float] | None:
    t, bpm = obj.get("t"), obj.get("bpm")
    if not (_number(t) and t >= 0 and _number(bpm) and SMF_BPM[0] <= bpm <= SMF_BPM[1]):
        return None
    return float(t), float(bpm)
