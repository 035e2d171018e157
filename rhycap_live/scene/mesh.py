"""Triangle meshes as arrays, and the primitives the scene is built from.

Shapes: ``V`` vertices, ``T`` triangles. ``positions (V, 3)`` metres, ``normals (V, 3)`` unit,
``colours (V, 3)`` linear RGB in 0..1, ``indices (T, 3)`` counter-clockwise seen from outside.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

F32 = NDArray[np.float32]


@dataclass(frozen=True)
class Mesh:
    """An indexed triangle mesh with a colour per vertex."""

    positions: F32
    normals: F32
    colours: F32
    indices: NDArray[np.uint32]

    @property
    def vertices(self) -> int:
        return int(self.positions.shape[0])

    def transformed(self, matrix: NDArray[np.float64]) -> Mesh:
        """This mesh moved by the affine ``matrix (4, 4)`` (normals by its inverse transpose)."""
        m = np.asarray(matrix, dtype=np.float64)
        pos = self.positions @ m[:3, :3].T + m[:3, 3]
        nrm = self.normals @ np.linalg.inv(m[:3, :3])
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        return Mesh(pos.astype(np.float32), nrm.astype(np.float32), self.colours, self.indices)

    def coloured(self, rgb: Sequence[float]) -> Mesh:
        """This mesh in one colour."""
        colours = np.broadcast_to(np.asarray(rgb, np.float32), self.positions.shape).copy()
        return Mesh(self.positions, self.normals, colours, self.indices)


def merge(meshes: Sequence[Mesh]) -> Mesh:
    """One mesh holding all of ``meshes`` (indices renumbered)."""
    offsets = np.cumsum([0] + [m.vertices for m in meshes[:-1]])
    return Mesh(
        np.concatenate([m.positions for m in meshes]).astype(np.float32),
        np.concatenate([m.normals for m in meshes]).astype(np.float32),
        np.concatenate([m.colours for m in meshes]).astype(np.float32),
        np.concatenate([m.indices + o for m, o in zip(meshes, offsets, strict=True)]).astype(
            np.uint32
        ),
    )


def _grid_indices(rows: int, cols: int, wrap: bool) -> NDArray[np.uint32]:
    """Two triangles per quad of a ``rows x cols`` vertex grid (columns wrap if ``wrap``)."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(cols if wrap else cols - 1), indexing="ij")
    a = r * cols + c
    b = r * cols + (c + 1) % cols
    d = (r + 1) * cols + c
    e = (r + 1) * cols + (c + 1) % cols
    tris = np.stack([np.stack([a, d, b], -1), np.stack([b, d, e], -1)], axis=2)
    return tris.reshape(-1, 3).astype(np.uint32)


def _mesh(pos: NDArray[np.float64], nrm: NDArray[np.float64], idx: NDArray[np.uint32]) -> Mesh:
    return Mesh(
        pos.astype(np.float32),
        nrm.astype(np.float32),
        np.ones_like(pos, dtype=np.float32),
        idx.astype(np.uint32),
    )


def uv_sphere(radius: float = 1.0, rings: int = 12, segments: int = 16) -> Mesh:
    """A sphere centred on the origin (white)."""
    theta = np.linspace(0.0, np.pi, rings + 1)[:, None]
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)[None, :]
    n = np.stack(
        np.broadcast_arrays(
            np.sin(theta) * np.sin(phi), np.cos(theta), np.sin(theta) * np.cos(phi)
        ),
        axis=-1,
    ).reshape(-1, 3)
    return _mesh(radius * n, n, _grid_indices(rings + 1, segments, wrap=True))


def tapered_tube(r0: float, r1: float, segments: int = 12, caps: bool = True) -> Mesh:
    """A tube along +y from y = 0 (radius ``r0``) to y = 1 (radius ``r1``), with round-ish
    flat caps: scaled along y it becomes a limb between two joints (white)."""
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([np.sin(phi), np.zeros_like(phi), np.cos(phi)], axis=-1)
    slope = (r0 - r1) / 1.0
    side_n = ring + np.array([0.0, slope, 0.0])
    side_n /= np.linalg.norm(side_n, axis=1, keepdims=True)
    pos = np.concatenate([r0 * ring, r1 * ring + [0.0, 1.0, 0.0]])
    nrm = np.concatenate([side_n, side_n])
    meshes = [_mesh(pos, nrm, _grid_indices(2, segments, wrap=True)[:, [0, 2, 1]])]
    if caps:
        for y, r, up in ((0.0, r0, -1.0), (1.0, r1, 1.0)):
            centre = np.array([[0.0, y, 0.0]])
            cap_pos = np.concatenate([centre, r * ring + [0.0, y, 0.0]])
            cap_n = np.tile([0.0, up, 0.0], (segments + 1, 1))
            k = np.arange(segments)
            tri = np.stack([np.zeros(segments, int), 1 + k, 1 + (k + 1) % segments], -1)
            if up < 0:
                tri = tri[:, [0, 2, 1]]
            meshes.append(_mesh(cap_pos, cap_n, tri.astype(np.uint32)))
    return merge(meshes)


def box(size: Sequence[float], centre: Sequence[float] = (0.0, 0.0, 0.0)) -> Mesh:
    """An axis-aligned box (white), flat-shaded (4 vertices a face)."""
    half = np.asarray(size, np.float64) / 2.0
    c = np.asarray(centre, np.float64)
    faces = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u = np.roll(np.eye(3)[axis], 1)
            v = np.cross(n, u)
            corners = np.array([-u - v, u - v, u + v, -u + v]) + n
            pos = c + corners * half
            faces.append(
                _mesh(pos, np.tile(n, (4, 1)), np.array([[0, 1, 2], [0, 2, 3]], np.uint32))
            )
    return merge(faces)


def disc(radius: float = 1.0, segments: int = 32) -> Mesh:
    """A flat disc in the xz plane facing +y (white); its centre vertex first."""
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    pos = np.concatenate([[[0.0, 0.0, 0.0]], np.stack([np.sin(phi), 0 * phi, np.cos(phi)], -1)])
    k = np.arange(segments)
    tri = np.stack([np.zeros(segments, int), 1 + k, 1 + (k + 1) % segments], -1)
    return _mesh(radius * pos, np.tile([0.0, 1.0, 0.0], (segments + 1, 1)), tri.astype(np.uint32))
