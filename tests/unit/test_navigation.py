"""Leading and following on a stage: steering, the tail near obstacles, goal keys, troupes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rhycap_live.core.body import adult
from rhycap_live.core.commands import ActionCommand, GoalCommand, PlaySettings, script_commands
from rhycap_live.core.director import Director, Frame, LionStart
from rhycap_live.core.navigation import (
    ARRIVAL,
    MAX_TURN,
    Navigator,
    point_at,
    project,
    steer,
    trail_point,
)
from rhycap_live.core.planner import Planner
from rhycap_live.core.script import ActionCode
from rhycap_live.core.stage import Box, Circle, LionSpec, Stage
from rhycap_live.formats.play import load_play

PLAYS = Path(__file__).resolve().parents[2] / "plays"
BODY = adult()
R = BODY.radius


def test_project_and_point_at_walk_the_polyline() -> None:
    path = np.array([[0.0, 0.0], [0.0, 2.0], [2.0, 2.0]])
    assert project(path, np.array([0.3, 1.0])) == pytest.approx(1.0)
    assert project(path, np.array([1.0, 2.4])) == pytest.approx(3.0)
    assert point_at(path, 3.5) == pytest.approx([1.5, 2.0])
    assert point_at(path, 99.0) == pytest.approx([2.0, 2.0])


def test_steer_straight_turning_arriving_and_without_a_path() -> None:
    path = np.array([[0.0, 0.0], [0.0, 5.0]])
    straight = steer(path, (0.0, 5.0), np.array([0.0, 0.0]), 0.0, 0.3)
    assert straight.facing == pytest.approx(0.0) and straight.stride == pytest.approx(1.0)
    # a goal behind: turn on the spot, at most MAX_TURN a step
    back = steer(np.array([[0.0, 0.0], [0.0, -5.0]]), (0.0, -5.0), np.zeros(2), 0.0, 0.3)
    assert abs(back.facing) == pytest.approx(MAX_TURN) and back.stride == 0.0
    # close to the goal: the stride shrinks, then stops
    near = steer(path, (0.0, 5.0), np.array([0.0, 4.85]), 0.0, 0.3)
    assert near.stride == 0.0
    close = steer(path, (0.0, 5.0), np.array([0.0, 4.5]), 0.0, 0.3)
    assert 0.0 < close.stride <= 1.0
    # no path: look at the goal, do not walk
    lost = steer(None, (5.0, 0.0), np.zeros(2), 0.0, 0.3)
    assert lost.stride == 0.0 and lost.facing == pytest.approx(MAX_TURN)


def test_trail_point_is_at_the_distance() -> None:
    trail = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    leader = np.array([1.5, 1.0])
    point = trail_point(trail, leader, 0.8)
    assert point is not None
    assert np.linalg.norm(point - leader) == pytest.approx(0.8)
    assert trail_point(trail[:1], np.array([0.1, 0.0]), 5.0) is None


def run_stage(stage: Stage, seconds: float, goals: list[GoalCommand] = ()) -> list[Frame]:
    """Run the procession play (repeated) on ``stage`` at 30 fps."""
    play = load_play(PLAYS / "procession.toml")
    plays = [play] * 8
    navigator = Navigator(Planner(stage, R), [s.goal for s in stage.lions], R)
    starts = [LionStart(*s.start) for s in stage.lions]
    director = Director(starts, BODY, navigator=navigator, finales=[s.finale for s in stage.lions])
    commands, total = script_commands(plays, range(director.lions), PlaySettings())
    director.schedule(commands)
    director.schedule(goals)
    frames = []
    for k in range(int(min(seconds, total) * 30) + 1):
        frames.append(director.advance(k / 30))
    return frames


def pelvises(frames: list[Frame]) -> np.ndarray:
    """(F, N, 2) pelvis positions on the floor."""
    return np.array([f.poses.root[:, [0, 2]] for f in frames])


def step_ends(frames: list[Frame], dancer: int) -> list[float]:
    return [a.t_end for f in frames for a in f.actions if a.dancer == dancer and a.kind == "stance"]


CORNER = Stage(
    bounds=(-4.0, -4.0, 4.0, 4.0),
    cell=0.05,
    # an L-shaped corridor: walls force a sharp left turn
    obstacles=(Box(-4.0, -1.0, 1.0, 4.0), Box(2.6, -4.0, 4.0, 4.0)),
    lions=(LionSpec((1.8, 2.6, np.pi), goal=(-3.0, -2.5)),),
)


@pytest.fixture(scope="module")
def corner_run() -> list[Frame]:
    return run_stage(CORNER, 40.0)


def test_lion_reaches_the_goal_round_a_corner(corner_run: list[Frame]) -> None:
    head = pelvises(corner_run)[:, 0]
    goal = np.array(CORNER.lions[0].goal)
    assert np.min(np.linalg.norm(head - goal, axis=1)) < ARRIVAL + 0.05
    plans = [p for f in corner_run for p in f.plans]
    assert plans and plans[0].t == 0.0 and plans[0].path is not None


def test_finale_plays_on_arrival(corner_run: list[Frame]) -> None:
    finale = [a for f in corner_run for a in f.actions if a.source == "finale"]
    assert [a.code[0] for a in finale] == ["5", "3", "2", "4"]
    arrive = finale[0].t_start
    # after arriving the lion steps on the spot: its steps end where they started
    head = pelvises(corner_run)[:, 0]
    times = np.array([f.t for f in corner_run])
    ends = [t for t in step_ends(corner_run, 0) if t > arrive and t <= times[-1]]
    assert len(ends) > 4
    settled = head[[int(np.argmin(np.abs(times - t))) for t in ends]]
    assert np.ptp(settled, axis=0).max() < 0.08  # frames fall near, not on, the step ends


def test_dancers_stay_clear_of_obstacles(corner_run: list[Frame]) -> None:
    places = pelvises(corner_run).reshape(-1, 2)
    # the enclosing circle may brush an obstacle mid-step, never enter it deeply
    assert CORNER.clearance(places).min() > 0.6 * R


def test_tail_distance_at_step_ends(corner_run: list[Frame]) -> None:
    p = pelvises(corner_run)
    times = np.array([f.t for f in corner_run])
    for t_end in step_ends(corner_run, 1):
        k = int(np.argmin(np.abs(times - t_end)))
        if abs(times[k] - t_end) < 1e-9:
            assert np.linalg.norm(p[k, 0] - p[k, 1]) == pytest.approx(0.78, abs=0.02)


def test_goal_key_replans_and_the_lion_follows() -> None:
    stage = Stage((-5.0, -5.0, 5.0, 5.0), 0.05, (Circle(0.0, 1.0, 0.8),),
                  (LionSpec((0.0, -3.5, 0.0), goal=(0.0, 3.5)),))  # fmt: skip
    frames = run_stage(stage, 30.0, [GoalCommand(4.0, 0, (3.5, -3.0))])
    plans = [p for f in frames for p in f.plans]
    assert [p.goal for p in plans[:2]] == [(0.0, 3.5), (3.5, -3.0)]
    assert plans[1].t == pytest.approx(4.0)
    head = pelvises(frames)[:, 0]
    assert np.min(np.linalg.norm(head - np.array([3.5, -3.0]), axis=1)) < ARRIVAL + 0.05


def test_unreachable_goal_stops_and_looks() -> None:
    walls = (Box(1.0, 1.0, 3.0, 1.2), Box(1.0, 2.8, 3.0, 3.0), Box(1.0, 1.0, 1.2, 3.0),
             Box(2.8, 1.0, 3.0, 3.0))  # fmt: skip
    stage = Stage((-4.0, -4.0, 4.0, 4.0), 0.05, walls, (LionSpec((-2.0, -2.0, 0.0), (2.0, 2.0)),))
    frames = run_stage(stage, 8.0)
    first = frames[0].plans[0]
    assert first.path is None and "walled" in (first.reason or "")
    head = pelvises(frames)[:, 0]
    assert np.linalg.norm(head - head[0], axis=1).max() < 0.4
    # it turns to face the goal (north-east: yaw 45 degrees)
    assert frames[-1].facing[0] @ np.array([np.sqrt(0.5), np.sqrt(0.5)]) > 0.95


def test_two_lions_cross_without_overlap() -> None:
    stage = Stage((-5.0, -5.0, 5.0, 5.0), 0.05, (),
                  (LionSpec((-0.3, -3.5, 0.0), goal=(0.3, 3.5)),
                   LionSpec((0.3, 3.5, np.pi), goal=(-0.3, -3.5))))  # fmt: skip
    frames = run_stage(stage, 40.0)
    p = pelvises(frames)
    for a in (0, 1):
        for b in (2, 3):
            assert np.linalg.norm(p[:, a] - p[:, b], axis=1).min() > 1.5 * R
    assert np.linalg.norm(p[:, 0] - np.array([0.3, 3.5]), axis=1).min() < ARRIVAL + 0.1
    assert np.linalg.norm(p[:, 2] - np.array([-0.3, -3.5]), axis=1).min() < ARRIVAL + 0.1


def test_stage_runs_are_deterministic() -> None:
    a = pelvises(run_stage(CORNER, 6.0))
    b = pelvises(run_stage(CORNER, 6.0))
    assert np.array_equal(a, b)


def test_a_pad_gesture_plays_over_the_finale(corner_run: list[Frame]) -> None:
    """While the lion eats the greens the play's gestures give way, but the drummer's do
    not: a pad gesture at the instant a finale gesture would start plays instead of it."""
    finale = [a for f in corner_run for a in f.actions if a.source == "finale"]
    second = finale[1]
    pad = ActionCommand(second.t_start, 0, "gesture", ActionCode(4, 1, 9, 4), 100.0,
                        0.5, 0.5, "midi")  # fmt: skip
    frames = run_stage(CORNER, second.t_start + 1.0, [pad])  # type: ignore[list-item]
    at = [a for f in frames for a in f.actions if a.kind == "gesture" and a.dancer == 0
          and abs(a.t_start - second.t_start) < 1e-9]  # fmt: skip
    assert [a.source for a in at] == ["midi"] and at[0].code == "4194"


def test_a_lion_standing_across_the_path_is_avoided() -> None:
    """Local avoidance: the walker steps round a lion standing across its straight path (on
    its own goal: it marks time) and reaches its goal. The other lion never makes it replan
    while it moves on; caught in front of it (the greedy fan's local minimum) it is planned
    round it once. No dancer of one lion comes within two radii of the other's at a step's
    end."""
    stage = Stage((-4.0, -5.0, 4.0, 5.0), 0.05, (),
                  (LionSpec((0.0, -3.5, 0.0), goal=(0.0, 3.5)),
                   LionSpec((0.1, 0.0, np.pi / 2), goal=(0.1, 0.0))))  # fmt: skip
    frames = run_stage(stage, 40.0)
    plans = [p for f in frames for p in f.plans]
    assert [(p.lion, p.t) for p in plans[:2]] == [(0, 0.0), (1, 0.0)]
    detours = plans[2:]
    assert len(detours) == 1 and detours[0].lion == 0 and detours[0].path is not None
    assert any(x > 0.9 for x, _ in detours[0].path)  # round the standing lion's head
    p = pelvises(frames)
    times = np.array([f.t for f in frames])
    assert np.linalg.norm(p[:, 0] - np.array([0.0, 3.5]), axis=1).min() < ARRIVAL + 0.05
    ends = [int(np.argmin(np.abs(times - t))) for t in step_ends(frames, 0) if t <= times[-1]]
    for a in (0, 1):
        for b in (2, 3):
            gap = np.linalg.norm(p[ends, a] - p[ends, b], axis=1)
            assert gap.min() > 2.0 * R - 0.05
    # and on every frame the dancers stay clearly apart (mid-step included)
    assert min(np.linalg.norm(p[:, a] - p[:, b], axis=1).min() for a in (0, 1)
               for b in (2, 3)) > 1.5 * R  # fmt: skip


def test_a_lion_stuck_behind_another_in_a_corridor_replans_and_says_why() -> None:
    """A corridor one lion wide, another lion standing in it: the fan finds no step, and
    after ``STUCK`` blocked steps the walker is planned round the other lions, which walls
    its goal off: the plan line gives the reason (and the walker stays where it is)."""
    walls = (Box(-4.0, -5.0, -0.6, 5.0), Box(0.6, -5.0, 4.0, 5.0))
    stage = Stage((-4.0, -5.0, 4.0, 5.0), 0.05, walls,
                  (LionSpec((0.0, -3.5, 0.0), goal=(0.0, 3.5)),
                   LionSpec((0.0, -1.0, 0.0), goal=(0.0, -1.0))))  # fmt: skip
    frames = run_stage(stage, 12.0)
    plans = [p for f in frames for p in f.plans]
    assert plans[0].t == 0.0 and plans[0].path is not None
    stuck = [p for p in plans[1:] if p.path is None]
    assert stuck and stuck[0].lion == 0
    assert "walled off" in (stuck[0].reason or "") and "temporary" in (stuck[0].reason or "")
    head = pelvises(frames)[:, 0]
    assert head[:, 1].max() < -1.0 - 2.0 * R + 0.05


def test_a_troupe_with_moving_goals_is_deterministic_and_keeps_apart() -> None:
    """Eight lions on a small troupe stage whose goals move at a goal key: two runs give
    the same frames bit for bit; the lions replan when the goals move (every lion at once)
    and not because of each other; at step ends no two lions' dancers overlap."""
    from rhycap_live.bench.planner import troupe_stage

    stage = troupe_stage(8, width=12.0, depth=16.0, discs=4, capacity=8, goal_keys=(4.0,))
    keys = [GoalCommand(k.beat * 60.0 / 112.0, lion, k.at)
            for lion, spec in enumerate(stage.lions) for k in spec.goal_keys]  # fmt: skip
    a = run_stage(stage, 6.0, keys)
    b = run_stage(stage, 6.0, keys)
    assert np.array_equal(pelvises(a), pelvises(b))
    assert [f.plans for f in a] == [f.plans for f in b]
    plans = [p for f in a for p in f.plans]
    moved = [p for p in plans if p.t > 0.0]
    assert sorted(p.lion for p in moved) == list(range(8))  # each lion once: the goal key
    assert all(p.t == pytest.approx(4.0 * 60.0 / 112.0) for p in moved)
    p = pelvises(a)
    times = np.array([f.t for f in a])
    ends = sorted({int(np.argmin(np.abs(times - t))) for t in step_ends(a, 0)})
    q = p[ends]  # (E, 16, 2)
    for i in range(8):
        for j in range(i + 1, 8):
            for di in (2 * i, 2 * i + 1):
                for dj in (2 * j, 2 * j + 1):
                    assert np.linalg.norm(q[:, di] - q[:, dj], axis=1).min() > 2.0 * R - 0.05


def test_plans_made_ahead_change_nothing() -> None:
    """In the wait after a frame (``Director.work_ahead``) the director plans queued goal
    keys ahead; the same run without working ahead gives the same frames and plan lines bit
    for bit."""
    from rhycap_live.bench.planner import troupe_stage

    stage = troupe_stage(4, width=10.0, depth=14.0, discs=3, capacity=4, goal_keys=(4.0, 8.0))
    keys = [GoalCommand(k.beat * 60.0 / 112.0, lion, k.at)
            for lion, spec in enumerate(stage.lions) for k in spec.goal_keys]  # fmt: skip

    def run(ahead: bool) -> tuple[list[Frame], int]:
        navigator = Navigator(Planner(stage, R), [s.goal for s in stage.lions], R)
        starts = [LionStart(*s.start) for s in stage.lions]
        director = Director(starts, BODY, navigator=navigator)
        play = load_play(PLAYS / "procession.toml")
        director.schedule(script_commands([play], range(4), PlaySettings())[0])
        director.schedule(keys)
        frames = []
        for k in range(60 * 6):
            frames.append(director.advance(k / 60))
            if ahead:
                director.work_ahead(lambda: True)
        return frames, navigator.ahead_used

    ahead, used = run(True)
    assert used == 8  # every goal key's plan was made ahead
    inline, none = run(False)
    assert none == 0
    assert np.array_equal(pelvises(ahead), pelvises(inline))
    assert [f.plans for f in ahead] == [f.plans for f in inline]
    assert [f.actions for f in ahead] == [f.actions for f in inline]


def test_step_check_agrees_with_checking_each_lion_in_turn() -> None:
    """The batched clearance check of a troupe stepping at one instant gives, row by row,
    what checking each lion against the others (as they have stepped by then) gives, also
    when some lions step elsewhere than planned."""
    stage = Stage((-6.0, -6.0, 6.0, 6.0), 0.05)
    nav = Navigator(Planner(stage, R), [None] * 12, R)
    rng = np.random.default_rng(7)
    verdicts = []
    for _ in range(20):
        lions = rng.permutation(12)[:9]
        places = rng.uniform(-6.0, 6.0, (24, 2))  # a crowd: many steps are blocked
        froms = places.reshape(12, 2, 2)[lions].copy()
        ends = froms + rng.normal(0.0, 0.35, froms.shape)
        check = nav.step_check(lions, froms, ends, places)
        origins, now = places.copy(), places.copy()
        for i, lion in enumerate(lions):
            rows = [2 * lion, 2 * lion + 1]
            one_by_one = nav.clear_of_lions(int(lion), ends[i], now, froms[i], origins)
            assert bool(check.clear[i]) == bool(one_by_one.all())
            end = ends[i] if rng.random() < 0.5 else froms[i] + rng.normal(0.0, 0.2, (2, 2))
            origins[rows], now[rows] = froms[i], end
            if not np.array_equal(end, ends[i]):
                check.moved(i, end)
        verdicts += check.clear.tolist()
    assert 0.2 < np.mean(verdicts) < 0.8  # both verdicts were checked, often


def _trail_point_walk(trail: np.ndarray, leader: np.ndarray, distance: float) -> np.ndarray | None:
    """The walk ``trail_point`` replaced: one norm per point, newest first."""
    points = np.vstack([trail, leader[None, :]])
    for k in range(len(points) - 1, 0, -1):
        a, b = points[k], points[k - 1]
        if np.linalg.norm(a - leader) <= distance <= np.linalg.norm(b - leader):
            d, f = b - a, a - leader
            qa, qb, qc = d @ d, 2 * f @ d, f @ f - distance * distance
            t = (-qb + np.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa) if qa > 0 else 0.0
            out: np.ndarray = a + float(np.clip(t, 0.0, 1.0)) * d
            return out
    return None


def test_trail_point_is_the_walks_point_bit_for_bit() -> None:
    """One distance call per trail finds the same point as walking the trail point by
    point, also when a trail point lies exactly at the distance."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        trail = np.cumsum(rng.normal(0.0, 0.3, (rng.integers(1, 12), 2)), axis=0)
        leader = trail[-1] + rng.normal(0.0, 0.3, 2)
        exact = float(np.linalg.norm(trail[rng.integers(len(trail))] - leader))
        for distance in (0.78, exact, float(rng.uniform(0.1, 2.0))):
            ours, walk = (
                trail_point(trail, leader, distance),
                _trail_point_walk(trail, leader, distance),
            )
            assert (ours is None) == (walk is None)
            if ours is not None and walk is not None:
                assert ours.tobytes() == walk.tobytes()
