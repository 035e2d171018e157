"""Valid Standard MIDI Files for the reader and replay tests, one per feature of the standard
and a whole song, written with mido (running status and alien chunks by hand).

Each builder writes its file and returns a ``Built``: the seconds of every note-on with a
velocity above 0 and the file's length, computed here from the ticks and the tempo events
(the standard's arithmetic, not the reader under test).
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mido

#: Ticks per beat of the metrical files.
TPB = 480
#: General MIDI drum notes of the whole song: kick, snare, closed hi-hat, crash, cowbell.
KICK, SNARE, HIHAT, CRASH, COWBELL = 36, 38, 42, 49, 56

Timed = tuple[int, mido.Message | mido.MetaMessage]


@dataclass(frozen=True)
class Built:
    """A corpus file: its path, the seconds of its note-ons (velocity > 0) in time order,
    and its length in seconds (to its last end of track)."""

    path: Path
    note_ons: list[float]
    length: float


def _track(timed: list[Timed], end: int | None = None) -> mido.MidiTrack:
    """A track of ``(absolute tick, message)`` (stable order at equal ticks), ending at tick
    ``end`` (default: its last message)."""
    track = mido.MidiTrack()
    last = 0
    for tick, msg in sorted(timed, key=lambda e: e[0]):
        track.append(msg.copy(time=tick - last))
        last = tick
    end_tick = last if end is None else max(end, last)
    track.append(mido.MetaMessage("end_of_track", time=end_tick - last))
    return track


def _end(timed: list[Timed], end: int | None) -> int:
    return max([t for t, _ in timed] + [end or 0])


def _tempo_seconds(tempos: list[tuple[int, int]], tpb: int) -> Callable[[int], float]:
    """Ticks -> seconds under tempo events ``(tick, microseconds per beat)`` (120 BPM
    before the first)."""
    points = sorted(tempos)

    def seconds(tick: int) -> float:
        t, at, tempo = 0.0, 0, 500_000
        for start, value in points:
            if start > tick:
                break
            t += (start - at) * tempo / 1e6 / tpb
            at, tempo = start, value
        return t + (tick - at) * tempo / 1e6 / tpb

    return seconds


def _note_ticks(tracks: list[list[Timed]]) -> list[int]:
    return sorted(t for track in tracks for t, m in track if m.type == "note_on" and m.velocity > 0)


def _tempo_events(tracks: list[list[Timed]]) -> list[tuple[int, int]]:
    return [(t, m.tempo) for track in tracks for t, m in track if m.type == "set_tempo"]


def metrical(
    path: Path, tracks: list[list[Timed]], kind: int = 1, ends: list[int | None] | None = None
) -> Built:
    """Write a format 0 or 1 file of ``tracks`` at ``TPB``; every track ends at its
    ``ends`` entry (default: its last message)."""
    ends = ends or [None] * len(tracks)
    midi = mido.MidiFile(type=kind, ticks_per_beat=TPB)
    midi.tracks.extend(_track(t, e) for t, e in zip(tracks, ends, strict=True))
    midi.save(path)
    seconds = _tempo_seconds(_tempo_events(tracks), TPB)
    last = max(_end(t, e) for t, e in zip(tracks, ends, strict=True))
    return Built(path, [seconds(t) for t in _note_ticks(tracks)], seconds(last))


def on(tick: int, note: int, velocity: int = 100, channel: int = 9) -> Timed:
    return tick, mido.Message("note_on", channel=channel, note=note, velocity=velocity)


def off(tick: int, note: int, channel: int = 9) -> Timed:
    return tick, mido.Message("note_off", channel=channel, note=note, velocity=64)


def tempo(tick: int, bpm: float) -> Timed:
    return tick, mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(bpm))


def beats(count: int, notes: tuple[int, ...] = (KICK, SNARE), step: int = TPB) -> list[Timed]:
    """``count`` hits a ``step`` apart cycling through ``notes``, each released 60 ticks on
    by a note-on of velocity 0."""
    out: list[Timed] = []
    for k in range(count):
        n = notes[k % len(notes)]
        out += [on(k * step, n, 40 + k % 80), on(k * step + 60, n, 0)]
    return out


# -- one file per feature ------------------------------------------------------------------


def format_0(path: Path) -> Built:
    return metrical(path, [[tempo(0, 120.0), *beats(16)]], kind=0)


def format_1_many_tracks(path: Path) -> Built:
    """A tempo track and 24 note tracks (two per channel on eight channels, drums too)."""
    tracks = [[tempo(0, 96.0), tempo(4 * TPB, 132.0), tempo(8 * TPB, 77.0)]]
    for k in range(24):
        channel = (9, 0, 1, 2, 3, 4, 5, 6)[k % 8]
        tracks.append(
            [on(k * 97 + j * TPB, 40 + k, 90, channel) for j in range(4)]
            + [off(k * 97 + j * TPB + 200, 40 + k, channel) for j in range(4)]
        )
    return metrical(path, tracks)


def format_2(path: Path) -> Built:
    """Three independent sequences, each with its own tempo (the third with none: 120 BPM),
    played one after another."""
    notes: list[float] = []
    midi = mido.MidiFile(type=2, ticks_per_beat=TPB)
    start = 0.0
    for bpm in (90.0, 150.0, None):
        timed = beats(6) + ([tempo(0, bpm)] if bpm is not None else [])
        end = 8 * TPB
        midi.tracks.append(_track(timed, end))
        seconds = _tempo_seconds(_tempo_events([timed]), TPB)
        notes += [start + seconds(t) for t in _note_ticks([timed])]
        start += seconds(end)
    midi.save(path)
    return Built(path, notes, start)


def tempo_changes(path: Path) -> Built:
    """300 tempo changes, some between notes and some on them, 40 to 240 BPM."""
    changes = [tempo(37 * k, 40.0 + (k * 53) % 200) for k in range(300)]
    return metrical(path, [changes, beats(120, step=91)])


def extreme_tempos(path: Path) -> Built:
    """The slowest tempo a file can hold (2^24 - 1 us per beat, 3.6 BPM), 120 BPM, then to
    the end the fastest (1 us per beat, 60 million BPM): notes in each."""
    timed = [
        (0, mido.MetaMessage("set_tempo", tempo=0xFFFFFF)),
        (200, mido.MetaMessage("set_tempo", tempo=500_000)),
        (400, mido.MetaMessage("set_tempo", tempo=1)),
        *beats(14, step=50),
    ]
    return metrical(path, [timed], kind=0)


def smpte(path: Path, fps: int = 25, per_frame: int = 40) -> Built:
    """SMPTE time division: a tick is ``1 / (fps * per_frame)`` seconds (29 is 29.97 fps),
    whatever the tempo events say."""
    rate = {29: 30000.0 / 1001.0}.get(fps, float(fps))
    division = struct.unpack(">h", bytes([256 - fps, per_frame]))[0]
    timed = [tempo(0, 60.0), tempo(700, 200.0), *beats(20, step=333)]
    midi = mido.MidiFile(type=0, ticks_per_beat=division)
    midi.tracks.append(_track(timed, 10_000))
    midi.save(path)
    return Built(
        path, [t / (rate * per_frame) for t in _note_ticks([timed])], 10_000 / (rate * per_frame)
    )


def running_status(path: Path) -> Built:
    """A track written byte by byte with running status throughout: one status byte, then
    notes and note-ons of velocity 0 as data bytes only (a note-off with its own status
    between them, a meta event that cancels running status)."""

    body = bytearray(varint(0) + bytes([0x99, KICK, 100]))
    ticks, tick = [0], 0
    for k in range(1, 40):
        body += varint(60) + bytes([(KICK, SNARE)[(k - 1) % 2], 0])  # running: off
        body += varint(200) + bytes([(KICK, SNARE)[k % 2], 20 + k])  # running: on
        tick += 260
        ticks.append(tick)
    body += varint(1000) + bytes([0x89, SNARE, 0])  # a note-off status
    body += varint(0) + bytes([0xFF, 0x01, 3]) + b"hey"  # a meta event
    body += varint(10) + bytes([0x99, HIHAT, 90])  # status again after the meta event
    body += varint(5) + bytes([HIHAT, 0])
    ticks.append(tick + 1010)
    end = tick + 1015
    return _by_hand(path, body, ticks, end)


def sysex_escapes(path: Path) -> Built:
    """SysEx in two packets (``F0`` without its ``F7``, then an ``F7`` continuation) and
    escapes (``F7`` events carrying a clock and a song select) between notes, by hand."""
    body = bytearray(varint(0) + bytes([0x99, KICK, 100]))
    body += varint(10) + bytes([0xF7, 1, 0xF8])  # an escape: a timing clock
    body += varint(10) + bytes([0xF0, 3, 0x43, 0x12, 0x00])  # a first packet, no F7
    body += varint(10) + bytes([0xF7, 3, 0x43, 0x12, 0xF7])  # the continuation, ends
    body += varint(10) + bytes([0xF7, 2, 0xF3, 0x01])  # an escape: song select 1
    body += varint(10) + bytes([0x99, SNARE, 90])
    body += varint(100) + bytes([SNARE, 0])
    return _by_hand(path, body, [0, 50], 150)


def varint(n: int) -> bytes:
    """A variable-length quantity (delta times, lengths)."""
    out = [n & 0x7F]
    while n > 0x7F:
        n >>= 7
        out.insert(0, 0x80 | (n & 0x7F))
    return bytes(out)


def _by_hand(path: Path, body: bytearray, ticks: list[int], end: int) -> Built:
    """Write a format 0 file of one track ``body`` (its end of track added) at ``TPB``
    and 120 BPM; ``ticks`` are its note-ons, ``end`` its last tick."""
    body += varint(0) + bytes([0xFF, 0x2F, 0])
    head = b"MThd" + struct.pack(">Ihhh", 6, 0, 1, TPB)
    path.write_bytes(head + b"MTrk" + struct.pack(">I", len(body)) + bytes(body))
    seconds = _tempo_seconds([], TPB)
    return Built(path, [seconds(t) for t in ticks], seconds(end))


def velocity_zero(path: Path) -> Built:
    """Note-ons of velocity 0 are note-offs (also one with no note sounding): no hit."""
    timed = [*beats(10), on(5000, KICK, 0), on(5000, SNARE, 0), on(5100, KICK, 1)]
    return metrical(path, [timed], kind=0)


def overlapping(path: Path) -> Built:
    """The same note struck again before its release, chords, offs in another order."""
    timed = [
        on(0, KICK),
        on(100, KICK),
        on(100, SNARE),
        on(100, HIHAT),
        off(150, KICK),
        on(150, KICK, 60),
        off(400, HIHAT),
        off(400, KICK),
        off(500, KICK),
        on(500, SNARE, 70),
        off(900, SNARE),
        off(901, SNARE),
    ]
    return metrical(path, [timed], kind=0)


def every_channel(path: Path) -> Built:
    """A note on each of the 16 channels (10 is drums), twice, and other channel messages."""
    timed: list[Timed] = []
    for c in range(16):
        timed += [
            on(c * 120, 36 + c, 100, c),
            off(c * 120 + 90, 36 + c, c),
            on(2000 + c, 60, 80, c),
            on(2100 + c, 60, 0, c),
            (c * 120 + 1, mido.Message("program_change", channel=c, program=c)),
            (c * 120 + 2, mido.Message("pitchwheel", channel=c, pitch=100 * c)),
            (c * 120 + 3, mido.Message("aftertouch", channel=c, value=c)),
            (c * 120 + 4, mido.Message("polytouch", channel=c, note=36 + c, value=1)),
            (c * 120 + 5, mido.Message("control_change", channel=c, control=7, value=c)),
        ]
    return metrical(path, [timed], kind=0)


def meta_anywhere(path: Path) -> Built:
    """Meta events and SysEx before, between and on the notes of every track."""
    metas = [
        mido.MetaMessage("track_name", name="drums"),
        mido.MetaMessage("copyright", text="(c) nobody"),
        mido.MetaMessage("time_signature", numerator=7, denominator=8),
        mido.MetaMessage("key_signature", key="F#m"),
        mido.MetaMessage("marker", text="verse"),
        mido.MetaMessage("cue_marker", text="go"),
        mido.MetaMessage("lyrics", text="la"),
        mido.MetaMessage("text", text="anything"),
        mido.MetaMessage("instrument_name", name="kit"),
        mido.MetaMessage("smpte_offset", hours=1),
        mido.MetaMessage("sequencer_specific", data=(0x43, 1, 2)),
        mido.MetaMessage("midi_port", port=1),
        mido.MetaMessage("channel_prefix", channel=9),
        mido.Message("sysex", data=(0x7E, 0x7F, 0x09, 0x01)),
    ]
    drums = beats(len(metas))
    tracks = [
        [tempo(0, 110.0)] + [(k * 500, m) for k, m in enumerate(metas)],
        drums
        + [(k * TPB, m) for k, m in enumerate(metas)]
        + [(k * TPB + 30, m) for k, m in enumerate(metas)],
    ]
    return metrical(path, tracks)


def alien_chunks(path: Path) -> Built:
    """``meta_anywhere`` with chunks of an unknown type before the first track, between the
    tracks and at the end, which a reader must skip (mido alone refuses them)."""
    built = meta_anywhere(path)
    data = path.read_bytes()
    alien = b"XFIH" + struct.pack(">I", 5) + b"hello"
    first = data.index(b"MTrk")
    second = data.index(b"MTrk", first + 8)
    path.write_bytes(data[:first] + alien + data[first:second] + alien + data[second:] + alien)
    return built


def late_start(path: Path) -> Built:
    """Nothing for 40 s (but a tempo and a text), then the notes."""
    late = 40 * 2 * TPB  # 40 s at 120 BPM
    timed = [tempo(0, 120.0), (TPB, mido.MetaMessage("text", text="wait"))]
    timed += [(late + t, m) for t, m in beats(8)]
    return metrical(path, [timed], kind=0)


def trailing_silence(path: Path) -> Built:
    """Eight hits, then 30 s of nothing before the end of track."""
    timed = beats(8)
    return metrical(path, [timed], kind=0, ends=[8 * TPB + 30 * 2 * TPB])


def whole_song(path: Path, seconds: float = 60.0) -> Built:
    """A whole song as pretty-midi's ``example.mid`` is one: type 0, 420 tempo changes,
    drums on channel 10 (kick, snare, hi-hat, crash and a cowbell on every beat: taps), the
    hi-hat pedal (CC4) moving, melody notes on the other 15 channels, overlapping."""
    beats_n = int(seconds * 2)  # about 120 BPM
    timed: list[Timed] = [
        tempo(round(k * beats_n * TPB / 420), 100.0 + (k * 7) % 41) for k in range(420)
    ]
    for b in range(beats_n):
        tick = b * TPB
        timed += [
            on(tick, COWBELL, 70),
            on(tick + 50, COWBELL, 0),
            on(tick + 3, KICK if b % 2 == 0 else SNARE, 60 + b % 60),
            off(tick + 100, KICK if b % 2 == 0 else SNARE),
            on(tick + TPB // 2, HIHAT, 50),
            on(tick + TPB // 2 + 40, HIHAT, 0),
            (tick + 7, mido.Message("control_change", channel=9, control=4, value=(b * 9) % 128)),
        ]
        if b % 16 == 0:
            timed += [on(tick, CRASH, 120), off(tick + 900, CRASH)]
        channel = b % 16 if b % 16 != 9 else 0
        timed += [
            on(tick + 11, 60 + b % 12, 80, channel),
            off(tick + 3 * TPB, 60 + b % 12, channel),
        ]
    return metrical(path, [timed], kind=0, ends=[beats_n * TPB + 4 * TPB])


#: Every feature file by name (the SMPTE ones at each frame rate).
FEATURES: dict[str, Callable[[Path], Built]] = {
    "format_0": format_0,
    "format_1_many_tracks": format_1_many_tracks,
    "format_2": format_2,
    "tempo_changes": tempo_changes,
    "extreme_tempos": extreme_tempos,
    "smpte_24": lambda p: smpte(p, 24, 4),
    "smpte_25": smpte,
    "smpte_29_97": lambda p: smpte(p, 29, 80),
    "smpte_30": lambda p: smpte(p, 30, 100),
    "running_status": running_status,
    "sysex_escapes": sysex_escapes,
    "velocity_zero": velocity_zero,
    "overlapping": overlapping,
    "every_channel": every_channel,
    "meta_anywhere": meta_anywhere,
    "alien_chunks": alien_chunks,
    "late_start": late_start,
    "trailing_silence": trailing_silence,
}
