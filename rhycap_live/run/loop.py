"""The frame loop of every run (play, replay, live, in a window or not).

Frame ``k`` is at ``t = k / fps``. Each pass of the loop handles the display's events, then
runs every frame due by the clock's now, back to back (file time: all of them; the wall
clock: those whose time has come, catching up after a slow draw and never skipping one),
and then lets the display draw the newest frame (at most once a display period). A frame:
the director prepares it with the commands known before it (``Source.ahead``,
``Director.prepare``: on the wall clock ahead, while the loop waits for the frame's time),
the source hands over the hits that came and what they bring, the director schedules that
and advances (the new hits' accents), and every sink observes the frame. Preparing ahead or
not gives the same frames, bit for bit (file time runs the same steps without the wait).
The first frame is prepared before the clock starts. On the wall clock the rest of each
wait, up to ``AHEAD_BUDGET_S``, goes to
``Director.work_ahead`` (the goals' plans and the next instant's steps, on a fork the
instant's frame takes over): that too leaves every frame as it would be without it.
When drawing is slow, draws are dropped, never frames, so the show keeps the drummer's time.
With ``--av-offset`` a display's run goes that far ahead of the wall clock
(``clock.AheadClock``): each frame is made and drawn early, the hits keep their stamps.
"""

from __future__ import annotations

import contextlib
import gc
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from time import perf_counter

from ..core.conductor import HitRecord
from ..core.director import Director, Frame
from ..core.planner import Planner
from .clock import AheadClock, Clock, FileClock
from .plan_worker import PlanWorker
from .pose_worker import PoseWorker
from .profile import Profile
from .sinks import Display, Sink, SinkFactory
from .source import Source

#: A frame is due when its time is at most this much after now, seconds (float slack).
DUE_SLACK = 1e-9
#: On the wall clock, how much of the wait before a frame the loop may spend starting the
#: next instant's commands ahead of their time (``Director.work_ahead``), seconds, and how
#: long before the frame's time it stops doing so.
AHEAD_BUDGET_S = 0.002
AHEAD_MARGIN_S = 0.003
#: On the wall clock, how often the loop polls the live ports while it waits, seconds.
LISTEN_S = 0.002
#: How many planner refusals a summary lists (a blocked goal refuses every step for hours).
REFUSALS_KEPT = 50


@dataclass
class RunSummary:
    """What a run produced, for the CLI to report."""

    frames: int = 0
    seconds: float = 0.0
    actions: int = 0
    clamped_frames: int = 0
    hits: int = 0
    #: The first ``REFUSALS_KEPT`` planner refusals; ``refused`` counts them all.
    refusals: list[str] = field(default_factory=list)
    refused: int = 0
    #: What the conductor told (a tap the file's tempo map overrides, a missing phrase).
    messages: list[str] = field(default_factory=list)
    trace: Path | None = None
    bvh: list[Path] = field(default_factory=list)
    glb: list[Path] = field(default_factory=list)
    #: ``--profile``: the time per stage of the frame loop.
    profile: Profile | None = None
    #: On the wall clock: how long the run took, seconds (None on file time).
    wall_seconds: float | None = None
    #: How many times the display drew (0 without one).
    draws: int = 0
    #: On the wall clock: the frames whose poses the pose worker solved.
    worker_poses: int = 0

    def add(self, frame: Frame, hits: Sequence[HitRecord]) -> None:
        """Count one frame and the hits before it."""
        self.frames += 1
        self.seconds = frame.t
        self.actions += len(frame.actions)
        self.hits += len(hits)
        for p in frame.plans:
            if p.path is None:
                self.refused += 1
                if len(self.refusals) < REFUSALS_KEPT:
                    self.refusals.append(f"t={p.t:.2f}s lion {p.lion}: {p.reason}")
        self.clamped_frames += int(frame.poses.clamped.any())


def budget(
    seconds: float,
    left: Callable[[], float] | None = None,
    now: Callable[[], float] = perf_counter,
) -> Callable[[], bool]:
    """The ``more`` of one ``Director.work_ahead``: True while the time spent since this was
    made, plus as long again as the last part took (the time since the previous call), is
    within ``seconds``, and that last part's length is within ``left()`` (the seconds left
    before the frame's time, less ``AHEAD_MARGIN_S``), so a part that would likely overrun
    is not started. ``now``: the clock (seconds) that measures the parts."""
    start = now()
    last = start

    def more() -> bool:
        nonlocal last
        t = now()
        part, last = t - last, t
        if t - start + part > seconds:
            return False
        return left is None or part <= left()

    return more


def _left(clock: Clock, t: float) -> float:
    """Seconds left for work ahead before the frame at ``t`` (less ``AHEAD_MARGIN_S``)."""
    return t - AHEAD_MARGIN_S - clock.now()


def frame_count(seconds: float, fps: float) -> int:
    """Frames of a run of ``seconds`` at ``fps``, both ends included (``t = 0 .. seconds``)."""
    return math.floor(seconds * fps + 1e-9) + 1


@dataclass
class Run:
    """One run: a source, the director, a clock and the sinks.

    Attributes:
        director: the simulation.
        source: what is due by each frame (hits and commands).
        fps: frames per second of the simulation.
        seconds: how long the run lasts (None: until ``stop`` or the display closes).
        sinks: makers of the outputs, opened in this order in one ``ExitStack`` (a display
            among them is pumped and drawn by the loop).
        clock: the run's clock; None: the display's wall clock if one is shown, else file
            time.
        stop: asked once a pass; True ends the run (SIGINT/SIGTERM in a live show).
        summary: what the run did (sinks that write files list them in it).
        ahead: on file time, the ``more`` of each frame's ``Director.work_ahead`` (made
            anew for each frame; tests give so many parts a frame); None: no work ahead.
            The wall clock always works ahead, within ``AHEAD_BUDGET_S`` of each wait.
            Working ahead or not gives the same frames, bit for bit.
        plan_worker: when working ahead on a stage, make the plans ahead in a second
            process (``run.plan_worker``) rather than in the show's.
        pose_worker: on the wall clock, have each frame's poses solved in a second process
            (``run.pose_worker``), asked in the wait before the frame, rather than in the
            show's. Either gives the same frames, bit for bit.
        present_ahead_s: ``--av-offset``: with a display on the wall clock, make each frame
            this much before its time (``run.clock.AheadClock``), so the picture reaches
            a drummer behind a lagging display on time; seconds, negative: late.
    """

    director: Director
    source: Source
    fps: float
    seconds: float | None
    sinks: list[SinkFactory] = field(default_factory=list)
    clock: Clock | None = None
    stop: Callable[[], bool] = lambda: False
    summary: RunSummary = field(default_factory=RunSummary)
    ahead: Callable[[], Callable[[], bool]] | None = None
    plan_worker: bool = True
    pose_worker: bool = True
    present_ahead_s: float = 0.0


def _name(sink: Sink) -> str:
    return str(getattr(sink, "name", type(sink).__name__))


def run_frames(run: Run) -> RunSummary:
    """Run ``run`` to its end (see the module's doc); returns its summary. The sinks are
    closed at the end, with ``failed`` set when the run stopped on an error."""
    summary = run.summary
    director, source, fps = run.director, run.source, run.fps
    frames = None if run.seconds is None else frame_count(run.seconds, fps)
    profile = summary.profile
    with contextlib.ExitStack() as stack:
        sinks: list[Sink] = []
        for make in run.sinks:
            sink = make()
            stack.push(lambda kind, *_, sink=sink: sink.close(kind is not None))
            sinks.append(sink)
        names = [f"sink {_name(s)}" for s in sinks]
        display = next((s for s in sinks if isinstance(s, Display)), None)
        clock = run.clock or getattr(display, "clock", None) or FileClock()
        wall_clock = clock
        if display is not None and clock.wall and run.present_ahead_s:
            clock = AheadClock(clock, run.present_ahead_s)
        if frames is None and not clock.wall:
            raise ValueError("a run on file time needs a length (seconds)")

        prepared_k, prepared_s = -1, 0.0  # the frame prepared last, and how long it took
        ahead_s = 0.0  # the work ahead done in the wait before the next frame, seconds
        worker = None
        if run.plan_worker and (clock.wall or run.ahead is not None):
            nav = director.navigator
            if nav is not None and isinstance(nav.planner, Planner):
                worker = PlanWorker(nav.planner, director.goals_coming())
                stack.callback(worker.close)
        poses = PoseWorker(director.solver) if run.pose_worker and clock.wall else None
        if poses is not None:
            stack.callback(poses.close)
            stack.callback(setattr, director, "pose_service", None)

        def tell(message: str) -> None:
            summary.messages.append(message)
            source.conductor.messages.append(message)  # on the screen too

        def work_ahead(more: Callable[[], bool]) -> None:
            nonlocal ahead_s, worker
            a0 = perf_counter()
            director.work_ahead(more, worker)
            if worker is not None and worker.failed is not None:
                tell(worker.failed)
                worker = None
            spent = perf_counter() - a0
            ahead_s += spent
            if profile is not None:
                profile.add("ahead", spent)

        def accents_ahead(t: float) -> None:
            nonlocal ahead_s
            a0 = perf_counter()
            director.accents_ahead(source.accents_coming(t), max(0.0, _left(clock, t)))
            spent = perf_counter() - a0
            ahead_s += spent  # work for the frame, done in the wait before it
            if profile is not None:
                profile.add("accents ahead", spent)

        def check_poses() -> None:
            """Give the director the pose worker once it is ready; tell when it fails."""
            nonlocal poses
            if poses is None:
                return
            if poses.failed is not None:
                tell(poses.failed)
                summary.worker_poses = poses.answered
                director.pose_service, poses = None, None
            elif director.pose_service is None and poses.poll_ready():
                director.pose_service = poses

        def prepare(k: int) -> float:
            """``Director.prepare`` of frame ``k`` (once); returns its seconds."""
            nonlocal prepared_k, prepared_s
            if prepared_k != k:
                p0 = perf_counter()
                director.schedule(source.ahead(k / fps))
                director.prepare(k / fps)
                prepared_k, prepared_s = k, perf_counter() - p0
                if profile is not None:
                    profile.add("prepare", prepared_s)
            return prepared_s

        def step(k: int) -> None:
            nonlocal ahead_s
            t = k / fps
            prepared = prepare(k) + ahead_s
            ahead_s = 0.0
            t0 = perf_counter()
            hits, commands = source.due(t)
            t1 = perf_counter()
            director.schedule(commands)
            t2 = perf_counter()
            frame = director.advance(t)
            t3 = perf_counter()
            check_poses()
            if profile is None:
                for sink in sinks:
                    sink.observe(frame, hits)
            else:
                profile.add("poll/feed", t1 - t0)
                profile.add("schedule", t2 - t1)
                profile.add("advance", t3 - t2)
                for sink, name in zip(sinks, names, strict=True):
                    s0 = perf_counter()
                    sink.observe(frame, hits)
                    profile.add(name, perf_counter() - s0)
                profile.add("frame", prepared + perf_counter() - t0)
            summary.add(frame, hits)
            if run.ahead is not None and not clock.wall:
                work_ahead(run.ahead())

        if clock.wall:
            prepare(0)  # the first frame (every lion's first step), before the show starts
            # what was made before the show lives through it: out of the collector's way,
            # so a collection in a frame walks only what the show makes
            gc.collect()
            gc.freeze()
            stack.callback(gc.unfreeze)
        clock.start()
        k = 0
        while frames is None or k < frames:
            if run.stop() or (display is not None and not display.pump()):
                break
            now = clock.now()
            while (frames is None or k < frames) and k / fps <= now + DUE_SLACK:
                step(k)
                k += 1
            if display is not None:
                d0 = perf_counter()
                if display.present(clock.now()):
                    summary.draws += 1
                    if profile is not None:
                        profile.add("draw", perf_counter() - d0)
            if frames is None or k < frames:
                if clock.wall:
                    prepare(k)  # what the frame's hits cannot change, in the wait before it
                    # and the next instant's steps and plans, in what is left
                    work_ahead(budget(AHEAD_BUDGET_S, partial(_left, clock, k / fps)))
                    accents_ahead(k / fps)
                    while clock.now() < k / fps - LISTEN_S:  # stamp hits as they come
                        clock.wait(clock.now() + LISTEN_S)
                        director.await_poses(0.0)  # the pose process's answer, once it came
                        # and solve their accents before the frame, while there is time
                        if source.listen() and clock.now() < k / fps - AHEAD_MARGIN_S:
                            accents_ahead(k / fps)
                clock.wait(k / fps)
        summary.wall_seconds = wall_clock.now() if clock.wall else None
        if poses is not None:
            summary.worker_poses = poses.answered
    return summary
