"""Key-pose timelines of many dancers, interpolated in one batch.

Each of ``N`` rows holds up to ``K`` key poses (times ``(N, K)`` seconds, values
``(N, K, D)``); rows with fewer keys repeat their last one. Between keys the values follow a
monotone cubic (Fritsch-Carlson): smooth through a run of key poses, easing in and out at
both ends of an action and at every turning point, and never overshooting a key. A planted
foot, constant across keys, stays exactly constant; a lowered foot never dips under the
floor.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def monotone_tangents(times: Array, values: Array) -> Array:
    """Fritsch-Carlson tangents ``(..., K, D)`` for keys ``times (..., K)``, ``values (..., K, D)``
    (a leading batch axis is optional: one row or ``M`` rows in one call).

    End tangents are zero (ease in and out); interior tangents are zero where the
    neighbouring slopes differ in sign, else their harmonic mean.
    """
    k = times.shape[-1]
    tangents = np.zeros_like(values)
    if k < 3:
        return tangents
    h = np.diff(times, axis=-1)[..., None]
    slope = np.diff(values, axis=-2) / np.where(h > 0, h, 1.0)
    s0, s1 = slope[..., :-1, :], slope[..., 1:, :]
    h0, h1 = h[..., :-1, :], h[..., 1:, :]
    same = s0 * s1 > 0
    w0, w1 = 2.0 * h1 + h0, h1 + 2.0 * h0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        harmonic = (w0 + w1) / (w0 / s0 + w1 / s1)
    tangents[..., 1:-1, :] = np.where(same, harmonic, 0.0)
    return tangents


class TimelineBatch:
    """Timelines of ``n`` rows of ``dim`` values, each a run of key poses.

    ``set_row`` replaces one row's keys (``set_rows`` many at once); ``sample`` evaluates all
    rows at one time.
    """

    def __init__(self, initial: Array, max_keys: int = 12) -> None:
        """Start every row holding ``initial (n, dim)`` forever."""
        n, dim = initial.shape
        self.max_keys = max_keys
        self.times = np.zeros((n, max_keys))
        self.values = np.repeat(initial[:, None, :], max_keys, axis=1)
        self.tangents = np.zeros((n, max_keys, dim))
        self.end = np.zeros(n)

    def copy(self) -> TimelineBatch:
        """An independent copy (the same keys; keying one leaves the other as it was)."""
        out = object.__new__(TimelineBatch)
        out.max_keys = self.max_keys
        out.times, out.values = self.times.copy(), self.values.copy()
        out.tangents, out.end = self.tangents.copy(), self.end.copy()
        return out

    def set_row(self, row: int, times: Array, values: Array) -> None:
        """Give ``row`` the keys ``times (K,)`` (non-decreasing) and ``values (K, dim)``."""
        self.set_rows(np.array([row]), times[None], values[None])

    def set_rows(self, rows: NDArray[np.int_], times: Array, values: Array) -> None:
        """Give each of ``rows (M,)`` (distinct) its keys ``times (M, K)`` (non-decreasing
        along K) and ``values (M, K, dim)``: one batch of numpy calls for a whole troupe."""
        k = times.shape[1]
        if k > self.max_keys:
            raise ValueError(f"{k} key poses exceed the timeline's {self.max_keys}")
        self.times[rows, :k] = times
        self.times[rows, k:] = times[:, -1:]
        self.values[rows, :k] = values
        self.values[rows, k:] = values[:, -1:]
        tangents = np.zeros((len(rows), self.max_keys, values.shape[2]))
        tangents[:, :k] = monotone_tangents(times, values)
        self.tangents[rows] = tangents
        self.end[rows] = times[:, -1]

    def sample(self, t: float, rows: Array | None = None) -> Array:
        """Values ``(n, dim)`` (or of ``rows`` only) at time ``t`` seconds."""
        r = np.arange(self.times.shape[0]) if rows is None else np.asarray(rows, dtype=np.intp)
        times = self.times if rows is None else self.times[r]
        idx = np.clip(np.sum(times <= t, axis=1) - 1, 0, self.max_keys - 2)
        # the two keys of each row picked straight from the tables (no copy of the rows)
        values, tangents = self.values, self.tangents
        t0, t1 = self.times[r, idx], self.times[r, idx + 1]
        h = t1 - t0
        span = h > 0
        u = np.where(span, np.clip((t - t0) / np.where(span, h, 1.0), 0.0, 1.0), 1.0)
        u2, u3 = u * u, u * u * u
        h10 = u3 - 2 * u2 + u
        h01 = -2 * u3 + 3 * u2
        h11 = u3 - u2
        p0, p1 = values[r, idx], values[r, idx + 1]
        m0, m1 = tangents[r, idx], tangents[r, idx + 1]
        hh = h[:, None]
        # p0 h00 + p1 h01 written as p0 + h01 (p1 - p0) (h00 = 1 - h01): a value equal at
        # both keys, with zero tangents, comes out bit for bit unchanged
        out: Array = p0 + h01[:, None] * (p1 - p0) + hh * (h10[:, None] * m0 + h11[:, None] * m1)
        return out
