"""Flat, see-through things on the floor: a blob shadow under each dancer, the planned paths
and a halo around each goal, as unlit RGBA triangles (every three vertices one triangle).

Shapes: ``positions (V, 3)`` metres (a hair above y = 0 so they sit on the carpet),
``colours (V, 4)`` linear RGB and alpha.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

SHADOW_RADIUS = 0.38
SHADOW_ALPHA = 0.45
PATH_WIDTH = 0.07
PATH_COLOUR = (1.0, 0.85, 0.35, 0.45)
_RING = 20
_LIFT = 0.012


def _fans(centres: Array, radii: Array, inner: Array, outer: Array) -> tuple[Array, Array]:
    """A triangle fan disc per centre ``(M, 2)``, colour ``inner (M, 4)`` at the middle
    fading to ``outer (M, 4)`` at the rim."""
    m = centres.shape[0]
    a = np.linspace(0.0, 2 * np.pi, _RING + 1)
    rim = np.stack([np.cos(a), np.sin(a)], -1)  # (R+1, 2)
    p0 = np.broadcast_to(centres[:, None, :], (m, _RING, 2))
    p1 = centres[:, None, :] + radii[:, None, None] * rim[None, :-1]
    p2 = centres[:, None, :] + radii[:, None, None] * rim[None, 1:]
    tri = np.stack([p0, p1, p2], axis=2).reshape(-1, 2)  # (M * R * 3, 2)
    pos = np.column_stack([tri[:, 0], np.full(tri.shape[0], _LIFT), tri[:, 1]])
    col = np.stack(
        [
            np.broadcast_to(inner[:, None], (m, _RING, 4)),
            np.broadcast_to(outer[:, None], (m, _RING, 4)),
            np.broadcast_to(outer[:, None], (m, _RING, 4)),
        ],
        axis=2,
    ).reshape(-1, 4)
    return pos, col


def shadows(pelvis: Array, heights: Array) -> tuple[Array, Array]:
    """Blob shadows under pelvises ``(N, 3)``: smaller and fainter the higher the dancer's
    pelvis is above its rest height ``heights (N,)`` (a jump lifts the shadow's owner)."""
    lift = np.clip(pelvis[:, 1] - heights, 0.0, 1.0)
    radii = SHADOW_RADIUS * (1.0 - 0.4 * lift)
    alpha = SHADOW_ALPHA * (1.0 - 0.6 * lift)
    n = pelvis.shape[0]
    inner = np.column_stack([np.zeros((n, 3)), alpha])
    outer = np.zeros((n, 4))
    return _fans(pelvis[:, [0, 2]], radii, inner, outer)


def paths(
    polylines: Sequence[Array], colour: tuple[float, float, float, float] = PATH_COLOUR
) -> tuple[Array, Array]:
    """Ribbons ``PATH_WIDTH`` wide along polylines (each ``(P, 2)`` floor points)."""
    pos_parts, col_parts = [np.zeros((0, 3))], [np.zeros((0, 4))]
    for line in polylines:
        if len(line) < 2:
            continue
        a, b = line[:-1], line[1:]
        d = b - a
        length = np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
        side = np.column_stack([-d[:, 1], d[:, 0]]) / length * (PATH_WIDTH / 2)
        quad = np.stack([a - side, a + side, b + side, a - side, b + side, b - side], axis=1)
        flat = quad.reshape(-1, 2)
        pos_parts.append(np.column_stack([flat[:, 0], np.full(len(flat), _LIFT), flat[:, 1]]))
        col_parts.append(np.tile(colour, (len(flat), 1)))
    return np.concatenate(pos_parts), np.concatenate(col_parts)


def halos(goals: Array, t: float) -> tuple[Array, Array]:
    """A soft golden glow on the floor under each goal ``(G, 2)``, pulsing at ~1 Hz."""
    g = goals.shape[0]
    pulse = 0.5 + 0.5 * np.sin(2 * np.pi * 0.9 * t + np.arange(g))
    inner = np.column_stack([np.tile([1.0, 0.8, 0.3], (g, 1)), 0.25 + 0.2 * pulse])
    outer = np.column_stack([np.tile([1.0, 0.6, 0.1], (g, 1)), np.zeros(g)])
    return _fans(goals, np.full(g, 0.6), inner, outer)
