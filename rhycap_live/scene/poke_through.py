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

Where the sheet folds, the nearest point's side misreads: a turned-back layer faces the
body, so a shoe under the skirt next to a fold hanging low, or a head under a fold by the
rim, seemed through by tens of centimetres. So, given the dancers' joints, a point out by
the nearest point counts only if its body reaches it through the cloth: the path from the
dancer's pelvis down his bones to the point crosses the sheet an odd number of times
(``through_cloth``); and a point inside the lion head's shell is hidden by the head and
does not count (``hidden_by_head``).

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

from ..core.body import PARENTS
from ..core.pose_solver import PoseBatch
from .costume import COLUMNS, ROWS, boundary, sheet_triangles
from .dancer import SEGMENT_JOINTS, SEGMENTS
from .lion_head import head_matrices, inside_shell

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


def hidden_by_head(poses: PoseBatch, heads: NDArray[np.int_], points: Array) -> NDArray[np.bool_]:
    """``(L, P)`` which of the body ``points (L, P, 3)`` (world) of the lions whose head
    dancers are ``heads (L,)`` are inside the lion head's shell (``lion_head.inside_shell``):
    hidden by the head, not through the cloth."""
    m = head_matrices(poses, np.asarray(heads, dtype=np.int_))  # (L, 4, 4)
    local = np.einsum("lji,lpj->lpi", m[:, :3, :3], points - m[:, None, :3, 3])
    return inside_shell(local)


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


def crossings(flat: Array, start: Array, end: Array) -> NDArray[np.int_]:
    """``(N,)`` how many times each segment from ``start`` to ``end`` (``(N, 3)`` each)
    crosses the sheet ``flat (ROWS * COLUMNS, 3)`` (its triangles as ``mesh.surface``
    winds them; Moeller-Trumbore, the segment's own length)."""
    tri = sheet_triangles()
    a = flat[tri[:, 0]]
    e1, e2 = flat[tri[:, 1]] - a, flat[tri[:, 2]] - a  # (T, 3)
    d = (end - start)[:, None, :]  # (N, 1, 3)
    h = np.cross(d, e2[None])  # (N, T, 3)
    det = np.sum(h * e1[None], -1)
    ok = np.abs(det) > 1e-14
    inv = 1.0 / np.where(ok, det, 1.0)
    q = start[:, None, :] - a[None]
    u = np.sum(q * h, -1) * inv
    r = np.cross(q, e1[None])
    v = np.sum(r * d, -1) * inv
    t = np.sum(r * e2[None], -1) * inv
    hit = ok & (u >= 0.0) & (v >= 0.0) & (u + v < 1.0) & (t >= 0.0) & (t < 1.0)
    return np.asarray(hit.sum(axis=1), np.int_)


def through_cloth(
    sheet: Array, points: Array, owner: Array, joints: Array, candidates: NDArray[np.bool_]
) -> NDArray[np.bool_]:
    """``(L, P)`` which of the body ``points (L, P, 3)`` (of ``owner (P,)``, as
    :func:`body_points` gives them) are on the far side of the cloth ``sheet (L, ROWS,
    COLUMNS, 3)`` from their dancer's pelvis along his body: the path from the pelvis down
    the bones (``joints (L, 2, J, 3)``, world, the head dancer then the tail dancer) to the
    point's joint and on to the point crosses the sheet an odd number of times (the pelvis
    itself taken as inside where an odd number of layers is above it). A shin under the
    hem, a hand under the head's rim or a foot beside a fold hanging low crosses it an even
    number of times: not through. Only ``candidates (L, P)`` are tested (the rest are
    False)."""
    lions = sheet.shape[0]
    flat = sheet.reshape(lions, -1, 3)
    out = np.zeros(points.shape[:2], np.bool_)
    dancer = owner.astype(np.int_) // len(SEGMENTS)
    joint = SEGMENT_JOINTS[owner.astype(np.int_) % len(SEGMENTS)]
    parents = np.array(PARENTS)  # each joint's parent comes before it
    root = parents < 0
    bones = np.flatnonzero(~root)
    for k in range(lions):
        test = np.flatnonzero(candidates[k])
        if not len(test):
            continue
        # per dancer and joint: crossings from his pelvis out to it (odd: outside)
        parity = np.zeros((2, len(PARENTS)), np.int_)
        for d in range(2):
            at = joints[k, d]
            parity[d, root] = 1 - layers_above(at[root], flat[k]) % 2
            hits = crossings(flat[k], at[parents[bones]], at[bones])
            for j, n in zip(bones, hits, strict=True):
                parity[d, j] = parity[d, parents[j]] + n
        start = joints[k, dancer[test], joint[test]]
        last = crossings(flat[k], start, points[k, test])
        out[k, test] = (parity[dancer[test], joint[test]] + last) % 2 == 1
    return out


def layers_above(points: Array, flat: Array) -> NDArray[np.int_]:
    """``(N,)`` how many times the vertical ray up from each of ``points (N, 3)`` crosses
    the sheet ``flat (ROWS * COLUMNS, 3)`` (its triangles as ``mesh.surface`` winds them):
    odd under the cloth (one layer, or three where it folds), even outside it."""
    tri = sheet_triangles()
    a, b, c = flat[tri[:, 0]], flat[tri[:, 1]], flat[tri[:, 2]]  # (T, 3) each
    # barycentric coordinates of the points in each triangle seen from above (x, z)
    e1, e2 = (b - a)[:, [0, 2]], (c - a)[:, [0, 2]]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    ok = np.abs(det) > 1e-14
    inv = 1.0 / np.where(ok, det, 1.0)
    q = points[:, None, [0, 2]] - a[None, :, [0, 2]]  # (N, T, 2)
    v = (q[..., 0] * e2[:, 1] - q[..., 1] * e2[:, 0]) * inv
    w = (e1[:, 0] * q[..., 1] - e1[:, 1] * q[..., 0]) * inv
    inside = ok & (v >= 0.0) & (w >= 0.0) & (v + w < 1.0)
    height = a[:, 1] + v * (b - a)[:, 1] + w * (c - a)[:, 1]
    return np.asarray(np.sum(inside & (height > points[:, None, 1]), axis=1), np.int_)


def _to_border(points: Array, flat: Array) -> Array:
    """``(L, P)`` distance from ``points (L, P, 3)`` to the border of their lion's sheet
    ``flat (L, ROWS * COLUMNS, 3)``, metres."""
    loop = boundary(ROWS, COLUMNS)
    a = flat[:, loop][:, None]  # (L, 1, B, 3)
    ab = flat[:, np.roll(loop, -1)][:, None] - a
    ap = points[:, :, None] - a
    t = np.clip(np.sum(ap * ab, -1) / np.maximum(np.sum(ab * ab, -1), 1e-18), 0.0, 1.0)
    return np.asarray(np.linalg.norm(ap - t[..., None] * ab, axis=-1).min(axis=2), np.float64)


def poke_through(
    sheet: Array,
    normals: Array,
    points: Array,
    owner: Array,
    joints: Array | None = None,
    hidden: NDArray[np.bool_] | None = None,
) -> PokeThrough:
    """The deepest poke of each lion's body ``points (L, P, 3)`` (of ``owner (P,)``, as
    :func:`body_points` gives them) through its ``sheet`` and ``normals`` (``(L, ROWS,
    COLUMNS, 3)``, as :func:`rhycap_live.scene.costume.sheet` gives them).

    With the dancers' ``joints (L, 2, J, 3)`` a point outside the nearest cloth counts only
    if its body reaches it through the cloth (:func:`through_cloth`): where the sheet folds,
    a turned-back layer faces the body, and the side of the nearest point alone reads a
    point under it (a shoe under the skirt beside a fold) as through. Points where
    ``hidden (L, P)`` (:func:`hidden_by_head`) do not count at all."""
    parts = [
        signed_depths(sheet[k : k + CHUNK], normals[k : k + CHUNK], points[k : k + CHUNK])
        for k in range(0, len(sheet), CHUNK)
    ]
    depth, row, col = (np.concatenate([part[i] for part in parts]) for i in range(3))
    if hidden is not None:
        depth = np.where(hidden, -np.inf, depth)
    if joints is not None:
        out = through_cloth(sheet, points, owner, joints, depth > 0.0)
        depth = np.where(out, depth, np.minimum(depth, 0.0))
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
