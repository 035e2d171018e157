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


def grid_indices(rows: int, cols: int, wrap: bool) -> NDArray[np.uint32]:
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
    return _mesh(radius * n, n, grid_indices(rings + 1, segments, wrap=True))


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
    meshes = [_mesh(pos, nrm, grid_indices(2, segments, wrap=True)[:, [0, 2, 1]])]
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
    """A flat disc in the xy plane facing +z (white); its centre vertex first."""
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(phi), np.sin(phi), 0 * phi], -1)
    pos = np.concatenate([[[0.0, 0.0, 0.0]], radius * ring])
    k = np.arange(segments)
    tri = np.stack([np.zeros(segments, int), 1 + k, 1 + (k + 1) % segments], -1)
    return _mesh(pos, np.tile([0.0, 0.0, 1.0], (segments + 1, 1)), tri.astype(np.uint32))


def vertex_normals(positions: NDArray[np.floating], indices: NDArray[np.integer]) -> F32:
    """``(V, 3)`` unit vertex normals: the area-weighted normals of the triangles around each
    vertex, facing the side the triangles wind counter-clockwise (+z for a vertex no triangle
    with area touches)."""
    p = np.asarray(positions, np.float64)
    tri = np.asarray(indices, np.int64)
    face = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    acc = np.zeros_like(p)
    for corner in range(3):
        np.add.at(acc, tri[:, corner], face)
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    out = np.where(length > 1e-20, acc / np.maximum(length, 1e-20), [0.0, 0.0, 1.0])
    return out.astype(np.float32)


def surface(
    points: NDArray[np.floating],
    colours: NDArray[np.floating] | None = None,
    wrap: bool = False,
) -> Mesh:
    """A smooth-shaded mesh through the vertex grid ``points (R, C, 3)`` (``colours (R, C, 3)``,
    white if None); the outside is the side ``d/dr x d/dc`` points to (rows then columns, as in
    ``uv_sphere``). Columns join the last to the first if ``wrap``."""
    rows, cols = points.shape[:2]
    pos = np.asarray(points, np.float64).reshape(-1, 3)
    idx = grid_indices(rows, cols, wrap)
    rgb = np.ones_like(pos) if colours is None else np.asarray(colours).reshape(-1, 3)
    return Mesh(pos.astype(np.float32), vertex_normals(pos, idx), rgb.astype(np.float32), idx)


def spikes(
    bases: NDArray[np.floating],
    tips: NDArray[np.floating],
    radii: NDArray[np.floating] | float,
    segments: int = 4,
    caps: bool = True,
) -> Mesh:
    """``P`` cones (fur tufts, teeth, horns) from the circles of ``radii (P,)`` metres around
    ``bases (P, 3)`` to the points ``tips (P, 3)`` (white), ``segments + 1`` vertices a cone,
    or ``segments + 2`` with ``caps``: a fan from a centre vertex that closes the base."""
    base = np.asarray(bases, np.float64).reshape(-1, 3)
    tip = np.asarray(tips, np.float64).reshape(-1, 3)
    p = base.shape[0]
    r = np.broadcast_to(np.asarray(radii, np.float64), (p,))
    axis = tip - base
    height = np.maximum(np.linalg.norm(axis, axis=1), 1e-9)
    w = axis / height[:, None]
    helper = np.where(np.abs(w[:, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    e1 = np.cross(helper, w)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(w, e1)
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    radial = np.cos(phi)[None, :, None] * e1[:, None] + np.sin(phi)[None, :, None] * e2[:, None]
    ring = base[:, None] + r[:, None, None] * radial
    side_n = radial + (r / height)[:, None, None] * w[:, None]
    side_n /= np.linalg.norm(side_n, axis=2, keepdims=True)
    parts_p = [ring, tip[:, None]]
    parts_n = [side_n, w[:, None]]
    k = np.arange(segments)
    one = np.stack([k, (k + 1) % segments, np.full(segments, segments)], -1)
    if caps:
        parts_p.append(base[:, None])
        parts_n.append(-w[:, None])
        centre = np.full(segments, segments + 1)
        one = np.concatenate([one, np.stack([centre, (k + 1) % segments, k], -1)])
    per = segments + (2 if caps else 1)
    pos = np.concatenate(parts_p, axis=1).reshape(-1, 3)
    nrm = np.concatenate(parts_n, axis=1).reshape(-1, 3)
    idx = one[None] + per * np.arange(p)[:, None, None]
    return _mesh(pos, nrm, idx.reshape(-1, 3).astype(np.uint32))


def flipped(mesh: Mesh) -> Mesh:
    """``mesh`` seen from the other side: winding and normals reversed (for linings)."""
    return Mesh(
        mesh.positions, -mesh.normals, mesh.colours, np.ascontiguousarray(mesh.indices[:, ::-1])
    )


def swept_tube(
    centres: NDArray[np.floating], radii: NDArray[np.floating], segments: int = 10
) -> Mesh:
    """A tube through the polyline ``centres (K, 3)`` with ring radii ``radii (K,)`` metres
    (white), smooth-shaded; an end whose radius is 0 closes in a point, any other end is
    open. For horns, tails, curved fur and ropes."""
    c = np.asarray(centres, np.float64)
    r = np.asarray(radii, np.float64)
    tangent = np.gradient(c, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    # rotation-minimising ring frames (double reflection would be exact; projection is
    # enough for the gentle curves this is used for)
    helper = np.array([0.0, 1.0, 0.0]) if abs(tangent[0, 1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.empty_like(c)
    prev = np.cross(helper, tangent[0])
    for k in range(len(c)):
        v = prev - tangent[k] * (prev @ tangent[k])
        e1[k] = v / np.linalg.norm(v)
        prev = e1[k]
    e2 = np.cross(tangent, e1)
    phi = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)[None, :, None]
    # rows along the tube, columns clockwise seen from the start: d/dr x d/dc points out
    radial = np.cos(phi) * e1[:, None] - np.sin(phi) * e2[:, None]
    return surface(c[:, None] + r[:, None, None] * radial, wrap=True)
