"""Reading traces back (``formats.trace_reader``) and scoring constructed ones (``scoring``).

The traces here are written with the trace format's own line makers, so they are what a run
writes; the motion in them is made so that each measure's answer is known.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rhycap_live.core.body import INDEX, JOINTS
from rhycap_live.core.conductor import HitRecord
from rhycap_live.core.director import ActionRecord, Dancer
from rhycap_live.formats import trace
from rhycap_live.formats.bundled import PLAY, bundled_file
from rhycap_live.formats.play import load_play
from rhycap_live.formats.trace_reader import TraceError, read_run
from rhycap_live.scoring import score_run, score_trace

FPS = 100.0
T0 = 0.5 / FPS  # pair speeds sit at frame midpoints
PERIOD = 0.5
SECONDS = 3.75
DANCERS = [Dancer(0, 0, "head"), Dancer(1, 0, "tail")]


def _frames(slide: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Times ``(F,)`` and joints ``(F, 2, J, 3)``: every joint swings along z with its speed
    minima at ``T0 + k PERIOD``; the ankles stay at the floor height, the left ankle of
    both dancers sliding along x at ``slide`` m/s."""
    t = np.arange(round(SECONDS * FPS) + 1) / FPS
    pos = np.zeros((t.size, 2, len(JOINTS), 3))
    pos[..., 1] = np.linspace(0.08, 1.6, len(JOINTS))[None, None, :]
    pos[..., 2] = (0.3 * np.cos(np.pi * (t - T0) / PERIOD))[:, None, None]
    for ankle in ("l_ankle", "r_ankle"):
        pos[:, :, INDEX[ankle], 1] = 0.08
        pos[:, :, INDEX[ankle], 2] = 0.0
    pos[:, :, INDEX["l_ankle"], 0] = slide * t[:, None]
    return t, pos


def _write(
    path: Path,
    hits: list[float] = (),  # type: ignore[assignment]
    slide: float = 0.0,
    clamped_frames: tuple[int, ...] = (),
    actions: tuple[ActionRecord, ...] = (),
    header: dict[str, object] | None = None,
) -> Path:
    """A trace of :func:`_frames`, with mapped hits at ``hits`` seconds (before the frame
    they fall before), the clamped frames flagged and the action lines before frame 0."""
    t, pos = _frames(slide)
    lines = [trace.header_line(FPS, DANCERS, {"tail_distance": 0.78, **(header or {})})]
    lines += [trace.action_line(a) for a in actions]
    pending = sorted(hits)
    facing = np.tile([0.0, 1.0], (2, 1))
    for k, when in enumerate(t):
        while pending and pending[0] <= when:
            h = pending.pop(0)
            lines.append(trace.hit_line(HitRecord(h, "kit", 10, 36, 100, "step", h, source="midi")))
        clamped = np.zeros((2, 4), dtype=bool)
        clamped[1, 3] = k in clamped_frames
        lines.append(trace.frame_line(when, pos[k], facing, clamped))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_a_trace_reads_back_as_arrays(tmp_path: Path) -> None:
    path = _write(tmp_path / "t.jsonl", hits=[0.5], clamped_frames=(3, 7))
    run = read_run(path)
    t, pos = _frames()
    assert run.times == pytest.approx(t)
    assert run.joints == pytest.approx(np.round(pos, 5))
    assert run.clamped.nonzero()[0].tolist() == [3, 7]
    assert [(h.t, h.command, h.note) for h in run.hits] == [(0.5, "step", 36)]
    assert run.joint_names == list(JOINTS)


def test_a_frame_without_clamped_limbs_is_written_as_before() -> None:
    pos, facing = np.zeros((2, len(JOINTS), 3)), np.tile([0.0, 1.0], (2, 1))
    plain = trace.frame_line(0.5, pos, facing)
    assert trace.frame_line(0.5, pos, facing, np.zeros((2, 4), dtype=bool)) == plain
    assert "clamped" not in plain
    flagged = np.zeros((2, 4), dtype=bool)
    flagged[1, 2] = True
    assert json.loads(trace.frame_line(0.5, pos, facing, flagged))["clamped"] == [[1, "l_leg"]]


def test_motion_on_the_hits_scores_one_and_50_ms_late_hits_exp_minus_half(
    tmp_path: Path,
) -> None:
    beats = list(T0 + PERIOD * np.arange(8))
    on = score_trace(_write(tmp_path / "on.jsonl", hits=beats))
    assert on.music == "hits" and on.music_beats == 8
    assert on.beat_alignment == pytest.approx(1.0, abs=1e-9)
    assert on.beat_distance_median_s == pytest.approx(0.0, abs=1e-9)
    late = score_trace(_write(tmp_path / "late.jsonl", hits=[b + 0.05 for b in beats]))
    assert late.beat_alignment == pytest.approx(math.exp(-0.5), abs=1e-5)
    assert on.motion_beats == 8
    assert on.beat_alignment_chance == pytest.approx(late.beat_alignment_chance)  # the same motion
    assert on.foot_skate_mean_mps == 0.0 and on.clamped_frames == 0


def test_a_planted_foot_sliding_at_a_tenth_and_clamped_frames(tmp_path: Path) -> None:
    clamped = tuple(range(0, 376, 4))  # 94 of 376 frames
    result = score_trace(
        _write(tmp_path / "s.jsonl", hits=[1.0], slide=0.1, clamped_frames=clamped)
    )
    # both dancers: the left ankle slides at 0.1 m/s, the right stands still
    assert result.foot_skate_max_mps == pytest.approx(0.1, abs=1e-4)
    assert result.foot_skate_mean_mps == pytest.approx(0.05, abs=1e-4)
    assert result.planted_share == 1.0
    assert result.clamped_frames == 94 and result.clamped_share == pytest.approx(94 / 376)


def _action(kind: str, dancer: int, start: float, end: float, posers: tuple[str, ...]):
    return ActionRecord(dancer, kind, "4164", start, start + 0.7 * (end - start), end, 0.6, 0.5,
                        120.0, posers, "midi")  # fmt: skip


def test_accents_on_the_grid(tmp_path: Path) -> None:
    """At 120 BPM a sixteenth is 0.125 s. An aim (PH1 PH1) peaks at its end; a step's
    landing (PF3) at three quarters of its action phase."""
    aim = ("PH1", "PH1")
    step = ("PT1", "PT2", "PF2", "PT3", "PF1", "PF3", "PT1")
    actions = (
        _action("gesture", 0, 0.5, 1.0, aim),  # apex 1.0: on a line
        _action("gesture", 0, 1.0, 1.505, aim),  # apex 1.505: 5 ms off, on the grid
        _action("gesture", 0, 1.6, 2.02, aim),  # apex 2.02: 20 ms off
        # landing at 2.0 + 0.35 + 0.15 * 3 / 4 = 2.4625: 37.5 ms before the line at 2.5
        _action("stance", 0, 2.0, 2.5, step),
        _action("stance", 1, 2.0, 2.5, step),  # the tail's copy: not counted again
        _action("gesture", 0, 3.0, 3.5, ("PH9",)),  # not a composed action
        _action("gesture", 0, 3.5, 9.0, aim),  # apex after the last frame: not danced
    )
    result = score_trace(_write(tmp_path / "a.jsonl", hits=[0.0], actions=actions))
    assert (result.actions, result.actions_on_grid, result.actions_unknown) == (4, 2, 1)
    assert result.on_grid_share == 0.5


@pytest.mark.parametrize(
    ("text", "where", "says"),
    [
        ("", "", "empty"),
        ("not json\n", "line 1", "not JSON"),
        ('{"type":"header"}\n', "line 1", "not a rhycap-trace file"),
        (None, "line 3", "not JSON"),
        (None, "line 4", "joints must be (2, 15, 3)"),
        (None, "line 4", "'t' must be a finite number"),
        (None, "line 4", "is not after the last"),
        (None, "line 4", "a hit's 't' must be a finite number"),
        (None, "", "no frame lines"),
    ],
)
def test_bad_traces_are_named_by_file_and_line(
    tmp_path: Path, text: str | None, where: str, says: str
) -> None:
    good = _write(tmp_path / "good.jsonl").read_text().splitlines()
    header, frame = good[0], json.loads(good[1])
    if text is None:
        damaged = {
            "not JSON": [header, good[1], '{"type": "frame", "t": 0.2,'],
            "joints must be (2, 15, 3)": [
                header,
                good[1],
                good[2],
                json.dumps({**frame, "t": 9.0, "joints": [[[0, 0, 0]]]}),
            ],
            "'t' must be a finite number": [
                header,
                good[1],
                good[2],
                json.dumps({**frame, "t": "soon"}),
            ],
            "is not after the last": [header, good[1], good[2], good[1]],
            "a hit's 't' must be a finite number": [
                header,
                good[1],
                good[2],
                '{"type":"hit","note":36}',
            ],
            "no frame lines": [header],
        }[says]
        text = "\n".join(damaged) + "\n"
    bad = tmp_path / "bad.jsonl"
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(TraceError) as err:
        read_run(bad)
    message = str(err.value)
    assert message.startswith(f"{bad}: {where + ': ' if where else ''}"), message
    assert says in message


def test_the_plays_are_the_music_of_a_run_that_names_them(tmp_path: Path) -> None:
    sneaking = bundled_file(PLAY, "sneaking_lion")
    play = load_play(sneaking)
    named = {"plays": [{"title": play.title, "source": str(sneaking),
                        "tempo_bpm": play.tempo_bpm, "columns": play.columns}]}  # fmt: skip
    path = _write(tmp_path / "p.jsonl", hits=[0.5, 1.0], header=named)
    on_plays = score_trace(path)
    step = 60.0 / (4 * play.tempo_bpm)
    columns = {h.column for hits in play.beats.values() for h in hits if h.column * step <= SECONDS}
    assert on_plays.music == "plays" and on_plays.music_beats == len(columns)
    assert score_trace(path, "hits").music_beats == 2
    named["plays"][0]["columns"] = 32
    with pytest.raises(TraceError, match="has changed since the run"):
        score_trace(_write(tmp_path / "q.jsonl", header=named))


def test_not_utf8_and_missing_files(tmp_path: Path) -> None:
    binary = tmp_path / "b.jsonl"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(TraceError, match="not UTF-8"):
        read_run(binary)
    with pytest.raises(TraceError, match="no such file"):
        read_run(tmp_path / "none.jsonl")
    with pytest.raises(TraceError, match="names no plays"):
        score_run(read_run(_write(tmp_path / "t.jsonl")), "plays")
