"""The accent layer: every mapped hit marks the lion head in the very next frame, and never
moves a planted foot, stretches a bone or takes a joint past its range."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from test_gltf import read_glb

from rhycap_live.bench import accent as bench
from rhycap_live.core import accent as ac
from rhycap_live.core import keypose as kp
from rhycap_live.core.body import INDEX, PARENTS, adult
from rhycap_live.core.commands import AccentCommand, ActionCommand
from rhycap_live.core.conductor import Conductor
from rhycap_live.core.director import Director, Frame, default_starts
from rhycap_live.core.events import MidiEvent
from rhycap_live.core.mapping import Binding, Mapping, accent_kind
from rhycap_live.formats import bundled
from rhycap_live.formats.errors import MappingError
from rhycap_live.formats.gltf import GltfRecorder, format_glb
from rhycap_live.formats.mapping import default_mapping, parse_mapping
from rhycap_live.formats.smf import load_midi
from rhycap_live.formats.stage import load_stage
from rhycap_live.scene.lion_head import ear_amount, expression, lion_head_model
from rhycap_live.scene.lion_model import L_EAR, LION_HEAD, R_EAR, lion_bones
from rhycap_live.scene.palette import PALETTES

FPS = 60.0
BPM = 120.0
S16 = 60.0 / (4 * BPM)
#: General MIDI: kick, snare, crash, high floor tom, ride, open hi-hat.
PADS = (36, 38, 49, 43, 51, 46)
ANKLES = [INDEX["l_ankle"], INDEX["r_ankle"]]
LEG_JOINTS = [INDEX[n] for n in ("l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle")]


def note(t: float, n: int, velocity: int = 100) -> MidiEvent:
    return MidiEvent(t, "kit", "note_on", 10, n, velocity)


def wired(accent: float | None = None, lions: int = 1) -> bench.ReplayRun:
    director = Director(default_starts(lions))
    conductor = Conductor(default_mapping(), lions, BPM, accent=accent)
    conductor.busy = director.busy_until
    return bench.ReplayRun(director, conductor)


def busy_groove(seconds: float = 6.0) -> list[MidiEvent]:
    """Every sixteenth a pad, most of them hard, some ghost notes, a little off the grid."""
    events = []
    for k in range(int(seconds / S16)):
        velocity = 127 if k % 3 else 25
        events.append(note(k * S16 + 0.004 * ((k * 7) % 5 - 2), PADS[k % len(PADS)], velocity))
    return sorted(events, key=lambda e: e.t)


def frames(run: bench.ReplayRun, events: list[MidiEvent], seconds: float) -> Iterator[Frame]:
    cursor = 0
    for k in range(round(seconds * FPS) + 1):
        t = k / FPS
        start = cursor
        while cursor < len(events) and events[cursor].t <= t:
            cursor += 1
        yield run.step(t, events[start:cursor])


@cache
def groove_runs() -> tuple[list[Frame], list[Frame]]:
    """The busy groove at the full accent level and with accents off."""
    events = busy_groove()
    return list(frames(wired(1.0), events, 6.5)), list(frames(wired(0.0), events, 6.5))


# -- the state ------------------------------------------------------------------------------


def test_an_accent_is_full_at_once_decays_and_is_gone_after_its_decay() -> None:
    state = ac.AccentState(2)
    assert not np.any(state.evaluate(0.0).upper)
    state.add(1, 0.5, ac.NOD, 1.0, 0.125)
    at_hit = state.evaluate(0.5)
    np.testing.assert_allclose(at_hit.upper[1], ac.SHAPES[ac.NOD].upper)
    assert not np.any(at_hit.upper[0])  # the other lion
    sizes = [abs(state.evaluate(0.5 + x).upper[1, kp.PITCH]) for x in (0.03, 0.06, 0.09, 0.12)]
    assert sizes == sorted(sizes, reverse=True) and sizes[-1] > 0
    assert not np.any(state.evaluate(0.5 + 0.125).upper)
    assert not np.any(state.evaluate(0.49).upper)  # nothing before the hit


def test_a_hits_still_moment_stops_the_heads_own_motion_dead_and_catches_up() -> None:
    state = ac.AccentState(2)
    assert not state.lag(0.0).any()
    state.add(1, 0.5, ac.NOD, 1.0, 0.2)
    ts = 0.5 + np.linspace(0.0, ac.STILL_S, 301)
    lag = np.array([state.lag(t)[1] for t in ts])
    assert not any(state.lag(t)[0] for t in ts)  # the other lion
    held = ts - 0.5 <= ac.HOLD_S
    np.testing.assert_allclose(lag[held], ts[held] - 0.5, atol=1e-12)  # stopped dead
    rate = 1.0 - np.diff(lag) / np.diff(ts)  # how fast the motion under the accent goes
    assert rate.min() >= -1e-9 and rate.max() <= 2.0  # never backwards, catches up
    assert lag.max() <= 2.0 * ac.HOLD_S
    assert abs(lag[-2]) < 1e-5 and np.abs(np.diff(rate)).max() < 0.1  # rejoins smoothly
    assert state.lag(0.5 + ac.STILL_S)[1] < 1e-15 and state.lag(0.49)[1] == 0.0
    state.add(1, 0.53, ac.JAW, 1.0, 0.2)  # a second hit: the larger lag, continuous
    assert state.lag(0.53)[1] == pytest.approx(lag[np.searchsorted(ts, 0.53)], abs=1e-3)


def test_a_hit_during_a_gesture_is_a_still_moment_of_the_lion_head() -> None:
    """The frame pair after the accent snaps in: the head dancer's upper body moves far less
    than the gesture alone moves it there (the body's speed has its minimum, a motion beat,
    on the hit); the legs are the gesture's own."""
    upper = [INDEX[n] for n in ("chest", "head", "l_elbow", "l_wrist", "r_elbow", "r_wrist")]
    gesture = [note(0.5, 40)]  # push up
    alone = [f.poses.positions[0] for f in frames(wired(), gesture, 1.5)]

    def moved(run: list[np.ndarray], k: int, joints: list[int]) -> float:
        return float(np.linalg.norm(run[k + 1][joints] - run[k][joints], axis=-1).mean())

    k = max(range(35, 80), key=lambda i: moved(alone, i, upper))  # the gesture at full speed
    hit = note((k - 0.6) / FPS, 43)  # a tom (stance 3: no action of its own): ear flick
    marked = [f.poses.positions[0] for f in frames(wired(), [*gesture, hit], 1.5)]
    assert not np.array_equal(marked[k][upper], alone[k][upper])  # the snap, at once
    assert moved(marked, k, upper) < 0.4 * moved(alone, k, upper)  # the still moment
    for i in range(len(alone)):
        assert np.array_equal(marked[i][LEG_JOINTS], alone[i][LEG_JOINTS])


def test_the_state_is_bounded_and_a_burst_keeps_the_newest() -> None:
    state = ac.AccentState(1)
    for k in range(3 * ac.MAX_ACTIVE):
        state.add(0, 0.01 * k, ac.JAW, 0.5, 1.0)
    assert state.start.shape == (1, ac.MAX_ACTIVE)
    newest = 0.01 * np.arange(2 * ac.MAX_ACTIVE, 3 * ac.MAX_ACTIVE)
    np.testing.assert_allclose(np.sort(state.start[0]), newest)
    assert np.all(state.evaluate(0.5).face <= 1.0)


def test_a_shake_swings_both_ways_and_mirrors_with_its_sign() -> None:
    state = ac.AccentState(2)
    state.add(0, 0.0, ac.SHAKE, 1.0, 0.2)
    state.add(1, 0.0, ac.SHAKE, 1.0, 0.2, sign=-1.0)
    rolls = np.array([state.evaluate(t).upper[:, kp.ROLL] for t in np.linspace(0, 0.199, 60)])
    assert rolls[:, 0].max() > 0 > rolls[:, 0].min()
    np.testing.assert_allclose(rolls[:, 1], -rolls[:, 0])
    flash = np.array([state.evaluate(t).face[0, ac.FACE_FLASH] for t in np.linspace(0, 0.3, 61)])
    assert flash[0] == 0.0 and 0.5 < flash.max() <= 0.8  # it rises quickly, then eases out
    assert state.evaluate(0.2 + ac.FACE_RISE_S).face[0, ac.FACE_FLASH] == 0.0


def test_the_upper_body_stays_inside_its_limits_and_is_never_pushed_further_out() -> None:
    lo, hi = ac.UPPER_LIMITS[:, 0], ac.UPPER_LIMITS[:, 1]
    base = np.stack([lo + 0.01, hi - 0.01, hi + 0.2])  # near both ends, and beyond
    out = ac.accented_upper(base, np.stack([-np.ones(6), np.ones(6), np.ones(6)]))
    np.testing.assert_allclose(out[0], lo)
    np.testing.assert_allclose(out[1], hi)
    np.testing.assert_allclose(out[2], base[2])
    bend = ac.accented_bend(np.array([1.2, 1.4]), np.array([0.5, 0.5]))
    np.testing.assert_allclose(bend, [ac.TAIL_BEND_MAX - 1.2, 0.0])


# -- the pipeline ---------------------------------------------------------------------------


def test_every_mapped_hit_gives_an_accent_at_its_own_time_shaped_by_its_pad() -> None:
    c = Conductor(default_mapping(), 1, BPM)
    hits = [note(0.35, n, 90) for n in PADS] + [note(0.35, 42)]  # 42 closed hi-hat: unmapped
    for hit in hits:
        c.feed(hit)
    out = c.due(0.36)
    accents = [x for x in out if isinstance(x, AccentCommand)]
    assert [ac.KINDS[a.kind] for a in accents] == ["nod", "jaw", "shake", "ear", "shake", "jaw"]
    assert all(a.t == 0.35 for a in accents)  # not the grid line (0.375)
    size = ac.DEFAULT_LEVEL * ac.velocity_gain(90)
    assert all(a.amplitude == pytest.approx(size) for a in accents)
    assert accents[0].decay == pytest.approx(ac.decay_seconds(S16))
    assert [a.sign for a in accents[3:5]] == [-1.0, 1.0]  # tips alternate sides
    assert not any(isinstance(x, ActionCommand) for x in out)  # the actions wait for 0.375


def test_the_level_and_a_pads_accent_key_size_it_and_zero_turns_it_off() -> None:
    text = (
        "[notes]\n36 = { command = 'step', accent = 0.5 }\n"
        "38 = { command = 'gesture 1', accent = 0 }\n"
        "40 = { command = 'gesture 2', accent_kind = 'Ear' }\n"
    )
    mapping = parse_mapping(text, "pads.toml")
    c = Conductor(mapping, 1, BPM, accent=0.8)
    for n in (36, 38, 40):
        c.feed(note(0.0, n, 127))
    accents = [x for x in c.due(0.0) if isinstance(x, AccentCommand)]
    assert [(ac.KINDS[a.kind], a.amplitude) for a in accents] == [
        ("nod", pytest.approx(0.4)),
        ("ear", pytest.approx(0.8)),
    ]
    c.state[0].accent_level = 0.0  # the HUD's slider down
    c.feed(note(1.0, 36, 127))
    assert not [x for x in c.due(1.0) if isinstance(x, AccentCommand)]
    off = Conductor(mapping, 1, BPM, accent=0.0)
    off.press(0.0, Binding("step", "step", duration=4), 0)
    assert not [x for x in off.due(1.0) if isinstance(x, AccentCommand)]
    keyed = Conductor(Mapping("keyboard"), 1, BPM)
    keyed.press(0.0, Binding("gesture", "gesture 1", form=1, facing=1, duration=4), 0)
    (key_accent,) = [x for x in keyed.due(0.0) if isinstance(x, AccentCommand)]
    assert key_accent.source == "key" and ac.KINDS[key_accent.kind] == "jaw"


@pytest.mark.parametrize("pad", PADS)
def test_a_hit_changes_the_head_in_the_very_next_frame(pad: int) -> None:
    run = wired()
    for k in range(10):
        run.step(k / FPS, [])
    hit = note(10.4 / FPS, pad)  # mid-frame, off the grid
    t = bench.first_differing_frame(run.director, run.conductor, hit, FPS)
    assert t == pytest.approx(11 / FPS)
    assert run.director.t == pytest.approx(9 / FPS)  # the arguments were copies


def test_without_accents_a_hit_waiting_for_its_line_leaves_the_next_frames_alone() -> None:
    run = wired(0.0)
    for k in range(12):
        run.step(k / FPS, [])
    hit = note(12.4 / FPS, 36)  # early for the line at 0.25 s = frame 15: waits for it
    # the step starts on its line from the pose of that instant: it shows a frame later
    t = bench.first_differing_frame(run.director, run.conductor, hit, FPS)
    assert t == pytest.approx(16 / FPS)


def test_accents_leave_every_action_as_it_was() -> None:
    with_accents, without = groove_runs()
    assert [f.actions for f in with_accents] == [f.actions for f in without]
    assert sum(len(f.actions) for f in without) > 20


def test_accents_never_move_a_foot_and_never_stretch_a_bone() -> None:
    with_accents, without = groove_runs()
    changed = 0
    body = adult()
    rest = np.array([body.segment(j) for j in range(1, len(PARENTS))])
    for a, b in zip(with_accents, without, strict=True):
        # the legs (feet included) of every dancer are bit for bit those without accents
        assert np.array_equal(a.poses.positions[:, LEG_JOINTS], b.poses.positions[:, LEG_JOINTS])
        assert np.array_equal(a.poses.positions[:, 0], b.poses.positions[:, 0])  # pelvis
        p = a.poses.positions
        bones = np.linalg.norm(p[:, 1:] - p[:, list(PARENTS[1:])], axis=-1)
        np.testing.assert_allclose(bones, np.broadcast_to(rest, bones.shape), atol=1e-9)
        changed += not np.array_equal(a.poses.held_at, b.poses.held_at)
    assert changed > len(without) // 2  # and the accents did move the heads


def test_accents_keep_the_chest_and_head_joints_in_their_range() -> None:
    with_accents, _ = groove_runs()
    body = adult()
    for j in (INDEX["chest"], INDEX["head"]):
        local = np.stack([f.poses.local[:, j] for f in with_accents])
        cos = np.clip((np.trace(local, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
        assert np.arccos(cos).max() <= body.ball_max[j] + 1e-9
    for f in with_accents:
        assert np.all((f.poses.face >= 0.0) & (f.poses.face <= 1.0))


def test_the_face_snaps_the_jaw_and_flashes_the_eyes_and_gltf_carries_it() -> None:
    def run_with(pad: int | None) -> tuple[GltfRecorder, list[Frame]]:
        run = wired()
        recorder = GltfRecorder(run.director.dancers)
        out = []
        for k in range(12):
            events = [note(5.5 / FPS, pad, 127)] if pad is not None and k == 6 else []
            frame = run.step(k / FPS, events)
            recorder.add(frame.t, frame.poses)
            out.append(frame)
        return recorder, out

    plain, _ = run_with(None)
    snare, snare_frames = run_with(38)
    crash, _ = run_with(49)
    heads = np.array([0])
    # the jaw starts at once (the first frame after the hit) and snaps open within a few
    # frames (50 ms), not in one step (``core.accent.FACE_RISE_OMEGA``)
    jaw = np.array([f.poses.face[0, ac.FACE_JAW] for f in snare_frames])
    assert np.all(jaw[:6] == 0.0) and 0.0 < jaw[6] < 0.25 * jaw.max() and jaw[6:10].max() > 0.4
    assert np.all(np.diff(jaw[6:9]) > 0.0)
    mouth = [expression(f.t, f.poses, heads)[1][0] for f in snare_frames]
    assert max(mouth[6:10]) > mouth[5] + 0.3
    a, b, c = plain.animation(), snare.animation(), crash.animation()
    assert np.all(b.mouth[6:10, 0] > a.mouth[6:10, 0]) and np.array_equal(b.mouth[:6], a.mouth[:6])
    assert (b.mouth[6:10, 0] - a.mouth[6:10, 0]).max() > 0.3
    assert (c.blink[6:10, 0] - a.blink[6:10, 0]).max() > 0.25


def test_accented_runs_are_deterministic() -> None:
    events = busy_groove(2.0)
    first = [f.poses.positions for f in frames(wired(1.0), events, 2.0)]
    again = [f.poses.positions for f in frames(wired(1.0), events, 2.0)]
    assert all(np.array_equal(x, y) for x, y in zip(first, again, strict=True))


# -- the measurements ---------------------------------------------------------------------


def test_the_bundled_session_marks_every_hit_in_the_next_frame() -> None:
    marks = bench.session_marks(FPS, seconds=12.0)
    res = bench.summary(marks, FPS)
    assert res["hits"] >= 10 and res["unanswered"] == 0
    assert res["share"] >= bench.TARGET_SHARE
    assert res["frames_max"] == 0  # the first frame at or after the hit
    assert res["latency_ms"]["max"] < 1e3 / FPS
    off = bench.summary(bench.session_marks(FPS, 0.0, seconds=12.0), FPS)
    assert off["share"] < 0.5  # without accents most hits leave no mark in two frames


def test_a_mark_is_measured_against_the_run_without_the_hit() -> None:
    recording = load_midi(bundled.resolve(bundled.SESSION, bench.SESSION))
    stage = load_stage(bundled.resolve(bundled.STAGE, bench.SESSION_STAGE))
    run = bench.start_replay(recording, default_mapping(), stage)
    frame = run.step(0.0, [])
    assert bench.head_difference(frame, frame, 0) == (0.0, 0.0, 0.0)
    assert not bench.head_pose_differs(frame, frame, 0)
    mark = bench.HitMark(0.0, "step", 1.0, 0, 0.0, math.radians(5.0), 0.0)
    assert mark.visible and not bench.HitMark(0.0, "step", 1.0, 0, 0.019, 0.08, 0.08).visible


@pytest.mark.parametrize(
    ("text", "where", "phrase"),
    [
        ("[notes]\n36 = { command = 'step', accent = 1.5 }\n", "[notes].36.accent", "0..1"),
        ("[notes]\n36 = { command = 'step', accent = 'big' }\n", "[notes].36.accent", "a number"),
        ("[notes]\n36 = { command = 'step', accent = true }\n", "[notes].36.accent", "a number"),
        (
            "[notes]\n36 = { command = 'step', accent_kind = 'wiggle' }\n",
            "[notes].36.accent_kind",
            "nod, jaw, shake, ear",
        ),
        ("[notes]\n36 = { accent = 0.5 }\n", "[notes].36", "needs a command"),
        ("[notes]\n36 = { command = 'stepp' }\n", "[notes].36.command", "unknown command"),
        ("[notes]\n36 = { command = 'step', size = 1 }\n", "[notes].36", "key 'size'"),
        ("[controls]\n4 = { command = 'timing' }\n", "[controls].4", "found a table"),
        (
            "[[route]]\nchannel = 2\n[route.notes]\n38 = { command = 'gesture 1', accent = 2 }\n",
            "[[route]] 1.notes.38.accent",
            "0..1",
        ),
    ],
)
def test_a_bad_pad_accent_names_the_place(text: str, where: str, phrase: str) -> None:
    with pytest.raises(MappingError) as info:
        parse_mapping(text, "pads.toml")
    assert info.value.where == where
    assert phrase in info.value.reason


def test_the_mapping_readme_examples_of_pad_accents_load() -> None:
    readme = (bundled.folder(bundled.MAPPING) / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```toml\n(.*?)```", readme, re.S)
    first = parse_mapping(blocks[0], "mappings/README.md")
    assert first.notes[57].accent == 0.5 and first.notes[57].command == "accent"
    assert accent_kind(first.notes[55]) == "shake" and first.notes[55].command == "step"
    pads = parse_mapping(blocks[1], "mappings/README.md")
    assert [pads.notes[n].accent for n in (38, 42, 51)] == [0.5, 0.0, 1.0]
    assert [accent_kind(pads.notes[n]) for n in (38, 42, 51)] == ["jaw", "nod", "jaw"]
    assert accent_kind(default_mapping().notes[51]) == "shake"  # the ride, without the key


def test_a_tom_flicks_both_ears_back_in_the_window_and_in_the_gltf() -> None:
    run = wired()
    recorder = GltfRecorder(run.director.dancers)
    tom = []
    for k in range(14):
        frame = run.step(k / FPS, [note(5.5 / FPS, 43, 127)] if k == 6 else [])
        recorder.add(frame.t, frame.poses)
        tom.append(frame)
    heads = np.array([0])
    amounts = np.array([ear_amount(f.poses, heads)[0] for f in tom])
    peak = int(np.argmax(amounts))  # the flick rises over a few frames, then eases back
    assert np.all(amounts[:6] == 0.0) and amounts[6] > 0.0 and 7 <= peak <= 10
    assert amounts[peak] > 0.4 and amounts[13] < amounts[peak]
    model = lion_head_model(PALETTES[0])
    bones = lion_bones(tom[peak].poses, tom[peak].t)[0]
    head_inv = np.linalg.inv(bones[LION_HEAD])
    for ear, bone in zip(model.ears, (L_EAR, R_EAR), strict=True):
        pos = ear.mesh.positions.astype(np.float64)
        tip = pos[np.argmax(np.linalg.norm(pos - ear.pivot, axis=1))]
        moved = (head_inv @ bones[bone] @ np.append(tip, 1.0))[:3]  # in the head's frame
        assert moved[2] < tip[2] - 0.05  # back
        np.testing.assert_allclose(
            np.linalg.norm(moved - ear.pivot), np.linalg.norm(tip - ear.pivot)
        )
    left, right = model.ears
    np.testing.assert_allclose(right.pivot, left.pivot * [-1.0, 1.0, 1.0])
    glb = read_glb(format_glb(run.director.body, run.director.dancers, recorder.animation()))
    (animation,) = glb.doc["animations"]
    for side, ear in zip("lr", model.ears, strict=True):
        node = glb.node_index(f"lion0_lion_head.{side}_ear")
        (channel,) = [c for c in animation["channels"] if c["target"]["node"] == node]
        q = glb.accessor(animation["samplers"][channel["sampler"]]["output"]).astype(np.float64)
        angle = 2.0 * np.arctan2(q[:, :3] @ ear.axis, q[:, 3])
        np.testing.assert_allclose(angle, amounts * ear.max_angle, atol=1e-5)


def test_bench_accent_is_a_bench_entry_and_reports_pass_and_fail() -> None:
    from rhycap_live.cli import main

    assert main(["bench", "accent", "--bogus"]) == 2
    marks = [bench.HitMark(0.1, "step", 5.0, 0, 0.05, 0.2, 0.0)] * 99
    marks.append(bench.HitMark(0.2, "gesture", None, None, 0.0, 0.0, 0.0))
    row = {"what": "made up", **bench.summary(marks, FPS)}
    assert row["share"] == pytest.approx(0.99) and row["unanswered"] == 1
    lines = bench.report_lines({"rows": [row]})
    assert "groove: no sessions (--groove DIR" in lines[3]  # none measured: how to add them
    (line,) = lines[4:]
    assert "marked  99.0% PASS" in line and line.count("FAIL") == 1  # one hit unanswered


def test_bench_accent_finds_the_groove_sessions_beside_a_checkout_or_where_told(
    tmp_path: Path,
) -> None:
    default = bench.default_groove()
    beside = Path(bench.__file__).resolve().parents[3] / "shared" / "data" / "groove"
    assert default == (beside if beside.is_dir() else None)
    (tmp_path / "a" / "b").mkdir(parents=True)
    for name in ("a/b/2.mid", "a/1.mid", "notes.txt"):
        (tmp_path / name).write_bytes(b"")
    assert bench.groove_sessions(tmp_path) == [tmp_path / "a/1.mid", tmp_path / "a/b/2.mid"]
    assert bench.groove_sessions(None) == [] == bench.groove_sessions(tmp_path / "gone")
