"""Wiring: every way in (play scripts, a recorded file; live ports in ``live/show.py``)
builds one ``run.loop.Run``: a source, the director, a clock and the sinks (trace, BVH, glTF,
the window or an offline render), and runs its frame loop.

Headless runs advance the director at a fixed step as fast as the CPU allows; frame ``k``
is at ``t = k / fps``. In the window the run follows the wall clock.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

from .core.body import adult
from .core.commands import (
    GoalCommand,
    PlaySettings,
    beats_to_seconds,
    script_commands,
)
from .core.conductor import Conductor, HitRecord
from .core.director import Director, Frame, LionStart, default_starts
from .core.latency import InputLatency
from .core.mapping import Mapping
from .core.navigation import Navigator
from .core.planner import Planner
from .core.script import Play
from .core.stage import Stage
from .formats import bundled, trace
from .formats.errors import UserInputError
from .formats.play import load_play
from .formats.smf import Recording
from .osc.out import DEFAULT_RATE, OscOut, Target, run_unix_time
from .run.clock import Clock, FileClock
from .run.loop import Run, RunSummary, run_frames
from .run.profile import Profile
from .run.sinks import SinkFactory, TraceSink, export_sinks
from .run.source import FileEvents, Source, conductor_for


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
    #: ``--profile``: time each stage of the frame loop and report it at the end.
    profile: bool = False
    #: ``--osc-out`` targets (``osc.out.Target``), and ``--osc-rate``: places a second.
    osc_out: tuple[Target, ...] = ()
    osc_rate: float = DEFAULT_RATE
    #: Latency (``formats.settings``): hits stamped this much earlier (``--midi-offset``);
    #: a window shows its frames this much early (``--av-offset``) and sounds them this
    #: much early (``--audio-offset``; None: as the picture). Seconds.
    midi_offset_s: float = 0.0
    av_offset_s: float = 0.0
    audio_offset_s: float | None = None
    #: ``--clock-out PORT`` of a replay in the window (``live`` opens its own).
    clock_out: str | None = None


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
    planner = Planner(stage, body.clearance, narrow=body.radius, edge=body.radius)
    navigator = Navigator(planner, [s.goal for s in stage.lions], body.radius)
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
        clock: the run's wall clock (live: the one the ports stamp on); None lets a
            windowed view bring its own, started with the first frame.
        sound_lead_s: how much sooner than its frame the window sounds a hit, seconds
            (``--audio-offset`` less ``--av-offset``).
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
    clock: Clock | None = None
    sound_lead_s: float = 0.0


class View(Protocol):
    """A window or an offline render: a sink that watches every frame (the window also
    draws: ``run.sinks.Display``)."""

    def observe(self, frame: Frame, hits: Sequence[HitRecord]) -> None: ...

    def close(self, failed: bool) -> None:
        """The run is over (``failed``: it stopped on an error; drop unfinished files)."""
        ...


#: Makes the view of a run once its director, stage and conductor exist.
ViewFactory = Callable[[Show], View]


def assemble(
    show: Show,
    source: Source,
    options: RunOptions,
    header: dict[str, Any],
    view: ViewFactory | None,
    sinks: Sequence[SinkFactory] = (),
    stage: Stage | None = None,
    seconds: float | None = None,
) -> Run:
    """The run of ``show`` from ``source``: the view first (the slowest to open), then
    ``sinks`` (a live show's recorder, drums out, reports), the trace and the exports.
    ``stage`` is the one the trace names (None: a run without a stage); the run lasts
    ``seconds`` (None: until stopped)."""
    director = show.director
    summary = RunSummary(trace=options.trace, profile=Profile() if options.profile else None)
    if options.audio_offset_s is not None:  # the view's sound, against its picture
        show.sound_lead_s = options.audio_offset_s - options.av_offset_s
    if options.midi_offset_s:
        header = {**header, "midi_offset_ms": round(1000.0 * options.midi_offset_s, 3)}
    made: list[SinkFactory] = []
    opened: list[Any] = []  # the view, once the loop has opened it (its clock, the window's)
    if view is not None:

        def open_view() -> Any:
            opened.append(view(show))
            return opened[-1]

        made.append(open_view)
    made += sinks
    if options.trace is not None:
        path = options.trace
        header = {**header, "tail_distance": director.tail_distance}
        if stage is not None:
            body = director.body
            header["stage"] = trace.stage_header(stage, body.radius, body.clearance)
        made.append(lambda: TraceSink(path, options.fps, director, header, source.trace_lines))
    made += export_sinks(options.exports, director, options.fps, summary.glb, summary.bvh)
    if options.osc_out:
        targets, rate, conductor = options.osc_out, options.osc_rate, source.conductor

        def osc_out() -> OscOut:
            """On the run's clock: live's, else the window's (opened before it), else
            file time."""
            view_clock = getattr(opened[0], "clock", None) if opened else None
            clock = show.clock or view_clock or FileClock()
            return OscOut(targets, conductor, run_unix_time(clock), rate)

        made.append(osc_out)
    if options.clock_out is not None:
        made.append(_clock_out(options.clock_out, source.conductor, opened))
    return Run(
        director,
        source,
        options.fps,
        seconds,
        made,
        show.clock,
        summary=summary,
        present_ahead_s=options.av_offset_s,
    )


def _clock_out(port: str, conductor: Conductor, opened: list[Any]) -> SinkFactory:
    """``--clock-out`` on the window's wall clock (the view, opened before it)."""

    def make() -> Any:
        from .live.clock_out import ClockOutSink, wall_origin
        from .live.ports import pick_api

        clock = getattr(opened[0], "clock", None) if opened else None
        return ClockOutSink(pick_api(None)[1], port, conductor, lambda: wall_origin(clock))

    return make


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
    bpm = options.settings.tempo_bpm or (plays[0].tempo_bpm if plays else 100.0)
    conductor = conductor_for(
        director, Mapping("keyboard"), bpm, "play", accent=options.settings.accent
    )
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
    run = assemble(show, Source(conductor), options, header, view, stage=stage, seconds=run_for)
    return run_frames(run)


def replay(
    recording: Recording, mapping: Mapping, options: RunOptions, view: ViewFactory | None = None
) -> RunSummary:
    """Replay a MIDI recording through ``mapping`` on file time, headless: the same
    conductor as a live kit, its grid the file's tempo map (or its MIDI clock)."""
    stage = resolve_stage(options, []) or OPEN_STAGE
    director = build_director(stage)
    first_bpm = options.settings.tempo_bpm or recording.tempos[0][1]
    phrases = load_phrases(mapping)
    conductor = conductor_for(
        director, mapping, first_bpm, "file", phrases, options.settings.accent
    )
    if options.settings.tempo_bpm is None:  # else --tempo: a free grid that taps move
        conductor.follow_tempo_map(recording.tempos, "file")
    director.schedule(goal_commands(stage, grid_beat_time(conductor)))  # the file's beats
    # a bar after the last event, so the last actions finish; at least a frame, so the
    # last event comes before a frame however fast the file's tempo
    tail = max(16 * 60.0 / (4.0 * conductor.bpm(recording.length)), 1.0 / options.fps)
    seconds = options.seconds if options.seconds is not None else recording.length + tail
    run_for = None if options.until_closed and options.seconds is None else seconds
    header: dict[str, Any] = {
        "recording": {"source": recording.source, "length": round(recording.length, 6)},
        "mapping": {"name": mapping.name, "source": mapping.source},
    }
    show = Show(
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
    source = Source(
        conductor, FileEvents(recording), latency=InputLatency(options.midi_offset_s, mapping)
    )
    summary = run_frames(
        assemble(show, source, options, header, view, stage=stage, seconds=run_for)
    )
    summary.messages = list(conductor.messages)
    return summary


def load_phrases(mapping: Mapping, bundled_too: bool = False) -> dict[str, Play | str]:
    """The plays a mapping's ``phrase`` pads name, loaded now (so a hit never reads a
    file mid-show); a file that cannot be loaded maps to its one-line error, which the
    show reports when the pad is hit. A file is found as ``play`` finds it: from the working
    folder, else among the bundled plays (``plays/lion_awakes.toml`` or ``lion_awakes``).
    ``bundled_too``: every bundled play as well, by its name (what a remote's ``phrase``
    may name without a pad for it)."""
    files = {b.file for b in mapping.bindings() if b.command == "phrase" and b.file}
    if bundled_too:
        files |= set(bundled.bundled_names(bundled.PLAY))
    out: dict[str, Play | str] = {}
    for name in sorted(files):
        try:
            out[name] = load_play(bundled.resolve(bundled.PLAY, name))
        except UserInputError as err:
            out[name] = str(err)
    return out


def _play_header(p: Play) -> dict[str, Any]:
    return {"title": p.title, "source": p.source, "tempo_bpm": p.tempo_bpm, "columns": p.columns}
