"""Wiring: run the director from a source (play scripts for now) into sinks (trace, BVH, glTF).

Headless runs advance the director at a fixed step as fast as the CPU allows; frame ``k``
is at ``t = k / fps``.
"""

from __future__ import annotations

import contextlib
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from .core.body import adult
from .core.commands import (
    Command,
    GoalCommand,
    PlaySettings,
    beats_to_seconds,
    script_commands,
)
from .core.conductor import Conductor, HitRecord
from .core.director import Director, Frame, LionStart, default_starts
from .core.mapping import Mapping
from .core.navigation import Navigator
from .core.planner import Planner
from .core.script import Play
from .core.stage import Stage
from .formats import bundled, bvh, gltf, trace
from .formats.errors import UserInputError
from .formats.play import load_play
from .formats.smf import Recording


@dataclass(frozen=True)
class RunOptions:
    """What a headless run does (CLI options of ``play``)."""

    settings: PlaySettings = field(default_factory=PlaySettings)
    fps: float = 60.0
    seconds: float | None = None
    trace: Path | None = None
    #: ``--export`` files in order: ``.glb`` the troupe as glTF, anything else a BVH stem.
    exports: tuple[Path, ...] = ()
    stage: Stage | None = None
    goal: tuple[float, float] | None = None
    #: In a window without ``--seconds``: go on after the end until the window is closed
    #: (the lion idles and the keys still drive it).
    until_closed: bool = False


@dataclass
class RunSummary:
    """What a run produced, for the CLI to report."""

    frames: int = 0
    seconds: float = 0.0
    actions: int = 0
    clamped_frames: int = 0
    hits: int = 0
    refusals: list[str] = field(default_factory=list)
    #: What the conductor told (a tap the file's tempo map overrides, a missing phrase).
    messages: list[str] = field(default_factory=list)
    trace: Path | None = None
    bvh: list[Path] = field(default_factory=list)
    glb: list[Path] = field(default_factory=list)


def frame_count(seconds: float, fps: float) -> int:
    """Frames of a run of ``seconds`` at ``fps``, both ends included (``t = 0 .. seconds``)."""
    return math.floor(seconds * fps + 1e-9) + 1


def load_plays(paths: list[Path]) -> list[Play]:
    """Load every play first, so a bad file fails before any output is written."""
    return [load_play(p) for p in paths]


#: The stage used when only ``--goal`` is given: 12 m x 12 m, open, one lion at the origin.
OPEN_STAGE = Stage(bounds=(-6.0, -6.0, 6.0, 6.0), cell=0.05)


def resolve_stage(options: RunOptions, plays: list[Play]) -> Stage | None:
    """The stage of a run: ``--stage``, else the first play's ``[stage]``, else the open
    stage when a ``--goal`` is given, else none. ``--goal`` replaces the first lion's goal."""
    stage = options.stage
    if stage is None:
        stage = next((p.stage for p in plays if p.stage is not None), None)
    if stage is None and options.goal is not None:
        stage = OPEN_STAGE
    if stage is not None and options.goal is not None:
        first = replace(stage.lions[0], goal=options.goal)
        stage = replace(stage, lions=(first, *stage.lions[1:]))
    return stage


def build_director(stage: Stage | None) -> Director:
    """A director for one lion without a stage, or for the stage's troupe."""
    if stage is None:
        return Director(default_starts(1))
    body = adult()
    navigator = Navigator(Planner(stage, body.radius), [s.goal for s in stage.lions], body.radius)
    starts = [LionStart(*s.start) for s in stage.lions]
    return Director(starts, body, navigator=navigator, finales=[s.finale for s in stage.lions])


def goal_commands(stage: Stage, beat_time: Callable[[float], float]) -> list[GoalCommand]:
    """The stage's goal keys as timed commands; ``beat_time(b)`` is when ``b`` quarter
    notes of the run have passed, seconds (a play listing's tempos, a file's tempo map)."""
    return [
        GoalCommand(beat_time(key.beat), lion, key.at)
        for lion, spec in enumerate(stage.lions)
        for key in spec.goal_keys
    ]


def grid_beat_time(conductor: Conductor) -> Callable[[float], float]:
    """``beat_time`` on a conductor's free grid (its tempo as set so far)."""
    return lambda beat: conductor.free.line_time(round(4 * beat))


#: Something that, before the frame at ``t``, hands over hits to trace and commands to run.
Feeder = Callable[[float], tuple[list[HitRecord], list[Command]]]

#: The floor drawn under a run without a stage: 30 m x 30 m around the origin.
SHOW_FLOOR = Stage(bounds=(-15.0, -15.0, 15.0, 15.0), cell=0.1)


@dataclass
class Show:
    """What a window or an offline render watches, and what its keys may steer.

    Attributes:
        director: the run's director (read only: the view draws its frames).
        stage: the stage to draw (``SHOW_FLOOR`` for a run without one).
        conductor: the run's conductor; keys and clicks go through it like pad hits.
        plays: the plays of the run (their beat tracks sound), in order.
        recording: the recorded session a replay plays (its hits sound), if any.
        seconds: how long the run lasts (None: until stopped).
        fps: the simulation's frames per second.
        ports: each MIDI port's ``(name, state)`` (live only).
        settings: the run's tempo, exaggeration and timing overrides.
        clock: the run's wall clock in seconds (live: the ports' clock); None lets a
            windowed view start its own at the first frame.
    """

    director: Director
    stage: Stage
    conductor: Conductor
    plays: list[Play] = field(default_factory=list)
    recording: Recording | None = None
    seconds: float | None = None
    fps: float = 60.0
    ports: Callable[[], list[tuple[str, str]]] = list
    settings: PlaySettings = field(default_factory=PlaySettings)
    clock: Callable[[], float] | None = None


class View(Protocol):
    """A window or an offline render: it watches every frame and may pace the run."""

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None: ...

    def pace(self, t: float) -> bool:
        """Called before the frame at ``t``: wait for it if the view runs on the wall clock
        (pumping its events meanwhile); False stops the run."""
        ...

    def close(self, failed: bool) -> None:
        """The run is over (``failed``: it stopped on an error; drop unfinished files)."""
        ...


#: Makes the view of a run once its director, stage and conductor exist.
ViewFactory = Callable[[Show], View]


def run_plays(
    plays: list[Play], options: RunOptions, view: ViewFactory | None = None
) -> RunSummary:
    """Play ``plays`` one after another (on a stage if one is given: every lion of its
    troupe plays them); write the trace and the export. With a ``view``, its keys reach
    the lions through a conductor on the first play's tempo."""
    stage = resolve_stage(options, plays)
    director = build_director(stage)
    commands, total = script_commands(plays, range(director.lions), options.settings)
    director.schedule(commands)
    if stage is not None:
        director.schedule(
            goal_commands(stage, lambda b: beats_to_seconds(plays, options.settings, b))
        )
    seconds = total if options.seconds is None else options.seconds
    run_for = None if options.until_closed and options.seconds is None else seconds
    header: dict[str, Any] = {"plays": [_play_header(p) for p in plays]}
    if view is None:
        return run_frames(director, stage, run_for, options, header, None)
    bpm = options.settings.tempo_bpm or (plays[0].tempo_bpm if plays else 100.0)
    accent = options.settings.accent
    conductor = Conductor(Mapping("keyboard"), director.lions, bpm, "play", accent=accent)
    conductor.busy = director.busy_until

    def feed(t: float) -> tuple[list[HitRecord], list[Command]]:
        return [], conductor.due(t)

    show = Show(
        director,
        stage or SHOW_FLOOR,
        conductor,
        plays,
        None,
        seconds,
        options.fps,
        settings=options.settings,
    )
    return run_frames(director, stage, run_for, options, header, feed, view=view(show))


def replay(
    recording: Recording, mapping: Mapping, options: RunOptions, view: ViewFactory | None = None
) -> RunSummary:
    """Replay a MIDI recording through ``mapping`` on file time, headless: the same
    conductor as a live kit, its grid the file's tempo map (or its MIDI clock)."""
    stage = resolve_stage(options, []) or OPEN_STAGE
    director = build_director(stage)
    first_bpm = options.settings.tempo_bpm or recording.tempos[0][1]
    phrases = load_phrases(mapping)
    accent = options.settings.accent
    conductor = Conductor(mapping, director.lions, first_bpm, "file", phrases, accent)
    conductor.busy = director.busy_until
    if options.settings.tempo_bpm is None:  # else --tempo: a free grid that taps move
        conductor.follow_tempo_map(recording.tempos, "file")
    director.schedule(goal_commands(stage, grid_beat_time(conductor)))  # the file's beats
    events = recording.events
    cursor = 0

    def feed(t: float) -> tuple[list[HitRecord], list[Command]]:
        nonlocal cursor
        hits = []
        while cursor < len(events) and events[cursor].t <= t:
            hit = conductor.feed(events[cursor])
            cursor += 1
            if hit is not None:
                hits.append(hit)
        return hits, conductor.due(t)

    # a bar after the last event, so the last actions finish; at least a frame, so the
    # last event comes before a frame however fast the file's tempo
    tail = max(16 * 60.0 / (4.0 * conductor.bpm(recording.length)), 1.0 / options.fps)
    seconds = options.seconds if options.seconds is not None else recording.length + tail
    run_for = None if options.until_closed and options.seconds is None else seconds
    header: dict[str, Any] = {
        "recording": {"source": recording.source, "length": round(recording.length, 6)},
        "mapping": {"name": mapping.name, "source": mapping.source},
    }
    shown = None
    if view is not None:
        shown = view(
            Show(
                director,
                stage,
                conductor,
                [],
                recording,
                seconds,
                options.fps,
                ports=lambda: [(Path(recording.source).name, "replaying")],
                settings=options.settings,
            )
        )
    summary = run_frames(director, stage, run_for, options, header, feed, view=shown)
    summary.messages = list(conductor.messages)
    return summary


def load_phrases(mapping: Mapping) -> dict[str, Play | str]:
    """The plays a mapping's ``phrase`` pads name, loaded now (so a hit never reads a
    file mid-show); a file that cannot be loaded maps to its one-line error, which the
    show reports when the pad is hit. A file is found as ``play`` finds it: from the working
    folder, else among the bundled plays (``plays/lion_awakes.toml`` or ``lion_awakes``)."""
    files = {b.file for b in mapping.bindings() if b.command == "phrase" and b.file}
    out: dict[str, Play | str] = {}
    for name in sorted(files):
        try:
            out[name] = load_play(bundled.resolve(bundled.PLAY, name))
        except UserInputError as err:
            out[name] = str(err)
    return out


def _play_header(p: Play) -> dict[str, Any]:
    return {"title": p.title, "source": p.source, "tempo_bpm": p.tempo_bpm, "columns": p.columns}


class Exports:
    """The run's ``--export`` files: each format's frames are collected once however many
    files ask for it (``observe`` each frame), and every file is written at the end."""

    def __init__(self, paths: Sequence[Path], director: Director, fps: float) -> None:
        self.director = director
        self.fps = fps
        self.glb = [p for p in paths if p.suffix.lower() == ".glb"]
        self.bvh = [p for p in paths if p.suffix.lower() != ".glb"]
        self.recorder = gltf.GltfRecorder(director.dancers) if self.glb else None
        self.roots: list[NDArray[np.float64]] = []
        self.locals: list[NDArray[np.float64]] = []

    def observe(self, frame: Frame) -> None:
        if self.recorder is not None:
            self.recorder.add(frame.t, frame.poses)
        if self.bvh:
            self.roots.append(frame.poses.root)
            self.locals.append(frame.poses.local)

    def write(self, summary: RunSummary) -> None:
        """Write every file (none when no frame ran) and list them in ``summary``."""
        director = self.director
        if self.recorder is not None and len(self.recorder):
            animation = self.recorder.animation()
            for path in self.glb:
                path.parent.mkdir(parents=True, exist_ok=True)
                gltf.write_glb(path, director.body, director.dancers, animation)
                summary.glb.append(path)
        if self.roots:
            root, local = np.stack(self.roots), np.stack(self.locals)
            dancers = [(d.lion, d.role) for d in director.dancers]
            for stem in self.bvh:
                paths = bvh.bvh_paths(stem, dancers)
                for d, path in zip(director.dancers, paths, strict=True):
                    path.parent.mkdir(parents=True, exist_ok=True)
                    bvh.write_bvh(path, director.body, root[:, d.id], local[:, d.id], self.fps)
                summary.bvh += paths


def run_frames(
    director: Director,
    stage: Stage | None,
    seconds: float | None,
    options: RunOptions,
    header: dict[str, Any],
    feed: Feeder | None,
    pace: Callable[[float], bool] | None = None,
    view: View | None = None,
) -> RunSummary:
    """Advance ``director`` frame by frame at ``options.fps`` for ``seconds`` (None: until
    ``pace`` says stop), feeding it from ``feed`` first if given, writing the trace as it
    goes and the export at the end. ``pace(t)`` (live) waits for the wall clock to reach
    ``t`` and returns False to stop; without it frames run as fast as the CPU allows. A
    ``view`` watches every frame (and, without a ``pace``, paces the run); it is closed at
    the end."""
    if view is not None and pace is None:
        pace = view.pace
    frames = None if seconds is None else frame_count(seconds, options.fps)
    summary = RunSummary()
    exports = Exports(options.exports, director, options.fps)
    header = {**header, "tail_distance": director.tail_distance}
    if stage is not None:
        header["stage"] = trace.stage_header(stage, director.body.radius)
    with contextlib.ExitStack() as stack:
        if view is not None:
            closing = view
            stack.push(lambda kind, *_: closing.close(kind is not None))
        writer = None
        if options.trace is not None:
            writer = stack.enter_context(trace.TraceWriter(options.trace))
            writer.write(trace.header_line(options.fps, director.dancers, header))
        for k in itertools.count():
            if frames is not None and k >= frames:
                break
            t = k / options.fps
            if pace is not None and not pace(t):
                break
            hits: list[HitRecord] = []
            if feed is not None:
                hits, commands = feed(t)
                director.schedule(commands)
            frame = director.advance(t)
            if view is not None:
                view.observe(frame, hits)
            summary.frames += 1
            summary.seconds = t
            summary.actions += len(frame.actions)
            summary.hits += len(hits)
            summary.refusals += [
                f"t={p.t:.2f}s lion {p.lion}: {p.reason}" for p in frame.plans if p.path is None
            ]
            summary.clamped_frames += int(frame.poses.clamped.any())
            if writer is not None:
                for hit in hits:
                    writer.write(trace.hit_line(hit))
                for plan in frame.plans:
                    writer.write(trace.plan_line(plan))
                for action in frame.actions:
                    writer.write(trace.action_line(action))
                writer.write(trace.frame_line(frame.t, frame.poses.positions, frame.facing))
            exports.observe(frame)
    summary.trace = options.trace
    exports.write(summary)
    return summary
