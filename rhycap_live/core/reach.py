"""The body's reach as a soft limit: one smooth limiter that every limb's fix uses.

A limb asked for more than it has locks straight (or folds shut) and snaps back when the ask
comes back within reach. A dancer instead slows into the limit: the pelvis sinks as a step
opens, the tail dancer bends further to keep hold of the belt, the head dancer's arms keep
the lion head out from his chest. Each of those is a value kept under (or over) a limit
computed from the limb's lengths; :func:`soft_upper` and :func:`soft_lower` approach the
limit smoothly (the value and its rate of change stay continuous), so the fix itself never
snaps.

Shapes: any; every argument broadcasts. Units are the caller's (metres or radians).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: The farthest a pose asks a limb to stretch, as a fraction of its longest reach (and the
#: nearest, as the nearest reach divided by it): knees and elbows keep a little bend.
REACH = 0.995


def soft_upper(x: Array | float, limit: Array | float, width: Array | float) -> Array:
    """``x`` kept below ``limit``: unchanged up to ``limit - width``, then easing towards
    ``limit`` without reaching it (``limit - width * exp(-over / width)``, where ``over`` is
    how far ``x`` is past the knee). Continuous with a continuous first derivative, and
    monotone in ``x``; a limit of ``+inf`` (no limit) or ``-inf`` (none can be met) leaves
    ``x`` as it is. ``width > 0``."""
    x = np.asarray(x, dtype=np.float64)
    limit = np.asarray(limit, dtype=np.float64)
    finite = np.isfinite(limit)
    knee = np.where(finite, limit, 0.0) - width
    over = np.maximum(x - knee, 0.0)
    eased = knee + width * -np.expm1(-over / width)
    # (eased <= x exactly; the minimum keeps it so in rounding, for tiny x above a knee at 0)
    out: Array = np.where(finite & (x > knee), np.minimum(eased, x), x)
    return out


def soft_lower(x: Array | float, limit: Array | float, width: Array | float) -> Array:
    """``x`` kept above ``limit`` (the mirror of :func:`soft_upper`)."""
    x = np.asarray(x, dtype=np.float64)
    out: Array = -soft_upper(-x, -np.asarray(limit, dtype=np.float64), width)
    return out


def pelvis_ceiling(hips: Array, ankles: Array, reach: Array | float) -> Array:
    """The highest pelvis ``(N,)`` (metres) at which every leg reaches its ankle.

    Args:
        hips: ``(N, L, 3)`` each hip's place, metres, with the pelvis at height 0 (its
            world offset from the pelvis, plus the pelvis's ``x, z``).
        ankles: ``(N, L, 3)`` the ankles' targets, metres.
        reach: the farthest a leg may stretch, metres (scalar or broadcasting to ``(N, L)``).

    A hip at horizontal distance ``d`` from its ankle may be at most ``sqrt(reach^2 - d^2)``
    above it; ``-inf`` where a foot is farther than ``reach`` at any height.
    """
    d2 = (hips[..., 0] - ankles[..., 0]) ** 2 + (hips[..., 2] - ankles[..., 2]) ** 2
    room = np.asarray(reach, dtype=np.float64) ** 2 - d2
    rise = np.sqrt(np.maximum(room, 0.0))
    each = np.where(room >= 0.0, ankles[..., 1] + rise - hips[..., 1], -np.inf)
    out: Array = np.min(each, axis=-1)
    return out


def ankle_ceiling(hips: Array, ankles: Array, nearest: Array | float) -> Array:
    """The highest each ankle ``(N, L)`` (metres) may be at which its leg folds no closer
    than ``nearest`` metres from hip to ankle (the knee's hinge range).

    Args:
        hips: ``(N, L, 3)`` each hip's place, metres (world).
        ankles: ``(N, L, 3)`` the ankles' targets, metres; only their ``x, z`` are read.
        nearest: the nearest a leg may fold, metres (scalar or broadcasting to ``(N, L)``).

    An ankle at horizontal distance ``d`` from its hip must be at least
    ``sqrt(nearest^2 - d^2)`` below it; ``+inf`` (no limit) where ``d >= nearest``.
    """
    d2 = (hips[..., 0] - ankles[..., 0]) ** 2 + (hips[..., 2] - ankles[..., 2]) ** 2
    room = np.asarray(nearest, dtype=np.float64) ** 2 - d2
    out: Array = np.where(room > 0.0, hips[..., 1] - np.sqrt(np.maximum(room, 0.0)), np.inf)
    return out


def pitch_to_reach(shoulders: Array, points: Array, upto: Array | float) -> Array:
    """The smallest pitch ``(N,)`` (radians, about the chest's own x axis, + bending forward)
    at which each shoulder comes within ``upto`` metres of its point.

    Args:
        shoulders: ``(N, L, 3)`` the shoulders' offsets in the chest frame (metres; their
            ``y`` above 0 and ``z`` 0: they swing in the chest's y-z plane as it pitches).
        points: ``(N, L, 3)`` what each hand must reach, from the chest joint, in the frame
            of the chest's heading (turned by its yaw only), metres.
        upto: the farthest each arm may stretch, metres.

    A shoulder at pitch ``p`` is ``(sx, sy cos p, sy sin p)``: its squared distance to the
    point is ``C - 2 sy rho cos(p - alpha)``, nearest at ``p = alpha``; the answer is the
    first pitch before ``alpha`` within ``upto`` (``alpha`` itself where none is, ``-inf``
    where any pitch will do), the largest over the ``L`` arms.
    """
    sx, sy = shoulders[..., 0], shoulders[..., 1]
    qx, qy, qz = points[..., 0], points[..., 1], points[..., 2]
    rho = np.hypot(qy, qz)
    alpha = np.arctan2(qz, qy)
    c = (qx - sx) ** 2 + qy * qy + qz * qz + sy * sy
    span = 2.0 * sy * rho
    kappa = (c - np.asarray(upto, dtype=np.float64) ** 2) / np.where(span > 0, span, 1.0)
    each = np.where(kappa <= -1.0, -np.inf, alpha - np.arccos(np.clip(kappa, -1.0, 1.0)))
    out: Array = np.max(each, axis=-1)
    return out


def distance_floor(offsets: Array, direction: Array, nearest: Array | float) -> Array:
    """The smallest distance ``r`` ``(N,)`` (metres) along ``direction`` ``(N, 3)`` (unit)
    at which every point ``offsets + r * direction`` (``offsets (N, L, 3)``, metres, from
    its limb's root) is at least ``nearest`` from that root: the larger root of
    ``|w + r u|^2 = nearest^2``; ``-inf`` where any ``r`` will do."""
    b = np.einsum("nlk,nk->nl", offsets, direction)
    disc = b * b - np.sum(offsets * offsets, axis=-1) + np.asarray(nearest) ** 2
    each = np.where(disc > 0.0, -b + np.sqrt(np.maximum(disc, 0.0)), -np.inf)
    out: Array = np.max(each, axis=-1)
    return out
