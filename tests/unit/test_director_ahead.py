"""Starting an instant's commands ahead of their time (``Director.work_ahead``, in the wait
after a frame): the frame of the instant takes the work over, and the frames are the same,
bit for bit, as when nothing is done ahead; a command for the instant, or before it, makes
the director start it again at its time."""

from __future__ import annotations

import time as real_time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pytest
from manual_time import ManualTime

from rhycap_live.app import build_director, goal_commands
from rhycap_live.bench.planner import troupe_stage
from rhycap_live.core.commands import ActionCommand, GoalCommand, PlaySettings, script_commands
from rhycap_live.core.director import Director, Frame, default_starts
from rhycap_live.core.mapping import Mapping
from rhycap_live.core.navigation import PlanKey, PlanLike
from rhycap_live.core.planner import Planner
from rhycap_live.core.script import ActionCode
from rhycap_live.core.stage import LionSpec, Stage
from rhycap_live.formats.bundled import PLAY, bundled_file
from rhycap_live.formats.play import load_play
from rhycap_live.run.clock import WallClock
from rhycap_live.run.loop import Run, run_frames
from rhycap_live.run.sinks import TraceSink
from rhycap_live.run.source import Source, conductor_for

FPS = 60.0
STEP = ActionCode(1, 1, 5, 4)


def parts(n: int | None) -> Callable[[], bool]:
    """A ``more`` that allows ``n`` parts of work ahead (None: as many as there are)."""
    left = [n]

    def more() -> bool:
        if left[0] is None:
            return True
        left[0] -= 1
        return left[0] >= 0

    return more


def troupe(lions: int = 4) -> Director:
    """``lions`` lions walking the procession on a small troupe stage, moved by goal keys
    (so instants of steps, gestures, goals and, on arrival, finales)."""
    stage = troupe_stage(lions, width=10.0, depth=14.0, discs=3, capacity=lions,
                         goal_keys=(4.0, 8.0))  # fmt: skip
    director = build_director(stage)
    play = load_play(bundled_file(PLAY, "procession"))
    director.schedule(script_commands([play] * 2, range(lions), PlaySettings())[0])
    director.schedule(goal_commands(stage, lambda beat: beat * 60.0 / play.tempo_bpm))
    return director


def run(director: Director, frames: int, ahead: int | str | None) -> list[Frame]:
    """``frames`` frames; after each, work ahead ``ahead`` parts ("none": not at all)."""
    out = []
    for k in range(frames):
        out.append(director.advance(k / FPS))
        if ahead != "none":
            director.work_ahead(parts(ahead))  # type: ignore[arg-type]
    return out


def assert_same(a: list[Frame], b: list[Frame]) -> None:
    assert len(a) == len(b)
    for fa, fb in zip(a, b, strict=True):
        for name in ("positions", "local", "held_at", "face", "clamped"):
            np.testing.assert_array_equal(getattr(fa.poses, name), getattr(fb.poses, name))
        np.testing.assert_array_equal(fa.facing, fb.facing)
        assert fa.actions == fb.actions
        assert [(p.t, p.lion, p.goal, p.path, p.reason) for p in fa.plans] == [
            (p.t, p.lion, p.goal, p.path, p.reason) for p in fb.plans
        ]


@pytest.mark.parametrize("ahead", [1, 3, None])
def test_working_ahead_in_parts_gives_the_same_frames_bit_for_bit(ahead: int | None) -> None:
    plain = run(troupe(), 600, "none")
    worked = troupe()
    frames = run(worked, 600, ahead)
    assert_same(frames, plain)
    assert worked.taken_ahead >= 8 and worked.dropped_ahead == 0
    assert sum(len(f.plans) for f in frames) >= 8  # the goal keys' plans among them


def test_finales_scheduled_by_an_instant_worked_ahead_play_as_they_would() -> None:
    """Lions arriving near their goals: the step that arrives schedules the finale (in
    the fork that started it ahead); the frame that takes it over schedules it here."""

    def near() -> Director:
        lions = (LionSpec((0.0, 0.0, 0.0), goal=(0.0, 2.0)),
                 LionSpec((3.0, 0.0, 0.0), goal=(3.5, 2.5)))  # fmt: skip
        director = build_director(Stage((-6.0, -6.0, 6.0, 6.0), 0.05, (), lions))
        play = load_play(bundled_file(PLAY, "procession"))
        director.schedule(script_commands([play], range(2), PlaySettings())[0])
        return director

    plain = run(near(), 400, "none")
    worked = near()
    frames = run(worked, 400, 2)
    assert_same(frames, plain)
    finales = [a for f in frames for a in f.actions if a.source == "finale"]
    assert {a.dancer for a in finales} == {0, 2} and worked.taken_ahead > 0


@pytest.mark.parametrize("before", [0.0, 0.01])
def test_a_command_for_the_instant_worked_ahead_makes_it_start_at_its_time(
    before: float,
) -> None:
    """A pad for the very instant worked ahead (or one ``before`` it) drops the work done
    ahead; the frames are those of a director that never worked ahead."""
    plain, worked = troupe(), troupe()
    first = run(plain, 40, "none")
    assert_same(run(worked, 40, None), first)
    upcoming = worked.upcoming(1e9)[0]
    assert worked.pending == plain.pending
    pad = ActionCommand(upcoming.t - before, 0, "stance", STEP, 112.0, 0.5, 0.5, "midi")
    for director in (plain, worked):
        director.schedule([pad])
    assert worked.dropped_ahead == 1
    later = [k / FPS for k in range(40, 200)]
    assert_same([worked.advance(t) for t in later], [plain.advance(t) for t in later])


def test_an_instant_that_fails_ahead_fails_in_its_own_frame() -> None:
    """A goal command without a stage raises: not in the wait after the frame before, but
    when its frame starts it (as it does without working ahead)."""
    director = Director(default_starts(1))
    director.schedule([GoalCommand(0.5, 0, (1.0, 1.0))])
    director.advance(0.0)
    director.work_ahead(parts(None))  # nothing raised here
    for k in range(1, 30):
        director.advance(k / FPS)
    with pytest.raises(ValueError, match="needs a stage"):
        director.advance(30 / FPS)


def test_the_loop_works_ahead_on_the_wall_clock_and_the_trace_bytes_stay(
    tmp_path: Path,
) -> None:
    """A play on the troupe stage run by ``run_frames``: on file time, on file time working
    ahead two parts a frame, and on a (stepped) wall clock, which works ahead in every
    wait and has the poses solved in a second process: the same trace, byte for byte."""

    def trace(name: str, clock: WallClock | None, ahead: int | None) -> bytes:
        director = troupe()
        conductor = conductor_for(director, Mapping("keyboard"), 112.0, "play")
        path = tmp_path / f"{name}.jsonl"
        summary = run_frames(
            Run(
                director,
                Source(conductor),
                FPS,
                10.0,
                [lambda: TraceSink(path, FPS, director, {})],
                clock=clock,
                ahead=None if ahead is None else (lambda: parts(ahead)),
            )
        )
        assert (director.taken_ahead > 0) == (clock is not None or ahead is not None)
        # on the wall clock a second process solves the poses once it has started
        assert (summary.worker_poses > 0) == (clock is not None), summary.worker_poses
        return path.read_bytes()

    time = StartingTime()
    plain = trace("file", None, None)
    assert trace("ahead", None, 2) == plain
    assert trace("wall", WallClock(time, time.sleep), None) == plain


class StartingTime(ManualTime):
    """Manual time whose first ``real_s`` seconds also pass on the real clock: the pose
    process (a real one, at idle priority) gets the time it takes to start even on a loaded
    machine, where a run of manual time alone can end before it has answered once."""

    def __init__(self, real_s: float = 3.0) -> None:
        super().__init__()
        self.until = self.now + real_s

    def sleep(self, seconds: float) -> None:
        if self.now < self.until:
            real_time.sleep(max(seconds, 1e-4))
        super().sleep(seconds)


class Service:
    """A ``PlanService`` in this process: answers every key asked at the next call (or,
    ``silent``, never)."""

    def __init__(self, planner: Planner, silent: bool = False) -> None:
        self.planner, self.silent = planner, silent
        self.asked: list[PlanKey] = []
        self.answered = 0

    def ask(self, keys: Sequence[PlanKey]) -> None:
        self.asked += [k for k in keys if k not in self.asked]

    def answers(self) -> list[tuple[PlanKey, PlanLike]]:
        if self.silent:
            return []
        out = [(k, self.planner.plan(*k[1:])) for k in self.asked]
        self.answered += len(out)
        self.asked = []
        return out


@pytest.mark.parametrize("silent", [False, True])
def test_plans_from_a_service_change_nothing_and_a_silent_one_neither(silent: bool) -> None:
    """The goal keys' plans, and the replans wanted at the steps' starts (a step that
    strays, a lion stuck behind another), asked of a service and kept when it answers: the
    frames are those made without one; an instant whose goals or steps wait for their plans
    is not started ahead, and when no plan comes its frame plans them (the same frames
    still)."""
    plain = run(troupe(), 600, "none")
    worked = troupe()
    nav = worked.navigator
    assert nav is not None and isinstance(nav.planner, Planner)
    p = nav.planner  # the service plans as the navigator does (its room, edge, narrow)
    service = Service(Planner(p.stage, p.radius, narrow=p.narrow, edge=p.edge), silent)
    frames = []
    for k in range(600):
        frames.append(worked.advance(k / FPS))
        worked.work_ahead(parts(None), service)
    assert_same(frames, plain)
    assert nav.ahead_used == (0 if silent else 8)  # every goal key's, when answered
    # and replans wanted at steps' starts (one made ahead may be taken by a fork dropped)
    assert service.answered >= (0 if silent else 8 + nav.wanted_ahead)
    assert (nav.wanted_ahead == 0) if silent else (nav.wanted_ahead >= 1)
    assert worked.taken_ahead >= 6


def test_a_budget_does_not_start_a_part_as_long_as_the_last_that_would_overrun() -> None:
    """``run.loop.budget``: 2 ms; parts of 0.6 ms: a third is started (1.2 ms spent, it
    would end at 1.8), a fourth not (it would end at 2.4); a part of 1.2 ms is not followed
    by another; and no part is started that would end past the frame's time."""
    from rhycap_live.run.loop import budget

    clock = [0.0]
    more = budget(0.002, now=lambda: clock[0])
    calls = []
    for part in (0.0, 0.0006, 0.0006, 0.0006):
        clock[0] += part
        calls.append(more())
    assert calls == [True, True, True, False]
    clock[0] = 0.0
    more = budget(0.002, now=lambda: clock[0])
    assert more()
    clock[0] += 0.0012
    assert not more()  # 1.2 ms spent, and as long again would end at 2.4 ms
    clock[0] = 0.0
    more = budget(0.002, left=lambda: 0.0003, now=lambda: clock[0])
    assert more()
    clock[0] += 0.0005
    assert not more()  # only 0.3 ms left before the frame
