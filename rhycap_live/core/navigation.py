"""Steering along a planned path: where the head dancer's next step should face and how far
it should go; where the tail may stand; the finale on arrival.

Units: metres on the floor ``(x, z)``, radians; ``path (P, 2)`` waypoints from start to goal.
"""

from __future__ import annotations

import bisect
import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from .rotations import wrap_angle
from .script import ActionCode, ScriptAction

Array = NDArray[np.float64]


class PlanLike(Protocol):
    """What a planner returns (``core.planner.Plan``)."""

    @property
    def path(self) -> tuple[tuple[float, float], ...] | None: ...
    @property
    def reason(self) -> str | None: ...


#: Discs ``(x, z, radius)`` (metres) a plan treats as obstacles besides the stage's: the
#: other lions' dancers of a detour, none for a goal's plan.
Discs = tuple[tuple[float, float, float], ...]

#: A plan made ahead: the lion, its start (where its head dancer's step ends), the goal and
#: the discs (see :data:`Discs`) it plans round.
PlanKey = tuple[int, tuple[float, float], tuple[float, float], Discs]


class PlanService(Protocol):
    """Plans made elsewhere (another process) for ``Director.work_ahead``: the same pure
    function of start, goal and discs as the stage's planner."""

    def ask(self, keys: Sequence[PlanKey]) -> None:
        """Plan each of ``keys`` (a key asked already is not planned again)."""

    def answers(self) -> list[tuple[PlanKey, PlanLike]]:
        """The plans made since the last call."""


class PlannerLike(Protocol):
    """What the navigator needs of a planner (``core.planner.Planner``)."""

    @property
    def radius(self) -> float: ...
    def plan(
        self,
        start: tuple[float, float],
        goal: tuple[float, float],
        extra: Sequence[tuple[float, float, float]] = (),
    ) -> PlanLike: ...
    def free(self, points: Array) -> NDArray[np.bool_]: ...
    def pull_in(self, pelvis: Array, start: Array, end: Array) -> Array: ...
    def prefetch(self, goal: tuple[float, float]) -> bool: ...
    def potential(self, goal: tuple[float, float], points: Array) -> Array: ...


#: How far ahead along the path the head dancer aims (pure pursuit of a reference point).
LOOKAHEAD = 0.7
#: The most a dancer turns in one step, radians.
MAX_TURN = np.radians(40.0)
#: A turn larger than this is made on the spot (no stride), radians.
TURN_ON_SPOT = np.radians(70.0)
#: The lion has arrived when the head dancer's pelvis is this close to the goal, metres.
ARRIVAL = 0.4

#: Gestures played when a lion reaches the Chin ("eating the greens"), columns in sixteenths
#: from the end of the arriving step: a bow, the head down to pluck the greens, a rear up,
#: then a shake of joy. A stage may give its own (``LionSpec.finale``).
DEFAULT_FINALE: tuple[ScriptAction, ...] = (
    ScriptAction(0, ActionCode(5, 1, 6, 4)),
    ScriptAction(4, ActionCode(3, 5, 7, 4)),
    ScriptAction(8, ActionCode(2, 4, 8, 4)),
    ScriptAction(12, ActionCode(4, 1, 7, 4)),
)


@dataclass
class Route:
    """A lion's navigation state (owned by the director; changes only when a step starts or
    a goal changes).

    Attributes:
        goal: where the lion is going, or None to step where it faces.
        path: ``(P, 2)`` the current plan from where it was to the goal, or None.
        reason: why there is no path (None when there is one or no goal).
        arc: ``(P,)`` arclength of each waypoint of ``path``, metres.
        arrived: the lion reached the goal and played its finale.
        trail: ``(x, z)`` of the head dancer's pelvis at the end of each step, oldest first.
    """

    goal: tuple[float, float] | None = None
    path: Array | None = None
    reason: str | None = None
    arc: Array | None = None
    arrived: bool = False
    trail: list[tuple[float, float]] = field(default_factory=list)


def _arclength(path: Array) -> Array:
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def nearest(path: Array, point: Array, arc: Array | None = None) -> tuple[float, float]:
    """Arclength (metres from the path's start) of the point of ``path`` nearest ``point``,
    and the distance to it (metres). ``arc``: ``_arclength(path)`` if known."""
    a, b = path[:-1], path[1:]
    ab = b - a
    denom = np.maximum(np.sum(ab * ab, axis=1), 1e-18)
    t = np.clip(np.sum((point - a) * ab, axis=1) / denom, 0.0, 1.0)
    off = a + t[:, None] * ab - point
    dist = np.hypot(off[:, 0], off[:, 1])
    k = int(np.argmin(dist))
    s = _arclength(path) if arc is None else arc
    return float(s[k] + t[k] * np.sqrt(denom[k])), float(dist[k])


def _nearest_xz(
    path: list[list[float]], arc: list[float], px: float, pz: float
) -> tuple[float, float]:
    """:func:`nearest` in plain floats for a short path (a plan has a few waypoints: numpy's
    call overhead would dominate; the same operations in the same order)."""
    best, best_s = math.inf, 0.0
    for k in range(len(path) - 1):
        ax, az = path[k]
        abx, abz = path[k + 1][0] - ax, path[k + 1][1] - az
        denom = max(abx * abx + abz * abz, 1e-18)
        t = min(max(((px - ax) * abx + (pz - az) * abz) / denom, 0.0), 1.0)
        dist = math.hypot(ax + t * abx - px, az + t * abz - pz)
        if dist < best:
            best, best_s = dist, arc[k] + t * math.sqrt(denom)
    return best_s, best


def _point_at_xz(path: list[list[float]], arc: list[float], s: float) -> tuple[float, float]:
    """:func:`point_at` in plain floats (see :func:`_nearest_xz`)."""
    s = min(max(s, 0.0), arc[-1])
    k = min(max(bisect.bisect_right(arc, s) - 1, 0), len(path) - 2)
    span = arc[k + 1] - arc[k]
    t = 0.0 if span <= 0 else (s - arc[k]) / span
    (ax, az), (bx, bz) = path[k], path[k + 1]
    return ax + t * (bx - ax), az + t * (bz - az)


def project(path: Array, point: Array, arc: Array | None = None) -> float:
    """Arclength (metres from the path's start) of the point of ``path`` nearest ``point``."""
    return nearest(path, point, arc)[0]


def point_at(path: Array, s: float, arc: Array | None = None) -> Array:
    """The point ``(2,)`` of ``path`` at arclength ``s`` (clamped to its ends)."""
    arc = _arclength(path) if arc is None else arc
    s = float(np.clip(s, 0.0, arc[-1]))
    k = int(np.clip(np.searchsorted(arc, s, side="right") - 1, 0, len(path) - 2))
    span = arc[k + 1] - arc[k]
    t = 0.0 if span <= 0 else (s - arc[k]) / span
    out: Array = path[k] + t * (path[k + 1] - path[k])
    return out


@dataclass(frozen=True)
class Steer:
    """The next step of a head dancer: the yaw to face and the fraction of a full stride."""

    facing: float
    stride: float


def steer(
    path: Array | None,
    goal: tuple[float, float] | None,
    pelvis: Array,
    facing: float,
    advance: float,
    arc: Array | None = None,
) -> Steer:
    """Leading: face the reference point ``LOOKAHEAD`` ahead along the path.

    The paper keeps the facing vector along the path's tangent at a reference point ahead;
    aiming at the reference point itself (pure pursuit) gives the same facing on the path
    and brings a dancer who stepped off it back on. Turns are limited to ``MAX_TURN`` a
    step; a turn beyond ``TURN_ON_SPOT`` is stepped on the spot. Near the goal the stride
    shrinks so the pelvis stops on it.

    Args:
        path: ``(P, 2)`` the plan, or None (no path: turn to look at the goal, no stride).
        goal: the goal, or None (no goal: keep facing, full stride).
        pelvis: ``(2,)`` where the head dancer's pelvis is.
        facing: his current facing yaw.
        advance: how far a full stride moves the pelvis, metres.
        arc: ``(P,)`` the path's arclengths, if known.
    """
    if goal is None:
        return Steer(facing, 1.0)
    lists = None
    if path is not None and len(path) >= 2:
        lists = path.tolist(), (_arclength(path) if arc is None else arc).tolist()
    return _steer_xz(
        lists, path is not None, goal, float(pelvis[0]), float(pelvis[1]), facing, advance
    )


def _steer_xz(
    lists: tuple[list[list[float]], list[float]] | None,
    has_path: bool,
    goal: tuple[float, float],
    px: float,
    pz: float,
    facing: float,
    advance: float,
) -> Steer:
    """:func:`steer` towards ``goal`` in plain floats: ``lists`` the path's waypoints and
    arclengths as lists (None: no path of two points or more; ``has_path``: any path), the
    pelvis at ``(px, pz)``."""
    tx, tz = float(goal[0]), float(goal[1])
    if lists is not None:
        points, arcs = lists
        near = _nearest_xz(points, arcs, px, pz)[0]
        tx, tz = _point_at_xz(points, arcs, near + LOOKAHEAD)
    to_goal = math.hypot(goal[0] - px, goal[1] - pz)
    dx, dz = tx - px, tz - pz
    if math.hypot(dx, dz) < 1e-6:
        return Steer(facing, 0.0)
    wanted = float(wrap_angle(math.atan2(dx, dz) - facing))
    turn = min(max(wanted, -MAX_TURN), MAX_TURN)
    if not has_path or abs(wanted) > TURN_ON_SPOT or to_goal < ARRIVAL:
        return Steer(facing + turn, 0.0)
    stride = min(max(to_goal / max(advance, 1e-6), 0.0), 1.0) * math.cos(turn)
    return Steer(facing + turn, stride)


def trail_point(trail: Array, leader: Array, distance: float) -> Array | None:
    """The point ``(2,)`` on the leader's ``trail (T, 2)`` (oldest first), walking back from
    the newest point, that lies ``distance`` from ``leader (2,)``; None if the trail is too
    short. Used when the paper's following would put the tail inside an obstacle: the tail
    then stands where the head has already been."""
    points = np.vstack([trail, leader[None, :]])
    # Every point's distance from the leader in one call; only the points within a hair of
    # ``distance`` (where the call's rounding could differ from a point's own norm) are
    # measured one by one, so every comparison below comes out as the walk's would.
    off = points - leader
    dist = np.hypot(off[:, 0], off[:, 1])
    for j in np.flatnonzero(np.abs(dist - distance) <= 1e-9 * (1.0 + distance)):
        dist[j] = np.linalg.norm(off[j])
    inside, outside = dist <= distance, dist >= distance
    # walking from point k back to point k - 1, newest first
    hits = np.flatnonzero(inside[1:] & outside[:-1])
    if hits.size == 0:
        return None
    k = int(hits[-1]) + 1
    a, b = points[k], points[k - 1]
    # solve |a + t (b - a) - leader| = distance for t in [0, 1]
    d = b - a
    f = a - leader
    qa, qb, qc = d @ d, 2 * f @ d, f @ f - distance * distance
    disc = max(qb * qb - 4 * qa * qc, 0.0)
    t = (-qb + np.sqrt(disc)) / (2 * qa) if qa > 0 else 0.0
    out: Array = a + float(np.clip(t, 0.0, 1.0)) * d
    return out


def approach(a0: Array, a1: Array, b0: Array, b1: Array) -> Array:
    """Closest distance (metres, the broadcast shape without the last axis) between a point
    moving straight from ``a0`` to ``a1`` and one moving from ``b0`` to ``b1`` in the same time
    (``(..., 2)`` floor points, broadcast together)."""
    # x and z apart: a reduction over an axis of two is slow in numpy
    ax, az, bx, bz = a0[..., 0], a0[..., 1], b0[..., 0], b0[..., 1]
    dx, dz = ax - bx, az - bz  # apart at the step's start
    vx = (a1[..., 0] - ax) - (b1[..., 0] - bx)  # and its change over the step
    vz = (a1[..., 1] - az) - (b1[..., 1] - bz)
    speed = vx * vx + vz * vz
    when = np.clip(-(dx * vx + dz * vz) / np.maximum(speed, 1e-18), 0.0, 1.0)
    out: Array = np.hypot(dx + when * vx, dz + when * vz)  # closest within the step
    return out


class StepCheck:
    """Whether each lion of a batch stepping in order at one instant keeps ``gap`` metres
    (two dancer radii) from every dancer of the other lions over its whole step (see
    ``Navigator.clear_of_lions``), kept up to date as the lions take their steps.

    Row ``k`` (lion ``lions[k]``, its head and tail stepping from ``froms[k]`` to
    ``ends[k]``, ``(M, 2, 2)``: row, head/tail, ``(x, z)``) is checked against the lions of
    the rows before it stepping as they did (as planned unless :meth:`moved` says
    otherwise) and every other dancer standing at ``places (N, 2)``. The closest approaches
    of every row to every dancer are found once, as ``(M, 2, N)`` arrays, both for the
    dancer standing and for it stepping as its row plans; a row that steps elsewhere
    refreshes only its own two columns. So a troupe costs a few numpy calls per instant,
    not a check per lion.

    Attributes:
        clear: ``(M,)`` the current verdict of every row (rows already taken keep theirs).
    """

    def __init__(
        self, gap: float, lions: NDArray[np.int_], froms: Array, ends: Array, places: Array
    ) -> None:
        m, n = lions.shape[0], places.shape[0]
        self.gap = gap
        self.froms, self.ends = froms, ends
        self.cols = np.stack([2 * lions, 2 * lions + 1], axis=1)  # (M, 2) dancer rows
        row_of = np.full(n, -1, dtype=np.int64)  # batch row of each dancer (-1: not stepping)
        row_of[self.cols] = np.arange(m)[:, None]
        # every row against every dancer standing (N columns), then against the batch's
        # dancers stepping as planned (2 M columns, heads then tails), in one call
        b0 = np.concatenate([places, froms[:, 0], froms[:, 1]])[None, None]
        b1 = np.concatenate([places, ends[:, 0], ends[:, 1]])[None, None]
        both = approach(froms[:, :, None, :], ends[:, :, None, :], b0, b1)  # (M, 2, N + 2 M)
        self._stand = both[:, :, :n]
        self._stepped = self._stand.copy()  # the columns of batch dancers as they step
        self._stepped[:, :, self.cols.T.reshape(-1)] = both[:, :, n:]
        self._before = (row_of[None, :] >= 0) & (row_of[None, :] < np.arange(m)[:, None])
        self._own = (np.arange(n)[None, :] // 2) == lions[:, None]  # (M, N)
        self._m = m
        self.clear = self._verdict(0)

    def _verdict(self, first: int) -> NDArray[np.bool_]:
        """``(M - first,)`` the verdicts of rows ``first..``."""
        if first >= self._m:
            return np.ones(0, dtype=np.bool_)
        before = self._before[first:, None, :]
        dist = np.where(before, self._stepped[first:], self._stand[first:])
        dist[np.broadcast_to(self._own[first:, None, :], dist.shape)] = np.inf
        out: NDArray[np.bool_] = dist.reshape(dist.shape[0], -1).min(axis=1) >= self.gap
        return out

    def moved(self, row: int, end: Array) -> None:
        """Row ``row``'s dancers step to ``end (2, 2)`` instead of as planned: check the
        rows after it again."""
        a0, a1 = self.froms[row + 1 :, :, None, :], self.ends[row + 1 :, :, None, :]
        b0, b1 = self.froms[row][None, None], end[None, None]  # (1, 1, 2, 2)
        self._stepped[row + 1 :, :, self.cols[row]] = approach(a0, a1, b0, b1)
        self.clear[row + 1 :] = self._verdict(row + 1)


@dataclass(frozen=True)
class PlanRecord:
    """A (re)plan as the trace reports it: ``path`` None with a ``reason`` when it failed."""

    t: float
    lion: int
    goal: tuple[float, float]
    path: tuple[tuple[float, float], ...] | None
    reason: str | None


class Navigator:
    """The playacting level of a troupe on a stage: goals, plans, leading, safe steps.

    Plans see the stage only, so every plan to a goal shares that goal's NF1 field (see
    ``core.planner.Planner``): a lion is planned when its goal changes, when a step ends
    more than ``STRAY`` from its path, and while it has no path. Other lions are moving
    obstacles handled along the path by local avoidance, not by replanning: a step that
    would bring a dancer within two dancer radii of another lion's dancer at any time of the
    step (both moving straight from where their steps start to where they end: see
    :meth:`clear_of_lions`), or that does not fit the stage, is replaced by the best of a
    fan of other steps (:meth:`choose`: turned up to 40 degrees either way, full or half
    stride, lowest NF1 value at the head's landing), and when none fits the lion steps on
    the spot. A lion obstructed ``STUCK``
    times without coming nearer its goal (a greedy fan is caught in front of a standing
    lion: the potential field's local minimum) is replanned with the other lions' dancers
    as obstacles (the paper's planner on the grown grid plus discs: a detour, or a reason
    why there is none). Such a detour, and the replan of a step that strays, is asked for
    when the step starts (:meth:`want_plans`: from where that step ends, round where the
    others' steps end) and taken when the lion's next step starts, so that a planner
    elsewhere has the step's time to make it (``Director.work_ahead``); one not made by
    then is made in that frame, the same plan either way. Lions are handled in index
    order, so when two want the same place the lower index goes first. A goal command
    takes the plan made ahead for it (:meth:`plan_ahead`, in quiet frames) when its start
    and goal are the same.

    Args:
        planner: the stage's planner (its grid is built once and reused by every plan).
        goals: one goal (or None) per lion; their fields are filled here, before the show.
        radius: the dancer's enclosing circle, metres.
    """

    #: Retry a lion without a path every this many steps (a goal walled off by the stage).
    REPLAN_EVERY = 4
    #: Replan when the head dancer's pelvis is farther than this from its path, metres.
    STRAY = 0.6
    #: Replan with the other lions as obstacles after this many steps obstructed by other
    #: lions that brought the lion no nearer its goal.
    STUCK = 3
    #: How much nearer its goal (metres of NF1) an obstructed step must bring a lion to
    #: count as progress.
    PROGRESS = 0.15
    #: Other lions' dancers farther than this from a lion's head (metres) are left out of
    #: its detour plans.
    NEIGHBOURHOOD = 4.0
    #: The turns (radians, from the head dancer's facing) of the fan of steps tried when the
    #: planned step is blocked by another lion, in order of preference; each at full and
    #: half stride.
    FAN = tuple(np.radians(d) for d in (-20.0, 20.0, -40.0, 40.0, 0.0))

    def __init__(
        self, planner: PlannerLike, goals: Sequence[tuple[float, float] | None], radius: float
    ) -> None:
        self.planner = planner
        self.radius = radius
        self.routes = [Route(goal=g) for g in goals]
        self._steps = [0] * len(goals)
        self._blocked = [0] * len(goals)
        self._best = [np.inf] * len(goals)  # lowest NF1 value at the head since the plan
        # plans made ahead: (lion, start, goal, discs) -> plan (see ``plan_ahead``)
        self._ahead: dict[PlanKey, PlanLike] = {}
        # lion -> the plan it takes when its next step starts (see ``want_plans``)
        self._wanted: dict[int, PlanKey] = {}
        self._path_lists: dict[int, tuple[Array, list[list[float]], list[float]]] = {}
        self.ahead_used = 0
        """How many plans made ahead (:meth:`plan_ahead`) a goal command has used."""
        self.wanted_ahead = 0
        """How many plans wanted at a step's start (:meth:`want_plans`) were made ahead of
        the next step taking them."""
        for goal in goals:
            if goal is not None:
                planner.prefetch(goal)

    def fork(self) -> Navigator:
        """A navigator with a copy of this one's state (routes, step and obstruction counts),
        sharing the planner and the caches (plans made ahead, path lists: pure functions
        of their keys), for the director to start an instant's steps on ahead of time
        (``Director.work_ahead``): what the fork does leaves this one as it was."""
        out = copy.copy(self)
        out.routes = [replace(r, trail=list(r.trail)) for r in self.routes]
        out._steps, out._blocked = list(self._steps), list(self._blocked)
        out._best = list(self._best)
        out._wanted = dict(self._wanted)
        return out

    def take(self, fork: Navigator) -> None:
        """Take over the state of ``fork`` (made by :meth:`fork` of this one)."""
        vars(self).update(vars(fork))

    def prefetch(self, goal: tuple[float, float]) -> None:
        """Fill the field of a goal known ahead (a goal key) now, before the show."""
        self.planner.prefetch(goal)

    def _others(self, lion: int, places: Array) -> Discs:
        """Discs of the other lions' dancers (``places (N, 2)`` pelvis targets by dancer row)
        as obstacles for ``lion``'s detour plan; dancers already touching its head are left
        out (the step check keeps them apart)."""
        head = places[2 * lion]
        goal = self.routes[lion].goal
        # the planner grows each disc by its own radius: together they keep the two radii
        # between dancers that the step check keeps
        disc = max(2.0 * self.radius - self.planner.radius, 0.0)
        out = []
        for row in range(places.shape[0]):
            if row // 2 == lion:
                continue
            x, z = float(places[row, 0]), float(places[row, 1])
            gap = np.hypot(x - head[0], z - head[1])
            touching = gap <= 2.0 * self.radius
            if gap > self.NEIGHBOURHOOD:
                continue  # far lions will have moved by the time this one gets there
            # a lion standing on the goal will move on: plan to it anyway
            on_goal = goal is not None and np.hypot(x - goal[0], z - goal[1]) <= 2.0 * self.radius
            if not (touching or on_goal):
                out.append((x, z, disc))
        return tuple(out)

    @staticmethod
    def ahead_key(lion: int, places: Array, goal: tuple[float, float]) -> PlanKey:
        """The key of a plan ahead of ``lion`` from where its head dancer's step ends
        (``places (N, 2)``) to ``goal``, on the stage alone."""
        return (lion, (float(places[2 * lion, 0]), float(places[2 * lion, 1])), goal, ())

    def has_ahead(self, key: PlanKey) -> bool:
        """The plan ahead ``key`` was made and is kept (see :meth:`plan_ahead`)."""
        return key in self._ahead

    def plan_ahead(self, key: PlanKey) -> bool:
        """Plan ``key`` (:meth:`ahead_key`, or one of :meth:`plans_wanted`) now, for
        a goal command due later or a lion's next step (the director calls this in the wait
        after a frame). Kept until used (see :meth:`keep_ahead`). False when that plan is
        kept already (nothing was done)."""
        if key in self._ahead:
            return False
        self.keep_ahead(key, self.planner.plan(*key[1:]))
        return True

    def keep_ahead(self, key: PlanKey, plan: PlanLike) -> None:
        """Keep ``plan``, made ahead for ``key`` (here or by a ``PlanService``), until the
        goal command or the step uses it; an older plan ahead of the lion to the same goal
        is dropped. A detour the lion no longer waits for is not kept."""
        lion, _, goal, discs = key
        wanted = self._wanted.get(lion)
        if key != wanted:
            if discs:
                return
            for old in [k for k in self._ahead if k[0] == lion and k[2] == goal]:
                if old not in (key, wanted):
                    del self._ahead[old]
        self._ahead[key] = plan

    def want_plans(self, lions: Sequence[int], places: Array) -> None:
        """After ``lions`` have started their steps (``places (N, 2)``: where every
        dancer's step ends), the replans due when their next steps start, from where these
        steps end (see :meth:`plans_wanted`): a lion now ``STUCK`` is planned round the
        other lions' dancers, one whose head's step ends more than ``STRAY`` from its path
        is planned again."""
        for lion in lions:
            route = self.routes[lion]
            if route.goal is None or route.arrived:
                continue
            key = self.ahead_key(lion, places, route.goal)
            if self._blocked[lion] >= self.STUCK:
                key = (*key[:3], self._others(lion, places))
            elif route.path is None or len(route.path) < 2:
                continue  # retried at its steps (a quick answer: no path on the same field)
            else:
                points, arcs = self._lists(lion)
                if _nearest_xz(points, arcs, *key[1])[1] <= self.STRAY:
                    continue
            self._wanted[lion] = key

    def plans_wanted(self) -> list[PlanKey]:
        """The plans lions take at their next steps (:meth:`want_plans`) that are not made
        yet, by lion: what to plan ahead."""
        return [key for _, key in sorted(self._wanted.items()) if key not in self._ahead]

    def replan(self, t: float, lion: int, places: Array) -> PlanRecord | None:
        """Plan ``lion`` from where its head dancer's step ends to its goal (on the stage's
        shared field; round the other lions too when it is stuck). Returns the record to
        trace, or None when the lion has no goal or the result did not change."""
        route = self.routes[lion]
        if route.goal is None:
            return None
        wanted = self._wanted.pop(lion, None)
        key = wanted or self.ahead_key(lion, places, route.goal)
        self._blocked[lion] = 0
        self._best[lion] = np.inf
        plan = self._ahead.pop(key, None)
        if plan is None:
            plan = self.planner.plan(*key[1:])
        elif wanted is not None:
            self.wanted_ahead += 1
        else:
            self.ahead_used += 1
        path = None if plan.path is None else np.asarray(plan.path, dtype=np.float64)
        changed = (route.reason != plan.reason) or (
            (path is None) != (route.path is None)
            or (
                path is not None
                and route.path is not None
                and (path.shape != route.path.shape or not np.allclose(path, route.path))
            )
        )
        route.path, route.reason = path, plan.reason
        route.arc = None if path is None or len(path) < 2 else _arclength(path)
        if not changed:
            return None
        return PlanRecord(t, lion, route.goal, plan.path, plan.reason)

    def set_goal(self, t: float, lion: int, goal: tuple[float, float], places: Array) -> PlanRecord:
        """A new goal (a goal key, later a click or a pad): replan at once; the step under way
        finishes, the next follows the new path."""
        route = self.routes[lion]
        start = (float(places[2 * lion, 0]), float(places[2 * lion, 1]))
        for old in [k for k in self._ahead if k[0] == lion and k != (lion, start, goal, ())]:
            del self._ahead[old]  # made ahead from elsewhere, or to another goal: stale
        route.goal = goal
        route.arrived = False
        self._wanted.pop(lion, None)
        route.path, route.reason, route.arc = None, None, None
        self._blocked[lion] = 0
        record = self.replan(t, lion, places)
        assert record is not None  # a new goal always gives a record
        return record

    def lead(
        self,
        t: float,
        lions: Sequence[int],
        pelvis: Array,
        facing: Array,
        advance: Array,
        places: Array,
    ) -> tuple[list[PlanRecord], Array, Array]:
        """Leading for the next steps of a batch of lions at ``t``, in order: each lion that
        :meth:`_replan_due` is replanned from ``places (N, 2)``, then steered (see
        :func:`steer`) from its head dancer's pelvis ``pelvis (M, 2)`` and ``facing (M,)``,
        a full stride moving it ``advance (M,)`` metres. Returns the plan records to trace
        and the steps' facing and stride ``(M,)``. The paths' waypoints are kept as lists."""
        records: list[PlanRecord] = []
        out_facing, out_stride = facing.copy(), np.empty(len(lions))
        xz, yaws, fulls = pelvis.tolist(), facing.tolist(), advance.tolist()
        for i, lion in enumerate(lions):
            (px, pz), yaw = xz[i], yaws[i]
            route = self.routes[lion]
            if self._replan_due(lion):
                record = self.replan(t, lion, places)
                if record is not None:
                    records.append(record)
            if route.arrived:
                step = Steer(yaw, 0.0)
            elif route.goal is None:
                step = Steer(yaw, 1.0)
            else:
                path = route.path
                kept = self._lists(lion) if path is not None and len(path) >= 2 else None
                step = _steer_xz(kept, path is not None, route.goal, px, pz, yaw, fulls[i])
            out_facing[i], out_stride[i] = step.facing, step.stride
        return records, out_facing, out_stride

    def _replan_due(self, lion: int) -> bool:
        """Whether ``lion`` replans before its next step: wanted when its last step started
        (:meth:`want_plans`: strayed from its path, or stuck behind other lions), or no path
        yet (every ``REPLAN_EVERY`` steps)."""
        route = self.routes[lion]
        if route.goal is None or route.arrived:
            return False
        if lion in self._wanted:
            return True
        return route.path is None and (self._steps[lion] + lion) % self.REPLAN_EVERY == 0

    def _lists(self, lion: int) -> tuple[list[list[float]], list[float]]:
        """``lion``'s path (two waypoints or more) and its arclengths as lists, kept while
        the path is the same."""
        route = self.routes[lion]
        kept = self._path_lists.get(lion)
        if kept is None or kept[0] is not route.path:
            assert route.path is not None
            arc = route.arc if route.arc is not None else _arclength(route.path)
            kept = (route.path, route.path.tolist(), arc.tolist())
            self._path_lists[lion] = kept
        return kept[1], kept[2]

    def fits(self, points: Array) -> NDArray[np.bool_]:
        """``(M,)``: a dancer fits on the stage at each of ``points (M, 2)`` (one check)."""
        return self.planner.free(points)

    def keep_sway_clear(self, keys: Array, start: Array, end: Array) -> Array:
        """Stance key poses ``keys (M, K + 1, LOWER)`` (the first: where each dancer is)
        of steps whose pelvises go from ``start`` to ``end (M, 2)``, with every later key's
        pelvis drawn in towards the step's line where its sway would come nearer an obstacle
        than the planner's radius (``core.sway``); the feet are left as they are."""
        xz = [0, 2]  # the pelvis's (x, z) columns of a lower-body key
        pelvis = keys[:, 1:, xz]
        kept = self.planner.pull_in(pelvis, start, end)
        if kept is pelvis:  # nothing moved (``core.sway.pull_in`` returns its input then)
            return keys
        out = keys.copy()
        out[:, 1:, xz] = kept
        return out

    def clear_of_lions(
        self,
        lion: int,
        points: Array,
        places: Array,
        start: Array | None = None,
        origins: Array | None = None,
    ) -> NDArray[np.bool_]:
        """``(M,)``: a dancer of ``lion`` stepping from ``start`` to ``points`` (``(M, 2)``;
        ``start`` None: standing at ``points``) stays two radii from every dancer of the
        other lions stepping from ``origins`` to ``places`` (``(N, 2)``; None: standing at
        ``places``) over the whole step, both moving straight at their steady speed in the
        same time (a lion whose step is under way counts as standing where it ends)."""
        if places.shape[0] <= 2:  # no other lion
            return np.ones(points.shape[0], dtype=np.bool_)
        a0 = points if start is None else start
        b0 = places if origins is None else origins
        gap = approach(a0[:, None, :], points[:, None, :], b0[None], places[None])  # (M, N)
        gap[:, 2 * lion : 2 * lion + 2] = np.inf  # its own dancers
        out: NDArray[np.bool_] = np.min(gap, axis=1) >= 2.0 * self.radius
        return out

    def step_check(
        self, lions: NDArray[np.int_], froms: Array, ends: Array, places: Array
    ) -> StepCheck:
        """The check of a batch of lions stepping in order at one instant (see
        :class:`StepCheck`), every other dancer standing at ``places (N, 2)``."""
        return StepCheck(2.0 * self.radius, lions, froms, ends, places)

    def choose(
        self,
        lion: int,
        heads: Array,
        tails: Array,
        fit: NDArray[np.bool_],
        here: tuple[Array, Array],
        places: Array,
        origins: Array,
    ) -> tuple[int, float | None]:
        """Local avoidance: of the candidate steps ``heads``/``tails (K, 2)`` (the dancers'
        new pelvises from ``here``, the head's and the tail's ``(2,)``; ``fit (K,)`` whether
        both fit on the stage), the one to take: among those clear of the other lions
        (stepping from ``origins`` to ``places``, see :meth:`clear_of_lions`), the lowest NF1
        value towards the goal at the head (ties: the first). -1 when none is clear (the
        lion steps on the spot). Also returns the NF1 value at the chosen head when it was
        looked up (for :meth:`obstructed`), else None."""
        k = heads.shape[0]
        starts = np.concatenate(
            [np.broadcast_to(here[0], (k, 2)), np.broadcast_to(here[1], (k, 2))]
        )
        clear = self.clear_of_lions(lion, np.concatenate([heads, tails]), places, starts, origins)
        ok = fit & clear[:k] & clear[k:]
        if not ok.any():
            return -1, None
        goal = self.routes[lion].goal
        if goal is None:
            return int(np.flatnonzero(ok)[0]), None
        potential = self.planner.potential(goal, heads)
        value = np.where(ok, potential, np.inf)
        pick = int(np.argmin(value)) if np.isfinite(value).any() else int(np.flatnonzero(ok)[0])
        return pick, float(potential[pick])

    def obstructed(self, lion: int, head: Array, value: float | None = None) -> None:
        """Record that another lion was in the way of ``lion``'s planned step and where its
        head dancer goes instead (``head (2,)``): a step that brings it no nearer its goal
        (by ``PROGRESS`` of NF1 value) than it has been since its last plan counts towards
        ``STUCK``
        (the greedy fan is caught in front of the other lion: a plan round it follows).
        ``value``: the NF1 value at ``head`` if known (:meth:`choose` looked it up)."""
        goal = self.routes[lion].goal
        if goal is None:
            return
        if value is None:
            value = float(self.planner.potential(goal, head[None, :])[0])
        if value < self._best[lion] - self.PROGRESS:
            self._best[lion] = value
        else:
            self._blocked[lion] += 1

    def tail_places(
        self, lions: Sequence[int], tails: Array, heads: Array, distance: float
    ) -> Array:
        """Where the tails may stand ``(M, 2)`` (NaN rows: the tail stays put): the paper's
        points ``tails (M, 2)`` where they fit, else the point of the head's trail
        ``distance`` from ``heads (M, 2)``."""
        out = tails.copy()
        fit = self.fits(tails)
        found = []  # rows given a trail point, to check in one call
        for i in np.flatnonzero(~fit).tolist():
            trail = self.routes[lions[i]].trail
            point = None
            if trail:
                point = trail_point(np.asarray(trail, dtype=np.float64), heads[i], distance)
            out[i] = np.nan if point is None else point
            if point is not None:
                found.append(i)
        if found:
            out[np.array(found)[~self.fits(out[found])]] = np.nan
        return out

    def stepped(self, lion: int, head: Array) -> bool:
        """Record the end of a step at ``head (2,)``; True when this step reaches the goal."""
        route = self.routes[lion]
        route.trail.append((float(head[0]), float(head[1])))
        del route.trail[:-64]
        self._steps[lion] += 1
        if route.goal is None or route.arrived:
            return False
        if np.hypot(route.goal[0] - head[0], route.goal[1] - head[1]) < ARRIVAL:
            route.arrived = True
            return True
        return False
