"""The path planner of the paper ("Real-Time Path Planning and Following"): best-first
planning (BFP) on a uniform grid with the NF1 navigation function as its potential field.

The dancer is a circle of radius ``r`` on the floor, so planning is a 2-D search in the
configuration space: every obstacle (and the stage edge) is grown by ``r``.

* Preprocessing (once per :class:`Planner`): the grown occupancy grid. A cell is blocked when
  its centre is closer than ``r + cell * sqrt(2) / 2`` to an obstacle or to the stage edge,
  so every point of a free cell's square keeps at least ``r`` from every obstacle (distances
  are 1-Lipschitz and no point of the square is farther than ``cell * sqrt(2) / 2`` from its
  centre). The run structure the NF1 fill scans is built here too.
* Query (every :meth:`Planner.plan`): NF1 = the 4-connected wavefront (L1 grid distance)
  from the goal cell over free cells (filled once per goal cell and kept, bounded, for every
  later plan to that cell: see :class:`Planner`); a best-first search from the start cell
  with the NF1 value as its priority (8-connected moves, no corner cutting; with an exact
  NF1 its pops are a steepest descent, which is how it runs); line-of-sight smoothing
  (greedy farthest-visible jumps, or the faster "halving") whose segments never leave free
  cells; the exact start and goal as the end points.
* A detour (a plan round discs, the other lions): the discs are stamped into the grid and
  the field is filled only in a window round them and the start, seeded at the window's
  edge with the goal's own field (see :meth:`Planner._detour_field`); the whole grid is
  filled only when the descent from the start finds that field turning back into the
  window.

How the NF1 fill works (exact, numpy only): a segmented min-plus scan along a run of free
cells gives ``d[i] = min_j (d[j] + |i - j|)`` with two ``np.minimum.accumulate`` calls (the
"offset trick": subtract ``pos + k * BIG`` so that later runs can never see earlier ones).
Alternating row scans and column scans converge to the BFS distance. Only the runs that
contain a cell changed by the previous (perpendicular) pass are rescanned; the free cells
are stored twice, once in row order and once in column order, so that the selected runs
are gathered with one ``np.repeat`` and scanned as one flat 1-D array.

Units: metres on the floor plane ``(x, z)``. Shapes (the glossary):

* grid ``(H, W)``: ``H`` rows along ``z`` starting at ``zmin``, ``W`` columns along ``x``
  starting at ``xmin`` (``Planner.shape == (H, W)``); cell ``(row, col)`` covers
  ``[xmin + col * cell, xmin + (col + 1) * cell) x [zmin + row * cell, ...)`` and its centre
  is ``(xmin + (col + 0.5) * cell, zmin + (row + 0.5) * cell)``.
* ``points (M, 2)``: world ``(x, z)`` rows; internally also grid coordinates ``(u, w) =
  ((x - xmin) / cell, (z - zmin) / cell)`` (cells), so cell ``(row, col)`` is
  ``[col, col + 1) x [row, row + 1)``.
* padded flat grid ``((H + 2) * (W + 2),)``: the grid with a blocked (unreached) border,
  cell ``(row, col)`` at ``(row + 1) * (W + 2) + col + 1``; the search and the segment
  checks index it.
* NF1 ``(H, W)`` int32: grid steps to the goal cell, :data:`NF1_UNREACHED` where blocked or
  walled off.
* paths: tuples of world ``(x, z)`` waypoints from the exact start to the exact goal.
"""

from __future__ import annotations

import heapq
import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import sway
from .stage import Box, Circle, Polygon, Stage

Array = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
Work = NDArray[Any]  # int32 or int64 scan values (int64 only for huge run counts)

NF1_UNREACHED: Final = 1 << 30
"""NF1 value of blocked cells and of free cells the wavefront never reaches (int32; above
any distance on a grid of fewer cells, which every grid up to 32768 x 32768 is)."""

_TOL: Final = 1e-9  # grid units: points this close to a cell boundary count in both cells
_CHUNK: Final = 1 << 16  # cell centres per call of an obstacle's distance function
_REFINE: Final = 32  # candidates per refinement probe of the smoothing
DETOUR_ROOM: Final = 1.0
"""How far (metres) the window of a detour's fill reaches beyond its discs and its start
(see :meth:`Planner.plan`): room to walk round the discs inside it."""
_NEAR: Final = 2  # rings of cells searched to leave an exactly free start off the grid
_GALLOP: Final = 64  # farthest probe of the first smoothing batch, in path cells
_INT32_TOP = 2**31  # scan values must stay below this to work in int32 (else int64)
_RUNS: Final = 3  # longest run of consecutive waypoints the halving smoothing drops at once
FIELD_CACHE_BYTES: Final = 64 << 20
"""Default bound on the NF1 fields a :class:`Planner` keeps (bytes; the least recently used
go first): 86 fields of a 400 x 480 grid, 270 of a 240 x 280 one."""


@dataclass(frozen=True)
class Plan:
    """The answer of :meth:`Planner.plan`.

    Attributes:
        goal: the goal ``(x, z)`` as asked, metres.
        path: world ``(x, z)`` waypoints from the exact start to the exact goal (both
            included), or None when there is no path.
        reason: None when a path exists, else why not (a sentence).
    """

    goal: tuple[float, float]
    path: tuple[tuple[float, float], ...] | None
    reason: str | None


class _Runs:
    """The free cells of one scan order (row-major or column-major) cut into runs.

    ``starts``/``lengths``/``pos0``: ``(R,)`` first element, length and first coordinate
    along the line of each run; ``runid``: ``(N,)`` run of each element. ``to_other``/
    ``other_run`` (``(N,)``, set by :class:`_Field`): the element's index and run in the
    other order.
    """

    def __init__(self, flat: IntArray, coord: IntArray, line: IntArray) -> None:
        n = flat.size
        start = np.ones(n, dtype=np.bool_)
        if n > 1:
            np.not_equal(flat[1:], flat[:-1] + 1, out=start[1:])
            start[1:] |= line[1:] != line[:-1]
        self.starts: IntArray = np.flatnonzero(start)
        self.runid: IntArray = np.cumsum(start, dtype=np.int64) - 1
        self.lengths: IntArray = np.diff(np.append(self.starts, n))
        self.pos0: IntArray = coord[self.starts].astype(np.int64)
        self.count = int(self.starts.size)
        self.to_other: IntArray = np.zeros(0, dtype=np.int64)
        self.other_run: IntArray = np.zeros(0, dtype=np.int64)


class _Field:
    """The NF1 fill over one blocked mask ``(H, W)``: its runs, lookups and work buffers.

    Extra blocked cells (other lions) are handled without rebuilding: they stay in the runs
    but the scan offsets jump by ``BIG`` at each of them (an inclusive count for the forward
    scan, an exclusive one for the backward scan), which cuts the runs there exactly.
    """

    def __init__(self, blocked: BoolArray) -> None:
        h, w = blocked.shape
        self.h, self.w = h, w
        free = ~blocked
        flat_r = np.flatnonzero(free.ravel())
        row_r, col_r = np.divmod(flat_r, w)
        flat_t = np.flatnonzero(free.T.ravel())
        col_c, row_c = np.divmod(flat_t, h)
        n = int(flat_r.size)
        self.n = n
        rank: IntArray = np.full(h * w, -1, dtype=np.int64)  # flat cell -> row-order index
        rank[flat_r] = np.arange(n, dtype=np.int64)
        c2r: IntArray = rank[row_c * w + col_c]
        r2c = np.empty(n, dtype=np.int64)
        r2c[c2r] = np.arange(n, dtype=np.int64)
        self.rank = rank
        self.rows = _Runs(flat_r, col_r, row_r)
        self.cols = _Runs(flat_t, row_c, col_c)
        self.rows.to_other, self.rows.other_run = r2c, self.cols.runid[r2c]
        self.cols.to_other, self.cols.other_run = c2r, self.rows.runid[c2r]
        self.pad_index: IntArray = (row_r + 1) * (w + 2) + col_r + 1  # row order -> padded
        # Internal "unreached" value: above any BFS distance (< n), small so BIG stays small.
        self.inf = n + 1
        self.t64: IntArray = np.arange(n, dtype=np.int64)
        self.idx: IntArray = np.empty(n, dtype=np.int64)
        self.ch: BoolArray = np.empty(n, dtype=np.bool_)

    def fill(self, goal: int, extra: IntArray | None = None) -> NDArray[np.int32]:
        """NF1 from the flat goal cell ``row * W + col`` as a padded flat grid
        ``((H + 2) * (W + 2),)`` int32 (a border of :data:`NF1_UNREACHED` around the grid).

        ``extra``: flat indices of free cells to treat as blocked for this fill.
        """
        return self.fill_from(np.array([goal], dtype=np.int64), np.zeros(1, np.int64), extra)

    def fill_from(
        self, seeds: IntArray, values: IntArray, extra: IntArray | None = None
    ) -> NDArray[np.int32]:
        """:meth:`fill` from several cells, ``seeds (S,)`` flat ``row * W + col``, each
        starting at its own ``values (S,)`` (grid steps, below ``NF1_UNREACHED``): each
        cell gets the least ``value + steps`` over the seeds it reaches. Seeds that are
        blocked (or in ``extra``) are left out."""
        h, w = self.h, self.w
        out = np.full((h + 2) * (w + 2), NF1_UNREACHED, dtype=np.int32)
        g_all = self.rank[seeds]
        ext = np.zeros(0, dtype=np.int64) if extra is None else np.unique(self.rank[extra])
        ext = ext[ext >= 0]
        keep = (g_all >= 0) & ~np.isin(g_all, ext)
        g, start = g_all[keep], values[keep].astype(np.int64)
        if not g.size:
            return out
        low = int(start.min())  # scanned from 0, so the values stay small
        start -= low
        # "unreached": above every distance; BIG above it and any run's length, so no scan
        # of one run reaches into another
        unreached = self.inf + int(start.max())
        big = unreached + max(h, w) + 1
        top = (max(self.rows.count, self.cols.count) + int(ext.size) + 2) * big
        dt: type[np.integer[Any]] = np.int32 if top + 2 * unreached < _INT32_TOP else np.int64
        cut_rows: tuple[Work, Work] | None = None
        cut_cols: tuple[Work, Work] | None = None
        if ext.size:
            cut_rows = self._cuts(ext, dt, big)
            cut_cols = self._cuts(self.rows.to_other[ext], dt, big)
        d_row = np.full(self.n, unreached, dtype=dt)
        d_col = np.full(self.n, unreached, dtype=dt)
        d_row[g] = start
        d_col[self.rows.to_other[g]] = start
        t = self.t64.astype(dt)
        sel = np.unique(self.rows.runid[g])
        seed_cols: IntArray | None = np.unique(self.cols.runid[self.rows.to_other[g]])
        while sel.size:
            sel = self._pass(self.rows, self.cols, d_row, d_col, sel, t, cut_rows, big)
            if seed_cols is not None:  # the seeds' own column runs
                sel = np.union1d(sel, seed_cols)
                seed_cols = None
            if not sel.size:
                break
            sel = self._pass(self.cols, self.rows, d_col, d_row, sel, t, cut_cols, big)
        reached = d_row < unreached
        out[self.pad_index[reached]] = d_row[reached] + low
        return out

    def _cuts(self, where: IntArray, dt: type[np.integer[Any]], big: int) -> tuple[Work, Work]:
        """Offsets ``(N,)`` cutting the runs at the elements ``where`` of one order: the
        inclusive count of cut elements times ``big`` (forward scan) and the exclusive one
        (backward scan), so a cut element is alone in its segment both ways."""
        flag: Work = np.zeros(self.n, dtype=dt)
        flag[where] = 1
        inclusive: Work = np.cumsum(flag, dtype=dt)
        return inclusive * big, (inclusive - flag) * big

    def _pass(
        self,
        runs: _Runs,
        other: _Runs,
        d: Work,
        d_other: Work,
        sel: IntArray,
        t: Work,
        cut: tuple[Work, Work] | None,
        big: int,
    ) -> IntArray:
        """Scan the runs ``sel (K,)`` of ``runs`` both ways as one flat batch, write the
        improvements into ``d (N,)`` (this order) and ``d_other (N,)`` (the other order);
        return the runs of ``other`` holding a changed cell. ``t (N,)``: ``0, 1, ...`` in the
        work dtype; ``cut``: the two ``(N,)`` offsets of :meth:`_cuts`, or None; ``big``:
        the offset between runs (above every value of ``d`` plus a run's length)."""
        lengths = runs.lengths[sel]
        first = np.cumsum(lengths) - lengths  # where each selected run starts in the batch
        total = int(first[-1] + lengths[-1])
        idx = np.add(
            self.t64[:total], np.repeat(runs.starts[sel] - first, lengths), out=self.idx[:total]
        )
        rank_big = np.arange(sel.size, dtype=np.int64) * big
        off = t[:total] + np.repeat((runs.pos0[sel] - first + rank_big).astype(d.dtype), lengths)
        x = d[idx]
        if cut is None:
            off_back = off
        else:
            off_back = off + cut[1][idx]
            off += cut[0][idx]
        v = x - off
        np.minimum.accumulate(v, out=v)
        v += off
        v += off_back
        back = v[::-1]
        np.minimum.accumulate(back, out=back)
        v -= off_back
        changed = np.flatnonzero(np.less(v, x, out=self.ch[:total]))
        cells = idx[changed]
        values = v[changed]
        d[cells] = values
        d_other[runs.to_other[cells]] = values
        mark = np.zeros(other.count, dtype=np.bool_)
        mark[runs.other_run[cells]] = True
        return np.flatnonzero(mark)


class Planner:
    """Best-first planner for a dancer circle of ``radius`` metres on ``stage``.

    The grown occupancy grid (``stage.cell`` metres, covering ``stage.bounds``) and the NF1
    run structure are built once here and reused by every :meth:`plan`. The NF1 field of a
    goal cell over the grown grid (no ``extra`` discs) is filled once and shared by every
    later plan to that cell, whoever makes it (the lions of a troupe going to one goal, a
    lion replanning after a detour): up to ``cache_bytes`` of fields are kept, the least
    recently used dropped first. :meth:`prefetch` fills a goal's field ahead of its plans;
    :meth:`potential` reads it at points (the navigator's local avoidance). A field is a
    pure function of the grid and the goal cell, so sharing never changes a plan.

    ``smoothing``: ``"greedy"`` (from each waypoint jump to the farthest visible later path
    cell: about two vectorised segment checks per kept waypoint) or ``"halving"`` (drop
    alternate waypoints whose neighbours see each other: about ``log2`` of the path length
    checks in all, a few times faster on long paths, similar waypoint counts).
    """

    def __init__(
        self,
        stage: Stage,
        radius: float,
        smoothing: Literal["greedy", "halving"] = "halving",
        cache_bytes: int = FIELD_CACHE_BYTES,
        narrow: float | None = None,
        edge: float | None = None,
    ) -> None:
        if not (math.isfinite(radius) and radius >= 0.0):
            raise ValueError(f"radius must be a finite non-negative number, not {radius!r}")
        cell = float(stage.cell)
        if not (math.isfinite(cell) and cell > 0.0):
            raise ValueError(f"stage.cell must be a positive number, not {stage.cell!r}")
        xmin, zmin, xmax, zmax = (float(b) for b in stage.bounds)
        if not (xmax > xmin and zmax > zmin):
            raise ValueError(f"empty stage bounds {stage.bounds!r}")
        if smoothing not in ("greedy", "halving"):
            raise ValueError(f"smoothing must be 'greedy' or 'halving', not {smoothing!r}")
        self.stage = stage
        self.radius = float(radius)
        self.edge = self.radius if edge is None else min(float(edge), self.radius)
        """How far the dancer's centre keeps from the stage edge (at most ``radius``, which
        it keeps from every obstacle), metres."""
        self.narrow = None if narrow is None or not narrow < radius else float(narrow)
        """A smaller radius (one dancer's own circle) that tells a gap the lion cannot
        fit through from a goal walled off: see :meth:`plan` (its grid is built here too,
        before the show)."""
        self.smoothing = smoothing
        self.cell = cell
        self.origin = (xmin, zmin)
        w = max(1, math.ceil((xmax - xmin) / cell - 1e-9))
        h = max(1, math.ceil((zmax - zmin) / cell - 1e-9))
        if h * w >= NF1_UNREACHED:
            raise ValueError(f"grid {h}x{w} has more cells than NF1_UNREACHED allows")
        self.shape: tuple[int, int] = (h, w)
        self.margin = self.radius + cell * math.sqrt(2.0) / 2.0
        self._xs: Array = np.asarray(xmin + (np.arange(w) + 0.5) * cell, dtype=np.float64)  # (W,)
        self._zs: Array = np.asarray(zmin + (np.arange(h) + 0.5) * cell, dtype=np.float64)  # (H,)
        blocked = self._grow_stage()
        blocked.flags.writeable = False
        self.blocked: BoolArray = blocked
        """(H, W) read-only: True where the dancer's centre may not be (grown grid)."""
        self._field = _Field(blocked)
        self._pad = self._padded(blocked)
        self.cache_bytes = int(cache_bytes)
        # goal cell (flat row * W + col) -> padded NF1 over the grown grid, oldest use first
        self._fields: OrderedDict[int, NDArray[np.int32]] = OrderedDict()
        self.fills = 0
        """How many NF1 fields this planner has filled (the rest of its plans shared one)."""
        self._narrower: Planner | None = None
        if self.narrow is not None:  # built now, not in the frame of the first failed plan
            edge_narrow = min(self.edge, self.narrow)
            self._narrower = Planner(stage, self.narrow, smoothing, cache_bytes, edge=edge_narrow)

    def forget(self) -> None:
        """Drop every NF1 field kept, so the next plan fills its own afresh (the benchmark
        times whole replans this way)."""
        self._fields.clear()

    def _goal_field(self, goal_flat: int) -> NDArray[np.int32]:
        """The padded NF1 of the grown grid towards flat cell ``goal_flat``: the kept one
        (then marked as just used) or a fresh fill, kept within ``cache_bytes``."""
        nf = self._fields.get(goal_flat)
        if nf is not None:
            self._fields.move_to_end(goal_flat)
            return nf
        nf = self._field.fill(goal_flat)
        nf.flags.writeable = False
        self.fills += 1
        self._fields[goal_flat] = nf
        while len(self._fields) > 1 and len(self._fields) * nf.nbytes > self.cache_bytes:
            self._fields.popitem(last=False)
        return nf

    def _goal_cell(self, goal: tuple[float, float]) -> int | None:
        """The flat cell ``row * W + col`` a plan to ``goal`` (world ``(x, z)``) takes its
        field from, or None when the goal cannot be planned to (off the stage, not free)."""
        end = np.array([goal], dtype=np.float64)
        if not np.all(np.isfinite(end)) or self.stage.edge_distance(end)[0] < 0.0:
            return None
        uv = self._uv(end)[0]
        h, w = self.shape
        w2 = w + 2
        col, row = min(math.floor(uv[0]), w - 1), min(math.floor(uv[1]), h - 1)
        own = (row + 1) * w2 + col + 1
        if self._pad[own]:
            if self._why_not_free(end[0], np.zeros((0, 3))) is not None:
                return None
            own = self._link(uv, row, col, self._pad, np.zeros((0, 3)))
            if own < 0:
                return None
        return int((own // w2 - 1) * w + own % w2 - 1)

    def prefetch(self, goal: tuple[float, float]) -> bool:
        """Fill (and keep) the NF1 field of ``goal`` now, so the plans to it later share it
        (a stage's goals and goal keys are known before the show starts). False when the
        goal cannot be planned to (plans to it give the reason)."""
        cell = self._goal_cell(goal)
        if cell is None:
            return False
        self._goal_field(cell)
        return True

    def potential(self, goal: tuple[float, float], points: ArrayLike) -> Array:
        """The NF1 value towards ``goal`` at each of ``points (M, 2)`` (world ``(x, z)``),
        in metres (grid steps times the cell): ``inf`` off the grid, on blocked cells and
        where the goal is unreachable. Uses (and keeps) the goal's shared field."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.full(pts.shape[0], np.inf)
        cell = self._goal_cell(goal)
        if cell is None:
            return out
        nf = self._goal_field(cell)
        uv = np.floor(self._uv(pts))
        h, w = self.shape
        ok = np.isfinite(uv).all(axis=1) & (uv[:, 0] >= 0) & (uv[:, 0] < w)
        ok &= (uv[:, 1] >= 0) & (uv[:, 1] < h)
        flat = (uv[ok, 1].astype(np.int64) + 1) * (w + 2) + uv[ok, 0].astype(np.int64) + 1
        value = nf[flat].astype(np.float64)
        out[ok] = np.where(value < NF1_UNREACHED, value * self.cell, np.inf)
        return out

    # -- grid ------------------------------------------------------------------------------

    def _grow_stage(self) -> BoolArray:
        """The grown grid ``(H, W)``: centre closer than ``margin`` to an obstacle or edge."""
        h, w = self.shape
        xmin, zmin, xmax, zmax = self.stage.bounds
        m = self.margin
        xs, zs = self._xs, self._zs
        edge_x = np.minimum(xs - xmin, xmax - xs)
        edge_z = np.minimum(zs - zmin, zmax - zs)
        near_edge = m - (self.radius - self.edge)
        blocked: BoolArray = np.minimum(edge_z[:, None], edge_x[None, :]) < near_edge
        for obstacle in self.stage.obstacles:
            box = _bounding_box(obstacle)
            if box is None:
                r0, r1, c0, c1 = 0, h, 0, w
            else:
                r0, r1, c0, c1 = self._window(box, m)
            if r0 >= r1 or c0 >= c1:
                continue
            cx, cz = np.meshgrid(xs[c0:c1], zs[r0:r1])
            pts = np.stack([cx.ravel(), cz.ravel()], axis=1)
            near = np.empty(pts.shape[0], dtype=np.bool_)
            for i in range(0, pts.shape[0], _CHUNK):
                near[i : i + _CHUNK] = obstacle.distance(pts[i : i + _CHUNK]) < m
            blocked[r0:r1, c0:c1] |= near.reshape(r1 - r0, c1 - c0)
        return blocked

    def _window(
        self, box: tuple[float, float, float, float], margin: float
    ) -> tuple[int, int, int, int]:
        """Rows ``r0:r1`` and columns ``c0:c1`` holding every cell centre within ``margin``
        (L-infinity) of ``box (xmin, zmin, xmax, zmax)``, widened by one cell for safety."""
        h, w = self.shape
        x0, z0 = self.origin
        c = self.cell
        c0 = max(0, math.floor((box[0] - margin - x0) / c - 0.5) - 1)
        c1 = min(w, math.ceil((box[2] + margin - x0) / c - 0.5) + 2)
        r0 = max(0, math.floor((box[1] - margin - z0) / c - 0.5) - 1)
        r1 = min(h, math.ceil((box[3] + margin - z0) / c - 0.5) + 2)
        return r0, r1, c0, c1

    @staticmethod
    def _padded(blocked: BoolArray) -> BoolArray:
        """``blocked`` with a border of blocked cells, flattened: ``((H + 2) * (W + 2),)``."""
        h, w = blocked.shape
        pad = np.ones((h + 2, w + 2), dtype=np.bool_)
        pad[1:-1, 1:-1] = blocked
        return pad.ravel()

    def cell_of(self, xz: Sequence[float]) -> tuple[int, int] | None:
        """The grid cell ``(row, col)`` holding the point ``xz = (x, z)`` metres, or None when
        the point is off the grid (or not finite)."""
        x, z = float(xz[0]), float(xz[1])
        if not (math.isfinite(x) and math.isfinite(z)):
            return None
        col = math.floor((x - self.origin[0]) / self.cell)
        row = math.floor((z - self.origin[1]) / self.cell)
        h, w = self.shape
        if 0 <= row < h and 0 <= col < w:
            return row, col
        return None

    def centre(self, row: int, col: int) -> tuple[float, float]:
        """World ``(x, z)`` metres of the centre of cell ``(row, col)``."""
        h, w = self.shape
        if not (0 <= row < h and 0 <= col < w):
            raise IndexError(f"cell ({row}, {col}) is off the {h}x{w} grid")
        return (
            self.origin[0] + (col + 0.5) * self.cell,
            self.origin[1] + (row + 0.5) * self.cell,
        )

    def free(
        self, points: ArrayLike, extra: Sequence[tuple[float, float, float]] = ()
    ) -> BoolArray:
        """``(M,)``: the dancer circle centred at each of ``points (M, 2)`` fits, i.e. the
        exact room ``room(points) >= radius`` (and, with ``extra`` discs
        ``(x, z, radius)``, keeps ``radius`` from each of them too)."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out: BoolArray = self._clearance(pts, _discs(extra)) >= self.radius
        return out

    def pull_in(self, pelvis: Array, start: Array, end: Array) -> Array:
        """The key poses' pelvises ``pelvis (M, K, 2)`` of steps from ``start`` to
        ``end (M, 2)`` with their sway drawn in where it would bring them nearer an
        obstacle or the edge than ``radius`` (see ``core.sway.pull_in``)."""
        return sway.pull_in(pelvis, start, end, self.room, self.radius)

    def room(self, points: Array) -> Array:
        """``(M,)`` the free room round ``points (M, 2)`` as this planner counts it: the
        distance to the nearest obstacle, or to the stage edge plus ``radius - edge`` (the
        dancer fits where it is at least ``radius``), metres."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        obstacles = self.stage.obstacle_distance(pts)
        out: Array = np.minimum(obstacles, self.stage.edge_distance(pts) + self.radius - self.edge)
        return out

    def _clearance(self, pts: Array, discs: Array) -> Array:
        """Exact free room ``(M,)`` around ``pts (M, 2)``: stage clearance and distance to the
        ``discs (K, 3)``, metres."""
        out: Array = self.room(pts)
        for x, z, r in discs:
            out = np.minimum(out, np.hypot(pts[:, 0] - x, pts[:, 1] - z) - r)
        return out

    # -- NF1 -------------------------------------------------------------------------------

    def nf1(
        self, goal_cell: tuple[int, int], blocked: BoolArray | None = None
    ) -> NDArray[np.int32]:
        """The NF1 navigation function ``(H, W)`` int32: the 4-connected wavefront (L1 grid
        distance, in cells) from ``goal_cell (row, col)`` over the free cells of ``blocked``
        (default: the grown grid), :data:`NF1_UNREACHED` where blocked or unreachable."""
        h, w = self.shape
        row, col = int(goal_cell[0]), int(goal_cell[1])
        if not (0 <= row < h and 0 <= col < w):
            raise IndexError(f"goal cell ({row}, {col}) is off the {h}x{w} grid")
        goal = row * w + col
        if blocked is None:
            pad = self._field.fill(goal)
        else:
            mask = np.asarray(blocked, dtype=np.bool_)
            if mask.shape != self.shape:
                raise ValueError(f"blocked has shape {mask.shape}, the grid is {self.shape}")
            if np.any(self.blocked & ~mask):  # not a superset: a field of its own
                pad = _Field(mask).fill(goal)
            else:
                pad = self._field.fill(goal, np.flatnonzero(mask & ~self.blocked))
        out: NDArray[np.int32] = pad.reshape(h + 2, w + 2)[1:-1, 1:-1].copy()
        return out

    # -- planning --------------------------------------------------------------------------

    def plan(
        self,
        start: tuple[float, float],
        goal: tuple[float, float],
        extra: Sequence[tuple[float, float, float]] = (),
    ) -> Plan:
        """A collision-free path for the dancer from ``start`` to ``goal`` (world ``(x, z)``,
        metres), treating the ``extra`` discs ``(x, z, radius)`` (other lions) as obstacles
        for this plan only. Never moves the goal: no path gives a reason instead."""
        goal_t = (float(goal[0]), float(goal[1]))
        start_t = (float(start[0]), float(start[1]))
        discs = _discs(extra)
        ends = np.array([start_t, goal_t], dtype=np.float64)
        if not np.all(np.isfinite(ends)):
            what = "start" if not np.all(np.isfinite(ends[0])) else "goal"
            return Plan(goal_t, None, f"the {what} is not a finite point")
        edge = self.stage.edge_distance(ends)
        pad = self._pad
        stamped: IntArray | None = None
        if discs.shape[0]:
            pad, stamped = self._stamp(discs)
        w2 = self.shape[1] + 2
        ends_uv = self._uv(ends)
        attached: list[tuple[int, bool]] = []
        for i, what in enumerate(("start", "goal")):
            if edge[i] < 0.0:
                return Plan(goal_t, None, f"the {what} {_fmt(ends[i])} is off the stage")
            h, w = self.shape
            col, row = min(math.floor(ends_uv[i, 0]), w - 1), min(math.floor(ends_uv[i, 1]), h - 1)
            own = (row + 1) * w2 + col + 1
            if not pad[own]:  # a free cell: every point of it is free
                attached.append((own, False))
                continue
            why = self._why_not_free(ends[i], discs)
            if why is not None:
                return Plan(goal_t, None, f"the {what} {why}")
            cell = self._link(ends_uv[i], row, col, pad, discs)
            if cell < 0:
                return Plan(
                    goal_t,
                    None,
                    f"the {what} is too close to an obstacle to reach any free cell of the "
                    f"{self.cell:g} m planning grid",
                )
            attached.append((cell, True))
        (start_cell, start_link), (goal_cell, goal_link) = attached

        goal_flat = (goal_cell // w2 - 1) * self.shape[1] + goal_cell % w2 - 1
        cells: IntArray | None = None
        if stamped is None:
            nf = self._goal_field(goal_flat)
        else:
            nf = self._detour_field(goal_flat, goal_cell, start_t, discs, pad)
            if nf[start_cell] < NF1_UNREACHED:
                cells = _descend(memoryview(nf.data), start_cell, goal_cell, w2)
                if cells is None:  # the stage's field led back into the window: fill it all
                    nf = self._field.fill(goal_flat, stamped)
        if nf[start_cell] >= NF1_UNREACHED:
            # the lion's size is told for the stage alone: round other lions (a detour,
            # planned in a frame) it is not worth a second fill
            fit = None if discs.shape[0] else self._cannot_fit(start_t, goal_t)
            why = fit or "no path: the goal is walled off from the start"
            if discs.shape[0]:
                why += f" (with {discs.shape[0]} temporary obstacle(s))"
            return Plan(goal_t, None, why)
        view = memoryview(nf.data)
        if cells is None:
            cells = _descend(view, start_cell, goal_cell, w2)
        if cells is None:  # not with an exact NF1: the textbook search then
            cells = _best_first(view, start_cell, goal_cell, w2)
        if cells is None:
            return Plan(goal_t, None, "no path: the search never reached the goal")
        uv = np.stack([cells % w2 - 0.5, cells // w2 - 0.5], axis=1).astype(np.float64)
        uv = _corners(uv)
        uv = self._smooth(uv, pad) if self.smoothing == "greedy" else self._halve(uv, pad)
        pts_uv = self._ends(uv, ends_uv, pad, (start_link, goal_link), discs)
        x0, z0 = self.origin
        path = tuple((float(x0 + u * self.cell), float(z0 + v * self.cell)) for u, v in pts_uv)
        return Plan(goal_t, (start_t, *path[1:-1], goal_t), None)

    def _detour_field(
        self,
        goal_flat: int,
        goal_cell: int,
        start: tuple[float, float],
        discs: Array,
        pad: BoolArray,
    ) -> NDArray[np.int32]:
        """A navigation function ``((H + 2) * (W + 2),)`` towards ``goal_flat`` round the
        ``discs (K, 3)`` (``pad``: the padded grid with them stamped in), filled only in a
        window round them and ``start`` (``DETOUR_ROOM`` beyond): the stage's own field
        outside it and on the window's edge, and inside it the fill seeded from the edge (and
        the goal, if inside) with those values. Every disc is inside the window, so a start
        it leaves unreached is walled off; where it is reached, the field falls to the goal
        from every cell but where the stage's field from the window's edge turns back into
        it (then ``plan`` fills the whole grid)."""
        h, w = self.shape
        w2 = w + 2
        stage_field = self._goal_field(goal_flat)
        grow = discs[:, 2:3] * np.array([[-1.0, -1.0, 1.0, 1.0]])
        boxes = np.concatenate([discs[:, :2], discs[:, :2]], axis=1) + grow  # (K, 4)
        x0 = min(float(boxes[:, 0].min()), start[0])
        z0 = min(float(boxes[:, 1].min()), start[1])
        x1 = max(float(boxes[:, 2].max()), start[0])
        z1 = max(float(boxes[:, 3].max()), start[1])
        r0, r1, c0, c1 = self._window((x0, z0, x1, z1), self.margin + DETOUR_ROOM)
        inside = pad.reshape(h + 2, w2)[r0 + 1 : r1 + 1, c0 + 1 : c1 + 1]
        values = stage_field.reshape(h + 2, w2)[r0 + 1 : r1 + 1, c0 + 1 : c1 + 1]
        hw, ww = r1 - r0, c1 - c0
        edge = np.zeros((hw, ww), dtype=np.bool_)  # the window's sides inside the grid
        edge[0, :] |= r0 > 0
        edge[-1, :] |= r1 < h
        edge[:, 0] |= c0 > 0
        edge[:, -1] |= c1 < w
        goal_row, goal_col = goal_cell // w2 - 1 - r0, goal_cell % w2 - 1 - c0
        if 0 <= goal_row < hw and 0 <= goal_col < ww:
            edge[goal_row, goal_col] = True
        seeds = np.flatnonzero(edge & ~inside & (values < NF1_UNREACHED))
        local = _Field(inside.copy()).fill_from(seeds, values.ravel()[seeds].astype(np.int64))
        out = stage_field.copy()
        out.reshape(h + 2, w2)[r0 + 1 : r1 + 1, c0 + 1 : c1 + 1] = local.reshape(hw + 2, ww + 2)[
            1:-1, 1:-1
        ]
        return out

    def _cannot_fit(self, start: tuple[float, float], goal: tuple[float, float]) -> str | None:
        """Why there is no path when one for the ``narrow`` circle exists (the reason of a
        lion that would have to squeeze through a gap), else None."""
        if self._narrower is None or self.narrow is None:
            return None
        if self._narrower.plan(start, goal).path is None:
            return None
        return (
            f"no path: the lion cannot fit: every way to the goal passes a gap narrower than "
            f"the {2.0 * self.radius:g} m the lion needs (a lone dancer, "
            f"{2.0 * self.narrow:g} m, would squeeze through)"
        )

    def _uv(self, pts: Array) -> Array:
        """Grid coordinates ``(M, 2)`` (columns, rows; cell ``(r, c)`` spans ``[c, c+1) x
        [r, r+1)``) of world ``pts (M, 2)``."""
        out: Array = (pts - np.asarray(self.origin)) / self.cell
        return out

    def _stamp(self, discs: Array) -> tuple[BoolArray, IntArray]:
        """The padded blocked grid with the ``discs (K, 3)`` grown in (only their windows
        are touched), and the flat grid indices ``row * W + col`` newly blocked."""
        w = self.shape[1]
        blocked = self.blocked.copy()
        fresh: list[IntArray] = []
        for x, z, r in discs:
            m = r + self.margin
            r0, r1, c0, c1 = self._window((x, z, x, z), m)
            if r0 >= r1 or c0 >= c1:
                continue
            near = np.hypot(self._xs[None, c0:c1] - x, self._zs[r0:r1, None] - z) < m
            win = blocked[r0:r1, c0:c1]
            new = near & ~win
            rr, cc = np.nonzero(new)
            fresh.append((rr + r0) * w + cc + c0)
            win |= near
        stamped = np.concatenate(fresh) if fresh else np.zeros(0, dtype=np.int64)
        return self._padded(blocked), stamped.astype(np.int64)

    def _link(self, uv: Array, row: int, col: int, pad: BoolArray, discs: Array) -> int:
        """The padded flat cell a free point ``uv (2,)`` (grid coordinates) in the blocked
        cell ``(row, col)`` enters the grid at: the nearest free cell within ``_NEAR`` rings
        whose straight segment from the point is certified free on the exact clearance
        (ties: the lower index). ``-1`` when there is none."""
        h, w = self.shape
        w2 = w + 2
        rr, cc = np.mgrid[row - _NEAR : row + _NEAR + 1, col - _NEAR : col + _NEAR + 1]
        rr, cc = rr.ravel(), cc.ravel()
        ok = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
        rr, cc = rr[ok], cc[ok]
        flat = (rr + 1) * w2 + cc + 1
        keep = ~pad[flat]
        rr, cc, flat = rr[keep], cc[keep], flat[keep]
        if not flat.size:
            return -1
        centres = np.stack([cc + 0.5, rr + 0.5], axis=1).astype(np.float64)
        dist = np.hypot(centres[:, 0] - uv[0], centres[:, 1] - uv[1])
        good = self._certified(np.broadcast_to(uv, centres.shape), centres, discs)
        for i in np.lexsort((flat, dist)):
            if good[i]:
                return int(flat[i])
        return -1

    def _why_not_free(self, point: Array, discs: Array) -> str | None:
        """Why the dancer cannot stand at world ``point (2,)`` (the end of a sentence about
        it), or None when the exact clearance there is at least ``radius``."""
        pts = point[None, :]
        if self.stage.obstacle_distance(pts)[0] < self.radius:
            return f"is inside an obstacle (grown by the planning radius {self.radius:g} m)"
        if self.stage.edge_distance(pts)[0] < self.edge:
            return f"is closer to the stage edge than the dancer radius {self.edge:g} m"
        for x, z, r in discs:
            if math.hypot(point[0] - x, point[1] - z) - r < self.radius:
                return (
                    "is inside a temporary obstacle "
                    f"(another lion, grown by the planning radius {self.radius:g} m)"
                )
        return None

    def _certified(self, p: Array, q: Array, discs: Array) -> BoolArray:
        """``(S,)``: every point of each segment ``p[s] -> q[s]`` (grid coordinates, ``(S,
        2)``) has exact clearance >= radius, certified from samples by the 1-Lipschitz bound
        ``c_i + c_{i+1} >= 2 r + step`` on each pair of neighbouring samples."""
        s = p.shape[0]
        length = np.hypot(q[:, 0] - p[:, 0], q[:, 1] - p[:, 1])
        n = np.maximum(1, np.ceil(length * 10.0).astype(np.int64))  # steps of <= cell / 10
        seg = np.repeat(np.arange(s), n + 1)
        first = np.cumsum(n + 1) - (n + 1)
        frac = (np.arange(seg.size) - first[seg]) / n[seg]
        pts_uv = p[seg] + frac[:, None] * (q[seg] - p[seg])
        c = self._clearance(np.asarray(self.origin) + pts_uv * self.cell, discs)
        step = (length / n) * self.cell
        pair = c[:-1] + c[1:] >= 2.0 * self.radius + step[seg[:-1]]
        bad = ~pair & (seg[:-1] == seg[1:])
        out: BoolArray = np.bincount(seg[:-1][bad], minlength=s) == 0
        return out

    def _smooth(self, uv: Array, pad: BoolArray) -> Array:
        """Greedy line-of-sight smoothing of the cell-centre path ``uv (L, 2)`` (grid
        coordinates): from each kept waypoint jump to the farthest later path cell whose
        straight segment crosses only free cells (checked exactly by :meth:`_clear`).

        Candidates are probed at doubling distances along the path (up to ``_GALLOP``
        cells, then on to the last cell only if that probe is visible), each batch in one
        vectorised check; the gap after the farthest visible probe is then refined
        ``_REFINE`` candidates at a time. So a visible cell hidden beyond a blocked probe
        may be missed: the result is always safe, sometimes a waypoint longer than the
        exact greedy.
        """
        m = uv.shape[0]
        keep = [0]
        i = 0
        while i < m - 1:
            best, nxt = i + 1, m
            reach = 2
            while True:
                far = min(m - 1, i + _GALLOP) if reach == 2 else m - 1
                steps = [i + d for d in _powers(reach, far - i)]
                cand = np.array(steps + ([far] if steps[-1:] != [far] else []), dtype=np.int64)
                seen = np.flatnonzero(
                    self._clear(np.broadcast_to(uv[i], (cand.size, 2)), uv[cand], pad)
                )
                if seen.size:
                    k = int(seen[-1])
                    best = max(best, int(cand[k]))
                    nxt = int(cand[k + 1]) if k + 1 < cand.size else m
                else:
                    nxt = int(cand[0])
                if best < far or far == m - 1 or nxt < m:
                    break
                reach = 2 * _GALLOP  # the whole first batch was visible: probe farther
            while nxt > best + 1 and nxt < m:
                n_gap = nxt - best - 1
                if n_gap <= _REFINE:
                    gap = np.arange(best + 1, nxt, dtype=np.int64)
                else:
                    gap = np.unique(
                        np.linspace(best + 1, nxt - 1, _REFINE).round().astype(np.int64)
                    )
                seen = np.flatnonzero(
                    self._clear(np.broadcast_to(uv[i], (gap.size, 2)), uv[gap], pad)
                )
                if seen.size:
                    k = int(seen[-1])
                    best = int(gap[k])
                    nxt = int(gap[k + 1]) if k + 1 < gap.size else nxt
                else:
                    nxt = int(gap[0])
                if n_gap <= _REFINE:
                    break
            keep.append(best)
            i = best
        out: Array = uv[keep]
        return out

    def _halve(self, uv: Array, pad: BoolArray) -> Array:
        """Line-of-sight smoothing of the cell-centre path ``uv (L, 2)`` by halving: each
        round drops, in one vectorised check, every ``run`` consecutive interior waypoints
        (at alternate positions) whose outer neighbours see each other along a segment
        crossing only free cells. Single waypoints go first, odd positions then even; when
        neither parity drops any, runs of 2 and then ``_RUNS`` waypoints are tried (a bend
        round a rounded corner needs that), and any drop starts over with single ones.
        About ``log2(L)`` checks for the first phase (the greedy needs about two per kept
        waypoint)."""
        keep = np.arange(uv.shape[0])
        run, phase, idle = 1, 0, 0
        while keep.size > run + 1:
            # Runs [at, at + run) at stride run + 1 (offset by ``phase``) never touch each
            # other's outer neighbours, so all the visible ones can go at once.
            at = np.arange(1 + phase, keep.size - run, run + 1)
            seen = self._clear(uv[keep[at - 1]], uv[keep[at + run]], pad) if at.size else at
            if at.size and np.any(seen):
                drop = (at[seen][:, None] + np.arange(run)).ravel()
                keep = np.delete(keep, drop)
                run, phase, idle = 1, 0, 0
                continue
            idle += 1
            phase = (phase + 1) % (run + 1)
            if idle > run:  # every offset of this run length failed: try longer runs
                if run == _RUNS:
                    break
                run, phase, idle = run + 1, 0, 0
        out: Array = uv[keep]
        return out

    def _ends(
        self,
        uv: Array,
        ends_uv: Array,
        pad: BoolArray,
        links: tuple[bool, bool],
        discs: Array,
    ) -> list[Array]:
        """The waypoints (grid coordinates) from the exact start to the exact goal
        ``ends_uv (2, 2)`` around the smoothed cell path ``uv (L, 2)``: the first (last) cell
        centre is dropped when the segment from the start (to the goal) to the next
        waypoint stays free, and kept otherwise. ``links``: the start's (goal's) own cell is
        blocked, so segments from it are checked on the exact clearance instead."""
        s, g = ends_uv[0], ends_uv[1]
        pts = [s, *uv, g]

        def free(a: int, b: int) -> bool:
            p, q = pts[a][None, :], pts[b][None, :]
            if (a == 0 and links[0]) or (b == len(pts) - 1 and links[1]):
                return bool(self._certified(p, q, discs)[0])
            return bool(self._clear(p, q, pad)[0])

        if free(0, 2):
            del pts[1]
        if (
            len(pts) > 2
            and not (len(pts) == 3 and uv.shape[0] == 1)
            and free(len(pts) - 3, len(pts) - 1)
        ):
            del pts[-2]
        return pts

    def _clear(self, p: Array, q: Array, pad: BoolArray) -> BoolArray:
        """``(S,)``: segment ``p[s] -> q[s]`` (grid coordinates ``(S, 2)``, on the grid)
        crosses only free cells of ``pad``. Exact, not sampled: the cells on both sides of
        every crossing of a grid line are checked (all four around a grid vertex, so a
        diagonal step never cuts a corner); every piece of the segment between two events
        lies in one of them (or, with no crossing at all, in the cells of its ends, which
        are checked then). Every point of a free cell keeps ``radius`` clearance."""
        s = p.shape[0]
        w2 = self.shape[1] + 2
        # One line per segment and axis, ``a`` the coordinate whose grid lines are crossed:
        # lines 0..S-1 cross u = k (a = u, b = w), lines S..2S-1 cross w = k.
        x = np.concatenate(
            (np.concatenate((p, q), axis=1), np.concatenate((p[:, ::-1], q[:, ::-1]), axis=1))
        )
        a0, b0, a1, b1 = x.T  # (2S,) each
        k0 = np.floor(np.minimum(a0, a1)) + 1.0
        span = np.ceil(np.maximum(a0, a1)) - k0
        count = np.maximum(span, 0.0, out=span).astype(np.int64)  # lines strictly between
        cum = count.cumsum()
        total = int(cum[-1])
        bad = np.zeros(2 * s, dtype=np.bool_)
        if total:
            line = np.repeat(np.arange(2 * s), count)
            k = np.repeat(k0 - (cum - count), count)
            k += np.arange(total)  # the line a = k of each crossing
            slope = (b1 - b0) / (a1 - a0 + (count == 0))
            b = (k - a0[line]) * slope[line]
            b += b0[line]  # where the crossing is along b
            n0 = int(cum[s - 1])
            ki = k.astype(np.int64)
            row = np.floor(b + _TOL).astype(np.int64)
            cell = np.empty(total, dtype=np.int64)  # padded flat index of the cell a = k
            cell[:n0] = (row[:n0] + 1) * w2 + ki[:n0] + 1
            cell[n0:] = (ki[n0:] + 1) * w2 + row[n0:] + 1
            sa = np.full(total, w2, dtype=np.int64)  # flat stride along a
            sa[:n0] = 1
            hit = pad[cell] | pad[cell - sa]  # and the cell a = k - 1
            vertex = np.flatnonzero(np.ceil(b - _TOL) - 1.0 != row)
            if vertex.size:  # on a grid vertex: the two cells of the row below as well
                under = cell[vertex] - (w2 + 1 - sa[vertex])
                hit[vertex] |= pad[under] | pad[under - sa[vertex]]
            bad[line[hit]] = True
        out: BoolArray = ~(bad[:s] | bad[s:])
        none = (count[:s] == 0) & (count[s:] == 0)
        if none.any():  # a segment inside one cell: check the cells of both ends
            e = np.concatenate([p[none], q[none]])
            cells = [
                (np.floor(e[:, 1] + f) + 1.0) * w2 + np.floor(e[:, 0] + g) + 1.0
                for f in (_TOL, -_TOL)
                for g in (_TOL, -_TOL)
            ]
            stuck = np.asarray(pad[np.stack(cells, axis=1).astype(np.int64)].any(axis=1))
            m = int(np.count_nonzero(none))
            out[none] &= ~(stuck[:m] | stuck[m:])
        return out


def _corners(uv: Array) -> Array:
    """The cell path ``uv (L, 2)`` without the interior points of its straight runs (where
    the step direction does not change): the same polyline, far fewer waypoints for the
    smoothing to test."""
    if uv.shape[0] < 3:
        return uv
    step = np.diff(uv, axis=0)
    turn = np.any(step[1:] != step[:-1], axis=1)
    keep = np.concatenate(([True], turn, [True]))
    out: Array = uv[keep]
    return out


def _best_first(nf: memoryview, start: int, goal: int, w2: int) -> IntArray | None:
    """Best-first search on the padded flat grid from ``start`` to ``goal`` with the NF1
    value ``nf`` as the priority (heapq; ties: first pushed first); 8-connected, a diagonal
    move only when both orthogonal neighbours are free. Returns the cells ``(L,)`` in order
    (None if the goal is never popped).

    The textbook search: every unvisited free neighbour is pushed, marked when pushed.
    :func:`_descend` gives the same cells faster; this is its fallback and reference.
    """
    parent = {start: -1}
    heap = [(nf[start], 0, start)]
    count = 1
    while heap:
        _, _, c = heapq.heappop(heap)
        if c == goal:
            cells = [goal]
            while cells[-1] != start:
                cells.append(parent[cells[-1]])
            return np.array(cells[::-1], dtype=np.int64)
        for nb, a, b in _moves(c, w2):
            u = nf[nb]
            if u < NF1_UNREACHED and nb not in parent:
                if a and not (nf[a] < NF1_UNREACHED and nf[b] < NF1_UNREACHED):
                    continue
                parent[nb] = c
                heapq.heappush(heap, (u, count, nb))
                count += 1
    return None


def _moves(c: int, w2: int) -> tuple[tuple[int, int, int], ...]:
    """The 8 moves from padded flat cell ``c`` in search order: ``(cell, side, side)`` with
    the two orthogonal cells a diagonal move passes between (``0, 0`` for orthogonal)."""
    return (
        (c + 1, 0, 0),
        (c - 1, 0, 0),
        (c + w2, 0, 0),
        (c - w2, 0, 0),
        (c + 1 + w2, c + 1, c + w2),
        (c + 1 - w2, c + 1, c - w2),
        (c - 1 + w2, c - 1, c + w2),
        (c - 1 - w2, c - 1, c - w2),
    )


def _descend(nf: memoryview, start: int, goal: int, w2: int) -> IntArray | None:
    """The cells ``(L,)`` :func:`_best_first` pops, found as a steepest descent: from each
    cell the first (in move order) of its lowest strictly lower neighbours. None if some
    cell has no lower neighbour (impossible with an exact NF1).

    Why they agree with an exact NF1: every free cell of value ``v > 0`` has a neighbour of
    value ``v - 1``, so the pops strictly decrease; when cell ``c`` of value ``v`` is popped
    every heap entry is ``>= v``, so the next pop is one of the neighbours ``c`` just pushed
    below ``v`` (none of them can have been pushed before: it would have been popped before
    ``c``), the first pushed among the lowest, and its parent is ``c``.
    """
    inf = NF1_UNREACHED
    cells = [start]
    c = start
    v = nf[c]
    while c != goal:
        best, low = -1, v
        e, west, n, s = nf[c + 1], nf[c - 1], nf[c + w2], nf[c - w2]
        if e < low:
            best, low = c + 1, e
        if west < low:
            best, low = c - 1, west
        if n < low:
            best, low = c + w2, n
        if s < low:
            best, low = c - w2, s
        if e < inf:
            if n < inf and nf[c + 1 + w2] < low:
                best, low = c + 1 + w2, nf[c + 1 + w2]
            if s < inf and nf[c + 1 - w2] < low:
                best, low = c + 1 - w2, nf[c + 1 - w2]
        if west < inf:
            if n < inf and nf[c - 1 + w2] < low:
                best, low = c - 1 + w2, nf[c - 1 + w2]
            if s < inf and nf[c - 1 - w2] < low:
                best, low = c - 1 - w2, nf[c - 1 - w2]
        if best < 0:
            return None
        c, v = best, low
        cells.append(c)
    return np.array(cells, dtype=np.int64)


def _powers(first: int, limit: int) -> list[int]:
    """``first, 2 * first, 4 * first, ...`` up to ``limit`` (inclusive)."""
    out = []
    d = first
    while d <= limit:
        out.append(d)
        d *= 2
    return out


def _discs(extra: Sequence[tuple[float, float, float]]) -> Array:
    """The extra discs as ``(K, 3)`` rows ``(x, z, radius)``, checked finite, radius >= 0."""
    discs = np.asarray(extra, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(discs)) or np.any(discs[:, 2] < 0.0):
        raise ValueError("extra discs must be finite (x, z, radius) with radius >= 0")
    return discs


def _bounding_box(obstacle: object) -> tuple[float, float, float, float] | None:
    """``(xmin, zmin, xmax, zmax)`` holding the obstacle (None for unknown kinds)."""
    if isinstance(obstacle, Circle):
        return (
            obstacle.x - obstacle.r,
            obstacle.z - obstacle.r,
            obstacle.x + obstacle.r,
            (obstacle.z + obstacle.r),
        )
    if isinstance(obstacle, Box):
        return obstacle.xmin, obstacle.zmin, obstacle.xmax, obstacle.zmax
    if isinstance(obstacle, Polygon) and obstacle.points:
        v = np.asarray(obstacle.points, dtype=np.float64)
        return (
            float(v[:, 0].min()),
            float(v[:, 1].min()),
            float(v[:, 0].max()),
            float(v[:, 1].max()),
        )
    return None


def _fmt(p: Array) -> str:
    return f"({p[0]:.3f}, {p[1]:.3f})"
