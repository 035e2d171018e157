"""The stage as meshes: a wooden stage with a red carpet, the obstacles as lacquered props,
and the goal: the "Chin" (the greens a lion plucks) with a butterfly fluttering over it.

Units: metres; the floor is the plane y = 0, stage points are ``(x, z)``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..core.stage import Box, Circle, Obstacle, Polygon, Stage
from .mesh import Mesh, box, merge, tapered_tube, uv_sphere

Array = NDArray[np.float64]

WOOD = (0.42, 0.22, 0.09)
WOOD_DARK = (0.30, 0.15, 0.06)
CARPET = (0.36, 0.015, 0.02)
CARPET_BORDER = (0.80, 0.55, 0.08)
LACQUER = (0.45, 0.04, 0.03)
GOLD = (0.85, 0.60, 0.12)
GREENS = (0.16, 0.50, 0.08)
ENVELOPE = (0.80, 0.05, 0.04)
WING = (0.95, 0.55, 0.08)
WING_EDGE = (0.08, 0.05, 0.04)

#: Height of the props standing for obstacles, metres.
PROP_HEIGHT = {"circle": 0.55, "box": 0.45, "polygon": 0.35}


def prop_height(obstacle: Obstacle) -> float:
    """How tall the prop standing for ``obstacle`` is, metres."""
    if isinstance(obstacle, Circle):
        return PROP_HEIGHT["circle"]
    return PROP_HEIGHT["box" if isinstance(obstacle, Box) else "polygon"]


#: How far the wooden stage reaches past the stage bounds, and its thickness, metres.
STAGE_MARGIN, STAGE_THICKNESS = 0.6, 0.12
#: Bones of the goal model: the greens, the butterfly's body, its left and right wings.
GOAL_BONES = 4


def stage_mesh(stage: Stage) -> Mesh:
    """The floor and every obstacle, in world coordinates."""
    xmin, zmin, xmax, zmax = stage.bounds
    return merge([floor_mesh((xmin, zmin, xmax, zmax)), *(prop_mesh(o) for o in stage.obstacles)])


def floor_mesh(bounds: tuple[float, float, float, float]) -> Mesh:
    """Planks under the whole stage (and a margin), a red carpet with a gold border on it."""
    xmin, zmin, xmax, zmax = bounds
    x0, x1 = xmin - STAGE_MARGIN, xmax + STAGE_MARGIN
    z0, z1 = zmin - STAGE_MARGIN, zmax + STAGE_MARGIN
    planks = []
    width = 0.3
    count = max(1, math.ceil((x1 - x0) / width))
    width = (x1 - x0) / count
    for k in range(count):
        shade = 0.85 + 0.3 * ((k * 7919) % 13) / 13.0
        colour = tuple(c * shade for c in (WOOD if k % 2 else WOOD_DARK))
        centre = (x0 + (k + 0.5) * width, -STAGE_THICKNESS / 2, (z0 + z1) / 2)
        planks.append(box((width * 0.97, STAGE_THICKNESS, z1 - z0), centre).coloured(colour))
    cx, cz = (xmin + xmax) / 2, (zmin + zmax) / 2
    carpet = [
        box((xmax - xmin, 0.01, zmax - zmin), (cx, 0.004, cz)).coloured(CARPET_BORDER),
        box((xmax - xmin - 0.3, 0.01, zmax - zmin - 0.3), (cx, 0.006, cz)).coloured(CARPET),
    ]
    return merge(planks + carpet)


def prop_mesh(obstacle: Obstacle) -> Mesh:
    """An obstacle as a prop: a lacquered drum stool (circle), a chest (box), a low wall
    (polygon), each with a gold top."""
    if isinstance(obstacle, Circle):
        h = prop_height(obstacle)
        r = obstacle.r
        body = tapered_tube(r, r * 0.92, segments=24).transformed(_scale_y(h))
        top = tapered_tube(r * 0.95, r * 0.95, segments=24).transformed(
            _translate(0, h, 0) @ _scale_y(0.02)
        )
        parts = [body.coloured(LACQUER), top.coloured(GOLD)]
        return merge(parts).transformed(_translate(obstacle.x, 0.0, obstacle.z))
    if isinstance(obstacle, Box):
        h = prop_height(obstacle)
        w, d = obstacle.xmax - obstacle.xmin, obstacle.zmax - obstacle.zmin
        cx, cz = (obstacle.xmin + obstacle.xmax) / 2, (obstacle.zmin + obstacle.zmax) / 2
        return merge(
            [
                box((w, h, d), (cx, h / 2, cz)).coloured(LACQUER),
                box((w * 1.02, 0.03, d * 1.02), (cx, h, cz)).coloured(GOLD),
            ]
        )
    return prism(obstacle, prop_height(obstacle))


def prism(polygon: Polygon, height: float) -> Mesh:
    """The polygon extruded from the floor to ``height``: lacquered sides, a gold top."""
    p = np.asarray(polygon.points, np.float64)
    if _signed_area(p) < 0:  # counter-clockwise seen from above (+y): x right is -x here
        p = p[::-1]
    n = len(p)
    a, b = p, np.roll(p, -1, axis=0)
    sides = []
    for (ax, az), (bx, bz) in zip(a, b, strict=True):
        edge = np.array([bx - ax, bz - az])
        normal = np.array([edge[1], 0.0, -edge[0]])
        normal /= max(np.linalg.norm(normal), 1e-12)
        pos = np.array([[ax, 0, az], [bx, 0, bz], [bx, height, bz], [ax, height, az]])
        sides.append(_quad(pos, normal, LACQUER))
    top_pos = np.column_stack([p[:, 0], np.full(n, height), p[:, 1]])
    tris = ear_clip(p)
    top = Mesh(
        top_pos.astype(np.float32),
        np.tile(np.array([0, 1, 0], np.float32), (n, 1)),
        np.tile(np.array(GOLD, np.float32), (n, 1)),
        tris[:, [0, 2, 1]].astype(np.uint32),
    )
    return merge([*sides, top])


def _quad(pos: Array, normal: Array, colour: tuple[float, float, float]) -> Mesh:
    tri = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    # keep the winding counter-clockwise seen from the side the normal points to
    face = np.cross(pos[1] - pos[0], pos[2] - pos[0])
    if np.dot(face, normal) < 0:
        tri = tri[:, [0, 2, 1]]
    return Mesh(
        pos.astype(np.float32),
        np.tile(normal.astype(np.float32), (4, 1)),
        np.tile(np.array(colour, np.float32), (4, 1)),
        tri,
    )


def _signed_area(p: Array) -> float:
    x, z = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z))


def ear_clip(points: Array) -> NDArray[np.uint32]:
    """Triangles ``(n - 2, 3)`` of a simple polygon ``points (n, 2)`` with positive signed
    area (ear clipping; fine for the few dozen corners of a stage wall)."""
    remaining = list(range(len(points)))
    out: list[tuple[int, int, int]] = []

    def cross(o: Array, a: Array, b: Array) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    guard = 0
    while len(remaining) > 3 and guard < 10 * len(points) ** 2:
        guard += 1
        m = len(remaining)
        for k in range(m):
            i, j, l_ = remaining[k - 1], remaining[k], remaining[(k + 1) % m]
            a, b, c = points[i], points[j], points[l_]
            if cross(a, b, c) <= 1e-12:
                continue  # a reflex corner is no ear
            if any(
                cross(a, b, points[q]) >= 0
                and cross(b, c, points[q]) >= 0
                and cross(c, a, points[q]) >= 0
                for q in remaining
                if q not in (i, j, l_)
            ):
                continue
            out.append((i, j, l_))
            remaining.pop(k)
            break
        else:
            break  # degenerate: fan the rest
    for k in range(1, len(remaining) - 1):
        out.append((remaining[0], remaining[k], remaining[k + 1]))
    return np.array(out, np.uint32).reshape(-1, 3)


def _translate(x: float, y: float, z: float) -> Array:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def _scale_y(s: float) -> Array:
    return np.diag([1.0, s, 1.0, 1.0])


def goal_model() -> tuple[Mesh, NDArray[np.float32]]:
    """The goal: the greens (a lettuce with a red envelope on a small stand) and a
    butterfly; returns the mesh and each vertex's bone ``(V,)`` (see ``GOAL_BONES``)."""
    leaves = []
    for k in range(9):
        a = 2 * math.pi * k / 9
        r = 0.0 if k == 0 else 0.09
        leaves.append(
            uv_sphere(0.11 if k == 0 else 0.08, 8, 10)
            .transformed(_translate(r * math.cos(a), 0.62 + 0.03 * (k % 2), r * math.sin(a)))
            .coloured(tuple(c * (0.8 + 0.05 * (k % 4)) for c in GREENS))
        )
    stand = tapered_tube(0.03, 0.02, 8).transformed(_scale_y(0.55)).coloured(WOOD_DARK)
    foot = tapered_tube(0.14, 0.12, 16).transformed(_scale_y(0.04)).coloured(WOOD_DARK)
    envelope = box((0.1, 0.14, 0.02), (0.0, 0.5, 0.12)).coloured(ENVELOPE)
    greens = merge([stand, foot, envelope, *leaves])
    body = uv_sphere(1.0, 6, 8).transformed(np.diag([0.012, 0.012, 0.05, 1.0])).coloured(WING_EDGE)
    wings = [_wing(side) for side in (1.0, -1.0)]
    meshes = [greens, body, *wings]
    bones = np.concatenate(
        [np.full(m.vertices, float(b), np.float32) for b, m in enumerate(meshes)]
    )
    return merge(meshes), bones


def _wing(side: float) -> Mesh:
    """One wing: two lobes in the xz plane reaching towards ``side`` x, double-sided."""
    outline = np.array(
        [[0.0, 0.03], [0.07, 0.08], [0.1, 0.02], [0.06, -0.02], [0.08, -0.06], [0.02, -0.04]]
    )
    outline[:, 0] *= side
    n = len(outline)
    pos = np.column_stack([outline[:, 0], np.zeros(n), outline[:, 1]])
    centre = np.array([[0.0, 0.0, 0.0]])
    pos = np.concatenate([centre, pos])
    colours = np.concatenate([[WING_EDGE], np.tile(WING, (n, 1))]).astype(np.float32)
    k = np.arange(n)
    tri = np.stack([np.zeros(n, int), 1 + k, 1 + (k + 1) % n], -1)[:-1]
    tri = np.concatenate([tri, tri[:, [0, 2, 1]]]).astype(np.uint32)
    return Mesh(
        pos.astype(np.float32), np.tile(np.array([0, 1, 0], np.float32), (n + 1, 1)), colours, tri
    )


def goal_bones(goals: Array, t: float) -> Array:
    """``(G, GOAL_BONES, 4, 4)`` world matrices of the goals at ``goals (G, 2)`` at time
    ``t`` seconds: the greens stand still; the butterfly circles above them, bobbing, its
    wings beating at about 7 Hz. Each goal's butterfly keeps its own phase."""
    g = goals.shape[0]
    phase = np.arange(g) * 2.1 + t * 1.1
    out = np.tile(np.eye(4), (g, GOAL_BONES, 1, 1))
    out[:, 0, 0, 3], out[:, 0, 2, 3] = goals[:, 0], goals[:, 1]
    radius = 0.45
    bx = goals[:, 0] + radius * np.cos(phase)
    bz = goals[:, 1] + radius * np.sin(phase)
    by = 1.15 + 0.12 * np.sin(2.3 * phase)
    heading = np.arctan2(-np.sin(phase), np.cos(phase))  # along the circle, anticlockwise
    c, s = np.cos(heading), np.sin(heading)
    body = np.tile(np.eye(4), (g, 1, 1))
    body[:, 0, 0], body[:, 0, 2], body[:, 2, 0], body[:, 2, 2] = c, s, -s, c
    body[:, :3, 3] = np.column_stack([bx, by, bz])
    flap = 0.9 * np.sin(2 * math.pi * 7.0 * t + np.arange(g))
    out[:, 1] = body
    for bone, sign in ((2, 1.0), (3, -1.0)):
        a = sign * flap
        wing = np.tile(np.eye(4), (g, 1, 1))
        wing[:, 1, 1], wing[:, 1, 0], wing[:, 0, 1], wing[:, 0, 0] = (
            np.cos(a),
            np.sin(a),
            -np.sin(a),
            np.cos(a),
        )
        out[:, bone] = body @ wing
    return out
