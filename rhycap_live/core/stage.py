"""The stage: its bounds, obstacles and the lions that start on it (parsed in ``formats.stage``).

Units: metres on the floor plane ``(x, z)``; headings in radians (0 faces +z, positive turns
towards +x). Shapes: ``points (M, 2)`` as ``(x, z)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from .script import ScriptAction

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Circle:
    """A round obstacle: centre ``(x, z)`` and radius ``r``, metres."""

    x: float
    z: float
    r: float

    def distance(self, points: Array) -> Array:
        """Signed distance ``(M,)`` from ``points (M, 2)``: negative inside."""
        out: Array = np.hypot(points[:, 0] - self.x, points[:, 1] - self.z) - self.r
        return out


@dataclass(frozen=True)
class Box:
    """An axis-aligned rectangle ``[xmin, xmax] x [zmin, zmax]``, metres."""

    xmin: float
    zmin: float
    xmax: float
    zmax: float

    def distance(self, points: Array) -> Array:
        """Signed distance ``(M,)`` from ``points (M, 2)``: negative inside."""
        cx, cz = 0.5 * (self.xmin + self.xmax), 0.5 * (self.zmin + self.zmax)
        hx, hz = 0.5 * (self.xmax - self.xmin), 0.5 * (self.zmax - self.zmin)
        qx = np.abs(points[:, 0] - cx) - hx
        qz = np.abs(points[:, 1] - cz) - hz
        outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qz, 0.0))
        inside = np.minimum(np.maximum(qx, qz), 0.0)
        out: Array = outside + inside
        return out


@dataclass(frozen=True)
class Polygon:
    """A simple polygon given by its vertices ``(x, z)`` in order (either winding)."""

    points: tuple[tuple[float, float], ...]

    def distance(self, points: Array) -> Array:
        """Signed distance ``(M,)`` from ``points (M, 2)``: negative inside (even-odd rule)."""
        v = np.asarray(self.points, dtype=np.float64)
        a, b = v, np.roll(v, -1, axis=0)  # edges a -> b, (E, 2)
        p = points[:, None, :]  # (M, 1, 2)
        ab = b - a
        t = np.clip(np.sum((p - a) * ab, axis=2) / np.sum(ab * ab, axis=1), 0.0, 1.0)
        closest = a + t[:, :, None] * ab
        dist = np.min(np.linalg.norm(p - closest, axis=2), axis=1)
        px, pz = points[:, 0:1], points[:, 1:2]
        ax, az, bx, bz = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
        straddles = (az > pz) != (bz > pz)
        with np.errstate(divide="ignore", invalid="ignore"):
            cross_x = ax + (pz - az) * (bx - ax) / (bz - az)
        inside = np.sum(straddles & (px < cross_x), axis=1) % 2 == 1
        out: Array = np.where(inside, -dist, dist)
        return out


Obstacle = Circle | Box | Polygon


def obstacle_distance(obstacles: tuple[Obstacle, ...], points: Array) -> Array:
    """Distance ``(M,)`` from ``points (M, 2)`` to the nearest obstacle (negative inside one);
    ``inf`` when there are no obstacles."""
    return ObstacleTable(obstacles).distance(points)


class ObstacleTable:
    """A stage's obstacles made ready for many distance queries: the circles as one
    ``(C, 3)`` table ``(x, z, r)`` checked in one batch (a stage of many discs costs a few
    numpy calls, not a call per disc), the other shapes one by one."""

    def __init__(self, obstacles: tuple[Obstacle, ...]) -> None:
        circles = [o for o in obstacles if isinstance(o, Circle)]
        self.circles = np.array([(c.x, c.z, c.r) for c in circles], dtype=np.float64)
        self.others = tuple(o for o in obstacles if not isinstance(o, Circle))

    def distance(self, points: Array) -> Array:
        """:func:`obstacle_distance` of ``points (M, 2)``: ``(M,)`` metres."""
        out = np.full(points.shape[0], np.inf)
        if self.circles.shape[0]:
            x, z, r = self.circles.T
            # the same arithmetic per disc as ``Circle.distance``; the minimum is exact
            each = np.hypot(points[:, 0, None] - x, points[:, 1, None] - z) - r  # (M, C)
            out = np.minimum(out, each.min(axis=1))
        for obstacle in self.others:
            out = np.minimum(out, obstacle.distance(points))
        return out


@dataclass(frozen=True)
class GoalKey:
    """The goal moves to ``at (x, z)`` when ``beat`` quarter notes of the run have passed."""

    beat: float
    at: tuple[float, float]


@dataclass(frozen=True)
class LionSpec:
    """One lion of the troupe.

    Attributes:
        start: ``(x, z, heading)`` of the head dancer's pelvis, metres and radians.
        goal: the "Chin" ``(x, z)`` it makes for, or None to step where it faces.
        goal_keys: later goals, in beat order.
        finale: gesture actions played on arrival (columns relative to the arrival bar),
            or None for the default finale of ``core.navigation``.
    """

    start: tuple[float, float, float]
    goal: tuple[float, float] | None = None
    goal_keys: tuple[GoalKey, ...] = ()
    finale: tuple[ScriptAction, ...] | None = None


@dataclass(frozen=True)
class Stage:
    """A stage: ``bounds (xmin, zmin, xmax, zmax)``, planner ``cell`` size, obstacles, lions."""

    bounds: tuple[float, float, float, float]
    cell: float
    obstacles: tuple[Obstacle, ...] = ()
    lions: tuple[LionSpec, ...] = field(default_factory=lambda: (LionSpec((0.0, 0.0, 0.0)),))
    source: str = "<stage>"

    def edge_distance(self, points: Array) -> Array:
        """Distance ``(M,)`` from ``points (M, 2)`` to the stage edge (negative off stage)."""
        xmin, zmin, xmax, zmax = self.bounds
        out: Array = np.minimum.reduce(
            [points[:, 0] - xmin, xmax - points[:, 0], points[:, 1] - zmin, zmax - points[:, 1]]
        )
        return out

    def obstacle_distance(self, points: Array) -> Array:
        """:func:`obstacle_distance` of ``points (M, 2)`` on this stage's obstacle table
        (made once): ``(M,)`` metres."""
        return self._table.distance(points)

    def clearance(self, points: Array) -> Array:
        """Free room ``(M,)`` around ``points (M, 2)``: distance to the nearest obstacle or
        stage edge, metres (negative inside an obstacle or off the stage)."""
        out: Array = np.minimum(self.obstacle_distance(points), self.edge_distance(points))
        return out

    @cached_property
    def _table(self) -> ObstacleTable:
        return ObstacleTable(self.obstacles)
