"""The Director: a deterministic simulation of a troupe of lions driven by timed commands.

``advance(t)`` starts every command due by ``t`` (each at its own exact time, so the result
does not depend on the frame rate) and returns the poses of all dancers at ``t``. It is made
of two parts: ``prepare(t)`` starts the action and goal commands due by ``t``, samples the
timelines at ``t`` and solves the poses; then the accents due by ``t`` are layered on (the
poses of the lions with new ones solved again). The live loop prepares a frame ahead, in
the slack before its time, with what is known then; the hits it polls at the frame's time add
their accents to that frame, and the actions they start wait for the next frame's
``prepare`` (keyed from their own times). The same commands and times give the same frames,
bit for bit.

Dancers: lion ``k`` has the head dancer ``2k`` and the tail dancer ``2k + 1``. Shapes: ``N``
dancers, ``J = 15`` joints; ``Frame.poses.positions (N, J, 3)`` metres, ``Frame.facing (N, 2)``
unit ``(x, z)``.

Stance actions drive both dancers of a lion (same forms and stance legs; the head leads, the
tail follows); gestures drive the head dancer's arms relative to his lower body. A hit's
accent (``core.accent``) is layered on the pose from the hit's own time, not quantised.
"""

from __future__ import annotations

import copy
import dataclasses
import heapq
import math
from collections import defaultdict, deque
from collections.abc import Callable, Generator, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias, TypeVar

import numpy as np
from numpy.typing import NDArray

from . import behaviours
from . import keypose as kp
from .accent import AccentState, accented_upper
from .action_graph import GESTURE_GRAPH, STANCE_GRAPH, Node
from .body import Body, adult
from .commands import AccentCommand, ActionCommand, Command, GoalCommand
from .face import MOUTH, FaceState, mouth_target
from .navigation import DEFAULT_FINALE, Navigator, PlanKey, PlanRecord, PlanService
from .pose_solver import (
    HEAD_POSTURE,
    TAIL_POSTURE,
    PoseBatch,
    PoseService,
    PoseSolver,
    SolveInputs,
)
from .posers import (
    GESTURE_POSERS,
    STANCE_POSERS,
    GestureContext,
    StepContext,
    join_contexts,
    take_rows,
)
from .rhythm import action_seconds, anticipation_seconds, effective_exaggeration, key_times
from .rotations import facing_of
from .script import ScriptAction
from .timeline import TimelineBatch

Array = NDArray[np.float64]
_T = TypeVar("_T")
#: Work that may pause between its parts (``yield``) and returns ``T`` at the end: starting
#: an instant's commands (see ``Director.work_ahead``); run at once with :func:`_finish`.
_Work: TypeAlias = Generator[None, None, _T]
#: A queued command: its time, its place in the order of scheduling, the command.
_Entry = tuple[float, int, Command]

#: Distance L from the head dancer's pelvis to the tail dancer's, metres.
TAIL_DISTANCE = 0.78
#: Lions placed side by side when no start is given, metres apart.
LION_SPACING = 3.0
#: Who wins when two actions of a kind want a dancer at the same instant (lower first).
_PRECEDENCE = {"midi": 0, "key": 0, "finale": 1, "play": 2, "phrase": 2}
#: How far a relative goal (a ``goal left|right|ahead`` pad) is set, metres.
GOAL_STEP = 2.5
#: Commands due within this much of ``t`` count as due (guards float rounding of k / fps).
_DUE_EPS = 1e-9
#: How many skipped commands the director keeps (for tests and tools; a show runs for hours).
SKIPPED_KEPT = 256


@dataclass(frozen=True)
class _Fan:
    """A stance row's fan of avoiding steps (``Director._fans``): the ``K`` candidates'
    facing and stride ``(K,)``, head and tail pelvises ``(K, 2)`` and fit ``(K,)``; the
    batch's step contexts ``ctx`` they were led in, the candidates at rows
    ``first..first + K`` of it and the row's step on the spot at row ``spot``, with its
    tail at ``spot_tail (2,)``."""

    facing: Array
    stride: Array
    heads: Array
    tails: Array
    fit: NDArray[np.bool_]
    ctx: StepContext
    first: int
    spot: int
    spot_tail: Array


@dataclass(frozen=True)
class Dancer:
    """One dancer of the troupe: ``id`` is its row, ``role`` is ``head`` or ``tail``."""

    id: int
    lion: int
    role: str


@dataclass(frozen=True)
class ActionRecord:
    """An action as it was scheduled for one dancer (one ``action`` line of the trace)."""

    dancer: int
    kind: str
    code: str
    t_start: float
    t_split: float
    t_end: float
    ex: float
    timing: float
    tempo_bpm: float
    posers: tuple[str, ...]
    source: str


@dataclass(frozen=True)
class Frame:
    """The troupe at time ``t``: poses, facing vectors ``(N, 2)``, and the actions started
    and the (re)plans made since the previous frame."""

    t: float
    poses: PoseBatch
    facing: Array
    actions: tuple[ActionRecord, ...]
    plans: tuple[PlanRecord, ...] = ()


@dataclass(frozen=True)
class LionStart:
    """Where a lion starts: its head dancer's pelvis ``(x, z)`` and heading (radians)."""

    x: float
    z: float
    heading: float = 0.0


@dataclass
class _Prepared:
    """The first part of a frame (``Director.prepare``): its time, the sampled key poses
    ``lower (N, LOWER)`` and ``upper (N, UPPER)``, the actions it started, and the poses
    solved with the accents running then (:attr:`poses`: by the solver, or by a pose
    service, whose answer is waited for when the poses are first wanted)."""

    t: float
    lower: Array
    upper: Array
    actions: tuple[ActionRecord, ...]
    solver: PoseSolver
    inputs: SolveInputs
    pending: Callable[[float], PoseBatch | None] | None = None
    _poses: PoseBatch | None = None

    @property
    def poses(self) -> PoseBatch:
        """The poses: the service's answer if it has come, else solved here."""
        return self.solved()

    def receive(self, wait: float) -> None:
        """Take the service's answer if it comes within ``wait`` seconds (else it may come
        later)."""
        if self.pending is not None:
            got = self.pending(wait)
            if got is not None:
                self._poses, self.pending = got, None

    def solved(self) -> PoseBatch:
        """:attr:`poses`: the service's answer if it has come, else solved here, now."""
        self.receive(0.0)
        if self._poses is None:
            self._poses, self.pending = self.solver.solve(*self.inputs), None
        return self._poses


@dataclass(frozen=True)
class _AccentsAhead:
    """The prepared frame ``ready`` solved, in the wait before its time, with the accents
    it was then expected to start (``Director.accents_ahead``): ``due`` in the order
    ``advance`` would layer them on, and the ``poses`` that gives."""

    ready: _Prepared
    due: tuple[AccentCommand, ...]
    poses: PoseBatch


@dataclass
class _Ahead:
    """The next instant's commands started ahead of their time on a fork of the director
    (``Director.work_ahead``): the instant ``t``, its queue entries (taken off the queue
    while the fork owns them), the fork, and its work; ``records`` once the work is done,
    ``failed`` when it raised (the instant is then started at its time, as if never tried,
    and raises there)."""

    t: float
    entries: list[_Entry]
    fork: Director
    work: _Work[list[ActionRecord]]
    records: list[ActionRecord] | None = None
    failed: bool = False

    def step(self) -> bool:
        """Run the work to its next pause; True when it is done (or failed)."""
        if self.records is not None or self.failed:
            return True
        try:
            next(self.work)
        except StopIteration as end:
            self.records = end.value
        except Exception:  # the instant's own start, at its time, reports it
            self.failed = True
        return self.records is not None or self.failed


def _finish(work: _Work[_T]) -> _T:
    """Run ``work`` to its end, without pausing; its result."""
    while True:
        try:
            next(work)
        except StopIteration as end:
            result: _T = end.value
            return result


def default_starts(lions: int) -> list[LionStart]:
    """Lions side by side along x, ``LION_SPACING`` apart, centred on the origin, facing +z."""
    return [LionStart(LION_SPACING * (k - 0.5 * (lions - 1)), 0.0) for k in range(lions)]


class Director:
    """Runs the troupe. Feed it commands with ``schedule`` and query it with ``advance``.

    Args:
        starts: one LionStart per lion.
        body: the dancers' build (adult by default).
        tail_distance: L, metres.
        navigator: the stage's planning and leading (None: no stage; the head dancer steps
            along his facing).
        finales: per lion, the gestures played on arrival at the goal.
    """

    def __init__(
        self,
        starts: Sequence[LionStart],
        body: Body | None = None,
        tail_distance: float = TAIL_DISTANCE,
        navigator: Navigator | None = None,
        finales: Sequence[tuple[ScriptAction, ...] | None] | None = None,
    ) -> None:
        self.body = body if body is not None else adult()
        self.tail_distance = tail_distance
        self.lions = len(starts)
        self.dancers = tuple(
            Dancer(2 * k + r, k, role)
            for k in range(self.lions)
            for r, role in enumerate(("head", "tail"))
        )
        n = len(self.dancers)
        postures = [HEAD_POSTURE if d.role == "head" else TAIL_POSTURE for d in self.dancers]
        leaders = [-1 if d.role == "head" else d.id - 1 for d in self.dancers]
        self.solver = PoseSolver(self.body, postures, leaders, tail_distance)
        self._height_offset = np.array([p.height_offset for p in postures])
        self._pelvis_pitch = np.array([p.pelvis_pitch for p in postures])

        x = np.empty(n)
        z = np.empty(n)
        yaw = np.empty(n)
        for k, s in enumerate(starts):
            x[2 * k], z[2 * k], yaw[2 * k] = s.x, s.z, s.heading
            x[2 * k + 1] = s.x - tail_distance * np.sin(s.heading)
            z[2 * k + 1] = s.z - tail_distance * np.cos(s.heading)
            yaw[2 * k + 1] = s.heading
        lower = kp.standing(self.body, x, z, yaw, form=1)
        lower[:, kp.PELVIS_Y] += self._height_offset
        self._lower = TimelineBatch(lower, max_keys=len(STANCE_GRAPH.nodes) + 1)
        self._upper = TimelineBatch(kp.head_pose(m=n), max_keys=len(GESTURE_GRAPH.nodes) + 1)
        self.stance_form = [1] * self.lions
        self.gesture_form = [1] * self.lions
        #: The action and goal commands not started yet, and the accents not started yet.
        self._queue: list[_Entry] = []
        self._accents_due: list[tuple[float, int, AccentCommand]] = []
        self._seq = 0
        self._prepared: _Prepared | None = None
        self._ahead: _Ahead | None = None  # the next instant, started ahead (``work_ahead``)
        self._accents_ahead: _AccentsAhead | None = None  # (``accents_ahead``)
        #: Where ``prepare`` has its poses solved (None: by :attr:`solver`, here).
        self.pose_service: PoseService | None = None
        #: Instants started ahead (``work_ahead``) that their frame took over, and those a
        #: command for them (or before them) made the director start again at their time.
        self.taken_ahead = 0
        self.dropped_ahead = 0
        #: Frames whose accents were solved ahead (``accents_ahead``) and taken as they were.
        self.accents_taken_ahead = 0
        self.t = 0.0
        self.navigator = navigator
        self._finales = list(finales) if finales is not None else [None] * self.lions
        self._finale_until = [-np.inf] * self.lions
        #: ``(N, 2)`` where each dancer's pelvis is when its current step ends.
        self.places = lower[:, [0, 2]].copy()
        self._homes = [(s.x, s.z) for s in starts]
        self._plans: list[PlanRecord] = []
        self._goals_ahead: list[tuple[float, int, int, tuple[float, float]]] = []
        self._busy: dict[tuple[int, str], float] = {}
        #: The hits' accents running on each lion (layered on the pose in ``advance``).
        self.accents = AccentState(self.lions)
        #: Each lion's followed mouth (``core.face``), stepped once a frame in ``advance``.
        self.face = FaceState(self.lions)
        self._heads = 2 * np.arange(self.lions)  # the head dancers' rows
        #: The latest commands that came while their dancer was busy with an action of their
        #: kind (the newest ``SKIPPED_KEPT``; ``skipped_count`` counts them all).
        self.skipped: deque[ActionCommand] = deque(maxlen=SKIPPED_KEPT)
        self.skipped_count = 0
        if navigator is not None:
            for lion in range(self.lions):
                record = navigator.replan(0.0, lion, self.places)
                if record is not None:
                    self._plans.append(record)

    def schedule(self, commands: Iterable[Command]) -> None:
        """Queue commands; they start when ``advance`` reaches their time."""
        for cmd in commands:
            if not 0 <= cmd.lion < self.lions:
                raise ValueError(f"command for lion {cmd.lion}, troupe has {self.lions}")
            if isinstance(cmd, AccentCommand):
                heapq.heappush(self._accents_due, (cmd.t, self._seq, cmd))
                self._seq += 1
                continue
            if self._ahead is not None and cmd.t <= self._ahead.t:
                self._drop_ahead()  # it comes before or with the instant started ahead
            if isinstance(cmd, GoalCommand) and cmd.goal is not None and self.navigator:
                self.navigator.prefetch(cmd.goal)  # its field, before the show (goal keys)
                heapq.heappush(self._goals_ahead, (cmd.t, self._seq, cmd.lion, cmd.goal))
            heapq.heappush(self._queue, (cmd.t, self._seq, cmd))
            self._seq += 1

    @property
    def pending(self) -> int:
        """Number of commands not started yet."""
        ahead = 0 if self._ahead is None else len(self._ahead.entries)
        return len(self._queue) + len(self._accents_due) + ahead

    def upcoming(self, until: float) -> list[Command]:
        """The queued action and goal commands due by ``until`` seconds, in time order (what
        the show's lane draws ahead of the beat; the queue is not changed)."""
        queued = [*self._queue, *(self._ahead.entries if self._ahead is not None else ())]
        return [c for _, _, c in sorted(e for e in queued if e[0] <= until)]

    def prepare(self, t: float) -> None:
        """The first part of the frame at ``t`` seconds (see the module's doc): start the
        action and goal commands due by ``t``, sample the timelines at ``t`` and solve the
        poses with the accents running. Once per frame, before ``advance(t)`` (which calls it
        when it was not); action commands scheduled after it wait for the next frame's,
        whatever their time (accents do not: ``advance`` layers them on)."""
        if self._prepared is not None:
            if self._prepared.t != t:
                raise ValueError(f"frame {self._prepared.t} prepared, not advanced, before {t}")
            return
        records: list[ActionRecord] = []
        ahead = self._ahead
        if ahead is not None and ahead.t <= t + _DUE_EPS:  # it comes before every queued one
            self._ahead = None
            while not ahead.step():  # what is left of it
                pass
            if ahead.failed:  # start it here, where it raises
                records.extend(_finish(self._instant(ahead.t, ahead.entries)))
            else:
                records.extend(self._adopt(ahead))
        while self._queue and self._queue[0][0] <= t + _DUE_EPS:
            records.extend(_finish(self._instant(*self._pop_instant())))
        lower = self._lower.sample(t)
        upper = self._upper.sample(t)
        inputs = self._solve_inputs(t, lower, upper)
        pending = None if self.pose_service is None else self.pose_service.ask(inputs)
        ready = _Prepared(t, lower, upper, tuple(records), self.solver, inputs, pending)
        if pending is None:
            ready.solved()  # now, in the wait before the frame
        self._prepared = ready

    def advance(self, t: float) -> Frame:
        """The troupe's frame at ``t`` seconds: ``prepare(t)`` (unless done), then the
        accents due by ``t`` layered on, then the face's mouth stepped to ``t``
        (``core.face``: frames must come in time order)."""
        self.prepare(t)
        ready = self._prepared
        assert ready is not None
        self._prepared = None
        guess, self._accents_ahead = self._accents_ahead, None
        due: list[AccentCommand] = []
        while self._accents_due and self._accents_due[0][0] <= t + _DUE_EPS:
            due.append(heapq.heappop(self._accents_due)[2])
        if not due:
            poses = ready.poses
        elif guess is not None and guess.ready is ready and guess.due == tuple(due):
            for cmd in due:
                self.accents.add_command(cmd)
            poses = guess.poses
            self.accents_taken_ahead += 1
        else:
            for cmd in due:
                self.accents.add_command(cmd)
            poses = self._reaccented(t, ready, self.accents, {c.lion for c in due})
        poses = self._with_mouth(t, poses)
        self.t = t
        plans, self._plans = tuple(self._plans), []
        return Frame(t, poses, facing_of(ready.lower[:, kp.FACING]), ready.actions, plans)

    def _with_mouth(self, t: float, poses: PoseBatch) -> PoseBatch:
        """``poses`` with the head dancers' mouths (``PoseBatch.face``'s ``mouth``) followed
        to ``t`` from the targets their poses set."""
        heads = self._heads
        face = poses.face_of(np.arange(len(self.dancers)))  # a copy
        face[heads, MOUTH] = self.face.step(t, mouth_target(poses, heads))
        return dataclasses.replace(poses, face=face)

    def await_poses(self, wait: float) -> None:
        """Take the prepared frame's poses from the pose service if its answer comes within
        ``wait`` seconds (else it may come later; without it ``advance`` solves them)."""
        if self._prepared is not None:
            self._prepared.receive(wait)

    def accents_ahead(self, coming: Sequence[AccentCommand], wait: float = 0.0) -> None:
        """In the wait before the prepared frame's time: solve that frame with the accents
        due by it, those scheduled and ``coming`` (the accents of the hits polled so far,
        as the conductor will hand them over: in that order, none scheduled yet). When
        ``advance`` then finds exactly these accents due, it takes these poses instead of
        solving them in the frame: the same inputs through the same code, so the same
        frame bit for bit; when it finds others (a hit came after this, or the guess was
        wrong), it solves them as it would have. Each call replaces the last one's. The
        prepared poses are waited for up to ``wait`` seconds when a pose service has
        them (the loop gives what is left of its wait)."""
        ready = self._prepared
        self._accents_ahead = None
        if ready is None:
            return
        t = ready.t
        # ranked as ``schedule`` will rank them: after every one scheduled so far
        due = [e for e in self._accents_due if e[0] <= t + _DUE_EPS]
        due += [(c.t, self._seq + i, c) for i, c in enumerate(coming) if c.t <= t + _DUE_EPS]
        if not due:
            return
        due.sort(key=lambda e: (e[0], e[1]))  # the order ``advance`` pops them in
        commands = tuple(c for _, _, c in due)
        accents = self.accents.copy()
        for cmd in commands:
            accents.add_command(cmd)
        self.await_poses(wait)
        poses = self._reaccented(t, ready, accents, {c.lion for c in commands})
        self._accents_ahead = _AccentsAhead(ready, commands, poses)

    def work_ahead(self, more: Callable[[], bool], plans: PlanService | None = None) -> None:
        """Start the next instant's action and goal commands ahead of their time, part by
        part while ``more()`` says there is time (the live loop gives it the slack of a
        frame; each part is a fraction of a millisecond): on a fork of the director, which
        the frame of the instant then takes over, so a frame in which a whole troupe
        steps costs no more than a quiet one. The fork starts from the same state with the
        same commands and runs the same code as the instant's own frame would, so the
        frames are the same bit for bit whether this is called or not: a command scheduled
        for that instant or before it drops the work done ahead (the instant then starts
        at its time, from the state it finds). Nothing is done for an instant that the
        next ``prepare`` starts anyway.

        Before that it plans ahead the goal commands whose start is known
        (:meth:`_goals_ready`) and the replans lions take at their next steps
        (``Navigator.plans_wanted``: detours round other lions, strayed steps): itself, or,
        with ``plans``, by asking that service (a planner in another process: the live
        loop's) and keeping its answers; an instant with goals or steps whose plans are
        still being made waits for them before it starts."""
        started = self.t if self._prepared is None else self._prepared.t
        nav = self.navigator
        asked: list[tuple[float, PlanKey]] = []
        replans: list[PlanKey] = []
        if nav is not None:
            if plans is None:
                wanted = [key for _, key in self._goals_ready(started)] + nav.plans_wanted()
                for key in wanted:
                    if not more():
                        return
                    nav.plan_ahead(key)
            else:
                for key, plan in plans.answers():
                    nav.keep_ahead(key, plan)
                asked = self._goals_ready(started)
                replans = nav.plans_wanted()
                plans.ask([key for _, key in asked] + replans)
        ahead = self._ahead
        if ahead is None and self._queue:
            t_next = self._queue[0][0]
            if any(t_goal == t_next for t_goal, _ in asked):
                return  # its goals' plans are coming from the service
            if replans and self._steps_at(t_next, {key[0] for key in replans}):
                return  # a lion stepping then has its replan coming from the service
            if t_next > started + _DUE_EPS and more():  # (a late one: the next prepare's)
                t_next, entries = self._pop_instant()
                fork = self._fork()
                ahead = _Ahead(t_next, entries, fork, fork._instant(t_next, entries))
                self._ahead = ahead
        if ahead is not None:
            while more() and not ahead.step():
                pass

    def _steps_at(self, t: float, lions: set[int]) -> bool:
        """Some of ``lions`` has an action command queued at ``t``."""
        return any(
            at == t and isinstance(cmd, ActionCommand) and cmd.lion in lions
            for at, _, cmd in self._queue
        )

    def _pop_instant(self) -> tuple[float, list[_Entry]]:
        """Take the first instant's entries off the queue (in the order scheduled)."""
        t = self._queue[0][0]
        entries = []
        while self._queue and self._queue[0][0] == t:
            entries.append(heapq.heappop(self._queue))
        return t, entries

    def _fork(self) -> Director:
        """A copy of the director whose starting of an instant leaves this one as it was:
        its own copy of everything a start changes (timelines, forms, places, busy ends,
        finales, the navigator's routes), an empty queue and plan list to collect what the
        instant schedules and plans; the rest (body, solver, accents, face, caches) shared."""
        fork = copy.copy(self)
        fork._lower, fork._upper = self._lower.copy(), self._upper.copy()
        fork.stance_form, fork.gesture_form = list(self.stance_form), list(self.gesture_form)
        fork.places = self.places.copy()
        fork._busy = dict(self._busy)
        fork._finale_until = list(self._finale_until)
        fork.navigator = None if self.navigator is None else self.navigator.fork()
        fork._queue, fork._goals_ahead, fork._plans = [], [], []
        fork.skipped, fork.skipped_count = deque(maxlen=SKIPPED_KEPT), 0
        fork._ahead = None
        return fork

    def _adopt(self, ahead: _Ahead) -> list[ActionRecord]:
        """Take over the state of ``ahead``'s fork (done), with what it scheduled (the
        finales, in the order it scheduled them) and planned; its records."""
        fork = ahead.fork
        assert ahead.records is not None
        self.taken_ahead += 1
        self._lower, self._upper = fork._lower, fork._upper
        self.stance_form, self.gesture_form = fork.stance_form, fork.gesture_form
        self.places, self._busy, self._finale_until = fork.places, fork._busy, fork._finale_until
        if self.navigator is not None:
            assert fork.navigator is not None
            self.navigator.take(fork.navigator)
        self._plans.extend(fork._plans)
        self.skipped.extend(fork.skipped)
        self.skipped_count += fork.skipped_count
        self.schedule(c for _, _, c in sorted(fork._queue, key=lambda e: e[1]))
        return ahead.records

    def _drop_ahead(self) -> None:
        """Give the instant started ahead back to the queue, as it was scheduled."""
        ahead = self._ahead
        assert ahead is not None
        self._ahead = None
        self.dropped_ahead += 1
        for entry in ahead.entries:
            heapq.heappush(self._queue, entry)

    def _instant(self, t: float, entries: list[_Entry]) -> _Work[list[ActionRecord]]:
        """Start the queued ``entries`` of the instant ``t`` (in the order scheduled): the
        goal commands as they come, then the action commands in one batch."""
        batch: list[ActionCommand] = []
        for _, _, cmd in entries:
            if isinstance(cmd, GoalCommand):
                self._goal(cmd)
                yield
            elif isinstance(cmd, ActionCommand):
                batch.append(cmd)
        records: list[ActionRecord] = yield from self._start(t, batch)
        return records

    def _solve_inputs(self, t: float, lower: Array, upper: Array) -> SolveInputs:
        """What the solver takes for the troupe's poses at ``t`` with the running accents
        layered on: the head dancers' upper key poses and the tail dancers' chests (the
        timelines, and so every later action, stay as they were), and the faces in
        ``PoseBatch.face``."""
        if not self.accents.running(t):  # between hits, most frames: nothing to layer on
            return lower, upper, None, None
        return (lower, *self._accent_inputs(t, upper, self.accents))

    def _reaccented(
        self, t: float, ready: _Prepared, accents: AccentState, lions: set[int]
    ) -> PoseBatch:
        """The prepared poses with the dancers of ``lions`` (whose hits came after the
        frame was prepared) solved again with ``accents``; the other rows stay."""
        rows = self._rows(np.array(sorted(lions)))
        inputs = self._accent_inputs(t, ready.upper, accents)
        part = self.solver.solve(ready.lower, *inputs, rows)
        return ready.poses.with_rows(rows, part)

    def _accent_inputs(
        self, t: float, upper: Array, accents: AccentState
    ) -> tuple[Array, Array, Array]:
        """The solver's inputs for ``accents`` running at ``t``: the upper key poses
        ``(N, UPPER)`` with the heads' accents added (on their timeline sampled where a
        hit's still moment holds it back, ``AccentState.lag``), the tails' bends ``(N,)``
        and the faces ``(N, FACE)``."""
        accent = accents.evaluate(t)
        heads = self._heads
        upper = upper.copy()
        lag = accents.lag(t)
        for lion in np.flatnonzero(lag > 0.0):  # a hit's still moment (the lion head's own)
            row = heads[lion : lion + 1]
            upper[row] = self._upper.sample(t - float(lag[lion]), row.astype(np.float64))
        upper[heads] = accented_upper(upper[heads], accent.upper)
        bend = np.zeros(len(self.dancers))
        bend[heads + 1] = accent.tail
        face = np.zeros((len(self.dancers), accent.face.shape[1]))
        face[heads] = accent.face
        return upper, bend, face

    def _goals_ready(self, t: float) -> list[tuple[float, PlanKey]]:
        """The plans ahead wanted now, with their goal commands' times (soonest first, not
        made yet): of the queued goal
        commands (absolute goals, due after ``t``, the time of the last frame started),
        those whose lion cannot start a step before them (the goal is due by the end of its
        current step, or at the next instant), so the plan's start is known: where that
        step ends. ``Navigator.set_goal`` then takes the plan made ahead if its start and
        goal are the same, bit for bit, and plans afresh otherwise. A plan is a pure
        function of its start and goal, so planning ahead moves work out of the goal's
        frame and never changes a result."""
        nav = self.navigator
        ahead = self._goals_ahead
        while ahead and ahead[0][0] <= t + _DUE_EPS:
            heapq.heappop(ahead)
        if nav is None or not ahead:
            return []
        forked = self._ahead.t if self._ahead is not None else None
        t_next = math.inf if forked is None else forked
        if self._queue:
            t_next = min(t_next, self._queue[0][0])
        wanted = []
        for t_goal, _, lion, goal in sorted(ahead):
            if t_goal == forked:
                continue  # the instant started ahead has it (and has taken its plan)
            due = max(self.busy_until(lion, "stance"), t_next)
            if t_goal <= due + _DUE_EPS:
                key = nav.ahead_key(lion, self.places, goal)
                if not nav.has_ahead(key):
                    wanted.append((t_goal, key))
        return wanted

    def goals_coming(self) -> list[tuple[float, float]]:
        """The distinct goals of the queued goal commands (absolute goals), soonest first:
        what a planner elsewhere (``work_ahead``'s ``plans``) fills the fields of ahead."""
        out: dict[tuple[float, float], None] = {}
        for _, _, _, goal in sorted(self._goals_ahead):
            out.setdefault(goal)
        return list(out)

    def busy_until(self, lion: int, kind: str) -> float:
        """When ``lion``'s current action of ``kind`` ends (seconds; -inf if none yet)."""
        return self._busy.get((lion, kind), -np.inf)

    def _goal(self, cmd: GoalCommand) -> None:
        if self.navigator is None:
            raise ValueError("a goal command needs a stage (Director(navigator=...))")
        goal = cmd.goal if cmd.goal is not None else self._relative_goal(cmd)
        self._plans.append(self.navigator.set_goal(cmd.t, cmd.lion, goal, self.places))

    def _relative_goal(self, cmd: GoalCommand) -> tuple[float, float]:
        """A goal ``GOAL_STEP`` metres ahead, ahead-left or ahead-right of where the lion's
        head dancer will stand, or the lion's start (``home``)."""
        head = 2 * cmd.lion
        if cmd.direction == "home":
            return self._homes[cmd.lion]
        yaw = float(self._lower.sample(cmd.t, np.array([head]))[0, kp.FACING])
        forward = np.array([np.sin(yaw), np.cos(yaw)])
        left = np.array([np.cos(yaw), -np.sin(yaw)])
        side = {"left": 1.0, "right": -1.0}.get(cmd.direction or "ahead", 0.0)
        point = self.places[head] + GOAL_STEP * (forward + side * left) / np.hypot(1.0, side)
        return (float(point[0]), float(point[1]))

    # -- starting actions --------------------------------------------------------------

    def _start(self, t: float, batch: list[ActionCommand]) -> _Work[list[ActionRecord]]:
        """Start the commands of one instant, batched by kind and transition."""
        groups: dict[tuple[str, int, int], list[ActionCommand]] = defaultdict(list)
        taken: set[tuple[int, str]] = set()
        for cmd in sorted(batch, key=lambda c: _PRECEDENCE.get(c.source, 1)):
            slot = (cmd.lion, cmd.kind)
            if slot in taken or t < self.busy_until(cmd.lion, cmd.kind) - _DUE_EPS:
                # a step in progress is never cut (its stance foot must stay planted): a
                # command that comes while one runs, or with a pad's at the same instant,
                # gives way (pads play over a play)
                self.skipped.append(cmd)
                self.skipped_count += 1
                continue
            taken.add(slot)
            if (
                cmd.kind == "gesture"
                and cmd.source in ("play", "phrase")
                and t < self._finale_until[cmd.lion]
            ):
                continue  # the lion is eating the greens: the play's gesture gives way
            # (a drummer's pad or key still plays: the drum leads the lion)
            forms = self.stance_form if cmd.kind == "stance" else self.gesture_form
            groups[(cmd.kind, forms[cmd.lion], cmd.code.form)].append(cmd)
        records: list[ActionRecord] = []
        for (kind, from_form, to_form), cmds in sorted(groups.items()):
            if kind == "stance":
                records.extend((yield from self._start_stance(t, from_form, to_form, cmds)))
            else:
                records.extend((yield from self._start_gesture(t, from_form, to_form, cmds)))
            yield
        records.sort(key=lambda r: (r.dancer, r.kind))
        return records

    def _start_stance(
        self, t: float, from_form: int, to_form: int, cmds: list[ActionCommand]
    ) -> _Work[list[ActionRecord]]:
        lions = np.array([c.lion for c in cmds])
        heads, tails = 2 * lions, 2 * lions + 1
        e = _exaggerations(cmds)
        stance_leg = np.array([kp.RIGHT if c.code.side == 1 else kp.LEFT for c in cmds])
        forms = np.full(len(cmds), to_form)
        head_pose, tail_pose = np.split(self._lower.sample(t, np.concatenate([heads, tails])), 2)
        facing = head_pose[:, kp.FACING].copy()
        stride = np.ones(len(cmds))
        nav = self.navigator
        if nav is not None:
            yield
            advance = behaviours.advances(to_form, e)
            plans, facing, stride = nav.lead(
                t, lions.tolist(), head_pose[:, [0, 2]], facing, advance, self.places
            )
            self._plans.extend(plans)
            yield
        head_ctx, tail_ctx = yield from self._step_contexts(
            head_pose, tail_pose, stance_leg, forms, e, facing, stride, lions
        )
        yield
        path = STANCE_GRAPH.compose(from_form, to_form)
        # heads and tails keyed in one batch (the posers work row by row)
        rows = np.concatenate([heads, tails])
        ctx = join_contexts(head_ctx, tail_ctx)
        start = np.concatenate([head_pose, tail_pose])
        keys = yield from _poser_keys(STANCE_POSERS, start, ctx, path)
        if nav is not None:
            keys = nav.keep_sway_clear(keys, start[:, [0, 2]], ctx.pelvis_target)
        both = np.concatenate([e, e])
        records = self._set_keys(self._lower, rows, keys, t, cmds + cmds, path, "stance", both)
        yield
        self.places[rows] = ctx.pelvis_target
        for i, c in enumerate(cmds):
            self.stance_form[c.lion] = to_form
            if nav is not None and nav.stepped(c.lion, head_ctx.pelvis_target[i]):
                self._schedule_finale(c, t + c.seconds)
        if nav is not None:
            nav.want_plans(lions.tolist(), self.places)
        return records

    def _step_contexts(
        self,
        head_pose: Array,
        tail_pose: Array,
        stance_leg: NDArray[np.int_],
        forms: NDArray[np.int_],
        e: Array,
        facing: Array,
        stride: Array,
        lions: NDArray[np.int_],
    ) -> _Work[tuple[StepContext, StepContext]]:
        """Lead the heads, then follow with the tails; on a stage, a lion whose step would
        not fit (an obstacle, another lion) steps aside or on the spot instead."""
        heads, tails = 2 * lions, 2 * lions + 1

        def lead() -> StepContext:
            return behaviours.lead(
                self.body,
                head_pose,
                stance_leg,
                forms,
                e,
                facing,
                self._height_offset[heads],
                self._pelvis_pitch[heads],
                stride,
            )

        head_ctx = lead()
        nav = self.navigator
        tail_xz = self._tail_places(lions, tail_pose, head_ctx.pelvis_target)
        if nav is not None:
            fit = nav.fits(np.concatenate([head_ctx.pelvis_target, tail_xz]))
            fit = fit[: len(lions)] & fit[len(lions) :]
            origins = self.places.copy()  # lions not stepping now stand where they will be
            froms = np.stack([head_pose[:, [0, 2]], tail_pose[:, [0, 2]]], axis=1)  # (M, 2, 2)
            ends = np.stack([head_ctx.pelvis_target, tail_xz], axis=1)
            yield
            check = nav.step_check(lions, froms, ends, self.places)
            yield
            pose = (head_pose, tail_pose, stance_leg, forms, e)
            fans: dict[int, _Fan | None] = {}
            taken: list[tuple[int, _Fan, int]] = []  # rows stepping otherwise: fan, ctx row
            done = 0  # rows before this have taken their places
            while True:
                # lions earlier in this batch have already taken their places
                blocked = np.flatnonzero(~(fit[done:] & check.clear[done:]))
                upto = len(lions) if blocked.size == 0 else done + int(blocked[0])
                rows = self._rows(lions[done:upto])
                origins[rows] = froms[done:upto].reshape(-1, 2)
                self.places[rows] = ends[done:upto].reshape(-1, 2)
                if upto == len(lions):
                    break
                i = upto
                if i not in fans:  # the fans of every row blocked now, in one batch
                    todo = [int(r) for r in done + blocked if int(r) not in fans]
                    fans.update(self._fans(todo, lions, pose, facing, stride))
                    yield
                fan = fans[i]
                end, pick = self._avoid(i, int(lions[i]), pose, facing, stride, origins, fan)
                if fan is not None:
                    taken.append((i, fan, fan.spot if pick < 0 else fan.first + pick))
                rows = self._rows(lions[i : i + 1])
                origins[rows] = froms[i]
                self.places[rows] = end
                if not np.array_equal(end, ends[i]):  # not as planned: check the rest again
                    check.moved(i, end)
                done = i + 1
                yield
            # the blocked lions step aside or on the spot instead: their rows of the fans'
            # contexts (led row by row, so the same as leading the batch again)
            for fan_ctx in {id(f.ctx): f.ctx for _, f, _ in taken}.values():
                mine = [(i, f, r) for i, f, r in taken if f.ctx is fan_ctx]
                dst = np.array([i for i, _, _ in mine])
                head_ctx = take_rows(head_ctx, dst, fan_ctx, np.array([r for _, _, r in mine]))
                tail_xz = tail_xz.copy()
                tail_xz[dst] = [
                    f.spot_tail if r == f.spot else f.tails[r - f.first] for _, f, r in mine
                ]
        tail_ctx = behaviours.follow(
            self.body,
            tail_pose,
            stance_leg,
            forms,
            e,
            head_ctx.pelvis_target,
            self.tail_distance,
            self._height_offset[tails],
            self._pelvis_pitch[tails],
            tail_xz,
        )
        return head_ctx, tail_ctx

    @staticmethod
    def _rows(lions: NDArray[np.int_]) -> NDArray[np.int_]:
        """The dancer rows ``(2 M,)`` of ``lions (M,)``: head, tail, head, tail, ..."""
        return np.stack([2 * lions, 2 * lions + 1], axis=1).reshape(-1)

    def _fans(
        self,
        todo: list[int],
        lions: NDArray[np.int_],
        pose: tuple[Array, Array, NDArray[np.int_], NDArray[np.int_], Array],
        facing: Array,
        stride: Array,
    ) -> dict[int, _Fan | None]:
        """The navigator's fan of turned steps for each of the rows ``todo`` of a stance
        batch (see :meth:`_avoid`), and each row's step on the spot, led in one batch.
        Rows turning or arriving (no stride) get None."""
        nav = self.navigator
        assert nav is not None
        head_pose, tail_pose, stance_leg, forms, e = pose
        out: dict[int, _Fan | None] = {i: None for i in todo if stride[i] <= 0.0}
        moving = np.array([i for i in todo if stride[i] > 0.0], dtype=np.int_)
        if moving.size == 0:
            return out
        turns = np.array(nav.FAN)
        k = 2 * turns.size
        r = moving.size
        yaw = head_pose[moving, kp.FACING]
        # (R, K): the fan's turns at full stride, then at half stride
        cand_facing = np.concatenate([yaw[:, None] + turns, yaw[:, None] + turns], axis=1)
        full = np.broadcast_to(stride[moving][:, None], (r, turns.size))
        cand_stride = np.concatenate([full, 0.5 * full], axis=1)
        # then each row's step on the spot (stride 0, its planned facing)
        rows = np.concatenate([np.repeat(moving, k), moving])
        heads = 2 * lions[rows]
        ctx = behaviours.lead(
            self.body,
            head_pose[rows],
            stance_leg[rows],
            forms[rows],
            e[rows],
            np.concatenate([cand_facing.reshape(-1), facing[moving]]),
            self._height_offset[heads],
            self._pelvis_pitch[heads],
            np.concatenate([cand_stride.reshape(-1), np.zeros(r)]),
        )
        tails = self._tail_places(lions[rows], tail_pose[rows], ctx.pelvis_target)
        fit = nav.fits(np.concatenate([ctx.pelvis_target, tails]))
        fit = fit[: rows.size] & fit[rows.size :]
        for j, i in enumerate(moving.tolist()):
            part = slice(j * k, (j + 1) * k)
            out[i] = _Fan(
                cand_facing[j],
                cand_stride[j],
                ctx.pelvis_target[part],
                tails[part],
                fit[part],
                ctx,
                j * k,
                r * k + j,
                tails[r * k + j],
            )
        return out

    def _avoid(
        self,
        i: int,
        lion: int,
        pose: tuple[Array, Array, NDArray[np.int_], NDArray[np.int_], Array],
        facing: Array,
        stride: Array,
        origins: Array,
        fan: _Fan | None,
    ) -> tuple[Array, int]:
        """Local avoidance for row ``i`` (``lion``) of a stance batch whose planned step is
        blocked: of the navigator's fan of turned steps (``fan``, from :meth:`_fans`), take
        the one it chooses (``facing[i]``/``stride[i]`` are set to it) or step on the spot
        (stride 0).
        ``pose``: the batch's head and tail key poses, stance legs, forms and exaggerations
        (as :meth:`_step_contexts` has them).
        ``origins (N, 2)``: where the dancers' steps of this instant start (see
        ``Navigator.clear_of_lions``). Returns where the head's and the tail's pelvises
        settle, ``(2, 2)``, and the candidate taken (-1: on the spot)."""
        nav = self.navigator
        assert nav is not None
        head_pose, tail_pose = pose[0], pose[1]
        here = head_pose[i, [0, 2]], tail_pose[i, [0, 2]]
        if fan is None:  # turning or arrived: it stays where it is
            return np.stack(here), -1
        pick, value = nav.choose(lion, fan.heads, fan.tails, fan.fit, here, self.places, origins)
        if pick < 0:
            stride[i] = 0.0
            nav.obstructed(lion, here[0])
            return np.stack(here), -1
        facing[i], stride[i] = fan.facing[pick], fan.stride[pick]
        nav.obstructed(lion, fan.heads[pick], value)
        return np.stack([fan.heads[pick], fan.tails[pick]]), pick

    def _tail_places(self, lions: NDArray[np.int_], tail_pose: Array, heads: Array) -> Array:
        """Where the tails settle ``(M, 2)``: the paper's following point behind the heads'
        new pelvises ``heads (M, 2)``; on a stage, moved onto the head's trail where that
        point would be in an obstacle, or left where the tail stands if neither fits."""
        tail_xz = behaviours.follow_pelvis(tail_pose, heads, self.tail_distance)
        if self.navigator is None:
            return tail_xz
        places = self.navigator.tail_places(
            [int(lion) for lion in lions], tail_xz, heads, self.tail_distance
        )
        stay = np.isnan(places[:, 0])
        places[stay] = tail_pose[stay][:, [0, 2]]
        return places

    def _schedule_finale(self, cmd: ActionCommand, start: float) -> None:
        """Queue the finale gestures of ``cmd.lion`` from ``start`` seconds, in its tempo."""
        finale = self._finales[cmd.lion] or DEFAULT_FINALE
        step = action_seconds(1, cmd.tempo_bpm)
        end = start
        commands = []
        for action in finale:
            t0 = start + action.column * step
            end = max(end, t0 + action.code.duration * step)
            commands.append(
                ActionCommand(
                    t0,
                    cmd.lion,
                    "gesture",
                    action.code,
                    cmd.tempo_bpm,
                    cmd.ex,
                    cmd.timing,
                    "finale",
                )
            )
        self._finale_until[cmd.lion] = end
        self.schedule(commands)

    def _start_gesture(
        self, t: float, from_form: int, to_form: int, cmds: list[ActionCommand]
    ) -> _Work[list[ActionRecord]]:
        lions = np.array([c.lion for c in cmds])
        heads = 2 * lions
        e = _exaggerations(cmds)
        ctx = GestureContext(facing=np.array([c.code.side for c in cmds]), e=e)
        path = GESTURE_GRAPH.compose(from_form, to_form)
        keys = yield from _poser_keys(GESTURE_POSERS, self._upper.sample(t, heads), ctx, path)
        records = self._set_keys(self._upper, heads, keys, t, cmds, path, "gesture", e)
        for c in cmds:
            self.gesture_form[c.lion] = to_form
        return records

    def _set_keys(
        self,
        timeline: TimelineBatch,
        rows: NDArray[np.int_],
        keys: Array,
        t: float,
        cmds: list[ActionCommand],
        path: tuple[Node, ...],
        kind: str,
        e: Array,
    ) -> list[ActionRecord]:
        """Key the timelines of ``rows`` with ``keys (M, K + 1, D)`` and record the actions."""
        phases = [node.phase for node in path]
        posers = tuple(node.poser for node in path)
        lengths = np.array([cmd.seconds for cmd in cmds])
        timings = np.array([cmd.timing for cmd in cmds])
        # one batch for the whole troupe: a Python loop per lion here was most of the cost of
        # a frame in which many lions start an action at once
        timeline.set_rows(rows, key_times(phases, t, lengths, timings), keys)
        splits = (t + anticipation_seconds(lengths, timings)).tolist()
        records = []
        for row, cmd, length, split, ex in zip(
            rows.tolist(), cmds, lengths.tolist(), splits, e.tolist(), strict=True
        ):
            self._busy[(cmd.lion, kind)] = t + length
            records.append(
                ActionRecord(
                    dancer=row,
                    kind=kind,
                    code=cmd.code.text,
                    t_start=t,
                    t_split=split,
                    t_end=t + length,
                    ex=ex,
                    timing=cmd.timing,
                    tempo_bpm=cmd.tempo_bpm,
                    posers=posers,
                    source=cmd.source,
                )
            )
        return records


def _poser_keys(
    posers: Mapping[str, Callable[[Array, Any, Node], Array]],
    start: Array,
    ctx: object,
    path: tuple[Node, ...],
) -> _Work[Array]:
    """Key poses ``(M, K + 1, D)`` of an action: ``start (M, D)`` and one per poser of
    ``path``, each from the one before (a pause after each)."""
    keys = [start]
    for node in path:
        keys.append(posers[node.poser](keys[-1], ctx, node))
        yield
    return np.stack(keys, axis=1)


def _exaggerations(cmds: list[ActionCommand]) -> Array:
    """Effective exaggerations ``(M,)`` of ``cmds`` (one numpy call for the batch)."""
    digits = np.array([c.code.default_ex for c in cmds], dtype=np.float64)
    return effective_exaggeration(digits, np.array([c.ex for c in cmds], dtype=np.float64))
