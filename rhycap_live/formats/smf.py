"""Standard MIDI Files in and out: recordings become ``MidiEvent`` lists on file time.

A show's remote commands (OSC in) are kept beside its MIDI as text meta events
``rhycap-live SOURCE lion LION velocity V: COMMAND`` (``command_payload``), read back as
``RemoteCommand``s (``Recording.commands``), so a replay is given what the show was.

Reading catches every failure of mido's reader (damaged files raise EOFError, OSError,
ValueError, KeySignatureError, IndexError and more) and reports it as one ``MidiFileError``.
Channels are 1-16 as drummers count; a note-on with velocity 0 is a note-off.
"""

from __future__ import annotations

import bisect
import contextlib
import io
import os
import re
import struct
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import mido

from ..core.events import MidiEvent
from ..core.mapping import CommandError
from ..core.remote import RemoteCommand
from .errors import MidiFileError


@dataclass(frozen=True)
class Recording:
    """A MIDI file as events on file time.

    Attributes:
        events: every channel message in time order (seconds from the file's start).
        commands: the remote commands recorded with them.
        tempos: ``(t, bpm)`` of each tempo change, the first at 0 (120 BPM if none).
        length: the file's length in seconds.
        source: the path, for messages and for the events' ``port``.
    """

    events: tuple[MidiEvent, ...]
    tempos: tuple[tuple[float, float], ...]
    length: float
    source: str
    #: The remote commands a show recorded (OSC in), in time order.
    commands: tuple[RemoteCommand, ...] = ()

    def bpm_at(self, t: float) -> float:
        """The tempo in force at ``t`` seconds."""
        bpm = self.tempos[0][1]
        for start, value in self.tempos:
            if start > t:
                break
            bpm = value
        return bpm


def event_of(msg: mido.Message, t: float, port: str) -> MidiEvent | None:
    """The ``MidiEvent`` of a mido message at ``t`` (its bytes kept), or None for meta
    messages."""
    if msg.is_meta:
        return None
    return replace(_event_of(msg, t, port), raw=tuple(msg.bytes()))


def _event_of(msg: mido.Message, t: float, port: str) -> MidiEvent:
    kind = msg.type
    channel = getattr(msg, "channel", -1) + 1
    if kind == "note_on" and msg.velocity == 0:
        return MidiEvent(t, port, "note_off", channel, msg.note, 0)
    if kind in ("note_on", "note_off"):
        return MidiEvent(t, port, kind, channel, msg.note, msg.velocity)
    if kind == "control_change":
        return MidiEvent(t, port, "control_change", channel, control=msg.control, value=msg.value)
    if kind in ("clock", "start", "stop", "continue"):
        return MidiEvent(t, port, kind)
    if kind == "songpos":
        return MidiEvent(t, port, "songpos", position=msg.pos)
    return MidiEvent(t, port, "other", max(channel, 0), detail=kind)


def load_midi(path: str | Path) -> Recording:
    """Read a Standard MIDI File; any failure becomes a one-line ``MidiFileError``.

    Every valid file reads: formats 0 and 1 (tracks merged on one time line, tempo meta
    events from any track), format 2 (independent sequences: each track plays after the
    one before, on its own tempo map from 120 BPM), metrical and SMPTE time division
    (SMPTE: ``seconds = ticks / (fps * ticks_per_frame)``, 29 meaning 29.97 fps; tempo
    events then set only the grid's tempo, not the time), running status, meta events and
    ends of track anywhere, SysEx in packets and escapes, and chunks other than
    ``MThd``/``MTrk`` (skipped, as the standard asks). The length runs to the last end of
    track, silence included.
    """
    source = str(path)
    try:
        midi = _parse(_known_chunks(Path(source).read_bytes()))
        if midi.type not in (0, 1, 2):
            raise ValueError(f"unknown format {midi.type} (0, 1 and 2 exist)")
        seconds_per_tick = _division(midi.ticks_per_beat)
        sequences = [midi.tracks] if midi.type != 2 else [[track] for track in midi.tracks]
        events: list[MidiEvent | RemoteCommand] = []
        tempos: list[tuple[float, float]] = []
        length = 0.0
        for tracks in sequences:  # format 2: one after another
            length = _read_sequence(tracks, seconds_per_tick, length, source, events, tempos)
    except FileNotFoundError:
        raise MidiFileError(source, "", "no such file") from None
    except IsADirectoryError:
        raise MidiFileError(source, "", "is a directory, not a MIDI file") from None
    except Exception as err:  # mido's reader fails in many ways on damaged files
        reason = str(err) or type(err).__name__
        if isinstance(err, EOFError):  # mido says only "EOFError"
            size = Path(source).stat().st_size
            reason = f"it ends mid-chunk after {size} bytes (cut off, or not a MIDI file)"
        raise MidiFileError(source, "", f"not a readable Standard MIDI File: {reason}") from None
    if not tempos or tempos[0][0] > 0.0:
        tempos.insert(0, (0.0, DEFAULT_BPM))
    midi = tuple(e for e in events if isinstance(e, MidiEvent))
    commands = tuple(e for e in events if isinstance(e, RemoteCommand))
    return Recording(midi, tuple(tempos), length, source, commands)


#: The tempo of a file (or a format 2 sequence) until its first tempo event, BPM.
DEFAULT_BPM = 120.0

#: SMPTE frame rates by their header code; 29 is drop-frame 30, i.e. 29.97 fps.
SMPTE_FPS = {24: 24.0, 25: 25.0, 29: 30000.0 / 1001.0, 30: 30.0}

SecondsPerTick = Callable[[float], float]


def _division(division: int) -> SecondsPerTick:
    """Seconds per tick at a tempo (BPM) from the header's division (mido reads it as a
    signed 16-bit number: negative for SMPTE, whose high byte is minus the frame rate and
    low byte the ticks per frame)."""
    if division > 0:
        return lambda bpm: 60.0 / (bpm * division)
    if division == 0:
        raise ValueError("the header's time division is 0 ticks per beat")
    code, per_frame = -(division >> 8), division & 0xFF
    if code not in SMPTE_FPS or per_frame == 0:
        raise ValueError(f"SMPTE time division {code} fps x {per_frame} ticks is not valid")
    tick = 1.0 / (SMPTE_FPS[code] * per_frame)
    return lambda bpm: tick


def _read_sequence(
    tracks: list[mido.MidiTrack],
    seconds_per_tick: SecondsPerTick,
    start: float,
    source: str,
    events: list[MidiEvent | RemoteCommand],
    tempos: list[tuple[float, float]],
) -> float:
    """Append the events and tempo changes of ``tracks`` played together from ``start``
    seconds; returns when the sequence ends (its last end of track), seconds."""
    timed: list[tuple[int, int, int, mido.Message | mido.MetaMessage]] = []
    for n, track in enumerate(tracks):
        tick = 0
        for i, msg in enumerate(track):
            tick += msg.time
            timed.append((tick, n, i, msg))
    timed.sort(key=lambda e: e[:3])  # as mido merges: by tick, then track, then place
    anchor_tick, anchor_t, bpm = 0, start, DEFAULT_BPM
    _add_tempo(tempos, start, bpm)
    t = start
    for tick, _, _, msg in timed:
        t = anchor_t + (tick - anchor_tick) * seconds_per_tick(bpm)
        if msg.type == "set_tempo":
            if msg.tempo == 0:
                raise ValueError(f"a tempo event of 0 microseconds per beat at {t:.3f} s")
            anchor_tick, anchor_t, bpm = tick, t, mido.tempo2bpm(msg.tempo)
            _add_tempo(tempos, t, bpm)
            continue
        if msg.type == "text" and msg.text.startswith(COMMAND_PREFIX):
            events.append(_command_of(msg.text, t, source))
            continue
        event = event_of(msg, t, source)
        if event is not None:
            events.append(event)
    return t


#: How a recorded remote command's text event begins.
COMMAND_PREFIX = "rhycap-live "
_COMMAND_RE = re.compile(r"rhycap-live ([a-z]+) lion ([0-9]+) velocity ([0-9]+): (.+)", re.S)


def command_payload(cmd: RemoteCommand) -> str:
    """The text of the meta event that records ``cmd``."""
    return f"{COMMAND_PREFIX}{cmd.source} lion {cmd.lion} velocity {cmd.velocity}: {cmd.text}"


def command_bytes(payload: str) -> tuple[int, ...]:
    """The bytes of the text meta event holding ``payload`` (UTF-8; delta time not
    included)."""
    text = payload.encode("utf-8")
    return (0xFF, 0x01, *_variable(len(text)), *text)


def _command_of(text: str, t: float, source: str) -> RemoteCommand:
    """The remote command of a recorded text event at ``t`` seconds (mido reads text
    events as Latin-1; we wrote UTF-8); one that does not read is the file's error."""
    text = text.encode("latin-1", errors="replace").decode("utf-8", errors="replace")
    match = _COMMAND_RE.fullmatch(text)
    try:
        if match is None:
            raise CommandError("expected 'rhycap-live SOURCE lion N velocity V: COMMAND'")
        who, lion, velocity, command = match.groups()
        return RemoteCommand.of(t, source, int(lion), command, int(velocity), who)
    except CommandError as err:
        raise ValueError(f"the recorded command {text!r} at {t:.3f} s: {err}") from None


def _add_tempo(tempos: list[tuple[float, float]], t: float, bpm: float) -> None:
    """Append a tempo change: one at the same time as the last replaces it, one that
    changes nothing is dropped."""
    if tempos and tempos[-1][0] == t:
        tempos.pop()
    if not tempos or tempos[-1][1] != bpm:
        tempos.append((t, bpm))


def _parse(data: bytes) -> mido.MidiFile:
    """mido's reading of the file ``data``. SysEx escapes (``F7`` events, which may carry any
    bytes: a clock, a song select) make mido's strict reader refuse a valid file; such a
    file is read again with mido's clipping of data bytes, which in a valid file touches
    nothing but those escapes (read as SysEx, which a replay passes by)."""
    try:
        return mido.MidiFile(file=io.BytesIO(data))
    except ValueError as err:  # mido's own format errors are OSError and EOFError
        if "data byte" not in str(err):
            raise
    return mido.MidiFile(file=io.BytesIO(data), clip=True)


def _known_chunks(data: bytes) -> bytes:
    """The file without its alien chunks (anything but ``MThd`` and ``MTrk``), which a
    reader must skip; a file that does not parse as chunks is returned as it is (mido
    reports what is wrong)."""
    out, pos = bytearray(), 0
    while pos + 8 <= len(data):
        size = int.from_bytes(data[pos + 4 : pos + 8], "big")
        end = pos + 8 + size
        if data[pos : pos + 4] in (b"MThd", b"MTrk") or end > len(data):
            out += data[pos:end]
        pos = end
    return bytes(out + data[pos:]) if data[:4] == b"MThd" else data


#: Ticks per quarter note of the files we write: 33 us at 120 BPM, so a replay puts every hit
#: where it came, well within the 2 ms a replay must match a live show to.
TICKS_PER_BEAT = 15360


def write_midi(
    path: str | Path,
    messages: list[tuple[float, tuple[int, ...]]],
    tempos: list[tuple[float, float]],
) -> None:
    """Write channel messages ``(t seconds, bytes)`` as a type 0 Standard MIDI File with the
    tempo map ``(t, bpm)`` (first at 0), replacing ``path`` atomically (``replace_file``).
    Messages are placed in time order (those at one time as given), each tempo change
    before the messages at its time; a malformed message is not written."""
    encoder = TrackEncoder(tempos[:1] or [(0.0, DEFAULT_BPM)])
    encoder.add(messages, tempos[1:])
    replace_file(Path(path), encoder.file())


def replace_file(path: Path, data: bytes) -> None:
    """Replace ``path`` with ``data`` atomically: a temporary file in the same folder,
    flushed to disk, then renamed over it, so a reader never sees half a file. On failure
    (``OSError``, raised) the temporary file is removed and ``path`` is left as it was."""
    temp = path.with_name(f".{path.name}.tmp")
    try:
        with temp.open("wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(temp, path)
    except OSError:
        with contextlib.suppress(OSError):
            temp.unlink()
        raise


#: Bytes of a channel message by its status's high nibble (the status byte included).
_CHANNEL_LENGTH = {0x8: 3, 0x9: 3, 0xA: 3, 0xB: 3, 0xC: 2, 0xD: 2, 0xE: 3}
_END_OF_TRACK = b"\x00\xff\x2f\x00"


def track_bytes(data: tuple[int, ...]) -> bytes | None:
    """The bytes of a well-formed channel message or of a recorded command's text event
    (``command_bytes``), or None."""
    return channel_bytes(data) or _command_event(data)


def _command_event(data: tuple[int, ...]) -> bytes | None:
    if data[:2] != (0xFF, 0x01) or not all(isinstance(b, int) and 0 <= b <= 0xFF for b in data):
        return None
    raw = bytes(data)
    try:
        payload = raw[2:].lstrip(bytes(range(0x80, 0x100)))[1:].decode("utf-8")
    except UnicodeDecodeError:
        return None
    return raw if command_bytes(payload) == data and payload.startswith(COMMAND_PREFIX) else None


def channel_bytes(data: tuple[int, ...]) -> bytes | None:
    """The bytes of a well-formed channel message (status 0x80-0xEF and as many data bytes
    as it takes, each 0-127), or None."""
    if not data or not 0x80 <= data[0] < 0xF0 or len(data) != _CHANNEL_LENGTH[data[0] >> 4]:
        return None
    if not all(isinstance(b, int) and 0 <= b < 0x80 for b in data[1:]):
        return None
    return bytes(data)


def _variable(n: int) -> bytes:
    """``n`` >= 0 as a MIDI variable-length quantity."""
    out = bytearray([n & 0x7F])
    n >>= 7
    while n:
        out.append(0x80 | (n & 0x7F))
        n >>= 7
    return bytes(reversed(out))


def _tempo_event(bpm: float) -> bytes:
    """A set-tempo meta event's bytes (delta time not included), clamped to what a file
    holds (1 to 2^24 - 1 microseconds per beat)."""
    us = min(max(int(mido.bpm2tempo(bpm)), 1), 0xFFFFFF)
    return b"\xff\x51\x03" + us.to_bytes(3, "big")


#: An encoded event: its place ``(t seconds, 0 tempo | 1 message, order given)``, its bytes
#: (delta time not included), where it starts in the track and the ticks before it.
_Encoded = tuple[tuple[float, int, int], bytes, int, int]


class TrackEncoder:
    """The one track of a type 0 Standard MIDI File, encoded as events come: ``add`` costs
    the new events, not the whole track, so a show's file can be saved every second.

    An event placed before events already encoded (a tempo change noted from a tap's time,
    a late message) re-encodes the track from that place: the bytes are those the events
    all given at once would make. Only the last ``HORIZON`` seconds (before the latest
    event) stay open to that: an event placed earlier goes at the start of that window,
    a tempo change earlier moves only the events in it.
    """

    #: How far back (seconds before the latest event) the track can still be re-encoded.
    HORIZON = 60.0

    def __init__(self, tempos: list[tuple[float, float]]) -> None:
        """``tempos``: the tempo map's start (its first change at 0, BPM)."""
        self.body = bytearray()
        self._ticks_done = 0
        self._starts: list[float] = []  # the tempo map: starts (seconds), BPM, ticks there
        self._bpms: list[float] = []
        self._prefix: list[float] = []
        self._open: list[_Encoded] = []  # the events still open to re-encoding, in order
        self._messages = 0
        self._tempos = 0
        self.add([], tempos)

    def add(
        self, messages: list[tuple[float, tuple[int, ...]]], tempos: list[tuple[float, float]]
    ) -> None:
        """Encode channel messages and recorded commands ``(t seconds, bytes)``
        (``track_bytes``) and tempo changes ``(t, bpm)``
        (each tempo change before the messages at its time; a malformed message is left
        out)."""
        new: list[tuple[tuple[float, int, int], bytes]] = []
        for t, bpm in tempos:
            self._tempo_map(t, bpm)
            new.append(((t, 0, self._tempos), _tempo_event(bpm)))
            self._tempos += 1
        for t, data in messages:
            raw = track_bytes(data)
            if raw is not None:
                new.append(((t, 1, self._messages), raw))
            self._messages += 1
        if not new:
            return
        new.sort(key=lambda e: e[0])
        at = bisect.bisect_left(self._open, new[0][0], key=lambda e: e[0])
        if at < len(self._open):  # placed before encoded events: re-encode from there
            _, _, offset, self._ticks_done = self._open[at]
            del self.body[offset:]
            new = sorted(new + [(key, raw) for key, raw, _, _ in self._open[at:]])
            del self._open[at:]
        for key, raw in new:
            tick = max(self._ticks_done, self._ticks(key[0]))
            self._open.append((key, raw, len(self.body), self._ticks_done))
            self.body += _variable(tick - self._ticks_done)
            self.body += raw
            self._ticks_done = tick
        self._close_old()

    def file(self) -> bytes:
        """The whole file as encoded so far (header, track, end of track)."""
        size = len(self.body) + len(_END_OF_TRACK)
        header = b"MThd" + struct.pack(">IHHH", 6, 0, 1, TICKS_PER_BEAT)
        return b"".join((header, b"MTrk", size.to_bytes(4, "big"), self.body, _END_OF_TRACK))

    def _tempo_map(self, t: float, bpm: float) -> None:
        """Put ``(t, bpm)`` in the tempo map (after the changes at the same time)."""
        at = bisect.bisect_right(self._starts, t)
        self._starts.insert(at, t)
        self._bpms.insert(at, bpm)
        self._prefix.insert(at, 0.0)
        for i in range(max(at, 1), len(self._starts)):
            span = self._starts[i] - self._starts[i - 1]
            self._prefix[i] = self._prefix[i - 1] + span * self._bpms[i - 1] / 60.0 * TICKS_PER_BEAT

    def _ticks(self, t: float) -> int:
        """Seconds -> ticks under the tempo map (each change's span summed in order)."""
        i = bisect.bisect_left(self._starts, t) - 1  # the last change before t
        if i < 0:
            return 0
        span = t - self._starts[i]
        return round(self._prefix[i] + span * self._bpms[i] / 60.0 * TICKS_PER_BEAT)

    def _close_old(self) -> None:
        """Forget the events more than ``HORIZON`` before the latest (once they are twice
        that many, so the forgetting costs nothing a frame on average)."""
        latest = self._open[-1][0][0]
        if latest - self._open[0][0][0] > 2 * self.HORIZON:
            keep = bisect.bisect_left(self._open, latest - self.HORIZON, key=lambda e: e[0][0])
            del self._open[:keep]
