"""`rhycap-live live` on real virtual MIDI ports: a JACK server with the dummy driver, the
show in a subprocess, notes sent from the test through python-rtmidi."""

from __future__ import annotations

import itertools
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import server_trouble, xfail_if_jack_ran_late
from jack_sender import open_sender

pytestmark = pytest.mark.integration

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(params=["jack", "alsa"])
def midi_api(request: pytest.FixtureRequest, jack: dict[str, str]) -> str:
    """The MIDI systems the core live tests run on: JACK always (the fixture starts a
    server); ALSA where a sequencer exists (/dev/snd/seq), as on a desktop Linux."""
    if request.param == "alsa" and not Path("/dev/snd/seq").exists():
        pytest.skip("no ALSA sequencer here (/dev/snd/seq; modprobe snd-seq): JACK only")
    return str(request.param)


def start_show(env: dict[str, str], port: str, trace: Path, *extra: str,
               api: str = "jack") -> subprocess.Popen[str]:  # fmt: skip
    return subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "live", "--headless", "--midi-api", api,
         "--virtual", port, "--trace", str(trace), *extra],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def lines(trace: Path) -> list[dict]:
    return [json.loads(line) for line in trace.read_text().splitlines()]


def test_hits_arrive_with_their_timing(
    jack: dict[str, str], midi_api: str, tmp_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> None:
    trace = tmp_path / "live.jsonl"
    trouble = server_trouble(tmp_path_factory)
    show = start_show(jack, "rhy-kit-a", trace, "--seconds", "6", api=midi_api)
    out = open_sender("rhy-kit-a", midi_api)
    # the show says its port's state at its first frame: from then on it polls on time (a
    # run's first message is stamped on the poll, and a show still starting polls late)
    assert show.stderr is not None
    first = show.stderr.readline()
    assert "port rhy-kit-a: connected" in first, first
    time.sleep(0.3)
    sent = []
    for k in range(8):
        out.send_message([0x99, 36 if k % 2 == 0 else 38, 100])
        sent.append(time.monotonic())
        time.sleep(0.25)
    out.close_port()
    _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    hits = [line for line in lines(trace) if line["type"] == "hit"]
    assert [h["note"] for h in hits] == [36, 38] * 4
    assert [h["command"] for h in hits] == ["step", "gesture 1"] * 4
    gaps = [b["t"] - a["t"] for a, b in itertools.pairwise(hits)]
    sent_gaps = [b - a for a, b in itertools.pairwise(sent)]
    off = max(abs(got - want) for got, want in zip(gaps, sent_gaps, strict=True))
    # a cycle the dummy server ran late delivers its MIDI a cycle or more late: the
    # server's time, not the show's stamp (CI once: 13 ms, with 32 late cycles logged)
    xfail_if_jack_ran_late(
        tmp_path_factory, trouble, midi_api == "jack" and off >= 0.01,
        "while the hits were sent", f"hit gaps off by up to {1000 * off:.1f} ms",
    )  # fmt: skip
    for k, (got, want) in enumerate(zip(gaps, sent_gaps, strict=True)):
        assert got == pytest.approx(want, abs=0.01), (k, gaps, sent_gaps)  # on arrival
    actions = [line for line in lines(trace) if line["type"] == "action"]
    assert actions and all(a["source"] == "midi" for a in actions)


def test_a_burst_loses_nothing_while_a_troupe_dances(
    jack: dict[str, str], midi_api: str, tmp_path: Path
) -> None:
    trace = tmp_path / "burst.jsonl"
    troupe = str(REPO / "plays" / "stages" / "troupe.toml")
    show = start_show(jack, "rhy-kit-b", trace, "--seconds", "5", "--stage", troupe, api=midi_api)
    out = open_sender("rhy-kit-b", midi_api)
    time.sleep(0.5)
    for k in range(2000):
        out.send_message([0x99, 36 + k % 4, 1 + k % 127])
        if k % 200 == 199:
            time.sleep(0.02)  # ~10,000 messages a second
    for _ in range(20):  # SysEx, active sensing and junk in the stream do no harm
        out.send_message([0xF0, 0x7E, 0x7F, 0x06, 0x01, 0xF7])
        out.send_message([0xFE])
    out.close_port()
    _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    hits = [line for line in lines(trace) if line["type"] == "hit"]
    assert len(hits) == 2000


def test_sigterm_closes_cleanly(jack: dict[str, str], midi_api: str, tmp_path: Path) -> None:
    trace = tmp_path / "term.jsonl"
    show = start_show(jack, "rhy-kit-c", trace, api=midi_api)
    out = open_sender("rhy-kit-c", midi_api)
    out.send_message([0x99, 36, 90])
    time.sleep(1.0)
    show.send_signal(signal.SIGTERM)
    _, stderr = show.communicate(timeout=30)
    out.close_port()
    assert show.returncode == 0, stderr
    assert "Traceback" not in stderr
    parsed = lines(trace)  # every line is whole JSON
    assert parsed[0]["type"] == "header" and parsed[-1]["type"] == "frame"
    assert any(line["type"] == "hit" for line in parsed)


def test_ports_lists_virtual_ports(jack: dict[str, str]) -> None:
    import rtmidi

    other = rtmidi.MidiOut(rtmidi.API_UNIX_JACK, "someone")
    other.open_virtual_port("drum-brain")
    try:
        result = subprocess.run([sys.executable, "-m", "rhycap_live", "ports", "--midi-api",
                                 "jack"], cwd=REPO, env=jack, capture_output=True, text=True,
                                timeout=60)  # fmt: skip
    finally:
        other.close_port()
    assert result.returncode == 0, result.stderr
    assert "drum-brain" in result.stdout


def _replays_to_the_same_actions(
    jack: dict[str, str], tmp_path: Path, port: str, sends: list[tuple[list[int], float]]
) -> list[dict]:
    """Play ``sends`` (message, pause after it in seconds) into a recorded show, replay the
    recording and check the actions match; returns the live actions."""
    live_trace, rec = tmp_path / "live.jsonl", tmp_path / "show.mid"
    show = start_show(jack, port, live_trace, "--seconds", "5", "--record", str(rec))
    out = open_sender(port)
    for message, pause in sends:
        out.send_message(message)
        time.sleep(pause)
    out.close_port()
    _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    replay_trace = tmp_path / "replay.jsonl"
    result = subprocess.run([sys.executable, "-m", "rhycap_live", "replay", str(rec), "--headless",
                             "--trace", str(replay_trace), "--seconds", "5"],
                            cwd=REPO, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stderr

    def acts(path: Path) -> list[dict]:
        return [line for line in lines(path) if line["type"] == "action"]

    live_actions, replayed = acts(live_trace), acts(replay_trace)
    assert len(live_actions) == len(replayed) > 0
    for a, b in zip(live_actions, replayed, strict=True):
        assert (a["dancer"], a["kind"], a["code"]) == (b["dancer"], b["kind"], b["code"])
        assert abs(a["t_start"] - b["t_start"]) < 0.002 and abs(a["t_end"] - b["t_end"]) < 0.002
    return live_actions


def test_a_recording_replays_to_the_same_actions(jack: dict[str, str], tmp_path: Path) -> None:
    sends = []
    for k in range(12):
        sends.append(([0x99, (36, 38, 49, 45)[k % 4], 30 + 7 * k], 0.0))
        sends.append(([0xB9, 4, 10 * k], 0.21))  # hi-hat pedal: timing
    _replays_to_the_same_actions(jack, tmp_path, "rhy-kit-d", sends)


def test_a_recording_with_taps_replays_on_the_tapped_tempo(
    jack: dict[str, str], tmp_path: Path
) -> None:
    """Taps move the live grid; the recording's tempo map holds what they did (from the
    tap itself), and the replay, whose map holds its grid, acts the same."""
    sends = [([0x99, 56, 100], 0.45) for _ in range(6)]  # the cowbell: 133 BPM
    sends += [([0x99, (36, 38)[k % 2], 60 + 5 * k], 0.17) for k in range(10)]
    live = _replays_to_the_same_actions(jack, tmp_path, "rhy-kit-t", sends)
    assert live[-1]["tempo_bpm"] == pytest.approx(60 / 0.45, abs=4)


def test_kill_9_leaves_a_valid_recording_and_recover_restores_the_rest(
    jack: dict[str, str], tmp_path: Path
) -> None:
    from rhycap_live.formats.smf import load_midi

    rec = tmp_path / "crash.mid"
    show = start_show(jack, "rhy-kit-e", tmp_path / "crash.jsonl", "--record", str(rec))
    out = open_sender("rhy-kit-e")
    sent: list[float] = []
    for k in range(30):
        out.send_message([0x99, 36, 60 + k])
        sent.append(time.monotonic())
        time.sleep(0.1)
    time.sleep(0.2)
    killed = time.monotonic()
    show.send_signal(signal.SIGKILL)
    show.communicate(timeout=30)
    out.close_port()
    on_disk = [e for e in load_midi(rec).events if e.type == "note_on"]
    safe = sum(1 for t in sent if t < killed - 1.0)
    assert len(on_disk) >= safe  # everything up to a second before the kill
    result = subprocess.run([sys.executable, "-m", "rhycap_live", "recover", str(rec)],
                            cwd=REPO, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert result.returncode == 0, result.stderr
    recovered = [e for e in load_midi(rec).events if e.type == "note_on"]
    assert [e.velocity for e in recovered] == [60 + k for k in range(30)]  # nothing lost


def test_a_pulled_cable_is_reported_and_the_port_comes_back(
    jack: dict[str, str], tmp_path: Path
) -> None:
    import rtmidi

    def kit() -> rtmidi.MidiOut:
        out = rtmidi.MidiOut(rtmidi.API_UNIX_JACK, "e-drum")
        out.open_virtual_port("td-brain")
        return out

    trace = tmp_path / "cable.jsonl"
    brain = kit()
    show = subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "live", "--headless", "--midi-api", "jack",
         "--port", "td-brain", "--trace", str(trace), "--seconds", "7"],
        cwd=REPO, env=jack, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(2.5)  # the show starts and connects
    brain.send_message([0x99, 36, 100])
    time.sleep(0.5)
    brain.close_port()  # the cable is pulled
    brain.delete()
    time.sleep(1.5)
    brain = kit()  # and plugged back in
    time.sleep(1.5)
    brain.send_message([0x99, 38, 100])
    time.sleep(0.3)
    _, stderr = show.communicate(timeout=60)
    brain.close_port()
    assert show.returncode == 0, stderr
    states = [line.split(": ")[-1] for line in stderr.splitlines() if "port " in line]
    assert states[:3] == ["connected", "disconnected", "connected"], stderr
    hits = [line["note"] for line in lines(trace) if line["type"] == "hit"]
    assert hits == [36, 38]
    assert lines(trace)[-1]["type"] == "frame"  # the lion danced on to the end


def test_clock_drives_the_grid_and_a_lost_clock_is_reported(
    jack: dict[str, str], tmp_path: Path
) -> None:
    trace = tmp_path / "clock.jsonl"
    show = start_show(jack, "rhy-daw", trace, "--seconds", "6")
    out = open_sender("rhy-daw")
    out.send_message([0xFA])  # Start
    period = 60.0 / (132.0 * 24)
    t0 = time.monotonic()
    for k in range(24 * 6):  # six beats at 132 BPM
        while time.monotonic() < t0 + k * period:
            pass
        out.send_message([0xF8])
        if k % 24 == 12 and k >= 48:  # kicks once the estimate has two beats of clock
            out.send_message([0x99, 36, 100])
    time.sleep(1.0)  # the DAW goes quiet: clock lost
    out.close_port()
    _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    assert "tempo 132 BPM (clock), clock running" in stderr, stderr
    assert "clock clock lost" in stderr, stderr
    actions = [line for line in lines(trace) if line["type"] == "action"]
    assert actions, "no action"
    # from two beats of clock on the estimate holds (JACK delivers MIDI once a 1.3 ms period
    # and the sender is Python on a busy machine: 1 BPM here; 0.5 BPM under +-1 ms jitter is
    # the estimator's unit test, test_tempo.py)
    assert all(abs(a["tempo_bpm"] - 132.0) < 1.0 for a in actions)


def test_drums_out_sends_the_plays_beat_tracks(jack: dict[str, str], tmp_path: Path) -> None:
    import rtmidi

    from rhycap_live.formats.mapping import default_mapping
    from rhycap_live.formats.play import load_play

    sound = rtmidi.MidiIn(rtmidi.API_UNIX_JACK, "sound-module")
    sound.open_virtual_port("gm-module")
    play_path = REPO / "plays" / "sneaking_lion.toml"
    show = start_show(jack, "rhy-kit-f", tmp_path / "drums.jsonl", "--seconds", "4",
                      "--play", str(play_path), "--drums-out", "gm-module")  # fmt: skip
    _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    got = []
    while (message := sound.get_message()) is not None:
        got.append(tuple(message[0]))
    sound.close_port()
    mapping = default_mapping()
    play = load_play(play_path)
    step = 60.0 / (4 * play.tempo_bpm)
    hits = sorted((h.column, mapping.drums_out[track]) for track, hs in play.beats.items()
                  for h in hs if h.column * step <= 3.5)  # fmt: skip
    ons = [d for d in got if d[0] == 0x99]
    # the beat, column by column, on the mapping's notes (order within a column is free)
    by_column: dict[int, list[int]] = {}
    for column, note in hits:
        by_column.setdefault(column, []).append(note)
    want = [n for column in sorted(by_column) for n in sorted(by_column[column])]
    assert len(ons) >= len(want) - 2  # the last line may fall after the show's end
    assert sorted(d[1] for d in ons[: len(want)]) == sorted(want[: len(ons)])
    assert {d[1] for d in got if d[0] == 0x99} <= set(mapping.drums_out.values())


def test_learn_writes_a_mapping_from_the_pads_hit(jack: dict[str, str], tmp_path: Path) -> None:
    from rhycap_live.formats.mapping import load_mapping

    out_file = tmp_path / "my_kit.toml"
    learner = subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "learn", "--virtual", "rhy-learn", "--out",
         str(out_file), "--timeout", "0.8", "--midi-api", "jack"],
        cwd=REPO, env=jack, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    sender = open_sender("rhy-learn")
    answers = {"step": [0x99, 36, 100], "gesture 1": [0x99, 38, 90], "accent": [0x99, 49, 120],
               "timing": [0xB9, 4, 64]}  # fmt: skip
    assert learner.stdout is not None
    for line in learner.stdout:
        if line.startswith("hit the pad for: "):
            command = line.removeprefix("hit the pad for: ").split(" -- ")[0]
            if command in answers:
                time.sleep(0.1)
                sender.send_message(answers[command])
        if line.startswith("wrote "):
            break
    _, stderr = learner.communicate(timeout=60)
    sender.close_port()
    assert learner.returncode == 0, stderr
    mapping = load_mapping(out_file)
    assert mapping.notes[36].command == "step" and mapping.notes[38].text == "gesture 1"
    assert mapping.notes[49].command == "accent" and mapping.controls[4].command == "timing"
    assert len(mapping.notes) == 3  # the pads not hit were skipped


def test_two_drummers_drive_two_lions(jack: dict[str, str], tmp_path: Path) -> None:
    mapping = tmp_path / "two.toml"
    mapping.write_text(
        'name = "two kits"\n[notes]\n36 = "step"\n'
        '[[route]]\nport = "kit-one"\nlion = 0\n[[route]]\nport = "kit-two"\nlion = 1\n'
    )
    stage = tmp_path / "two.toml.stage"
    stage.write_text("bounds = [-6, -6, 6, 6]\n[[lion]]\nstart = [-2, 0, 0]\n"
                     "[[lion]]\nstart = [2, 0, 0]\n")  # fmt: skip
    trace = tmp_path / "two.jsonl"
    show = subprocess.Popen(
        [sys.executable, "-m", "rhycap_live", "live", "--headless", "--midi-api", "jack",
         "--virtual", "kit-one", "--virtual", "kit-two", "--mapping", str(mapping),
         "--stage", str(stage), "--trace", str(trace), "--seconds", "5"],
        cwd=REPO, env=jack, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    one, two = open_sender("kit-one"), open_sender("kit-two")
    for _ in range(4):
        one.send_message([0x99, 36, 100])
        time.sleep(0.3)
    two.send_message([0x99, 36, 100])
    time.sleep(0.3)
    one.close_port()
    two.close_port()
    _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    steps = [line for line in lines(trace) if line["type"] == "action"]
    by_dancer = {d: sum(1 for a in steps if a["dancer"] == d) for d in range(4)}
    assert by_dancer[0] >= 2 and by_dancer[2] == 1  # lion 0 (kit one) and lion 1 (kit two)
    assert by_dancer[0] == by_dancer[1] and by_dancer[2] == by_dancer[3]


def test_a_show_survives_junk_and_a_missing_phrase(jack: dict[str, str], tmp_path: Path) -> None:
    mapping = tmp_path / "phrase.toml"
    mapping.write_text('name = "x"\n[notes]\n36 = "step"\n52 = "phrase plays/no_such.toml"\n')
    trace = tmp_path / "junk.jsonl"
    show = start_show(jack, "rhy-kit-g", trace, "--seconds", "4", "--mapping", str(mapping))
    out = open_sender("rhy-kit-g")
    for data in ([0xF0, 0x41, 0x10, 0x00, 0xF7], [0xFE], [0xF4], [0xF5], [0xFF],
                 [0x99, 52, 100], [0x99, 36, 100], [0xE9, 0, 64], [0xC9, 5]):  # fmt: skip
        out.send_message(data)
        time.sleep(0.05)
    out.close_port()
    _, stderr = show.communicate(timeout=60)
    assert show.returncode == 0, stderr
    assert "Traceback" not in stderr
    assert "phrase plays/no_such.toml" in stderr and "no such file" in stderr
    parsed = lines(trace)
    assert [h["note"] for h in parsed if h["type"] == "hit"] == [52, 36]
    assert any(line["type"] == "action" for line in parsed)
