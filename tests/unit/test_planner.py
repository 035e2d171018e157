"""Planner (``rhycap_live.core.planner``): the grown grid, the NF1 wavefront, best-first
search, line-of-sight smoothing and the reasons for no path (paper: "Real-Time Path Planning
and Following")."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
import scipy.sparse as sp
from numpy.typing import NDArray
from scipy.sparse.csgraph import shortest_path

from rhycap_live.core.planner import NF1_UNREACHED, Plan, Planner, _Field
from rhycap_live.core.stage import Box, Circle, Polygon, Stage, obstacle_distance

U = NF1_UNREACHED
SMOOTHINGS = ("greedy", "halving")


def bfs(blocked: NDArray[np.bool_], goal: tuple[int, int]) -> NDArray[np.int64]:
    """Reference NF1: unweighted 4-connected shortest paths by scipy's csgraph."""
    h, w = blocked.shape
    idx = np.arange(h * w).reshape(h, w)
    free = ~blocked.ravel()
    rows, cols = [], []
    for a, b in ((idx[:, :-1], idx[:, 1:]), (idx[:-1, :], idx[1:, :])):
        a, b = a.ravel(), b.ravel()
        both = free[a] & free[b]
        rows.append(a[both])
        cols.append(b[both])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = sp.csr_matrix((np.ones(r.size), (r, c)), shape=(h * w, h * w))
    dist = shortest_path(graph, directed=False, unweighted=True, indices=idx[goal])
    out = np.where(np.isinf(dist) | ~free, U, dist).reshape(h, w)
    if blocked[goal]:
        out[:] = U
    return out.astype(np.int64)


def grid_planner(h: int, w: int) -> Planner:
    """A planner whose grid is ``h x w`` cells of 1 m (its own mask is not used)."""
    return Planner(Stage(bounds=(0.0, 0.0, float(w), float(h)), cell=1.0), radius=0.0)


def mask(rows: list[str]) -> NDArray[np.bool_]:
    """``#`` blocked, ``.`` free; the first string is row 0 (smallest z)."""
    return np.array([[ch == "#" for ch in line] for line in rows], dtype=np.bool_)


def sample_path(path: tuple[tuple[float, float], ...], step: float = 0.01) -> NDArray[np.float64]:
    """Points ``(M, 2)`` every <= ``step`` metres along the polyline ``path``."""
    pts = np.asarray(path, dtype=np.float64)
    out = [pts[:1]]
    for a, b in itertools.pairwise(pts):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
        out.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.concatenate(out)


def min_clearance(
    stage: Stage,
    path: tuple[tuple[float, float], ...],
    extra: tuple[tuple[float, float, float], ...] = (),
) -> float:
    pts = sample_path(path)
    c = stage.clearance(pts)
    for x, z, r in extra:
        c = np.minimum(c, np.hypot(pts[:, 0] - x, pts[:, 1] - z) - r)
    return float(c.min())


def random_stage(seed: int, size: float = 8.0, cell: float = 0.1, k: int = 14) -> Stage:
    """Discs, boxes and polygons scattered over a ``size`` m square, corners kept clear."""
    rng = np.random.default_rng(seed)
    obstacles: list[Circle | Box | Polygon] = []
    while len(obstacles) < k:
        x, z = rng.uniform(0.0, size, 2)
        if min(np.hypot(x - 0.7, z - 0.7), np.hypot(x - size + 0.7, z - size + 0.7)) < 1.8:
            continue
        kind = len(obstacles) % 3
        if kind == 0:
            obstacles.append(Circle(float(x), float(z), float(rng.uniform(0.2, 0.6))))
        elif kind == 1:
            hx, hz = rng.uniform(0.1, 0.5, 2)
            obstacles.append(Box(float(x - hx), float(z - hz), float(x + hx), float(z + hz)))
        else:
            ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, 5))
            rad = rng.uniform(0.2, 0.6, 5)
            obstacles.append(
                Polygon(
                    tuple(
                        (float(x + r * np.cos(a)), float(z + r * np.sin(a)))
                        for a, r in zip(ang, rad, strict=True)
                    )
                )
            )
    return Stage(bounds=(0.0, 0.0, size, size), cell=cell, obstacles=tuple(obstacles))


# -- the grown grid ------------------------------------------------------------------------


def test_grown_grid_is_the_definition_over_every_cell_centre() -> None:
    stage = random_stage(3)
    planner = Planner(stage, radius=0.35)
    h, w = planner.shape
    assert (h, w) == (80, 80)
    xs = 0.05 + 0.1 * np.arange(w)
    cx, cz = np.meshgrid(xs, xs)
    centres = np.stack([cx.ravel(), cz.ravel()], axis=1)
    expected = stage.clearance(centres).reshape(h, w) < 0.35 + 0.1 * np.sqrt(2.0) / 2.0
    assert np.array_equal(planner.blocked, expected)
    assert not planner.blocked.flags.writeable


def test_cells_centres_and_free() -> None:
    stage = Stage(bounds=(-1.0, 2.0, 3.0, 5.0), cell=0.25, obstacles=(Circle(1.0, 3.5, 0.5),))
    planner = Planner(stage, radius=0.3)
    assert planner.shape == (12, 16)
    assert planner.cell_of((-1.0, 2.0)) == (0, 0)
    assert planner.cell_of((2.99, 4.99)) == (11, 15)
    assert planner.cell_of((3.0, 3.0)) is None
    assert planner.cell_of((0.0, 1.99)) is None
    assert planner.cell_of((float("nan"), 3.0)) is None
    assert planner.centre(0, 0) == pytest.approx((-0.875, 2.125))
    assert planner.cell_of(planner.centre(7, 9)) == (7, 9)
    with pytest.raises(IndexError):
        planner.centre(12, 0)
    pts = np.array([[1.0, 3.5], [1.0, 4.31], [1.0, 4.29], [-0.75, 3.5], [-0.69, 3.5]])
    assert planner.free(pts).tolist() == [False, True, False, False, True]
    assert planner.free(pts[1:2], extra=[(1.0, 4.6, 0.1)]).tolist() == [False]
    assert planner.free(pts[1:2], extra=[(1.0, 4.8, 0.1)]).tolist() == [True]


def test_bad_arguments_are_refused() -> None:
    stage = Stage(bounds=(0.0, 0.0, 2.0, 2.0), cell=0.1)
    with pytest.raises(ValueError, match="radius"):
        Planner(stage, radius=-0.1)
    with pytest.raises(ValueError, match="cell"):
        Planner(Stage(bounds=(0.0, 0.0, 2.0, 2.0), cell=0.0), radius=0.1)
    with pytest.raises(ValueError, match="smoothing"):
        Planner(stage, radius=0.1, smoothing="wiggly")  # type: ignore[arg-type]
    planner = Planner(stage, radius=0.1)
    with pytest.raises(ValueError, match="extra"):
        planner.plan((0.5, 0.5), (1.5, 1.5), extra=[(1.0, 1.0, -0.2)])
    with pytest.raises(IndexError):
        planner.nf1((20, 0))
    with pytest.raises(ValueError, match="shape"):
        planner.nf1((1, 1), blocked=np.zeros((3, 3), dtype=np.bool_))


# -- NF1 -----------------------------------------------------------------------------------


def test_nf1_on_an_open_grid_is_the_l1_distance() -> None:
    planner = grid_planner(3, 4)
    nf = planner.nf1((1, 2), blocked=np.zeros((3, 4), dtype=np.bool_))
    assert nf.dtype == np.int32
    assert nf.tolist() == [[3, 2, 1, 2], [2, 1, 0, 1], [3, 2, 1, 2]]


def test_nf1_goes_round_a_wall_through_its_gap() -> None:
    blocked = mask(
        [
            ".....",
            "####.",
            ".....",
        ]
    )
    nf = grid_planner(3, 5).nf1((0, 0), blocked=blocked)
    assert nf.tolist() == [
        [0, 1, 2, 3, 4],
        [U, U, U, U, 5],
        [10, 9, 8, 7, 6],
    ]


def test_nf1_leaves_walled_off_pockets_unreached() -> None:
    blocked = mask(
        [
            "..#..",
            "..#..",
            "###..",
            ".#...",
        ]
    )
    nf = grid_planner(4, 5).nf1((0, 4), blocked=blocked)
    assert nf.tolist() == [
        [U, U, U, 1, 0],
        [U, U, U, 2, 1],
        [U, U, U, 3, 2],
        [U, U, 5, 4, 3],
    ]


def test_nf1_from_a_goal_with_no_neighbour_in_its_row() -> None:
    blocked = mask(
        [
            "#.#",
            "#.#",
            "...",
        ]
    )
    nf = grid_planner(3, 3).nf1((0, 1), blocked=blocked)
    assert nf.tolist() == [[U, 0, U], [U, 1, U], [3, 2, 3]]


def test_nf1_of_a_blocked_goal_reaches_nothing() -> None:
    blocked = mask(["...", ".#.", "..."])
    nf = grid_planner(3, 3).nf1((1, 1), blocked=blocked)
    assert np.all(nf == U)


@pytest.mark.parametrize("seed", range(6))
def test_nf1_equals_bfs_on_random_grids(seed: int) -> None:
    rng = np.random.default_rng(seed)
    h, w = 60, 80
    yy, xx = np.mgrid[0:h, 0:w]
    blocked = rng.random((h, w)) < 0.12
    for _ in range(12):
        cy, cx, r = rng.uniform(0, h), rng.uniform(0, w), rng.uniform(2, 9)
        blocked |= (yy - cy) ** 2 + (xx - cx) ** 2 < r * r
    free = np.argwhere(~blocked)
    planner = grid_planner(h, w)
    for goal in free[rng.choice(len(free), 3, replace=False)]:
        g = (int(goal[0]), int(goal[1]))
        assert np.array_equal(planner.nf1(g, blocked=blocked), bfs(blocked, g))


@pytest.mark.parametrize("seed", range(4))
def test_nf1_with_extra_blocked_cells_equals_bfs(seed: int) -> None:
    """A mask that only adds blocked cells to the planner's own grid reuses its runs, cut
    at the added cells (the path taken for other lions)."""
    planner = Planner(random_stage(seed, size=8.0, cell=0.1, k=10), radius=0.3)
    rng = np.random.default_rng(100 + seed)
    h, w = planner.shape
    yy, xx = np.mgrid[0:h, 0:w]
    blocked = planner.blocked | (rng.random((h, w)) < 0.03)
    for _ in range(4):
        cy, cx, r = rng.uniform(0, h), rng.uniform(0, w), rng.uniform(2, 8)
        blocked |= (yy - cy) ** 2 + (xx - cx) ** 2 < r * r
    free = np.argwhere(~blocked)
    for goal in free[rng.choice(len(free), 3, replace=False)]:
        g = (int(goal[0]), int(goal[1]))
        assert np.array_equal(planner.nf1(g, blocked=blocked), bfs(blocked, g))
    g = (int(free[0][0]), int(free[0][1]))
    assert np.array_equal(planner.nf1(g), bfs(planner.blocked, g))


def test_nf1_in_int64_when_int32_would_overflow(monkeypatch: pytest.MonkeyPatch) -> None:
    """Huge grids scan in int64 (the run offsets outgrow int32): same answer."""
    import rhycap_live.core.planner as planner_module

    rng = np.random.default_rng(7)
    blocked = rng.random((40, 50)) < 0.25
    free = np.argwhere(~blocked)
    g = (int(free[5][0]), int(free[5][1]))
    monkeypatch.setattr(planner_module, "_INT32_TOP", 0)
    assert np.array_equal(grid_planner(40, 50).nf1(g, blocked=blocked), bfs(blocked, g))


@pytest.mark.parametrize("seed", range(3))
def test_segment_check_never_passes_a_segment_through_a_blocked_cell(seed: int) -> None:
    """Whatever the segment check accepts, dense samples along it all lie in free cells;
    on an open grid it accepts everything (it is exact, not merely conservative)."""
    rng = np.random.default_rng(seed)
    planner = grid_planner(30, 40)
    blocked = rng.random((30, 40)) < 0.08
    pad = np.ones((32, 42), dtype=np.bool_)
    pad[1:-1, 1:-1] = blocked
    centres = (np.argwhere(~blocked)[:, ::-1] + 0.5).astype(np.float64)  # grid (u, w)
    pick = rng.choice(len(centres), (400, 2))
    p: NDArray[np.float64] = centres[pick[:, 0]]
    q: NDArray[np.float64] = centres[pick[:, 1]]
    p[:100] += rng.uniform(-0.5, 0.5, (100, 2))  # some ends anywhere in their cells
    ok = planner._clear(p, q, pad.ravel())
    assert 0 < ok.sum() < len(ok)
    t = np.linspace(0.0, 1.0, 4001)[None, :, None]
    pts = p[:, None, :] + t * (q - p)[:, None, :]  # (S, 4001, 2)
    cells = blocked[pts[..., 1].astype(int).clip(0, 29), pts[..., 0].astype(int).clip(0, 39)]
    assert not np.any(cells[ok])
    open_pad = np.ones((32, 42), dtype=np.bool_)
    open_pad[1:-1, 1:-1] = False
    assert planner._clear(p, q, open_pad.ravel()).all()


# -- paths ---------------------------------------------------------------------------------


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
@pytest.mark.parametrize("seed", range(8))
def test_paths_keep_the_dancer_clear_of_everything(seed: int, smoothing: str) -> None:
    stage = random_stage(seed)
    radius = 0.35
    planner = Planner(stage, radius, smoothing=smoothing)  # type: ignore[arg-type]
    rng = np.random.default_rng(seed)
    ends = [((0.7, 0.7), (7.3, 7.3))]
    while len(ends) < 4:
        a, b = rng.uniform(0.4, 7.6, (2, 2))
        if planner.free(np.array([a, b])).all():
            ends.append(((float(a[0]), float(a[1])), (float(b[0]), float(b[1]))))
    found = 0
    for start, goal in ends:
        plan = planner.plan(start, goal)
        assert plan.goal == goal
        if plan.path is None:
            assert plan.reason is not None
            continue
        found += 1
        assert plan.reason is None
        assert plan.path[0] == start
        assert plan.path[-1] == goal
        assert len(plan.path) >= 2
        assert min_clearance(stage, plan.path) >= radius
    assert found >= 1


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
def test_an_open_stage_path_is_one_straight_segment(smoothing: str) -> None:
    stage = Stage(bounds=(0.0, 0.0, 10.0, 6.0), cell=0.05)
    planner = Planner(stage, 0.4, smoothing=smoothing)  # type: ignore[arg-type]
    start, goal = (0.61, 0.83), (9.12, 5.37)
    assert planner.plan(start, goal) == Plan(goal, (start, goal), None)


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
def test_smoothing_cuts_the_staircase_but_not_the_corner(smoothing: str) -> None:
    """An L-shaped detour round a wall: a few waypoints, none of them through the wall."""
    wall = Box(3.0, 0.0, 3.4, 4.5)
    stage = Stage(bounds=(0.0, 0.0, 6.0, 6.0), cell=0.05, obstacles=(wall,))
    planner = Planner(stage, 0.4, smoothing=smoothing)  # type: ignore[arg-type]
    plan = planner.plan((1.0, 1.0), (5.0, 1.0))
    assert plan.path is not None
    assert 3 <= len(plan.path) <= 8  # the raw cell path has about 150 cells
    assert min_clearance(stage, plan.path) >= 0.4
    assert max(z for _, z in plan.path) > 4.5 + 0.4


def test_same_cell_start_and_goal() -> None:
    planner = Planner(Stage(bounds=(0.0, 0.0, 4.0, 4.0), cell=0.1), 0.3)
    assert planner.plan((2.01, 2.02), (2.07, 2.05)).path == ((2.01, 2.02), (2.07, 2.05))
    assert planner.plan((2.0, 2.0), (2.0, 2.0)).path == ((2.0, 2.0), (2.0, 2.0))


def test_a_free_goal_in_a_blocked_cell_is_still_reached_exactly() -> None:
    """0.32 m from the wall is free for a 0.3 m dancer although the goal's cell (centre
    margin 0.3 + 0.07 m) is blocked: the path ends there, never through the wall."""
    wall = Box(4.0, 0.0, 5.0, 5.0)
    stage = Stage(bounds=(0.0, 0.0, 5.0, 5.0), cell=0.1, obstacles=(wall,))
    planner = Planner(stage, 0.3)
    goal = (3.68, 2.5)
    cell = planner.cell_of(goal)
    assert cell is not None and planner.blocked[cell]
    plan = planner.plan((1.0, 1.0), goal)
    assert plan.reason is None and plan.path is not None
    assert plan.path[0] == (1.0, 1.0) and plan.path[-1] == goal
    assert min_clearance(stage, plan.path) >= 0.3
    back = planner.plan(goal, (1.0, 4.0))
    assert back.path is not None and back.path[0] == goal
    assert min_clearance(stage, back.path) >= 0.3


def test_plans_are_deterministic() -> None:
    stage = random_stage(5)
    first = Planner(stage, 0.35).plan((0.7, 0.7), (7.3, 7.3), extra=[(4.0, 4.0, 0.4)])
    planner = Planner(stage, 0.35)
    again = [planner.plan((0.7, 0.7), (7.3, 7.3), extra=[(4.0, 4.0, 0.4)]) for _ in range(2)]
    assert first == again[0] == again[1]
    assert planner.plan((0.7, 0.7), (7.3, 7.3)) == planner.plan((0.7, 0.7), (7.3, 7.3))


@pytest.mark.parametrize("seed", range(4))
def test_the_descent_pops_what_the_heapq_best_first_search_pops(seed: int) -> None:
    import rhycap_live.core.planner as planner_module

    planner = Planner(random_stage(seed), 0.35)
    h, w = planner.shape
    rng = np.random.default_rng(seed)
    free = np.argwhere(~planner.blocked)
    for _ in range(5):
        g, s = free[rng.choice(len(free), 2, replace=False)]
        nf = np.full((h + 2, w + 2), U, dtype=np.int32)
        nf[1:-1, 1:-1] = planner.nf1((int(g[0]), int(g[1])))
        if nf[s[0] + 1, s[1] + 1] >= U:
            continue
        view = memoryview(nf.ravel().data)
        start, goal = (s[0] + 1) * (w + 2) + s[1] + 1, (g[0] + 1) * (w + 2) + g[1] + 1
        ref = planner_module._best_first(view, int(start), int(goal), w + 2)
        fast = planner_module._descend(view, int(start), int(goal), w + 2)
        assert ref is not None and fast is not None
        assert ref.tolist() == fast.tolist()
        assert np.all(np.diff(nf.ravel()[fast]) < 0)


# -- other lions ---------------------------------------------------------------------------


def two_doors() -> Stage:
    """A wall across z = 3 with doors at x in (1.5, 2.5) and (6.5, 7.5)."""
    wall = (Box(0.0, 2.8, 1.5, 3.2), Box(2.5, 2.8, 6.5, 3.2), Box(7.5, 2.8, 10.0, 3.2))
    return Stage(bounds=(0.0, 0.0, 10.0, 6.0), cell=0.05, obstacles=wall)


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
def test_another_lion_in_a_door_sends_the_path_through_the_other(smoothing: str) -> None:
    stage = two_doors()
    planner = Planner(stage, 0.3, smoothing=smoothing)  # type: ignore[arg-type]
    start, goal = (2.0, 1.0), (2.0, 5.0)
    direct = planner.plan(start, goal)
    assert direct.path is not None and all(x < 3.0 for x, _ in direct.path)
    lion = ((2.0, 3.0, 0.4),)
    around = planner.plan(start, goal, extra=lion)
    assert around.reason is None and around.path is not None
    assert around.path[0] == start and around.path[-1] == goal
    assert any(x > 6.0 for x, _ in around.path)
    assert min_clearance(stage, around.path, lion) >= 0.3
    assert planner.plan(start, goal) == direct  # the lion was for that plan only


def path_length(path: tuple[tuple[float, float], ...]) -> float:
    return float(np.sum(np.hypot(*np.diff(np.asarray(path), axis=0).T)))


@pytest.mark.parametrize("seed", range(3))
def test_a_fill_from_several_seeds_is_the_least_over_the_seeds(seed: int) -> None:
    """The window of a detour is filled from its edge, each cell of the edge starting at
    the stage field's value there: the least of ``value + steps`` over the seeds."""
    rng = np.random.default_rng(seed)
    h, w = 40, 50
    blocked = rng.random((h, w)) < 0.2
    free = np.argwhere(~blocked)
    picks = free[rng.choice(len(free), 5, replace=False)]
    seeds = picks[:, 0] * w + picks[:, 1]
    values = rng.integers(0, 60, 5)
    blocked_seed = np.argwhere(blocked)[0]  # a blocked seed is left out
    seeds = np.append(seeds, blocked_seed[0] * w + blocked_seed[1])
    values = np.append(values, 0)
    got = _Field(blocked).fill_from(seeds, values).reshape(h + 2, w + 2)[1:-1, 1:-1]
    want = np.full((h, w), U, dtype=np.int64)
    for (row, col), v in zip(picks, values[:5], strict=True):
        d = bfs(blocked, (int(row), int(col)))
        want = np.minimum(want, np.where(d < U, d + v, U))
    assert np.array_equal(got, want)


@pytest.mark.parametrize("seed", range(12))
def test_a_detour_filled_in_a_window_plans_what_the_whole_grid_plans(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A plan round discs (other lions) fills the field only in a window round them and
    the start, seeded from the stage's own field at its edge, and fills the whole grid only
    where the stage's field from that edge turns back into the window. Against a plan with
    the whole grid filled: the same verdict (walled off or not) and the same path, clear of
    the stage and the discs."""
    import rhycap_live.core.planner as planner_module

    stage = random_stage(seed, size=8.0, cell=0.1, k=8)
    planner = Planner(stage, 0.3)
    rng = np.random.default_rng(seed)
    fills = {"window": 0, "whole": 0}
    real_fill = planner_module._Field.fill

    def counted(field: object, *args: object, **kwargs: object) -> object:
        fills["whole"] += 1
        return real_fill(field, *args, **kwargs)  # type: ignore[arg-type]

    cases = 0
    while cases < 6:
        a, b = rng.uniform(0.4, 7.6, (2, 2))
        if not planner.free(np.array([a, b])).all():
            continue
        cases += 1
        start, goal = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
        ahead = (b - a) / max(1e-9, float(np.hypot(*(b - a))))
        centre = a + ahead * rng.uniform(0.3, 1.5)
        k = int(rng.integers(1, 6))
        discs = tuple((float(x), float(z), 0.3) for x, z in centre + rng.normal(0, 0.8, (k, 2)))
        planner.prefetch(goal)
        with monkeypatch.context() as m:
            m.setattr(planner_module._Field, "fill", counted)
            before = fills["whole"]
            got = planner.plan(start, goal, discs)
            fills["window"] += fills["whole"] == before
        with monkeypatch.context() as m:
            m.setattr(
                Planner,
                "_detour_field",
                lambda self, goal_flat, _cell, _start, d, _pad: self._field.fill(
                    goal_flat, self._stamp(d)[1]
                ),
            )
            whole = planner.plan(start, goal, discs)
        assert (got.path is None) == (whole.path is None), (got.reason, whole.reason)
        if got.path is None:
            assert got.reason == whole.reason
            continue
        assert whole.path is not None
        assert min_clearance(stage, got.path, discs) >= 0.3 - 1e-9
        assert path_length(got.path) <= path_length(whole.path) + 1e-9
    assert fills["window"] >= 1


def test_a_detour_through_the_far_door_fills_the_whole_grid(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The door beside the start is taken by a lion: the window round it is left by its
    edge towards the far door, from where the stage's own field turns back through the
    near door; so the plan fills the whole grid, and goes through the far door."""
    import rhycap_live.core.planner as planner_module

    planner = Planner(two_doors(), 0.3)
    start, goal = (2.0, 1.0), (2.0, 5.0)
    planner.prefetch(goal)
    whole: list[int] = []
    real_fill = planner_module._Field.fill

    def counted(field: planner_module._Field, *args: Any) -> NDArray[np.int32]:
        whole.append(1)
        return real_fill(field, *args)

    monkeypatch.setattr(planner_module._Field, "fill", counted)
    around = planner.plan(start, goal, extra=((2.0, 3.0, 0.4),))
    assert around.path is not None and any(x > 6.0 for x, _ in around.path)
    assert whole == [1]
    near = planner.plan(start, goal, extra=((2.0, 1.8, 0.2),))
    assert near.path is not None and all(x < 3.0 for x, _ in near.path)
    assert whole == [1]  # round a lion short of the near door: the window's field did


def test_lions_in_both_doors_wall_the_goal_off() -> None:
    planner = Planner(two_doors(), 0.3)
    plan = planner.plan((2.0, 1.0), (2.0, 5.0), extra=[(2.0, 3.0, 0.4), (7.0, 3.0, 0.4)])
    assert plan.path is None
    assert plan.reason is not None and "walled off" in plan.reason
    assert "temporary" in plan.reason


def test_a_goal_on_another_lion_is_refused() -> None:
    planner = Planner(two_doors(), 0.3)
    plan = planner.plan((2.0, 1.0), (5.0, 1.0), extra=[(5.2, 1.0, 0.4)])
    assert plan.path is None and plan.reason is not None
    assert "goal" in plan.reason and "another lion" in plan.reason


# -- reasons -------------------------------------------------------------------------------


def test_reasons_for_no_path() -> None:
    stage = Stage(
        bounds=(0.0, 0.0, 10.0, 6.0),
        cell=0.05,
        obstacles=(Box(4.0, 0.0, 4.5, 6.0), Circle(2.0, 3.0, 0.5)),
    )
    planner = Planner(stage, 0.3)

    def reason(start: tuple[float, float], goal: tuple[float, float]) -> str:
        plan = planner.plan(start, goal)
        assert plan.path is None and plan.goal == goal and plan.reason is not None
        return plan.reason

    assert reason((1.0, 1.0), (8.0, 3.0)) == "no path: the goal is walled off from the start"
    r = reason((1.0, 1.0), (2.1, 3.2))
    assert "goal" in r and "obstacle" in r
    r = reason((1.0, 1.0), (4.2, 1.0))
    assert "goal" in r and "obstacle" in r
    r = reason((1.0, 1.0), (12.0, 3.0))
    assert "goal" in r and "off the stage" in r
    r = reason((2.0, 3.3), (1.0, 1.0))
    assert "start" in r and "obstacle" in r
    r = reason((-1.0, 1.0), (1.0, 1.0))
    assert "start" in r and "off the stage" in r
    r = reason((1.0, 0.1), (1.0, 1.0))
    assert "start" in r and "edge" in r
    r = reason((1.0, 1.0), (float("nan"), 1.0))
    assert "goal" in r and "finite" in r


def test_a_goal_inside_an_obstacle_is_never_moved() -> None:
    stage = Stage(bounds=(0.0, 0.0, 6.0, 6.0), cell=0.05, obstacles=(Circle(3.0, 3.0, 1.0),))
    planner = Planner(stage, 0.3)
    for goal in ((3.0, 3.0), (3.0, 4.25), (4.2, 3.0)):
        plan = planner.plan((0.5, 0.5), goal)
        assert plan.path is None and plan.goal == goal
        assert plan.reason is not None and "obstacle" in plan.reason


# -- shared fields -------------------------------------------------------------------------


def test_plans_to_one_goal_share_its_field_and_sharing_changes_no_plan() -> None:
    stage = two_doors()
    shared = Planner(stage, 0.3)
    goal = (2.0, 5.0)
    starts = [(2.0, 1.0), (8.0, 1.0), (5.0, 0.8)]
    plans = [shared.plan(s, goal) for s in starts]
    assert shared.fills == 1  # one NF1 fill for the three lions going there
    for s, plan in zip(starts, plans, strict=True):
        alone = Planner(stage, 0.3).plan(s, goal)  # a planner of its own: a fresh fill
        assert plan == alone and plan.path is not None
    # a plan round a temporary obstacle fills its own field and leaves the shared one alone
    around = shared.plan(starts[0], goal, extra=[(2.0, 3.0, 0.4)])
    assert around.path is not None and shared.fills == 1
    assert shared.plan(starts[0], goal) == plans[0]


def test_prefetch_fills_once_and_refuses_what_cannot_be_planned_to() -> None:
    planner = Planner(two_doors(), 0.3)
    assert planner.prefetch((2.0, 5.0)) and planner.fills == 1
    assert planner.prefetch((2.0, 5.0)) and planner.fills == 1
    planner.plan((8.0, 1.0), (2.0, 5.0))
    assert planner.fills == 1
    assert not planner.prefetch((4.0, 3.0))  # inside the wall
    assert not planner.prefetch((20.0, 3.0))  # off the stage
    assert planner.fills == 1


def test_the_field_cache_keeps_its_bound_and_drops_the_least_recently_used() -> None:
    stage = two_doors()
    one = Planner(stage, 0.3).nf1((10, 10)).size + 2 * (sum(Planner(stage, 0.3).shape) + 2)
    planner = Planner(stage, 0.3, cache_bytes=2 * 4 * one)  # two padded int32 fields
    goals = [(1.0, 1.0), (5.0, 1.0), (9.0, 1.0)]
    for g in goals:
        planner.prefetch(g)
    assert planner.fills == 3
    planner.prefetch(goals[2])
    planner.prefetch(goals[1])  # both still kept
    assert planner.fills == 3
    planner.prefetch(goals[0])  # was dropped first
    assert planner.fills == 4


def test_potential_reads_the_goal_field_in_metres() -> None:
    stage = two_doors()
    planner = Planner(stage, 0.3)
    goal = (2.0, 5.0)
    goal_cell = planner.cell_of(goal)
    assert goal_cell is not None
    nf = planner.nf1(goal_cell)
    points = np.array([[2.0, 1.0], [8.0, 1.0], [4.0, 3.0], [-1.0, 1.0]])
    value = planner.potential(goal, points)
    for p, v in zip(points[:2], value[:2], strict=True):
        cell = planner.cell_of(p)
        assert cell is not None and v == pytest.approx(nf[cell] * stage.cell)
    assert np.isinf(value[2]) and np.isinf(value[3])  # in the wall, off the stage
    assert value[0] < value[1]  # the near door is nearer
    assert np.isinf(planner.potential((4.0, 3.0), points)).all()  # a goal in the wall


def test_a_lion_that_cannot_fit_through_the_only_gap_is_told_so() -> None:
    """A wall with a 1.2 m gap: the lion's 0.75 m room does not pass, one dancer's 0.45 m
    does; the reason says which, and a wall with no gap still says it is walled off."""
    gap = Stage(
        (-4.0, -5.0, 4.0, 5.0), 0.05, (Box(-4.0, -0.3, -0.6, 0.3), Box(0.6, -0.3, 4.0, 0.3))
    )
    lion = Planner(gap, 0.75, narrow=0.45, edge=0.45)
    plan = lion.plan((0.0, -3.0), (0.0, 3.0))
    assert plan.path is None and plan.reason is not None
    assert plan.reason.startswith("no path: the lion cannot fit")
    assert "1.5 m the lion needs" in plan.reason and "0.9 m" in plan.reason
    assert Planner(gap, 0.45).plan((0.0, -3.0), (0.0, 3.0)).path is not None
    wall = Stage((-4.0, -5.0, 4.0, 5.0), 0.05, (Box(-4.0, -0.3, 4.0, 0.3),))
    closed = Planner(wall, 0.75, narrow=0.45, edge=0.45).plan((0.0, -3.0), (0.0, 3.0))
    assert closed.reason == "no path: the goal is walled off from the start"
    # without a narrow circle to ask, it is walled off as far as the planner knows
    assert Planner(gap, 0.75).plan((0.0, -3.0), (0.0, 3.0)).reason == closed.reason


def test_the_edge_keeps_its_own_radius() -> None:
    """Obstacles are grown by ``radius``, the stage edge by ``edge`` only: a lion may walk
    0.5 m from the edge, not 0.5 m from a prop."""
    stage = Stage((-3.0, -3.0, 3.0, 3.0), 0.05, (Circle(0.0, 0.0, 0.5),))
    planner = Planner(stage, 0.75, edge=0.45)
    assert planner.free(np.array([[2.5, 0.0], [-2.5, -2.5], [1.2, 0.0], [1.3, 0.0]])).tolist() == [
        True, True, False, True,
    ]  # fmt: skip
    assert planner.room(np.array([[2.5, 0.0]]))[0] == pytest.approx(0.5 + 0.75 - 0.45)
    plan = planner.plan((-2.5, -2.5), (2.5, 2.5))
    assert plan.path is not None
    assert min_clearance(stage, plan.path) >= 0.45 - 1e-9
    assert obstacle_distance(stage.obstacles, sample_path(plan.path)).min() >= 0.75 - 1e-6
