"""``core.smoothness``: finite-difference acceleration and jerk, per-action peaks and the
frame-to-frame jump bound, on made-up motion whose derivatives are known."""

from __future__ import annotations

import numpy as np
import pytest

from rhycap_live.core import smoothness


def _motion(fps: float, seconds: float, x: object) -> tuple[np.ndarray, np.ndarray]:
    """Frames ``k / fps`` of one dancer with two joints: joint 0 at ``x(t)`` along x,
    joint 1 still."""
    t = np.arange(round(seconds * fps) + 1) / fps
    joints = np.zeros((t.size, 1, 2, 3))
    joints[:, 0, 0, 0] = x(t)  # type: ignore[operator]
    return t, joints


@pytest.mark.parametrize("fps", [30.0, 120.0])
def test_derivatives_of_a_cubic_are_exact(fps: float) -> None:
    t, joints = _motion(fps, 1.0, lambda t: 2.0 * t**3)
    d = smoothness.derivatives(t, joints)
    assert d.speed.shape == (t.size - 1, 1, 2) and d.jerk.shape == (t.size - 3, 1, 2)
    np.testing.assert_allclose(d.accel[:, 0, 0], 12.0 * d.accel_t, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(d.jerk[:, 0, 0], 12.0, rtol=1e-6)
    assert np.all(d.jerk[:, 0, 1] == 0.0)


def test_jerk_of_a_c1_curve_grows_with_the_frame_rate() -> None:
    """Acceleration jumps from 0 to 2 m/s^2 at t = 0.5 (a C1 curve): the finite-difference
    jerk there is the jump times the frame rate times 1/2 to 1 (where the kink falls
    between the frames)."""

    def x(t: np.ndarray) -> np.ndarray:
        return np.where(t > 0.5, (t - 0.5) ** 2, 0.0)

    peaks = []
    for fps in (30.0, 60.0, 120.0):
        t, joints = _motion(fps, 1.0, x)
        peaks.append(smoothness.derivatives(t, joints).jerk.max())
    per_fps = np.array(peaks) / np.array([30.0, 60.0, 120.0])
    assert np.all((per_fps > 0.99) & (per_fps < 2.01)), per_fps
    assert peaks[0] < peaks[1] < peaks[2]


def test_span_peaks_take_the_spans_own_samples() -> None:
    t, joints = _motion(60.0, 2.0, lambda t: np.where(t < 1.0, t**2, 3.0 * t**2))
    d = smoothness.derivatives(t, joints)
    peaks = smoothness.span_peaks(d, [0, 0, 0], [0.1, 1.2, 5.0], [0.9, 1.9, 6.0])
    np.testing.assert_allclose(peaks.accel[:2], [2.0, 6.0], rtol=1e-6)
    assert list(peaks.accel_joint[:2]) == [0, 0]
    assert 1.2 <= peaks.accel_t[1] <= 1.9
    np.testing.assert_allclose(peaks.jerk[:2], 0.0, atol=1e-4)
    assert np.isnan(peaks.accel[2]) and peaks.jerk_joint[2] == -1  # no frame in it


def test_a_jump_beyond_the_actions_speed_is_found() -> None:
    """Joint 0 moves at 1 m/s during the action 0.2..0.8 s and holds still outside it."""
    fps = 60.0
    t, joints = _motion(fps, 1.0, lambda t: np.clip(t, 0.2, 0.8) - 0.2)
    d = smoothness.derivatives(t, joints)
    spans = ([0], [0.2], [0.8])
    peaks = smoothness.interior_peak_speeds(d, t, *spans)
    np.testing.assert_allclose(peaks, [[1.0, 0.0]], rtol=1e-9)
    assert not smoothness.frame_jumps(t, joints, *spans, peaks).pair.size
    # 1.4 times the speed's step in one frame of the action: allowed (margin 1.5) ...
    moved = joints.copy()
    moved[31:, 0, 0, 0] += 0.4 / fps
    assert not smoothness.frame_jumps(t, moved, *spans, peaks).pair.size
    # ... 2 times is a jump, and so is 1 mm once the action has ended
    for k, size in ((31, 1.0 / fps), (55, 1e-3)):
        moved = joints.copy()
        moved[k:, 0, 0, 0] += size
        jumps = smoothness.frame_jumps(t, moved, *spans, peaks)
        assert list(zip(jumps.pair, jumps.dancer, jumps.joint, strict=True)) == [(k - 1, 0, 0)]
        assert jumps.step[0] > jumps.bound[0]
