"""Where the costume's cloth folds: triangles of its outer sheet that skinning turned over
or squashed.

A triangle of the sheet (``costume.sheet``'s grid, two a quad as ``mesh.surface`` winds
them) is **folded** in a skinned pose when

- it is turned over: its face normal points against the skinned normals of its corners
  (each the bind normal carried by that vertex's blended skinning matrix), so the cloth has
  crossed itself there; or
- it has collapsed: its area is under ``COLLAPSE`` of its area in the bind pose (linear
  blend skinning shrinks the cloth between two frames turned far apart; real cloth would
  buckle into a fold there).

Shapes: ``L`` lions, sheet ``(L, ROWS, COLUMNS, 3)`` world metres, ``T`` the sheet's
triangles with area in the bind pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .costume import sheet_triangles

Array = NDArray[np.float64]

#: A triangle whose area is under this fraction of its bind area has collapsed.
COLLAPSE = 0.3


@dataclass(frozen=True)
class Folds:
    """Per lion: ``count (L,)`` folded triangles, ``turned (L,)`` of them turned over,
    ``smallest (L,)`` the least area of any triangle as a fraction of its bind area."""

    count: NDArray[np.int_]
    turned: NDArray[np.int_]
    smallest: Array


def _faces(grid: Array) -> Array:
    """``(L, T, 3)`` area vectors (twice the area, along the face normal) of the sheet
    ``grid (L, ROWS, COLUMNS, 3)``'s triangles."""
    p = grid.reshape(grid.shape[0], -1, 3)
    t = sheet_triangles()
    return np.cross(p[:, t[:, 1]] - p[:, t[:, 0]], p[:, t[:, 2]] - p[:, t[:, 0]])


def folds(bind: Array, grid: Array, normals: Array) -> Folds:
    """The folds of the skinned sheets ``grid (L, ROWS, COLUMNS, 3)`` with skinned unit
    ``normals`` (same shape) against the bind sheet ``bind (ROWS, COLUMNS, 3)``."""
    rest = np.linalg.norm(_faces(np.asarray(bind, np.float64)[None]), axis=-1)[0]
    real = rest > 1e-10  # the rear's corners are points
    face = _faces(np.asarray(grid, np.float64))[:, real]
    t = sheet_triangles()[real]
    n = np.asarray(normals, np.float64).reshape(grid.shape[0], -1, 3)[:, t].sum(axis=2)
    turned = np.sum(face * n, axis=-1) < 0.0
    ratio = np.linalg.norm(face, axis=-1) / rest[real]
    folded = turned | (ratio < COLLAPSE)
    return Folds(
        count=folded.sum(axis=1),
        turned=turned.sum(axis=1),
        smallest=ratio.min(axis=1),
    )
