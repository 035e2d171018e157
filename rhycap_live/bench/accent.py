"""Benchmark of the accent layer (``rhycap-live bench accent``): does every hit mark the
lion, and how soon?

Each mapped hit of a replayed session is measured against the same run without it: at the
hit, the director and the conductor are copied, the copy is fed everything but that hit,
and both go on frame by frame through the real pipeline (``Conductor.feed`` -> ``due`` ->
``Director.schedule`` -> ``advance``, as ``app.replay`` runs them). Two numbers per hit:

- **latency**: from the hit's time to the first frame whose head pose (the head dancer's
  joints, the lion head he holds, its face) differs from the run without it, in
  milliseconds and in frames after the first frame at or after the hit;
- **mark**: over the first ``MARK_FRAMES`` frames from the hit, how far the lion head moved
  (metres) and turned (radians), and how far its jaw turned (radians), against the run
  without it. A hit leaves a visible mark when one of them reaches ``HEAD_MOVE_M`` or
  ``TURN_RAD``.

Targets (issue 10): a visible mark for at least 99% of the mapped hits of the bundled
session, and hit -> first differing frame p99 within one frame period + 3 ms. The live
port's own latency is measured by ``bench live``; :func:`first_differing_frame` is the
piece it needs for the rest.
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..app import OPEN_STAGE, build_director, goal_commands, grid_beat_time, load_phrases
from ..core.conductor import Conductor
from ..core.director import Director, Frame
from ..core.events import MidiEvent
from ..core.mapping import Mapping
from ..core.stage import Stage
from ..formats import bundled
from ..formats.mapping import default_mapping
from ..formats.smf import Recording, load_midi
from ..formats.stage import load_stage
from ..run.source import conductor_for
from ..scene.lion_head import JAW_ANGLE, expression
from .report import banner, bench_parser, machine, parse, spread_ms, verdict, write_json

Array = NDArray[np.float64]

#: A visible mark: the lion head moves this far (metres) or it or its jaw turns this far.
HEAD_MOVE_M = 0.02
TURN_RAD = math.radians(5.0)
#: ... within this many frames from the hit (the first at or after it counts as 1).
MARK_FRAMES = 2
#: How many frames to wait for a difference before calling a hit unanswered.
MAX_WAIT_FRAMES = 60
#: The share of mapped hits that must leave a visible mark.
TARGET_SHARE = 0.99
#: Hit -> first differing frame, p99 within one frame period plus this, milliseconds.
TARGET_SLACK_MS = 3.0
#: The bundled session and its stage; the Groove sessions (if there) replay on the open stage.
SESSION = "courtyard_jam"
SESSION_STAGE = "courtyard"
FPS = (60.0, 120.0)


# -- comparing frames --------------------------------------------------------------------


def head_difference(a: Frame, b: Frame, lion: int) -> tuple[float, float, float]:
    """How ``lion``'s head differs between frames ``a`` and ``b`` of the same instant:
    ``(metres the lion head moved, radians it turned, radians its jaw turned)``."""
    row = 2 * lion
    heads = np.array([row])
    move = float(np.linalg.norm(a.poses.held_at[row] - b.poses.held_at[row]))
    rel = a.poses.held_rot[row].T @ b.poses.held_rot[row]
    turn = float(np.arccos(np.clip((np.trace(rel) - 1.0) * 0.5, -1.0, 1.0)))
    mouth_a = expression(a.t, a.poses, heads)[1]
    mouth_b = expression(b.t, b.poses, heads)[1]
    jaw = float(abs(mouth_a[0] - mouth_b[0])) * JAW_ANGLE
    return move, turn, jaw


def head_pose_differs(a: Frame, b: Frame, lion: int) -> bool:
    """Whether ``lion``'s head pose differs at all between frames ``a`` and ``b``: the head
    dancer's joints, the lion head he holds or the accent on its face."""
    row = 2 * lion
    pa, pb = a.poses, b.poses
    return not (
        np.array_equal(pa.positions[row], pb.positions[row])
        and np.array_equal(pa.held_at[row], pb.held_at[row])
        and np.array_equal(pa.held_rot[row], pb.held_rot[row])
        and np.array_equal(pa.face_of(np.array([row])), pb.face_of(np.array([row])))
    )


# -- the pipeline, frame by frame ---------------------------------------------------------


@dataclass
class ReplayRun:
    """A director and its conductor stepped frame by frame as ``app.replay`` does:
    ``step(t, events)`` feeds the events that came since the last frame and advances."""

    director: Director
    conductor: Conductor

    def step(self, t: float, events: Sequence[MidiEvent]) -> Frame:
        for event in events:
            self.conductor.feed(event)
        self.director.schedule(self.conductor.due(t))
        return self.director.advance(t)

    def fork(self) -> ReplayRun:
        return copy.deepcopy(self)


def first_differing_frame(
    director: Director,
    conductor: Conductor,
    hit: MidiEvent,
    fps: float,
    later: Sequence[MidiEvent] = (),
    max_frames: int = MAX_WAIT_FRAMES,
) -> float | None:
    """The time (seconds) of the first frame whose head pose differs from the same run
    without ``hit``, or None within ``max_frames``. ``director`` and ``conductor`` (wired as a
    run wires them) have run up to the last frame before ``hit.t``; frames are at
    ``k / fps``; ``later`` are the events that follow (time order), fed to both runs. The
    arguments are not changed (both runs are copies)."""
    lion = conductor.mapping.lion(hit)
    with_hit = ReplayRun(director, conductor).fork()
    without = with_hit.fork()
    k = math.ceil(hit.t * fps - 1e-9)
    pending = [hit, *later]
    rest = list(later)
    for i in range(max_frames):
        t = (k + i) / fps
        due = [e for e in pending if e.t <= t + 1e-12]
        pending = pending[len(due) :]
        due_without = [e for e in rest if e.t <= t + 1e-12]
        rest = rest[len(due_without) :]
        a = with_hit.step(t, due)
        b = without.step(t, due_without)
        if head_pose_differs(a, b, lion):
            return t
    return None


@dataclass
class _Branch:
    """The run without one hit, followed next to the main run."""

    run: ReplayRun
    hit: MidiEvent
    lion: int
    first_k: int
    frames: int = 0
    differs_k: int | None = None
    mark: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    @property
    def done(self) -> bool:
        return self.frames >= MARK_FRAMES and (
            self.differs_k is not None or self.frames >= MAX_WAIT_FRAMES
        )


@dataclass(frozen=True)
class HitMark:
    """What one mapped hit did: its time, kind of command, its latency to the first
    differing frame (ms; None: no difference within ``MAX_WAIT_FRAMES``), the frames after
    the first frame at or after it, and its mark (metres moved, radians turned, jaw)."""

    t: float
    command: str
    latency_ms: float | None
    frames: int | None
    move: float
    turn: float
    jaw: float

    @property
    def visible(self) -> bool:
        return self.move >= HEAD_MOVE_M or self.turn >= TURN_RAD or self.jaw >= TURN_RAD


def start_replay(
    recording: Recording, mapping: Mapping, stage: Stage, accent: float | None = None
) -> ReplayRun:
    """The director and conductor of a replay of ``recording`` on ``stage`` (as
    ``app.replay`` sets them up, on the file's tempo map)."""
    director = build_director(stage)
    bpm = recording.tempos[0][1]
    conductor = conductor_for(director, mapping, bpm, "file", load_phrases(mapping), accent)
    conductor.follow_tempo_map(recording.tempos, "file")
    director.schedule(goal_commands(stage, grid_beat_time(conductor)))
    return ReplayRun(director, conductor)


def hit_marks(
    recording: Recording,
    mapping: Mapping,
    stage: Stage,
    fps: float = 60.0,
    accent: float | None = None,
    seconds: float | None = None,
) -> list[HitMark]:
    """Replay ``recording`` through ``mapping`` on ``stage`` at ``fps`` (the accent level
    ``accent``, None the default; the first ``seconds`` only if given) and measure every
    mapped hit that reaches a lion against the same run without it."""
    main = start_replay(recording, mapping, stage, accent)
    events = [e for e in recording.events if seconds is None or e.t <= seconds]
    end = (events[-1].t if events else 0.0) + (MAX_WAIT_FRAMES + 1) / fps
    branches: list[_Branch] = []
    out: list[HitMark] = []
    cursor = 0
    for k in range(math.floor(end * fps) + 1):
        t = k / fps
        start = cursor
        while cursor < len(events) and events[cursor].t <= t:
            cursor += 1
        window = events[start:cursor]
        for event in window:
            binding = mapping.note(event)
            lion = mapping.lion(event)
            if binding is not None and 0 <= lion < main.director.lions:
                branch = _Branch(main.fork(), event, lion, k)
                branches.append(branch)
        frame = main.step(t, window)
        for branch in branches:
            own = [e for e in window if e is not branch.hit] if branch.first_k == k else window
            other = branch.run.step(t, own)
            branch.frames += 1
            if branch.differs_k is None and head_pose_differs(frame, other, branch.lion):
                branch.differs_k = k
            if branch.frames <= MARK_FRAMES:
                diff = head_difference(frame, other, branch.lion)
                branch.mark = [max(m, d) for m, d in zip(branch.mark, diff, strict=True)]
        for branch in [b for b in branches if b.done]:
            branches.remove(branch)
            out.append(_result(branch, mapping, fps))
    out += [_result(b, mapping, fps) for b in branches]
    return sorted(out, key=lambda m: m.t)


def _result(branch: _Branch, mapping: Mapping, fps: float) -> HitMark:
    binding = mapping.note(branch.hit)
    k = branch.differs_k
    return HitMark(
        t=branch.hit.t,
        command=binding.command if binding is not None else "",
        latency_ms=None if k is None else 1e3 * (k / fps - branch.hit.t),
        frames=None if k is None else k - branch.first_k,
        move=branch.mark[0],
        turn=branch.mark[1],
        jaw=branch.mark[2],
    )


def summary(marks: Sequence[HitMark], fps: float) -> dict[str, Any]:
    """The share of visible marks and the latency's p50 / p99 / max (ms) of ``marks``."""
    answered = np.array([m.latency_ms for m in marks if m.latency_ms is not None])
    frames = np.array([m.frames for m in marks if m.frames is not None])
    visible = sum(m.visible for m in marks)
    budget = 1e3 / fps + TARGET_SLACK_MS

    return {
        "fps": fps,
        "hits": len(marks),
        "visible": visible,
        "share": visible / len(marks) if marks else None,
        "unanswered": len(marks) - int(answered.size),
        "latency_ms": spread_ms(answered),
        "frames_max": int(frames.max()) if frames.size else None,
        "budget_ms": budget,
    }


def session_marks(
    fps: float = 60.0, accent: float | None = None, seconds: float | None = None
) -> list[HitMark]:
    """:func:`hit_marks` of the bundled session on its stage, the default mapping."""
    recording = load_midi(bundled.bundled_file(bundled.SESSION, SESSION))
    stage = load_stage(bundled.bundled_file(bundled.STAGE, SESSION_STAGE))
    return hit_marks(recording, default_mapping(), stage, fps, accent, seconds)


def default_groove() -> Path | None:
    """``../shared/data/groove`` beside a source checkout of the project (the Groove MIDI
    Dataset's sessions); None from an installed package, or when it is absent."""
    project = Path(__file__).resolve().parents[2]
    folder = project.parent / "shared" / "data" / "groove"
    return folder if (project / "pyproject.toml").is_file() and folder.is_dir() else None


def groove_sessions(folder: Path | None) -> list[Path]:
    """The MIDI files under ``folder`` (none when it is None or absent), in name order."""
    return sorted(folder.rglob("*.mid")) if folder is not None and folder.is_dir() else []


def groove_marks(
    path: Path, fps: float = 60.0, accent: float | None = None, seconds: float | None = None
) -> list[HitMark]:
    """:func:`hit_marks` of a Groove session on the open stage, the default mapping."""
    return hit_marks(load_midi(path), default_mapping(), OPEN_STAGE, fps, accent, seconds)


# -- the report -----------------------------------------------------------------------------


def bench_accent(quick: bool = False, groove_folder: Path | None = None) -> dict[str, Any]:
    """Every number of the report: the bundled session at 60 and 120 fps, and without
    accents (``--accent 0``, for comparison), and the Groove sessions under
    ``groove_folder`` at 60 fps (their first 20 s; 8 s each and only two of them when
    ``quick``)."""
    seconds = 12.0 if quick else None
    out: dict[str, Any] = {"session": SESSION, "rows": []}
    for fps in FPS:
        out["rows"].append(
            {"what": f"{SESSION} accent default", **summary(session_marks(fps, None, seconds), fps)}
        )
    baseline = summary(session_marks(60.0, 0.0, seconds), 60.0)
    out["rows"].append({"what": f"{SESSION} --accent 0", "baseline": True, **baseline})
    groove = groove_sessions(groove_folder)[: 2 if quick else None]
    marks: list[HitMark] = []
    for path in groove:
        marks += groove_marks(path, 60.0, None, 8.0 if quick else 20.0)
    if groove:
        row = summary(marks, 60.0)
        out["rows"].append({"what": f"groove ({len(groove)} sessions)", **row})
    out["groove_folder"] = None if groove_folder is None else str(groove_folder)
    return out


def report_lines(res: dict[str, Any]) -> list[str]:
    """The report's lines: one row per run, with PASS/FAIL against the two targets."""
    lines = [
        "accent: every mapped hit against the same run without it (real conductor + director)",
        f"  visible mark: the lion head moves >= {100 * HEAD_MOVE_M:g} cm or it or its jaw turns"
        f" >= {math.degrees(TURN_RAD):g} deg within {MARK_FRAMES} frames;"
        f" target >= {100 * TARGET_SHARE:g}% of the mapped hits",
        "  latency: hit -> first frame whose head pose differs; target p99 <= a frame + "
        f"{TARGET_SLACK_MS:g} ms",
    ]
    if not any(row["what"].startswith("groove") for row in res["rows"]):
        lines.append(
            "  groove: no sessions (--groove DIR: a folder of .mid files, such as the Groove"
            " MIDI Dataset's)"
        )
    for row in res["rows"]:
        lat = row["latency_ms"]
        share = row["share"]
        shown = "-" if share is None else f"{100 * share:.1f}%"
        p99 = lat["p99"]
        ok_share = share is not None and share >= TARGET_SHARE
        ok_lat = p99 is not None and p99 <= row["budget_ms"] and row["unanswered"] == 0

        def ms(v: float | None) -> str:
            return "-" if v is None else f"{v:.1f}"

        # the run without accents is there to compare with (what the lion did before)
        base = row.get("baseline", False)
        lines.append(
            f"  {row['what']:<30} {row['fps']:>5.0f} fps  {row['hits']:>5} hits  marked {shown:>6}"
            f" {'(no target)' if base else verdict(ok_share)}  latency p50 {ms(lat['p50'])}"
            f" p99 {ms(p99)} max {ms(lat['max'])} ms (budget {row['budget_ms']:.1f})"
            f" {'(no target)' if base else verdict(ok_lat)}  unanswered {row['unanswered']}"
        )
    return lines


def _parser() -> argparse.ArgumentParser:
    parser = bench_parser(
        "rhycap-live bench accent",
        "Does every drum hit mark the lion, and in which frame?",
        "the first seconds only",
    )
    parser.add_argument(
        "--groove",
        metavar="DIR",
        type=Path,
        default=default_groove(),
        help="a folder of drum sessions (.mid) to measure too (default: ../shared/data/groove"
        " beside a checkout)",
    )
    return parser


def run(argv: Sequence[str] | None = None) -> int:
    """``rhycap-live bench accent [--quick] [--groove DIR] [--json FILE]``: prints the
    report; 0 when it
    ran (targets met or not), 2 on bad arguments, 1 when the bundled session is missing."""
    args = parse(_parser(), argv)
    if isinstance(args, int):
        return args
    out: dict[str, Any] = {"machine": machine(), "quick": args.quick}
    banner("accent benchmark", args.quick, out["machine"])
    try:
        out["accent"] = bench_accent(args.quick, args.groove)
    except FileNotFoundError as exc:
        print(f"rhycap-live bench accent: {exc}", file=sys.stderr)
        return 1
    print()
    print("\n".join(report_lines(out["accent"])))
    write_json(args.json, out)
    return 0
