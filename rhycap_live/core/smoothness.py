"""How smooth the limbs move: joint acceleration and jerk per action, and frame-to-frame steps
(``docs/smoothness.md``).

Pure numpy, batched over frames, dancers and joints; no I/O, no clock. Shapes and units:

- ``times (F,)`` frame times, seconds; ``joints (F, D, J, 3)`` every dancer's joint positions,
  metres (the trace's frame lines, or ``PoseBatch.positions`` frame after frame).
- velocities: forward differences over each pair of frames (``core.score.joint_velocities``);
  acceleration: the difference of two consecutive velocities over the time between their
  midpoints, ``(F - 2, D, J)`` m/s^2 magnitudes, at the middle frame; jerk: the difference of
  two consecutive accelerations likewise, ``(F - 3, D, J)`` m/s^3, midway between the two
  middle frames. Plain finite differences at the run's frame rate, no smoothing: on a curve
  whose acceleration is continuous they converge as the frame rate grows; where it jumps
  (the key-pose timelines are C1 cubics: it jumps at every key) the jerk grows with the
  frame rate, about ``jump * fps``, and that growth is what the report shows.
- an action span: one dancer and ``t_start..t_end`` seconds (a trace's action line).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .score import joint_velocities

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Derivatives:
    """The finite-difference derivatives of a run (see the module's doc).

    Attributes:
        speed: ``(F - 1, D, J)`` m/s over each pair of frames, at ``speed_t (F - 1,)``.
        accel: ``(F - 2, D, J)`` m/s^2 at ``accel_t (F - 2,)`` (the middle frames).
        jerk: ``(F - 3, D, J)`` m/s^3 at ``jerk_t (F - 3,)``.
    """

    speed: Array
    speed_t: Array
    accel: Array
    accel_t: Array
    jerk: Array
    jerk_t: Array


def derivatives(times: Array, joints: Array) -> Derivatives:
    """Speed, acceleration and jerk magnitudes of every joint of ``joints (F, D, J, 3)``
    metres at ``times (F,)`` seconds (at least 4 frames)."""
    v, vt = joint_velocities(times, joints)
    if v.shape[0] < 3:
        raise ValueError(f"jerk needs at least 4 frames, got {v.shape[0] + 1}")
    a = np.diff(v, axis=0) / np.diff(vt)[:, None, None, None]
    at = 0.5 * (vt[1:] + vt[:-1])
    j = np.diff(a, axis=0) / np.diff(at)[:, None, None, None]
    jt = 0.5 * (at[1:] + at[:-1])
    norm = np.linalg.norm
    return Derivatives(norm(v, axis=-1), vt, norm(a, axis=-1), at, norm(j, axis=-1), jt)


@dataclass(frozen=True)
class SpanPeaks:
    """The peaks of ``M`` action spans: ``accel (M,)`` m/s^2 and ``jerk (M,)`` m/s^3 (the
    largest over the span's joints and samples; NaN for a span with no sample in it),
    the joint ``(M,)`` and time ``(M,)`` seconds of each peak (-1 and NaN for none)."""

    accel: Array
    accel_joint: NDArray[np.int_]
    accel_t: Array
    jerk: Array
    jerk_joint: NDArray[np.int_]
    jerk_t: Array


def _peaks(
    values: Array, at: Array, dancers: NDArray[np.int_], t0: Array, t1: Array
) -> tuple[Array, NDArray[np.int_], Array]:
    """The largest of ``values (S, D, J)`` (sampled at ``at (S,)``, increasing) per span:
    over the samples ``t0 <= at <= t1`` of the span's dancer; its value, joint and time."""
    m = len(dancers)
    peak, joint, when = np.full(m, np.nan), np.full(m, -1, dtype=np.int_), np.full(m, np.nan)
    lo = np.searchsorted(at, t0 - 1e-9, side="left")
    hi = np.searchsorted(at, t1 + 1e-9, side="right")
    for i in np.flatnonzero(hi > lo):  # a loop over spans, each a slice: no (M, S, J) array
        part = values[lo[i] : hi[i], dancers[i]]  # (s, J)
        sample, joint[i] = np.unravel_index(int(np.argmax(part)), part.shape)
        peak[i], when[i] = part[sample, joint[i]], at[lo[i] + sample]
    return peak, joint, when


def span_peaks(
    d: Derivatives, dancers: Sequence[int], t_start: Sequence[float], t_end: Sequence[float]
) -> SpanPeaks:
    """The peak acceleration and jerk of each of ``M`` action spans (``dancers (M,)``,
    ``t_start (M,)`` to ``t_end (M,)`` seconds), over all of the dancer's joints and the
    samples whose time lies within the span (its ends included: the hand-over from the
    action before is part of it)."""
    who = np.asarray(dancers, dtype=np.int_)
    t0 = np.asarray(t_start, dtype=np.float64)
    t1 = np.asarray(t_end, dtype=np.float64)
    accel, accel_joint, accel_t = _peaks(d.accel, d.accel_t, who, t0, t1)
    jerk, jerk_joint, jerk_t = _peaks(d.jerk, d.jerk_t, who, t0, t1)
    return SpanPeaks(accel, accel_joint, accel_t, jerk, jerk_joint, jerk_t)


#: The frame-to-frame bound's margin over an action's own peak speed, and its floor, metres
#: (the trace rounds positions to 10 µm; a held joint settling by less than this is no jump).
STEP_MARGIN = 1.5
STEP_FLOOR_M = 5e-4


@dataclass(frozen=True)
class Jumps:
    """Frame pairs in which a joint moved further than its actions' own speed implies
    (:func:`frame_jumps`): ``pair (R,)`` the index ``k`` of the pair ``k, k + 1``,
    ``dancer (R,)``, ``joint (R,)``, ``step (R,)`` metres moved and ``bound (R,)`` metres
    allowed."""

    pair: NDArray[np.int_]
    dancer: NDArray[np.int_]
    joint: NDArray[np.int_]
    step: Array
    bound: Array


def interior_peak_speeds(
    d: Derivatives,
    times: Array,
    dancers: Sequence[int],
    t_start: Sequence[float],
    t_end: Sequence[float],
) -> Array:
    """``(M, J)`` the peak speed (m/s) of each joint of each span's dancer over the span's
    smooth interior: the frame pairs both of whose frames lie within ``t_start..t_end``
    (``times (F,)`` the frames; a pair that straddles an end is the hand-over from the
    action before or to the one after, where a jump would show); 0 for a span too short to
    hold a pair."""
    t = np.asarray(times, dtype=np.float64)
    t0 = np.asarray(t_start, dtype=np.float64)
    t1 = np.asarray(t_end, dtype=np.float64)
    lo = np.searchsorted(t, t0 - 1e-9, side="left")  # the first frame at or after the start
    hi = np.searchsorted(t, t1 + 1e-9, side="right") - 1  # pairs lo..hi-1 end by t_end
    who = np.asarray(dancers, dtype=np.int_)
    out = np.zeros((len(t0), d.speed.shape[2]))
    for i in np.flatnonzero(hi > lo):
        out[i] = d.speed[lo[i] : hi[i], who[i]].max(axis=0)
    return out


def frame_jumps(
    times: Array,
    joints: Array,
    dancers: Sequence[int],
    t_start: Sequence[float],
    t_end: Sequence[float],
    peaks: Array,
    margin: float = STEP_MARGIN,
    floor: float = STEP_FLOOR_M,
) -> Jumps:
    """The frame-to-frame jumps of ``joints (F, D, J, 3)`` metres at ``times (F,)`` seconds
    whose actions are the spans ``dancers (M,)``, ``t_start (M,)`` to ``t_end (M,)``, each
    joint of whose dancer moves at most ``peaks (M, J)`` m/s on its own (the action's own
    speed: :func:`interior_peak_speeds`, of this run or of the same run sampled finer).

    A joint of a dancer may move between frames ``k`` and ``k + 1`` (``dt`` apart) by
    ``margin * v * dt + floor``, ``v`` the largest of ``peaks`` of that joint over the
    dancer's spans that overlap the pair (at an action switch both the old and the new
    one); with none (the dancer between actions, holding still) by ``floor``. Anything
    beyond is a jump: the pose came apart from the motion its actions describe."""
    t = np.asarray(times, dtype=np.float64)
    dt = np.diff(t)
    velocities, _ = joint_velocities(t, joints)
    step = np.linalg.norm(velocities, axis=-1) * dt[:, None, None]  # (F - 1, D, J) metres
    allowed = np.zeros(step.shape)  # m/s
    who = np.asarray(dancers, dtype=np.int_)
    t0 = np.asarray(t_start, dtype=np.float64)
    t1 = np.asarray(t_end, dtype=np.float64)
    # the pairs k with t[k + 1] > t_start and t[k] < t_end overlap the span
    first = np.searchsorted(t[1:], t0 + 1e-9, side="right")
    last = np.searchsorted(t[:-1], t1 - 1e-9, side="left")
    for i in np.flatnonzero(last > first):
        part = allowed[first[i] : last[i], who[i]]
        np.maximum(part, peaks[i], out=part)
    bound = margin * allowed * dt[:, None, None] + floor
    pair, dancer, joint = np.nonzero(step > bound)
    return Jumps(pair, dancer, joint, step[pair, dancer, joint], bound[pair, dancer, joint])
