"""``core.face``: the mouth follows the pose with its own smooth dynamics, the same at every
frame rate, and the director carries it to the scene (``PoseBatch.face``)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from rhycap_live.app import load_plays
from rhycap_live.bench.engine import plays_dir
from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.director import Director, default_starts
from rhycap_live.core.face import MOUTH, MOUTH_OMEGA, FaceState, follow, mouth_target

PLAYS = sorted(p.stem for p in plays_dir().glob("*.toml"))
HEADS = np.array([0])


def _integrated(value: float, velocity: float, start: float, end: float, h: float) -> float:
    """The follower's ODE integrated numerically (RK4, 2000 steps) over a linear target."""
    w, n = MOUTH_OMEGA, 2000
    dt = h / n

    def f(s: float, y: np.ndarray) -> np.ndarray:
        x = start + (end - start) * s / h
        return np.array([y[1], w * w * (x - y[0]) - 2.0 * w * y[1]])

    y = np.array([value, velocity])
    for k in range(n):
        s = k * dt
        k1 = f(s, y)
        k2 = f(s + dt / 2, y + dt / 2 * k1)
        k3 = f(s + dt / 2, y + dt / 2 * k2)
        k4 = f(s + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return float(y[0])


@pytest.mark.parametrize("h", [1 / 120, 1 / 30, 0.5])
def test_the_step_is_the_exact_solution(h: float) -> None:
    got, _ = follow(
        np.array([0.2]), np.array([1.5]), np.array([0.1]), np.array([0.9]), h, MOUTH_OMEGA
    )
    assert got[0] == pytest.approx(_integrated(0.2, 1.5, 0.1, 0.9, h), abs=1e-9)


def test_a_step_of_the_whole_range_moves_the_mouth_little_a_frame() -> None:
    for fps in (30.0, 60.0):
        face = FaceState(1)
        face.step(0.0, np.zeros(1))
        mouth = [face.step(k / fps, np.ones(1))[0] for k in range(1, int(fps))]
        steps = np.diff(np.concatenate(([0.0], mouth)))
        assert steps.max() <= MOUTH_OMEGA / (np.e * fps) + 1e-9  # 0.15 at 30 fps
        assert mouth[-1] > 0.99  # and it gets there within a second


@functools.cache
def _dance(name: str, fps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The play ``name`` run by a director at ``fps``: times, the head dancer's followed
    mouth and the pose's mouth target, ``(F,)`` each."""
    director = Director(default_starts(1))
    commands, total = script_commands(
        load_plays([plays_dir() / f"{name}.toml"]), [0], PlaySettings()
    )
    director.schedule(commands)
    times = np.arange(round(total * fps)) / fps
    mouth, target = [], []
    for t in times:
        poses = director.advance(float(t)).poses
        mouth.append(poses.face[0, MOUTH])
        target.append(mouth_target(poses, HEADS)[0])
    return times, np.array(mouth), np.array(target)


def test_a_quick_thrust_moves_the_mouth_at_most_0_15_a_frame_at_30_fps() -> None:
    raw, followed = [], []
    for name in PLAYS:
        _, mouth, target = _dance(name, 30.0)
        raw.append(np.abs(np.diff(target)).max())
        followed.append(np.abs(np.diff(mouth)).max())
    assert max(raw) > 0.4  # the pose alone moves the mouth this much (0.56 in procession)
    assert max(followed) <= 0.15, followed


@pytest.mark.parametrize("name", ["procession", "greeting_the_greens"])
def test_the_mouth_is_the_same_at_the_same_time_at_every_frame_rate(name: str) -> None:
    t30, m30, target = _dance(name, 30.0)
    assert target.max() > 0.5  # the dance opens the mouth
    for fps in (60.0, 120.0):
        t, m, _ = _dance(name, fps)
        step = round(fps / 30.0)
        np.testing.assert_array_equal(t[::step][: t30.size], t30[: t[::step].size])
        common = min(t30.size, m[::step].size)
        assert np.abs(m[::step][:common] - m30[:common]).max() < 0.03


def test_the_face_is_deterministic_and_starts_on_its_target() -> None:
    _, mouth, target = _dance("procession", 60.0)
    _dance.cache_clear()
    _, again, _ = _dance("procession", 60.0)
    np.testing.assert_array_equal(mouth, again)
    assert mouth[0] == target[0]
