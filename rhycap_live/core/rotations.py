"""Batched rotation helpers.

Glossary of shapes (all float64, radians, right-handed, y up):

- ``(..., 3, 3)`` rotation matrices; a matrix maps a vector from the local frame to the
  parent frame, ``v_parent = R @ v_local``.
- ``(..., 3)`` vectors or axes; ``(...,)`` angles.

Every function broadcasts over the leading axes and returns a new array (never a view the
caller could scale in place).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

_EPS = 1e-12


def axis_angle(axis: Array, angle: Array | float) -> Array:
    """Rotation matrices ``(..., 3, 3)`` about unit ``axis`` ``(..., 3)`` by ``angle`` rad."""
    axis = np.asarray(axis, dtype=np.float64)
    angle = np.asarray(angle, dtype=np.float64)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    shape = np.broadcast_shapes(x.shape, c.shape)
    out = np.empty((*shape, 3, 3))
    out[..., 0, 0] = t * x * x + c
    out[..., 0, 1] = t * x * y - s * z
    out[..., 0, 2] = t * x * z + s * y
    out[..., 1, 0] = t * x * y + s * z
    out[..., 1, 1] = t * y * y + c
    out[..., 1, 2] = t * y * z - s * x
    out[..., 2, 0] = t * x * z - s * y
    out[..., 2, 1] = t * y * z + s * x
    out[..., 2, 2] = t * z * z + c
    return out


def rot_x(angle: Array | float) -> Array:
    """Rotations about +x, ``(..., 3, 3)``."""
    a = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    out[..., 0, 0] = 1.0
    out[..., 1, 1] = c
    out[..., 1, 2] = -s
    out[..., 2, 1] = s
    out[..., 2, 2] = c
    return out


def rot_y(angle: Array | float) -> Array:
    """Rotations about +y (yaw; 0 faces +z, positive turns +z towards +x), ``(..., 3, 3)``."""
    a = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    out[..., 0, 0] = c
    out[..., 0, 2] = s
    out[..., 1, 1] = 1.0
    out[..., 2, 0] = -s
    out[..., 2, 2] = c
    return out


def rot_z(angle: Array | float) -> Array:
    """Rotations about +z, ``(..., 3, 3)``."""
    a = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    return out


def euler_zxy(rz: Array | float, rx: Array | float, ry: Array | float) -> Array:
    """``Rz @ Rx @ Ry``: the matrix of BVH channels ``Zrotation Xrotation Yrotation`` (rad)."""
    return rot_z(rz) @ rot_x(rx) @ rot_y(ry)


def to_euler_zxy(m: Array) -> Array:
    """Inverse of :func:`euler_zxy`: ``(..., 3, 3)`` -> ``(..., 3)`` as ``(rz, rx, ry)`` rad.

    With ``R = Rz Rx Ry``: ``R[2,1] = sin(rx)``, ``R[0,1] = -sin(rz) cos(rx)``,
    ``R[1,1] = cos(rz) cos(rx)``, ``R[2,0] = -cos(rx) sin(ry)``, ``R[2,2] = cos(rx) cos(ry)``.
    Near gimbal lock (``|rx| = 90 deg``) ``ry`` is set to 0 and ``rz`` absorbs the rest.
    """
    m = np.asarray(m, dtype=np.float64)
    sx = np.clip(m[..., 2, 1], -1.0, 1.0)
    rx = np.arcsin(sx)
    cx = np.cos(rx)
    regular = cx > 1e-9
    rz = np.where(
        regular, np.arctan2(-m[..., 0, 1], m[..., 1, 1]), np.arctan2(m[..., 1, 0], m[..., 0, 0])
    )
    ry = np.where(regular, np.arctan2(-m[..., 2, 0], m[..., 2, 2]), 0.0)
    return np.stack([rz, rx, ry], axis=-1)


def cross(a: Array, b: Array) -> Array:
    """Cross products ``(..., 3)`` of ``a`` and ``b`` (broadcast): ``np.cross``'s products
    and differences in its order, so the same numbers, without its axis handling (which
    costs more than the arithmetic on a troupe's few rows)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out: Array = np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
    return out


def norm(v: Array, keepdims: bool = False) -> Array:
    """Euclidean lengths of ``v`` ``(..., k)`` over its last axis (``np.linalg.norm``'s sum
    of squares, so the same numbers, without its dispatch)."""
    squares = np.add.reduce(v * v, axis=-1, keepdims=True)
    out: Array = np.sqrt(squares if keepdims else squares[..., 0])
    return out


def normalize(v: Array, fallback: Array | None = None) -> Array:
    """Unit vectors of ``v`` ``(..., k)``; where ``|v|`` is ~0, ``fallback`` (or zeros)."""
    v = np.asarray(v, dtype=np.float64)
    n = norm(v, keepdims=True)
    safe = n > _EPS
    out = v / np.where(safe, n, 1.0)
    if fallback is not None:
        out = np.where(safe, out, np.broadcast_to(fallback, out.shape))
    return out


def yaw_of(direction_xz: Array) -> Array:
    """Yaw angle (rad) of horizontal directions ``(..., 2)`` given as ``(x, z)``; +z is 0."""
    d = np.asarray(direction_xz, dtype=np.float64)
    return np.arctan2(d[..., 0], d[..., 1])


def facing_of(yaw: Array | float) -> Array:
    """Horizontal unit facing ``(..., 2)`` as ``(x, z)`` for yaw angles ``(...,)`` rad."""
    a = np.asarray(yaw, dtype=np.float64)
    return np.stack([np.sin(a), np.cos(a)], axis=-1)


def wrap_angle(a: Array | float) -> Array:
    """Angles wrapped to ``[-pi, pi)``."""
    return (np.asarray(a, dtype=np.float64) + np.pi) % (2.0 * np.pi) - np.pi
