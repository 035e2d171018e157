"""Benchmark of the path planner beside two peers, and of the director on a stage
(``rhycap-live bench planner``).

Three measurements, all timed with :func:`time.perf_counter`:

- **replan**: one :meth:`~rhycap_live.core.planner.Planner.plan` (NF1 fill, best-first
  query, smoothing) on a prebuilt planner, on seeded random-disc stages at 5 cm cells:
  12 m x 12 m (240 x 240 cells, ~25 discs) and 25.6 m x 25.6 m (512 x 512, ~120 discs), from
  one corner to the opposite one (1 m in). The planner caches the NF1 of its last goal, so
  the cache is dropped before every timed call (``Planner.forget``: the bench
  reaches in on purpose); the cached query alone and the NF1 fill alone are reported too,
  and the one-off grid build separately. Every planner here keeps the lion's room, as the
  show's does (``app.build_director``): obstacles grown by ``Body.clearance``, the stage
  edge by the dancer's radius (:func:`room_planner`).
- **peers** on the *same* grown blocked grid (``Planner.blocked``): the ``pathfinding``
  package's A* (4-connected, ``DiagonalMovement.never``, like NF1; a fresh ``Grid`` per run
  because it keeps node state, its build timed with the search) and scipy's
  ``sparse.csgraph.breadth_first_order`` from the goal over a vectorised 4-connected
  adjacency (build and BFS timed apart and summed), plus, at 240 x 240 only, a pure-Python
  deque BFS for reference. All of them must agree with ours on the grid distance from the
  start cell to the goal cell (our NF1 value at the start); the report prints that check.
- **director**: frames per second of ``Director.advance`` for troupes of 1, 8 and 32 lions
  walking ``plays/procession.toml`` (repeated) at 60 fps of simulated time across a 20 m x
  24 m stage (400 x 480 cells: room for 32 lions in rows that do not wall each other in)
  with 20 random discs, each lion to its place in the same formation at the far end, the
  formation's goals moving at two goal keys (every lion replans in that frame); other
  lions are avoided along the path (no replans for them unless a lion is stuck); plans
  are counted and timed. The largest troupe gives the **frame work** verdict of issue 10:
  32 lions, p99 <= 4 ms and max <= 12 ms per frame (:func:`troupe_frame_work` returns that
  row for the summary table of all targets).

Targets: a replan within 5 ms at 240 x 240 and within 20 ms at 512 x 512 (the median), at
least 50 times as fast as pathfinding's A*, and no slower than 1.5 times scipy's BFS with
its build. Missing a target is reported, not an error.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import metadata
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..app import build_director, goal_commands
from ..core.body import adult
from ..core.commands import PlaySettings, beats_to_seconds, script_commands
from ..core.director import TAIL_DISTANCE
from ..core.navigation import PlanLike
from ..core.planner import NF1_UNREACHED, Planner
from ..core.stage import Circle, GoalKey, LionSpec, Stage
from ..formats.play import load_play
from ..run.loop import AHEAD_BUDGET_S, budget
from ..run.plan_worker import PlanWorker
from ..run.pose_worker import PoseWorker
from .engine import DEFAULT_FPS, WARMUP_FRAMES, plays_dir
from .report import (
    banner,
    bench_parser,
    machine,
    parse,
    spread_ms,
    spread_text,
    verdict,
    write_json,
)

Array = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
Cell = tuple[int, int]

#: Planner cell size, metres.
CELL = 0.05
#: The replan grids: (stage side in metres, number of random discs).
GRIDS = ((12.0, 25), (25.6, 120))
#: Disc radii are drawn uniformly from this range, metres.
DISC_RADII = (0.3, 0.8)
#: Start and goal sit this far in from opposite corners, metres.
CORNER_IN = 1.0
#: No disc comes closer than the lion's room (``Body.clearance``) plus this to a start, goal
#: or tail, metres.
CLEAR = 0.3
#: Seed of the random stages (retried upwards until a path exists).
SEED = 20061
#: Seeds tried before giving up on a stage.
MAX_ATTEMPTS = 200
#: Troupe sizes of the director table.
TROUPES = (1, 8, 32)
#: The director's stage: width and depth (metres), random discs.
TROUPE_STAGE = (20.0, 24.0, 20)
#: Lion slots of the director's stage: apart along a row, and rows apart, metres.
SLOT_DX = 2.2
SLOT_DZ = 2.6
#: Seconds of dance the director runs per troupe.
DIRECTOR_SECONDS = 10.0
#: The play the troupes walk.
PROCESSION = "procession.toml"
#: Beats of the run at which every lion's goal moves (the whole formation sidesteps by
#: ``GOAL_SHIFT``, then back): all lions replan in the same frame.
GOAL_KEYS = (6.0, 12.0)
#: How far the formation's goals move at a goal key, metres (half a slot).
GOAL_SHIFT = 1.1
#: The frame-work target of the troupe (issue 10): 32 lions, p99 and max, milliseconds.
FRAME_LIONS = 32
FRAME_P99_MS = 4.0
FRAME_MAX_MS = 12.0

#: Replan targets: milliseconds (the median) by grid side in cells.
TARGET_MS = {240: 5.0, 512: 20.0}
#: At least this many times as fast as pathfinding's A*.
TARGET_VS_ASTAR = 50.0
#: At most this many times scipy's BFS with its graph build.
TARGET_VS_SCIPY = 1.5

_INSTALL_HINT = "pip install rhycap_live[bench]"


def _ms(seconds: Sequence[float] | Array) -> dict[str, float]:
    a = np.asarray(seconds, dtype=np.float64) * 1e3
    return {"median": float(np.median(a)), "min": float(a.min())}


# ---------------------------------------------------------------- stages


@dataclass(frozen=True)
class Scene:
    """A random-disc stage with a start and goal that a path joins.

    Attributes:
        stage: the stage (bounds centred on the origin, ``CELL`` cells, circle obstacles).
        start: ``(x, z)`` 1 m in from the ``(xmin, zmin)`` corner.
        goal: ``(x, z)`` 1 m in from the opposite corner.
        seed: the seed that gave a path.
        attempts: seeds tried (1 when the first one did).
    """

    stage: Stage
    start: tuple[float, float]
    goal: tuple[float, float]
    seed: int
    attempts: int


def random_discs(
    rng: np.random.Generator,
    bounds: tuple[float, float, float, float],
    count: int,
    keep_clear: Array,
    clear: float,
) -> tuple[Circle, ...]:
    """``count`` discs of radius in ``DISC_RADII`` with centres on the stage, none closer than
    ``radius + clear`` to any of the points ``keep_clear (K, 2)`` (rejection sampling)."""
    xmin, zmin, xmax, zmax = bounds
    out: list[Circle] = []
    tries = 0
    while len(out) < count:
        tries += 1
        if tries > 1000 * max(count, 1):
            raise RuntimeError(f"could not place {count} discs clear of {len(keep_clear)} points")
        r = float(rng.uniform(*DISC_RADII))
        x, z = float(rng.uniform(xmin, xmax)), float(rng.uniform(zmin, zmax))
        if keep_clear.size and np.min(np.hypot(keep_clear[:, 0] - x, keep_clear[:, 1] - z)) < (
            r + clear
        ):
            continue
        out.append(Circle(x, z, r))
    return tuple(out)


def disc_stage(
    size: float,
    discs: int,
    seed: int = SEED,
    cell: float = CELL,
) -> Scene:
    """A ``size`` x ``size`` metre stage (``size / cell`` cells a side) with ``discs`` random
    discs, start and goal 1 m in from opposite corners. Seeds are tried from ``seed`` upwards
    until the lion's planner (:func:`room_planner`) finds a path."""
    radius = adult().clearance
    half = 0.5 * size
    bounds = (-half, -half, half, half)
    start = (-half + CORNER_IN, -half + CORNER_IN)
    goal = (half - CORNER_IN, half - CORNER_IN)
    ends = np.array([start, goal], dtype=np.float64)
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng(seed + attempt)
        obstacles = random_discs(rng, bounds, discs, ends, radius + CLEAR)
        stage = Stage(bounds=bounds, cell=cell, obstacles=obstacles, source=f"<random {seed}>")
        if room_planner(stage).plan(start, goal).path is not None:
            return Scene(stage, start, goal, seed + attempt, attempt + 1)
    raise RuntimeError(f"no seed in {seed}..{seed + MAX_ATTEMPTS - 1} gave a path")


def room_planner(stage: Stage) -> Planner:
    """A planner of ``stage`` for the lion's room, as the show plans (obstacles grown by
    ``Body.clearance``, the edge by the dancer's radius; no narrow grid: the benchmark
    times plans that find a path)."""
    body = adult()
    return Planner(stage, body.clearance, edge=body.radius)


def _cell(planner: Planner, xz: tuple[float, float]) -> Cell:
    cell = planner.cell_of(xz)
    if cell is None or planner.blocked[cell]:
        raise ValueError(f"{xz} is not in a free cell of the grid")
    return cell


# ---------------------------------------------------------------- ours


def _path_length(path: Sequence[tuple[float, float]]) -> float:
    p = np.asarray(path, dtype=np.float64)
    return float(np.sum(np.hypot(*np.diff(p, axis=0).T)))


def bench_ours(scene: Scene, repeats: int, builds: int = 3) -> dict[str, Any]:
    """Our planner on ``scene``: the grid build (``builds`` times), then ``repeats`` timed
    full replans (NF1 cache dropped each time), cached queries and NF1 fills alone."""
    clock = time.perf_counter
    build = []
    for _ in range(max(1, builds)):
        t0 = clock()
        planner = room_planner(scene.stage)
        build.append(clock() - t0)
    goal_cell = _cell(planner, scene.goal)
    start_cell = _cell(planner, scene.start)

    def full() -> PlanLike:
        planner.forget()
        return planner.plan(scene.start, scene.goal)

    for _ in range(2):  # warm up (not timed)
        full()
    replan, cached, fill = [], [], []
    plan = None
    for _ in range(repeats):
        planner.forget()
        t0 = clock()
        plan = planner.plan(scene.start, scene.goal)
        replan.append(clock() - t0)
    for _ in range(repeats):
        t0 = clock()
        planner.plan(scene.start, scene.goal)  # the NF1 of this goal is cached now
        cached.append(clock() - t0)
    nf = planner.nf1(goal_cell)
    for _ in range(repeats):
        t0 = clock()
        nf = planner.nf1(goal_cell)
        fill.append(clock() - t0)
    assert plan is not None
    if plan.path is None:
        raise RuntimeError(f"no path on the benchmark stage: {plan.reason}")
    nf1_start = int(nf[start_cell])
    return {
        "repeats": repeats,
        "replan_ms": _ms(replan),
        "cached_query_ms": _ms(cached),
        "nf1_ms": _ms(fill),
        "build_ms": _ms(build),
        "nf1_start": nf1_start if nf1_start < NF1_UNREACHED else None,
        "waypoints": len(plan.path),
        "path_m": _path_length(plan.path),
        "cache_dropped": True,
    }


# ---------------------------------------------------------------- peers


def import_pathfinding() -> ModuleType | None:
    """The ``pathfinding`` package with its grid and A* modules, or None if not installed."""
    try:
        import pathfinding
        import pathfinding.core.diagonal_movement
        import pathfinding.core.grid
        import pathfinding.finder.a_star
    except ImportError:
        return None
    return sys.modules[pathfinding.__name__]


def import_csgraph() -> ModuleType | None:
    """``scipy.sparse`` with ``csgraph`` loaded, or None if scipy is not installed."""
    try:
        import scipy.sparse
        import scipy.sparse.csgraph
    except ImportError:
        return None
    return sys.modules[scipy.sparse.__name__]


def bench_astar(
    pf: ModuleType, blocked: BoolArray, start: Cell, goal: Cell, repeats: int
) -> dict[str, Any]:
    """pathfinding's A* from ``start`` to ``goal`` (``(row, col)`` cells) on ``blocked``
    ``(H, W)``: per run a fresh ``Grid`` from the walkable matrix (1 = walkable, as a nested
    list: faster than indexing a numpy array) and ``find_path``, both timed."""
    grid_cls = pf.core.grid.Grid
    never = pf.core.diagonal_movement.DiagonalMovement.never
    finder = pf.finder.a_star.AStarFinder(diagonal_movement=never)
    walkable = ~blocked
    clock = time.perf_counter
    builds, finds = [], []
    steps: int | None = None
    for _ in range(repeats):
        t0 = clock()
        grid = grid_cls(matrix=walkable.astype(np.int8).tolist())
        s = grid.node(start[1], start[0])  # node(x = column, y = row)
        g = grid.node(goal[1], goal[0])
        t1 = clock()
        path, _runs = finder.find_path(s, g, grid)
        t2 = clock()
        builds.append(t1 - t0)
        finds.append(t2 - t1)
        steps = len(path) - 1 if path else None
    total = np.add(builds, finds)
    return {
        "version": metadata.version("pathfinding"),
        "repeats": repeats,
        "build_ms": _ms(builds),
        "find_ms": _ms(finds),
        "total_ms": _ms(total),
        "steps": steps,
    }


def csgraph_adjacency(sparse: ModuleType, blocked: BoolArray) -> Any:
    """The 4-connected graph of the free cells of ``blocked (H, W)`` as a CSR matrix over all
    ``H * W`` cells (flat ``row * W + col``; blocked cells have no edges), both directions."""
    h, w = blocked.shape
    free = ~blocked
    idx = np.arange(h * w, dtype=np.int32).reshape(h, w)
    right = free[:, :-1] & free[:, 1:]
    down = free[:-1, :] & free[1:, :]
    a = np.concatenate([idx[:, :-1][right], idx[:-1, :][down]])
    b = np.concatenate([idx[:, 1:][right], idx[1:, :][down]])
    rows = np.concatenate([a, b])
    cols = np.concatenate([b, a])
    data = np.ones(rows.size, dtype=np.float64)
    return sparse.csr_matrix((data, (rows, cols)), shape=(h * w, h * w))


def bench_csgraph(
    sparse: ModuleType, blocked: BoolArray, start: Cell, goal: Cell, repeats: int
) -> dict[str, Any]:
    """scipy's ``breadth_first_order`` from ``goal`` with predecessors, then the walk from
    ``start`` back to the goal (the path); the adjacency build timed apart."""
    import scipy

    bfs = sparse.csgraph.breadth_first_order
    w = blocked.shape[1]
    s, g = start[0] * w + start[1], goal[0] * w + goal[1]
    clock = time.perf_counter
    builds, searches = [], []
    steps: int | None = None
    for _ in range(repeats + 1):  # the first run warms up (not kept)
        t0 = clock()
        graph = csgraph_adjacency(sparse, blocked)
        t1 = clock()
        _order, pred = bfs(graph, g, directed=True, return_predecessors=True)
        node, n = s, 0
        while node != g and node >= 0:
            node = int(pred[node])
            n += 1
        t2 = clock()
        builds.append(t1 - t0)
        searches.append(t2 - t1)
        steps = n if node == g else None
    builds, searches = builds[1:], searches[1:]
    return {
        "version": scipy.__version__,
        "repeats": repeats,
        "build_ms": _ms(builds),
        "bfs_ms": _ms(searches),
        "total_ms": _ms(np.add(builds, searches)),
        "steps": steps,
    }


def python_bfs(blocked: BoolArray, start: Cell, goal: Cell) -> int | None:
    """Grid steps from ``goal`` to ``start`` by a pure-Python deque BFS over the whole grid
    (4-connected, a blocked border padded around it), or None when unreachable."""
    h, w = blocked.shape
    w2 = w + 2
    pad = np.ones((h + 2, w2), dtype=np.bool_)
    pad[1:-1, 1:-1] = blocked
    wall = pad.ravel().tolist()
    dist = [-1] * len(wall)
    g = (goal[0] + 1) * w2 + goal[1] + 1
    dist[g] = 0
    queue = deque([g])
    pop, push = queue.popleft, queue.append
    moves = (1, -1, w2, -w2)
    while queue:
        c = pop()
        d = dist[c] + 1
        for o in moves:
            nb = c + o
            if dist[nb] < 0 and not wall[nb]:
                dist[nb] = d
                push(nb)
    out = dist[(start[0] + 1) * w2 + start[1] + 1]
    return out if out >= 0 else None


def bench_python_bfs(blocked: BoolArray, start: Cell, goal: Cell, repeats: int) -> dict[str, Any]:
    """:func:`python_bfs` timed ``repeats`` times."""
    clock = time.perf_counter
    times = []
    steps: int | None = None
    for _ in range(repeats):
        t0 = clock()
        steps = python_bfs(blocked, start, goal)
        times.append(clock() - t0)
    return {"repeats": repeats, "total_ms": _ms(times), "steps": steps}


# ---------------------------------------------------------------- one grid


def bench_grid(
    size: float,
    discs: int,
    *,
    repeats: int = 30,
    astar_repeats: int = 2,
    csgraph_repeats: int = 10,
    python_repeats: int = 0,
    seed: int = SEED,
    cell: float = CELL,
) -> dict[str, Any]:
    """Ours and the peers on one random-disc stage (see the module docstring). A peer is None
    (and ``<peer>_missing`` says why) when not installed or not asked (0 repeats)."""
    scene = disc_stage(size, discs, seed, cell)
    planner = room_planner(scene.stage)
    blocked = np.array(planner.blocked)
    start, goal = _cell(planner, scene.start), _cell(planner, scene.goal)
    h, w = planner.shape
    res: dict[str, Any] = {
        "grid": [h, w],
        "size_m": size,
        "cell_m": cell,
        "discs": discs,
        "seed": scene.seed,
        "attempts": scene.attempts,
        "blocked_fraction": float(blocked.mean()),
        "start_cell": list(start),
        "goal_cell": list(goal),
        "ours": bench_ours(scene, repeats),
        "astar": None,
        "astar_missing": None,
        "csgraph": None,
        "csgraph_missing": None,
        "python_bfs": None,
    }
    if astar_repeats > 0:
        pf = import_pathfinding()
        if pf is None:
            res["astar_missing"] = f"pathfinding is not installed ({_INSTALL_HINT})"
        else:
            res["astar"] = bench_astar(pf, blocked, start, goal, astar_repeats)
    else:
        res["astar_missing"] = "skipped (--quick)"
    if csgraph_repeats > 0:
        sparse = import_csgraph()
        if sparse is None:
            res["csgraph_missing"] = f"scipy is not installed ({_INSTALL_HINT})"
        else:
            res["csgraph"] = bench_csgraph(sparse, blocked, start, goal, csgraph_repeats)
    if python_repeats > 0:
        res["python_bfs"] = bench_python_bfs(blocked, start, goal, python_repeats)
    res["agree"] = _agreement(res)
    res["verdicts"] = _verdicts(res)
    return res


def _agreement(res: dict[str, Any]) -> dict[str, Any]:
    """Grid steps start -> goal from each method; ``agree`` when all measured ones match."""
    steps = {"ours_nf1": res["ours"]["nf1_start"]}
    for key in ("astar", "csgraph", "python_bfs"):
        if res[key] is not None:
            steps[key] = res[key]["steps"]
    values = set(steps.values())
    return {"steps": steps, "agree": len(values) == 1 and None not in values}


def _verdicts(res: dict[str, Any]) -> dict[str, Any]:
    ours = res["ours"]["replan_ms"]["median"]
    side = max(res["grid"])
    out: dict[str, Any] = {"ms_target": TARGET_MS.get(side), "ms_pass": None}
    if side in TARGET_MS:
        out["ms_pass"] = ours < TARGET_MS[side]
    out["vs_astar"] = None if res["astar"] is None else res["astar"]["total_ms"]["median"] / ours
    out["vs_astar_pass"] = None if out["vs_astar"] is None else out["vs_astar"] >= TARGET_VS_ASTAR
    scipy_ms = None if res["csgraph"] is None else res["csgraph"]["total_ms"]["median"]
    out["vs_scipy"] = None if scipy_ms is None else ours / scipy_ms
    out["vs_scipy_pass"] = None if out["vs_scipy"] is None else out["vs_scipy"] <= TARGET_VS_SCIPY
    return out


# ---------------------------------------------------------------- director


class CountingPlanner:
    """Wraps a planner (what ``Navigator`` calls) to count and time its plans."""

    def __init__(self, planner: Planner) -> None:
        self.inner = planner
        self.plans = 0
        self.failed = 0
        self.prefetches = 0
        self.seconds = 0.0

    def plan(
        self,
        start: tuple[float, float],
        goal: tuple[float, float],
        extra: Sequence[tuple[float, float, float]] = (),
    ) -> PlanLike:
        t0 = time.perf_counter()
        out = self.inner.plan(start, goal, extra)
        self.seconds += time.perf_counter() - t0
        self.plans += 1
        self.failed += out.path is None
        return out

    @property
    def radius(self) -> float:
        return self.inner.radius

    def free(self, points: Array) -> BoolArray:
        return self.inner.free(points)

    def pull_in(self, pelvis: Array, start: Array, end: Array) -> Array:
        return self.inner.pull_in(pelvis, start, end)

    def prefetch(self, goal: tuple[float, float]) -> bool:
        t0 = time.perf_counter()
        out = self.inner.prefetch(goal)
        self.seconds += time.perf_counter() - t0
        self.prefetches += 1
        return out

    def potential(self, goal: tuple[float, float], points: Array) -> Array:
        return self.inner.potential(goal, points)


def troupe_stage(
    lions: int,
    width: float = TROUPE_STAGE[0],
    depth: float = TROUPE_STAGE[1],
    discs: int = TROUPE_STAGE[2],
    seed: int = SEED,
    cell: float = CELL,
    capacity: int = max(TROUPES),
    goal_keys: Sequence[float] = GOAL_KEYS,
) -> Stage:
    """A ``width`` x ``depth`` stage with ``discs`` random discs and ``lions`` lions in rows at
    the south end, facing north (+z), each making for its own place in the same formation
    moved to the north end (so the troupe walks through the discs as a procession).

    Slots are ``SLOT_DX`` apart along a row, every other row shifted by half of that, rows
    ``SLOT_DZ`` apart, laid out for ``capacity`` lions; a troupe takes the front row from the
    middle out, then the next row. (Neighbours much closer than ``SLOT_DX`` wall each other
    in: a plan grows another lion's dancer by both dancer radii and the cell margin.) At
    each of the ``goal_keys`` (beats) the formation's goals move ``GOAL_SHIFT`` east, then
    back west, and so on (moving goals: every lion replans in the same frame). The discs
    keep clear of every slot (head, tail, goal and moved goal), so troupes of up to
    ``capacity`` lions dance among the same discs. Seeds are tried from ``seed`` upwards
    until every slot is free and every slot's plan finds a path."""
    if not 1 <= lions <= capacity:
        raise ValueError(f"lions must be 1..{capacity}, got {lions}")
    body = adult()  # planned as the show plans (``app.build_director``): the lion's room
    radius = body.clearance
    xmin, zmin, xmax, zmax = -0.5 * width, -0.5 * depth, 0.5 * width, 0.5 * depth
    dx, dz, edge = SLOT_DX, SLOT_DZ, 1.0
    ncols = max(1, int((width - 2.0 * edge - 0.5 * dx) // dx) + 1)
    nrows = math.ceil(capacity / ncols)
    z_back = zmin + edge + TAIL_DISTANCE
    z_front = z_back + (nrows - 1) * dz
    shift = (zmax - edge) - z_front  # the front lions' goals are 1 m in from the north edge
    if shift <= (nrows - 1) * dz + 2.0 * TAIL_DISTANCE:
        raise ValueError(f"a {width} x {depth} m stage is too small for {capacity} lions")
    slots = []
    for row in range(nrows):
        xs = (np.arange(ncols) - 0.5 * (ncols - 1) + (0.25 if row % 2 else -0.25)) * dx
        slots += [(row, abs(float(x)), float(x)) for x in xs]
    slots = sorted(slots)[:capacity]
    specs = []
    points = []
    for row, _, x in slots:
        z = z_front - row * dz
        keys = tuple(
            GoalKey(b, (x + (GOAL_SHIFT if k % 2 == 0 else 0.0), z + shift))
            for k, b in enumerate(goal_keys)
        )
        specs.append(LionSpec((x, z, 0.0), goal=(x, z + shift), goal_keys=keys))
        points += [(x, z), (x, z - TAIL_DISTANCE), (x, z + shift), (x + GOAL_SHIFT, z + shift)]
    keep = np.asarray(points, dtype=np.float64)
    bounds = (xmin, zmin, xmax, zmax)
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng(seed + attempt)
        obstacles = random_discs(rng, bounds, discs, keep, radius + CLEAR)
        name = f"<troupe {seed + attempt}>"
        stage = Stage(bounds, cell, obstacles, tuple(specs[:lions]), source=name)
        planner = room_planner(stage)
        if not bool(np.all(planner.free(keep))):
            continue
        if all(planner.plan(s.start[:2], s.goal).path is not None for s in specs if s.goal):
            return stage
    raise RuntimeError(f"no seed in {seed}..{seed + MAX_ATTEMPTS - 1} gave paths for all lions")


#: How long ``bench_director`` waits for its planning process to be ready, seconds.
WORKER_READY_S = 60.0


def bench_director(
    stage: Stage,
    seconds: float = DIRECTOR_SECONDS,
    fps: float = DEFAULT_FPS,
    warmup: int = WARMUP_FRAMES,
    ahead: bool = True,
    paced: bool | None = None,
) -> dict[str, Any]:
    """Time the frames of the troupe of ``stage`` walking the procession (repeated to cover
    ``seconds``) at ``fps``: ``Director.advance`` and, with ``ahead``, what the live loop
    does in the wait after it: ``Director.work_ahead`` for at most
    ``run.loop.AHEAD_BUDGET_S``, the plans ahead made by a planning process
    (``run.plan_worker``). Both parts are counted in the frame. ``paced`` (default: as
    ``ahead``): each frame waits for its time on the wall clock, as in a show (a frame after
    a wait costs more than one run straight after another). The
    director is built as ``rhycap-live play`` builds it
    (:func:`rhycap_live.app.build_director`); its planner is then wrapped to count and time
    the replans made in this process during the timed frames. ``warmup`` frames run first
    on a throwaway director (untimed)."""
    if fps <= 0 or seconds <= 0:
        raise ValueError("fps and seconds must be > 0")
    play = load_play(plays_dir() / PROCESSION)
    one = script_commands([play], [0], PlaySettings())[1]
    plays = [play] * max(1, math.ceil(seconds / one))
    lions = len(stage.lions)
    settings = PlaySettings()
    commands, _ = script_commands(plays, range(lions), settings)
    goals = goal_commands(stage, lambda b: beats_to_seconds(plays, settings, b))
    frames = max(1, round(seconds * fps))

    warm = build_director(stage)
    warm.schedule(commands)
    for k in range(warmup):
        warm.advance(k / fps)

    clock = time.perf_counter
    t0 = clock()
    director = build_director(stage)
    director.schedule([*commands, *goals])  # fills the goal keys' fields, before the show
    setup = clock() - t0
    nav = director.navigator
    assert nav is not None
    inner = nav.planner
    assert isinstance(inner, Planner)
    fills = inner.fills
    counter = CountingPlanner(inner)
    nav.planner = counter
    times = np.empty(frames)
    ahead_times = np.zeros(frames)
    kind = np.zeros(frames, dtype=np.int64)  # 0 nothing started, 1 actions, 2 (re)plans
    traced = 0
    worker = None
    poses = None
    if ahead:  # as in a show that has run a while: the workers are ready
        worker = PlanWorker(inner, director.goals_coming())
        worker.wait_ready(WORKER_READY_S)
        poses = PoseWorker(director.solver)
        deadline = clock() + WORKER_READY_S
        while not poses.poll_ready() and poses.failed is None and clock() < deadline:
            time.sleep(0.01)
        director.pose_service = poses if poses.ready else None
    paced = ahead if paced is None else paced
    if ahead:
        director.prepare(0.0)  # as the show does before it starts (``run.loop``)
    prepared = 0.0  # the next frame's prepare, done in the wait before it
    start = clock()
    for k in range(frames):
        t = k / fps
        if paced:
            time.sleep(max(0.0, start + t - clock()))
        t0 = clock()
        frame = director.advance(t)
        times[k] = prepared + clock() - t0
        if ahead:  # the wait after it, as the live loop spends it
            t1 = clock()
            director.work_ahead(budget(AHEAD_BUDGET_S), worker)
            ahead_times[k] = clock() - t1
            t2 = clock()
            if k + 1 < frames:
                director.prepare((k + 1) / fps)
            prepared = clock() - t2
            director.await_poses(max(0.0, start + (k + 1) / fps - clock()))  # idle: not counted
            times[k] += ahead_times[k]
        traced += len(frame.plans)
        kind[k] = 2 if frame.plans else (1 if frame.actions else 0)
    if worker is not None:
        worker.close()
    poses_solved = 0 if poses is None else poses.answered
    if poses is not None:
        director.pose_service = None
        poses.close()
    heads = director.places[0::2]
    travelled = np.hypot(*(heads - np.array([s.start[:2] for s in stage.lions])).T)
    ms = times * 1e3
    total = float(times.sum())
    return {
        "lions": lions,
        "dancers": len(director.dancers),
        "grid": list(inner.shape),
        "obstacles": len(stage.obstacles),
        "frames": frames,
        "fps_sim": fps,
        "seconds": frames / fps,
        "setup_ms": setup * 1e3,
        "ms_median": float(np.median(ms)),
        "ms_p95": float(np.percentile(ms, 95)),
        "ms_p99": float(np.percentile(ms, 99)),
        "ms_max": float(ms.max()),
        "frame_pass": bool(np.percentile(ms, 99) <= FRAME_P99_MS and ms.max() <= FRAME_MAX_MS),
        "goal_keys": len(goals),
        "ms_max_by_kind": {
            name: float(ms[kind == code].max()) if np.any(kind == code) else None
            for code, name in enumerate(("quiet", "actions", "plans"))
        },
        "ms_mean": float(ms.mean()),
        "ahead": ahead,
        "paced": paced,
        "ahead_ms": spread_ms(ahead_times * 1e3),
        "taken_ahead": director.taken_ahead,
        "poses_from_worker": poses_solved,
        "fps": frames / total,
        "plans": counter.plans,
        "plans_failed": counter.failed,
        "plans_traced": traced,
        "plan_ms_total": counter.seconds * 1e3,
        "fields_setup": fills,
        "fields_in_frames": inner.fills - fills,
        "plans_ahead_used": nav.ahead_used,
        "plan_share": counter.seconds / total,
        "arrived": sum(r.arrived for r in nav.routes),
        "travelled_m_mean": float(travelled.mean()),
        "wall_s": total,
    }


# ---------------------------------------------------------------- all


def bench_planner(quick: bool = False) -> dict[str, Any]:
    """The replan table (both grids) and the director table. ``quick``: few repeats, no A*
    at 512 x 512, troupes of 1 and 8 for 1 s."""
    grids = []
    for size, discs in GRIDS:
        small = size <= 12.0
        if quick:
            kw = {"repeats": 5, "astar_repeats": 1 if small else 0, "csgraph_repeats": 3}
            kw["python_repeats"] = 1 if small else 0
        else:
            kw = {"repeats": 50 if small else 30, "astar_repeats": 3 if small else 2}
            kw["csgraph_repeats"] = 20 if small else 10
            kw["python_repeats"] = 5 if small else 0
        grids.append(bench_grid(size, discs, **kw))
    troupes = TROUPES[:2] if quick else TROUPES
    seconds = 1.0 if quick else DIRECTOR_SECONDS
    director = [bench_director(troupe_stage(n), seconds) for n in troupes]
    return {"grids": grids, "director": director}


# ---------------------------------------------------------------- report


def _num(x: float | None, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def grid_lines(grids: list[dict[str, Any]]) -> list[str]:
    """The replan table: ours beside the peers, the agreement check and the verdicts."""
    lines = [
        "planner: one replan (NF1 fill + best-first query + smoothing) corner to corner on"
        " seeded random-disc stages at 5 cm;",
        "  ours = Planner.plan on a prebuilt planner, NF1 cache dropped per call (median);"
        " peers on the same grown grid;",
        "  A* = pathfinding, 4-connected, fresh Grid per run (build included);"
        " scipy = csgraph adjacency build + breadth_first_order + path walk",
        f"  targets: < {TARGET_MS[240]:g} ms at 240x240, < {TARGET_MS[512]:g} ms at 512x512,"
        f" >= {TARGET_VS_ASTAR:g}x faster than A*, <= {TARGET_VS_SCIPY:g}x scipy",
        f"  {'grid':>9}  {'discs':>5}  {'ours ms':>7}  {'min':>5}  {'A* ms':>8}"
        f"  {'scipy ms':>13}  {'py BFS':>6}  {'x vs A*':>7}  {'/scipy':>6}"
        f"  {'ms':>4}  {'A*':>4}  {'scipy':>5}",
    ]
    for g in grids:
        ours = g["ours"]
        v = g["verdicts"]
        a = g["astar"]
        c = g["csgraph"]
        p = g["python_bfs"]
        scipy_ms = (
            "-"
            if c is None
            else f"{c['build_ms']['median']:.1f}+{c['bfs_ms']['median']:.1f}"
            f"={c['total_ms']['median']:.1f}"
        )
        lines.append(
            f"  {g['grid'][0]:>4}x{g['grid'][1]:<4}  {g['discs']:>5}"
            f"  {ours['replan_ms']['median']:>7.2f}  {ours['replan_ms']['min']:>5.2f}"
            f"  {_num(None if a is None else a['total_ms']['median'], '8.1f'):>8}"
            f"  {scipy_ms:>13}"
            f"  {_num(None if p is None else p['total_ms']['median'], '6.1f'):>6}"
            f"  {_num(v['vs_astar'], '7.0f'):>7}  {_num(v['vs_scipy'], '6.2f'):>6}"
            f"  {verdict(v['ms_pass']):>4}  {verdict(v['vs_astar_pass']):>4}"
            f"  {verdict(v['vs_scipy_pass']):>5}"
        )
    for g in grids:
        ours, a = g["ours"], g["astar"]
        name = f"{g['grid'][0]}x{g['grid'][1]}"
        detail = (
            f"  {name}: seed {g['seed']} ({g['attempts']} tried), "
            f"{100 * g['blocked_fraction']:.0f}% blocked; ours: grid build "
            f"{ours['build_ms']['median']:.1f} ms (once), NF1 fill {ours['nf1_ms']['median']:.2f}"
            f" ms, cached query {ours['cached_query_ms']['median']:.2f} ms"
        )
        lines.append(detail)
        if a is not None:
            lines.append(
                f"    A* (pathfinding {a['version']}): Grid build {a['build_ms']['median']:.0f} ms"
                f" + find_path {a['find_ms']['median']:.0f} ms ({a['repeats']} runs)"
            )
        steps = g["agree"]["steps"]
        shown = ", ".join(f"{k} {'-' if s is None else s}" for k, s in steps.items())
        agreed = "agree" if g["agree"]["agree"] else "DISAGREE"
        cells = steps["ours_nf1"]
        grid_m = "-" if cells is None else f"{cells * g['cell_m']:.2f}"
        lines.append(
            f"    grid steps start->goal: {shown}: {agreed}; ours smoothed {ours['path_m']:.2f} m"
            f" ({ours['waypoints']} waypoints) vs 4-connected {grid_m} m"
        )
        for key, peer in (("astar", "A*"), ("csgraph", "scipy")):
            if g[f"{key}_missing"]:
                lines.append(f"    {peer}: {g[f'{key}_missing']}")
    return lines


def director_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The director table: ms per frame and frames per second by troupe size."""
    first = rows[0]
    lines = [
        f"director on a stage: {first['seconds']:.1f} s of {PROCESSION} at"
        f" {first['fps_sim']:g} fps ({first['frames']} frames) per troupe, grid"
        f" {first['grid'][0]}x{first['grid'][1]} with {first['obstacles']} discs;",
        "  lions in rows at the south end, each to its place at the north end (moved at the"
        f" goal keys, beats {', '.join(f'{b:g}' for b in GOAL_KEYS)}); timing Director.advance"
        " and the work ahead in the wait after it (replans included)",
        "  fps = frames / time in advance; plans = Planner.plan calls in the timed frames, in"
        " this process (not the planning process's plans ahead)"
        " (their total ms and share of the time);",
        "  setup = build_director and scheduling (grid build, the goals' NF1 fields, each lion's"
        " first plan), once, not in the frames;",
        f"  frame = p99 <= {FRAME_P99_MS:g} ms and max <= {FRAME_MAX_MS:g} ms (the budget is set"
        f" for {FRAME_LIONS} lions)",
        f"  {'lions':>5}  {'ms/frame median':>15}  {'p99':>6}  {'max':>7}  {'fps':>5}"
        f"  {'plans':>5}  {'plan ms':>7}  {'share':>5}  {'setup ms':>8}  {'moved m':>7}"
        f"  {'frame':>5}",
    ]
    for r in rows:
        lines.append(
            f"  {r['lions']:>5}  {r['ms_median']:>15.2f}  {r['ms_p99']:>6.2f}"
            f"  {r['ms_max']:>7.1f}  {r['fps']:>5.0f}  {r['plans']:>5}  {r['plan_ms_total']:>7.0f}"
            f"  {100 * r['plan_share']:>4.0f}%  {r['setup_ms']:>8.1f}"
            f"  {r['travelled_m_mean']:>7.2f}  {verdict(r['frame_pass']):>5}"
        )
    failed = sum(r["plans_failed"] for r in rows)
    if failed:
        lines.append(f"  ({failed} of the plans found no path: lions walled in by other lions)")
    return lines


def troupe_frame_work(
    lions: int = FRAME_LIONS, seconds: float = DIRECTOR_SECONDS
) -> dict[str, Any]:
    """The frame-work row of issue 10's budget table: ``lions`` lions on the troupe stage
    with moving goals, ``seconds`` of the procession at 60 fps, ``Director.advance`` and the
    work ahead in the wait after it timed (replans included). Returns ``lions``, ``p50_ms``,
    ``p99_ms``, ``max_ms``, ``plan_share`` (of the frame time), ``ahead_ms`` (the work ahead
    alone), ``taken_ahead``, ``without_ahead`` (p50/p99/max of the same frames, paced the same,
    without working ahead, in the same run), ``p99_target_ms``, ``max_target_ms`` and ``pass``."""
    stage = troupe_stage(lions)
    r = bench_director(stage, seconds)
    bare = bench_director(stage, seconds, ahead=False, paced=True)
    return {
        "ahead_ms": r["ahead_ms"],
        "taken_ahead": r["taken_ahead"],
        "poses_from_worker": r["poses_from_worker"],
        "frames": r["frames"],
        "without_ahead": {"p50": bare["ms_median"], "p99": bare["ms_p99"], "max": bare["ms_max"]},
        "lions": lions,
        "p50_ms": r["ms_median"],
        "p99_ms": r["ms_p99"],
        "max_ms": r["ms_max"],
        "plan_share": r["plan_share"],
        "p99_target_ms": FRAME_P99_MS,
        "max_target_ms": FRAME_MAX_MS,
        "pass": r["frame_pass"],
    }


def frame_lines(rows: list[dict[str, Any]]) -> list[str]:
    """The frame-work verdict (issue 10's budget) for the largest troupe measured."""
    r = max(rows, key=lambda row: row["lions"])
    by = r["ms_max_by_kind"]
    shown = ", ".join(f"{k} {'-' if v is None else f'{v:.1f}'}" for k, v in by.items())
    verdict_text = verdict(r["frame_pass"])
    if r["lions"] != FRAME_LIONS:
        verdict_text += f" (target is for {FRAME_LIONS} lions)"
    return [
        f"frame work, {r['lions']} lions on the troupe stage with moving goals ({r['goal_keys']}"
        f" goal keys), replans included: p50 {r['ms_median']:.2f} ms, p99 {r['ms_p99']:.2f} ms,"
        f" max {r['ms_max']:.1f} ms; target p99 <= {FRAME_P99_MS:g} ms, max <= {FRAME_MAX_MS:g}"
        f" ms: {verdict_text}",
        f"  max ms by frame: {shown} (quiet: nothing started; plans: a plan line traced);"
        f" replans {100 * r['plan_share']:.0f}% of the time; NF1 fields filled before the show"
        f" {r['fields_setup']}, in the frames {r['fields_in_frames']}; goal plans made ahead"
        f" {r['plans_ahead_used']} of {r['goal_keys']}",
        f"  work ahead in the wait after each frame (at most {AHEAD_BUDGET_S * 1e3:g} ms, counted"
        f" in the frame): {spread_text(r['ahead_ms'])}; instants started ahead and taken over by"
        f" their frame: {r['taken_ahead']}",
    ]


def report_lines(res: dict[str, Any]) -> list[str]:
    """Both tables of :func:`bench_planner`."""
    director = res["director"]
    return [*grid_lines(res["grids"]), "", *director_lines(director), *frame_lines(director)]


def _parser() -> argparse.ArgumentParser:
    return bench_parser(
        "rhycap-live bench planner",
        "Benchmark the path planner (against pathfinding's A* and scipy's BFS) and the"
        " director on a stage.",
        "few repeats, no A* at 512x512, small troupes",
    )


def run(argv: Sequence[str] | None = None) -> int:
    """``python -m rhycap_live.bench.planner [--quick] [--json FILE]``; prints the report.
    Returns 0 when the benchmark ran (whether or not it met its targets), 2 on bad
    arguments, 1 when the bundled plays cannot be found."""
    args = parse(_parser(), argv)
    if isinstance(args, int):
        return args
    m = machine()
    banner("planner benchmark", args.quick, m)
    try:
        res = bench_planner(args.quick)
    except FileNotFoundError as exc:
        print(f"rhycap-live bench: {exc}", file=sys.stderr)
        return 1
    print()
    print("\n".join(report_lines(res)))
    write_json(args.json, {"machine": m, "quick": args.quick, "planner": res})
    return 0


def main() -> None:
    """Entry point: ``python -m rhycap_live.bench.planner [args]``."""
    sys.exit(run())


if __name__ == "__main__":
    main()
