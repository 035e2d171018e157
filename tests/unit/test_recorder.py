"""``--record``'s file: the track encoded as messages come decodes as the whole recording
written at once does (and as the mido writer the recorder used before did), the writer
thread never leaves a half file on disk, ``close`` writes everything, and trouble saving is
reported without stopping the show."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import mido
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rhycap_live.cli import main
from rhycap_live.core.events import MidiEvent
from rhycap_live.formats.errors import MidiFileError
from rhycap_live.formats.smf import TICKS_PER_BEAT, TrackEncoder, load_midi, write_midi
from rhycap_live.live.recorder import Recorder, journal_path

Messages = list[tuple[float, tuple[int, ...]]]
Tempos = list[tuple[float, float]]

#: The tempos the tests make, BPM, and one tick at the slowest, seconds (the slack of
#: "within a tick").
MIN_BPM, MAX_BPM = 40.0, 240.0
TICK = 60.0 / (MIN_BPM * TICKS_PER_BEAT)


def mido_reference(path: Path, messages: Messages, tempos: Tempos) -> None:
    """The recorder's former writer, on mido's own encoder, as the oracle: every event
    placed at ``round(ticks)`` under the tempo map, summed span by span."""

    def ticks(t: float) -> int:
        total = 0.0
        for i, (start, bpm) in enumerate(points):
            end = points[i + 1][0] if i + 1 < len(points) else float("inf")
            if t <= start:
                break
            total += (min(t, end) - start) * bpm / 60.0 * TICKS_PER_BEAT
        return round(total)

    points = sorted(tempos, key=lambda p: p[0])
    events: list[tuple[float, int, mido.Message | mido.MetaMessage]] = [
        (t, 0, mido.MetaMessage("set_tempo", tempo=mido.bpm2tempo(bpm))) for t, bpm in points
    ]
    events += [(t, 1, mido.Message.from_bytes(list(raw))) for t, raw in messages]
    events.sort(key=lambda e: (e[0], e[1]))
    track, done = mido.MidiTrack(), 0
    for t, _, msg in events:
        msg.time = max(0, ticks(t) - done)
        done += msg.time
        track.append(msg)
    midi = mido.MidiFile(type=0, ticks_per_beat=TICKS_PER_BEAT)
    midi.tracks.append(track)
    midi.save(path)


def decoded(path: Path) -> tuple[list[tuple[float, tuple[int, ...]]], list[tuple[float, float]]]:
    """``load_midi``'s messages and tempo map of ``path``."""
    recording = load_midi(path)
    return [(e.t, e.raw) for e in recording.events], list(recording.tempos)


def mido_times(path: Path) -> list[tuple[float, tuple[int, ...]]]:
    """mido's own reading: each channel message's time in seconds and its bytes."""
    out, t = [], 0.0
    for msg in mido.MidiFile(path):
        t += msg.time
        if not msg.is_meta:
            out.append((t, tuple(msg.bytes())))
    return out


def assert_tempos(got: Tempos, want: Tempos) -> None:
    """The same tempo maps: starts within a tick, BPM within the file's microsecond."""
    assert len(got) == len(want)
    assert [t for t, _ in got] == pytest.approx([t for t, _ in want], abs=TICK)
    assert [b for _, b in got] == pytest.approx([b for _, b in want], rel=1e-5)


def assert_same(got: Path, want: Path) -> None:
    """Both files decode (ours and mido's reader) to the same messages and tempos, within
    a tick."""
    (g_msgs, g_tempos), (w_msgs, w_tempos) = decoded(got), decoded(want)
    assert [raw for _, raw in g_msgs] == [raw for _, raw in w_msgs]
    assert [t for t, _ in g_msgs] == pytest.approx([t for t, _ in w_msgs], abs=TICK)
    assert_tempos(g_tempos, w_tempos)
    g_mido, w_mido = mido_times(got), mido_times(want)
    assert [raw for _, raw in g_mido] == [raw for _, raw in w_mido]
    assert [t for t, _ in g_mido] == pytest.approx([t for t, _ in w_mido], abs=TICK)


note = st.tuples(
    st.sampled_from([0x80, 0x90, 0x99, 0xB0, 0xE0]), st.integers(0, 127), st.integers(0, 127)
) | st.tuples(st.sampled_from([0xC0, 0xD9]), st.integers(0, 127))
#: A frame of show: its length (s), its messages (each up to 0.3 s late, a second port),
#: a tempo change noted from a tap up to 2 s back (or none), and whether the frame saves.
frame = st.tuples(
    st.floats(0.0, 0.5),
    st.lists(st.tuples(st.floats(0.0, 0.3), note), max_size=4),
    st.none() | st.tuples(st.floats(0.0, 2.0), st.floats(MIN_BPM, MAX_BPM)),
    st.booleans(),
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.floats(MIN_BPM, MAX_BPM), st.lists(frame, max_size=40))
def test_the_track_encoded_as_it_comes_decodes_as_the_whole_recording_does(
    tmp_path: Path, bpm: float, frames: list
) -> None:
    recorder = Recorder(tmp_path / "show.mid", bpm)
    messages: Messages = []
    now = 0.0
    for step, sent, tap, save in frames:
        now += step
        for late, raw in sent:
            t = max(0.0, now - late)
            messages.append((t, raw))
            recorder.record(MidiEvent(t, "kit", "other", raw=raw))
        if tap is not None and now - tap[0] > recorder.tempos[-1][0] + 0.001:
            recorder.tempo(now - tap[0], tap[1])  # changes ticks apart (see below for ties)
        if save:
            recorder.save(now)
    recorder.close()
    write_midi(tmp_path / "whole.mid", messages, recorder.tempos)
    mido_reference(tmp_path / "mido.mid", messages, recorder.tempos)
    assert (tmp_path / "show.mid").read_bytes() == (tmp_path / "whole.mid").read_bytes()
    assert_same(tmp_path / "show.mid", tmp_path / "mido.mid")
    got, tempos = decoded(tmp_path / "show.mid")  # and each message where it came
    assert [t for t, _ in got] == pytest.approx(sorted(t for t, _ in messages), abs=TICK)
    assert_tempos(tempos, recorder.tempos)


def test_a_tempo_noted_at_the_time_of_the_last_change_wins_over_it(tmp_path: Path) -> None:
    """``Recorder.tempo`` clamps a tap's time to the last change: two changes at one time,
    and the later one holds (the former writer sorted them by BPM: the faster held)."""
    recorder = Recorder(tmp_path / "show.mid", 100.0)
    recorder.tempo(2.0, 140.0)
    recorder.record(MidiEvent(2.5, "kit", "other", raw=(0x99, 36, 90)))
    recorder.tempo(1.0, 110.0)  # before the last change: counts from 2.0
    recorder.record(MidiEvent(3.0, "kit", "other", raw=(0x99, 38, 90)))
    recorder.close()
    recording = load_midi(tmp_path / "show.mid")
    assert_tempos(list(recording.tempos), [(0.0, 100.0), (2.0, 110.0)])
    assert [e.t for e in recording.events] == pytest.approx([2.5, 3.0], abs=TICK)


def test_an_event_older_than_the_horizon_goes_at_its_start(tmp_path: Path) -> None:
    encoder = TrackEncoder([(0.0, 120.0)])
    encoder.add([(t, (0x99, 36, 90)) for t in range(0, 200, 5)], [])
    encoder.add([(10.0, (0x99, 38, 90))], [])  # 185 s late: the window is [125, 195]
    path = tmp_path / "late.mid"
    path.write_bytes(encoder.file())
    events = load_midi(path).events
    late = next(e for e in events if e.note == 38)
    assert 120.0 <= late.t <= 195.0 - TrackEncoder.HORIZON + 5.0
    assert [e.t for e in events if e.note == 36] == pytest.approx(range(0, 200, 5), abs=TICK)


def test_malformed_messages_are_left_out_as_before(tmp_path: Path) -> None:
    messages: Messages = [(0.1, (0x99, 36)), (0.2, (0x99, 36, 200)), (0.3, (0xC0, 5, 6)),
                          (0.4, (0xF8,)), (0.5, (0x99, 36, 90))]  # fmt: skip
    write_midi(tmp_path / "m.mid", messages, [(0.0, 120.0)])
    assert decoded(tmp_path / "m.mid")[0] == [(pytest.approx(0.5, abs=TICK), (0x99, 36, 90))]


def _groove(recorder: Recorder, start: float, seconds: float) -> int:
    n = 0
    for k in range(int(seconds * 12)):
        t = start + k / 12
        recorder.record(MidiEvent(t, "kit", "other", raw=(0x99, 36 + k % 12, 1 + k % 127)))
        n += 1
    return n


def test_the_file_on_disk_is_a_whole_smf_all_through_the_saves(tmp_path: Path) -> None:
    """A reader reading the file again and again while the writer thread replaces it: every
    read is a valid SMF, never fewer messages than the read before."""
    path = tmp_path / "show.mid"
    recorder = Recorder(path, 120.0)
    reads: list[int] = []
    errors: list[MidiFileError] = []
    done = threading.Event()

    def reader() -> None:
        while not done.is_set():
            try:
                reads.append(len(load_midi(path).events))
            except MidiFileError as err:
                errors.append(err)

    thread = threading.Thread(target=reader)
    thread.start()
    total = 0
    for second in range(300):  # five minutes of groove, a save each second of it
        total += _groove(recorder, float(second), 1.0)
        recorder.save(float(second))
        time.sleep(0.002)
    recorder.close()
    done.set()
    thread.join()
    assert errors == [] and len(reads) > 10
    assert reads == sorted(reads)
    assert len(load_midi(path).events) == total


def test_close_writes_everything_recorded_even_without_a_save(tmp_path: Path) -> None:
    path = tmp_path / "show.mid"
    recorder = Recorder(path, 120.0)
    first = _groove(recorder, 0.0, 600.0)
    recorder.save(600.0)  # handed to the thread, which may still be writing it
    rest = _groove(recorder, 600.0, 0.5)
    recorder.tempo(600.2, 90.0)
    recorder.close()
    recording = load_midi(path)
    assert len(recording.events) == first + rest
    assert_tempos(list(recording.tempos), [(0.0, 120.0), (600.2, 90.0)])
    assert recorder.problems() == []


def _problems_after(recorder: Recorder, seconds: float = 5.0) -> list[str]:
    """The recorder's problems, waiting up to ``seconds`` for the writer thread to have one."""
    end, out = time.monotonic() + seconds, []
    while not out and time.monotonic() < end:
        time.sleep(0.01)
        out = recorder.problems()
    return out


@pytest.mark.parametrize("how", ["path made a directory", "folder removed"])
def test_trouble_saving_is_reported_once_and_the_recording_goes_on(
    tmp_path: Path, how: str
) -> None:
    folder = tmp_path / "rec"
    path = folder / "show.mid"
    recorder = Recorder(path, 120.0)
    _groove(recorder, 0.0, 2.0)
    recorder.save(2.0)
    end = time.monotonic() + 5.0
    while len(load_midi(path).events) < 24 and time.monotonic() < end:
        time.sleep(0.01)  # written: the writer thread is idle
    if how == "folder removed":
        journal_path(path).unlink()  # the journal stays open and written
        path.unlink()
        folder.rmdir()
        reason = "No such file or directory"
    else:
        path.unlink()
        path.mkdir()
        reason = "Is a directory"
    _groove(recorder, 2.0, 1.0)
    recorder.save(3.0)
    assert _problems_after(recorder) == [f"cannot save {path}: {reason}"]
    for second in range(3, 8):  # the same trouble again: not said again
        _groove(recorder, float(second), 1.0)
        recorder.save(float(second))
    time.sleep(0.2)
    assert recorder.problems() == []
    if how == "folder removed":
        folder.mkdir()
    else:
        path.rmdir()
    recorder.save(8.0)
    assert _problems_after(recorder) == [f"{path} saved again"]
    recorder.close()
    assert len(load_midi(path).events) == 8 * 12  # nothing lost meanwhile


def test_bench_record_reports_a_frames_recording_work_after_an_hour(tmp_path: Path) -> None:
    """``rhycap-live bench record``: an hour recorded, then frames with a save each second,
    timed (the numbers are the benchmark's to judge; here only that it measures them)."""
    out = tmp_path / "record.json"
    assert main(["bench", "record", "--hours", "1", "--seconds", "3", "--json", str(out)]) == 0
    res = json.loads(out.read_text())["record"]
    assert res["frames"] == 180 and res["messages"] > 40_000
    assert 0.0 <= res["p50_ms"] <= res["p99_ms"] <= res["max_ms"]


def test_a_journal_that_cannot_be_written_is_said_once_and_the_smf_still_saved(
    tmp_path: Path,
) -> None:
    path = tmp_path / "show.mid"
    journal_path(path).symlink_to("/dev/full")  # every write: no space left on device
    recorder = Recorder(path, 120.0)
    count = _groove(recorder, 0.0, 3.0)
    recorder.save(3.0)
    assert recorder.problems() == [f"cannot write {journal_path(path)}: No space left on device"]
    _groove(recorder, 3.0, 1.0)
    recorder.close()
    assert recorder.problems() == []
    assert len(load_midi(path).events) == count + 12


def test_remote_commands_are_recorded_as_text_events_and_read_back(tmp_path: Path) -> None:
    from rhycap_live.core.remote import RemoteCommand
    from rhycap_live.live.recorder import recover

    path = tmp_path / "show.mid"
    recorder = Recorder(path, 120.0)
    sent = [
        RemoteCommand.of(0.25, "OSC in 127.0.0.1:9001", 0, "stance 3"),
        RemoteCommand.of(0.5, "OSC in 127.0.0.1:9001", 1, "gesture 2 left 4", 120),
        RemoteCommand.of(0.75, "OSC in 127.0.0.1:9001", 0, "phrase plays/獅子.toml"),
        RemoteCommand.of(1.0, "OSC in 127.0.0.1:9001", 0, "tempo 132.5"),
    ]
    recorder.record(MidiEvent(0.5, "kit", "note_on", 10, 36, 100, raw=(0x99, 36, 100)))
    for cmd in sent:
        recorder.record(cmd)
    recorder.close()

    def check(recording_path: Path) -> None:
        recording = load_midi(recording_path)
        assert len(recording.events) == 1
        got = [(c.lion, c.text, c.velocity, c.source, c.port) for c in recording.commands]
        assert got == [(c.lion, c.text, c.velocity, "osc", str(recording_path)) for c in sent]
        for c, s in zip(recording.commands, sent, strict=True):
            assert c.t == pytest.approx(s.t, abs=TICK) and c.command == s.command
        # mido, a reader we did not write, sees them as text events
        texts = [m.text for m in mido.MidiFile(recording_path).tracks[0] if m.type == "text"]
        assert len(texts) == 4 and texts[0] == "rhycap-live osc lion 0 velocity 96: stance 3"

    check(path)
    path.unlink()
    assert recover(path).messages == 5  # the journal holds them too
    check(path)


def test_a_recorded_command_that_does_not_read_names_the_file_and_time(tmp_path: Path) -> None:
    path = tmp_path / "bad.mid"
    track = mido.MidiTrack(
        [mido.MetaMessage("text", text="rhycap-live osc lion 0 velocity 96: jump")]
    )
    midi = mido.MidiFile(type=0, ticks_per_beat=480)
    midi.tracks.append(track)
    midi.save(path)
    with pytest.raises(MidiFileError, match=r"the recorded command .*jump.* at 0.000 s: unknown"):
        load_midi(path)
    plain = tmp_path / "plain.mid"  # a text event of someone else's is just a text event
    midi.tracks[0] = mido.MidiTrack([mido.MetaMessage("text", text="drums by Ana")])
    midi.save(plain)
    assert load_midi(plain).commands == ()
