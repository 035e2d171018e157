"""How far the dancers' bodies poke out through the lion's costume.

The measure, per lion and frame: the body is the surface each dancer's mesh draws
(``scene.dancer``: the tapered tubes of torso, chest and limbs, the head, hands and hips,
the shoes; the head dancer's arms too, holding the lion head), sampled by
``dancer.surface_samples``. The cloth is the costume's outer sheet (``costume.sheet``), the
``ROWS x COLUMNS`` grid of the skinned costume, drawn as two triangles a quad. For every body
point ``p`` take the nearest point ``c`` of the sheet:

- if ``c`` lies on the sheet's edge (the hem, the front edge sewn to the head's rim and
  hanging down the head dancer's sides, the rear hem), ``p`` is past the cloth, not through
  it (a shin under the skirt, a hand in the head): it does not count;
- else ``p`` pokes through by ``|p - c|`` if it is on the cloth's outer side (``p - c``
  against the sheet's skinned normal interpolated at ``c``), and is inside otherwise.

A lion's **depth** is the largest such poke of any point of either dancer (0 when none
pokes out). The samples are at most 3 cm apart along a tube and 30 degrees round it, so
the measure can miss the true deepest point by a few millimetres (a ring's chord sags
``r (1 - cos 15deg)``, 3 mm for the thigh).

Shapes: ``L`` lions, ``P`` body points of a lion, sheet ``(L, ROWS, COLUMNS, 3)`` world
metres, depths metres.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..core.pose_solver import PoseBatch
from .costume import COLUMNS, ROWS, boundary
from .dancer import SEGMENT_JOINTS, SEGMENTS

Array = NDArray[np.float64]

#: Quads either side of the nearest sheet vertex searched for the nearest point.
REACH = 2
#: A nearest point this close to the sheet's border (in grid steps) is on its edge.
EDGE = 1e-3
#: ... or this close to it, metres.
EDGE_M = 1e-3
#: Lions measured in one batch (bounds the ``(L, P, V)`` distance table's memory).
CHUNK = 4


@dataclass(frozen=True)
class PokeThrough:
    """Per lion: ``depth (L,)`` metres (0: nothing through), and where the deepest point
    is: ``dancer (L,)`` 0 the head dancer, 1 the tail dancer; ``segment (L,)`` index into
    ``dancer.SEGMENTS``; ``row``, ``column (L,)`` the fractional sheet grid place of its
    nearest cloth point (row 0 at the head's rim, ``ROWS - 1`` the rear hem; column 0 the
    left hem, ``COLUMNS - 1`` the right)."""

    depth: Array
    dancer: NDArray[np.int_]
    segment: NDArray[np.int_]
    row: Array
    column: Array

    def where(self, lion: int) -> str:
        """Words for where lion ``lion``'s deepest point is: the bone, near which part of
        the costume."""
        role = ("head", "tail")[int(self.dancer[lion])]
        return f"{role} dancer's {SEGMENTS[int(self.segment[lion])].name} {self.part(lion)}"

    def part(self, lion: int) -> str:
        """The part of the costume nearest lion ``lion``'s deepest point."""
        along = float(self.row[lion]) / (ROWS - 1)
        across = 2.0 * float(self.column[lion]) / (COLUMNS - 1) - 1.0
        name = (
            "by the head's rim"
            if along < 0.12
            else "over the head dancer"
            if along < 0.4
            else "over the tail dancer"
            if along < 0.75
            else "at the rear"
        )
        if abs(across) < 0.35:
            return f"{name}, on top"
        return f"{name}, {'left' if across < 0 else 'right'} flank"


def body_points(
    poses: PoseBatch, heads: NDArray[np.int_], samples: tuple[Array, NDArray[np.int_]]
) -> tuple[Array, Array]:
    """``(L, P, 3)`` world points on both dancers' surfaces of the lions whose head
    dancers are ``heads (L,)``, and ``(P,)`` which segment of which dancer each is
    (``dancer * len(SEGMENTS) + segment``); ``samples`` are ``dancer.surface_samples`` of
    the dancers' build."""
    local, segment = samples
    joints = SEGMENT_JOINTS[segment]
    h = np.asarray(heads, dtype=np.int_)
    out = []
    for row in (h, h + 1):
        rot = poses.world[row][:, joints]  # (L, P', 3, 3)
        out.append(np.einsum("lpij,pj->lpi", rot, local) + poses.positions[row][:, joints])
    owner = np.concatenate([segment, len(SEGMENTS) + segment]).astype(np.float64)
    return np.concatenate(out, axis=1), owner


def _closest_on_triangles(p: Array, a: Array, b: Array, c: Array) -> Array:
    """``(..., 3)`` barycentric coordinates of the points of the triangles ``(a, b, c)``
    nearest to ``p`` (all ``(..., 3)``), by the triangle's Voronoi regions (Ericson,
    Real-Time Collision Detection, 5.1.5); a degenerate triangle gives one of its edges."""
    ab, ac = b - a, c - a
    ap, bp, cp = p - a, p - b, p - c
    d1, d2 = np.sum(ab * ap, -1), np.sum(ac * ap, -1)
    d3, d4 = np.sum(ab * bp, -1), np.sum(ac * bp, -1)
    d5, d6 = np.sum(ab * cp, -1), np.sum(ac * cp, -1)
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4

    def div(n: Array, d: Array) -> Array:
        return np.asarray(n / np.where(np.abs(d) > 1e-30, d, 1e-30), np.float64)

    v_ab = div(d1, d1 - d3)
    w_ac = div(d2, d2 - d6)
    w_bc = div(d4 - d3, (d4 - d3) + (d5 - d6))
    total = va + vb + vc
    v_in, w_in = div(vb, total), div(vc, total)
    zero, one = np.zeros_like(d1), np.ones_like(d1)
    cases = [
        (d1 <= 0) & (d2 <= 0),
        (d3 >= 0) & (d4 <= d3),
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),
        (d6 >= 0) & (d5 <= d6),
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),
        (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
    ]
    v = np.select(cases, [zero, one, v_ab, zero, zero, 1 - w_bc], v_in)
    w = np.select(cases, [zero, zero, zero, one, w_ac, w_bc], w_in)
    return np.stack([1.0 - v - w, v, w], axis=-1)


def _quad_corners() -> tuple[NDArray[np.int_], NDArray[np.int_]]:
    """``(2, 3)`` row and column offsets of the two triangles of a grid quad, wound as
    ``mesh.surface`` winds them."""
    rows = np.array([[0, 1, 0], [0, 1, 1]])
    cols = np.array([[0, 0, 1], [1, 0, 1]])
    return rows, cols


def signed_depths(sheet: Array, normals: Array, points: Array) -> tuple[Array, Array, Array]:
    """For every point of ``points (L, P, 3)`` against its lion's sheet ``(L, ROWS,
    COLUMNS, 3)`` with unit ``normals`` (same shape, pointing out of the body): ``(L, P)``
    how far it is outside the cloth, metres (< 0 inside; ``-inf`` past the sheet's edge),
    and the fractional grid row and column of its nearest cloth point, ``(L, P)`` each."""
    lions, rows, cols = sheet.shape[:3]
    flat = sheet.reshape(lions, rows * cols, 3)
    # the nearest vertex, then the quads round it
    # (|q|^2 - 2 p.q: the same order for every p; a matrix product)
    d2 = np.sum(flat**2, -1)[:, None, :] - 2.0 * (points @ flat.transpose(0, 2, 1))
    nearest = np.argmin(d2, axis=2)
    r0, c0 = nearest // cols, nearest % cols
    span = np.arange(-REACH, REACH)
    qr = np.clip(r0[..., None, None] + span[:, None], 0, rows - 2)  # (L, P, Q, 1)
    qc = np.clip(c0[..., None, None] + span[None, :], 0, cols - 2)  # (L, P, 1, Q)
    qr, qc = np.broadcast_arrays(qr, qc)
    tri_r, tri_c = _quad_corners()
    vr = qr.reshape(*qr.shape[:2], -1)[..., None, None] + tri_r  # (L, P, Q*Q, 2, 3)
    vc = qc.reshape(*qc.shape[:2], -1)[..., None, None] + tri_c
    vr = vr.reshape(*vr.shape[:2], -1, 3)  # (L, P, T, 3)
    vc = vc.reshape(*vc.shape[:2], -1, 3)
    lion = np.arange(lions)[:, None, None, None]
    corner = sheet[lion, vr, vc]  # (L, P, T, 3, 3)
    p = points[:, :, None, :]
    bary = _closest_on_triangles(p, corner[..., 0, :], corner[..., 1, :], corner[..., 2, :])
    at = (
        bary[..., 0:1] * corner[..., 0, :]
        + bary[..., 1:2] * corner[..., 1, :]
        + bary[..., 2:3] * corner[..., 2, :]
    )
    dist = np.linalg.norm(p - at, axis=-1)
    best = np.argmin(dist, axis=2)[..., None, None]  # (L, P, 1, 1)
    bary_b = np.take_along_axis(bary, best, axis=2)[:, :, 0]  # (L, P, 3)
    vr_b = np.take_along_axis(vr, best, axis=2)[:, :, 0]
    vc_b = np.take_along_axis(vc, best, axis=2)[:, :, 0]
    at_b = np.take_along_axis(at, best, axis=2)[:, :, 0]
    row = np.sum(bary_b * vr_b, -1)
    col = np.sum(bary_b * vc_b, -1)
    n = np.sum(bary_b[..., None] * normals[np.arange(lions)[:, None, None], vr_b, vc_b], axis=2)
    off = points - at_b
    depth = np.linalg.norm(off, axis=-1) * np.sign(np.sum(off * n, -1))
    # on the border: by its grid place, or by distance (the rear's corners are points, so
    # the cloth next to one touches the border away from row and column 0)
    edge = (row < EDGE) | (row > rows - 1 - EDGE) | (col < EDGE) | (col > cols - 1 - EDGE)
    edge |= _to_border(at_b, flat) < EDGE_M
    return np.where(edge, -np.inf, depth), row, col


def _to_border(points: Array, flat: Array) -> Array:
    """``(L, P)`` distance from ``points (L, P, 3)`` to the border of their lion's sheet
    ``flat (L, ROWS * COLUMNS, 3)``, metres."""
    loop = boundary(ROWS, COLUMNS)
    a = flat[:, loop][:, None]  # (L, 1, B, 3)
    ab = flat[:, np.roll(loop, -1)][:, None] - a
    ap = points[:, :, None] - a
    t = np.clip(np.sum(ap * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-18), 0.0, 1.0)
    return np.asarray(np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(axis=2), np.float64)


def poke_through(sheet: Array, normals: Array, points: Array, owner: Array) -> PokeThrough:
    """The deepest poke of each lion's body ``points (L, P, 3)`` (of ``owner (P,)``, as
    :func:`body_points` gives them) through its ``sheet`` and ``normals`` (``(L, ROWS,
    COLUMNS, 3)``, as :func:`rhycap_live.scene.costume.sheet` gives them)."""
    parts = [
        signed_depths(sheet[k : k + CHUNK], normals[k : k + CHUNK], points[k : k + CHUNK])
        for k in range(0, len(sheet), CHUNK)
    ]
    depth, row, col = (np.concatenate([part[i] for part in parts]) for i in range(3))
    worst = np.argmax(depth, axis=1)
    take = functools.partial(np.take_along_axis, indices=worst[:, None], axis=1)
    who = owner[worst].astype(np.int_)
    return PokeThrough(
        depth=np.maximum(take(depth)[:, 0], 0.0),
        dancer=who // len(SEGMENTS),
        segment=who % len(SEGMENTS),
        row=take(row)[:, 0],
        column=take(col)[:, 0],
    )
