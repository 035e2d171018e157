"""The show's camera: orbit, follow-the-lion and top views, and picking the floor.

Pure numpy (no GL). Matrices are ``(4, 4)`` float64, column vectors (``clip = P @ V @ p``);
the view looks down its own -z; world y is up. Angles in radians, distances in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: The camera modes Tab cycles through.
MODES: tuple[str, ...] = ("orbit", "follow", "top")
MIN_DISTANCE, MAX_DISTANCE = 1.5, 60.0
#: Where the follow camera stands: this far round from behind the lion (to its front left,
#: so the lion's face is seen), radians.
FOLLOW_ANGLE = math.radians(130.0)
MIN_PITCH, MAX_PITCH = math.radians(5.0), math.radians(89.0)


def perspective(fov_y: float, aspect: float, near: float, far: float) -> Array:
    """An OpenGL perspective projection (``fov_y`` radians, ``aspect`` width / height)."""
    f = 1.0 / math.tan(fov_y / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def look_at(eye: Array, target: Array, up: Array | None = None) -> Array:
    """The view matrix of an eye at ``eye (3,)`` looking at ``target (3,)``."""
    up = np.array([0.0, 1.0, 0.0]) if up is None else up
    f = target - eye
    f = f / np.linalg.norm(f)
    s = np.cross(f, up)
    if np.linalg.norm(s) < 1e-9:  # looking straight down: any horizontal side will do
        s = np.cross(f, np.array([0.0, 0.0, -1.0]))
    s = s / np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


@dataclass
class Camera:
    """Where the show looks from.

    Attributes:
        mode: ``orbit`` (mouse drag orbits ``target``), ``follow`` (the target rides on the
            followed lion, behind it), ``top`` (straight down over ``target``).
        target: ``(3,)`` the point looked at, metres.
        yaw: the eye's direction around the target, radians (0: the eye on -z, looking +z).
        pitch: the eye's elevation above the floor, radians.
        distance: eye to target, metres (the wheel zooms).
        fov_y: vertical field of view, radians.
    """

    mode: str = "orbit"
    target: Array = None  # type: ignore[assignment]
    yaw: float = math.radians(35.0)
    pitch: float = math.radians(28.0)
    distance: float = 9.0
    fov_y: float = math.radians(45.0)

    def __post_init__(self) -> None:
        if self.target is None:
            self.target = np.array([0.0, 0.8, 0.0])

    def cycle(self) -> str:
        """Switch to the next mode (Tab); returns it."""
        self.mode = MODES[(MODES.index(self.mode) + 1) % len(MODES)]
        return self.mode

    def orbit(self, d_yaw: float, d_pitch: float) -> None:
        """Turn around the target (a mouse drag), pitch kept between 5° and 89°."""
        self.yaw += d_yaw
        self.pitch = min(MAX_PITCH, max(MIN_PITCH, self.pitch + d_pitch))

    def zoom(self, steps: float) -> None:
        """Wheel steps: positive zooms in, by 10% a step."""
        self.distance = min(MAX_DISTANCE, max(MIN_DISTANCE, self.distance * 0.9**steps))

    def frame_stage(self, bounds: tuple[float, float, float, float]) -> None:
        """Aim at the middle of a stage ``(xmin, zmin, xmax, zmax)`` from far enough back."""
        xmin, zmin, xmax, zmax = bounds
        self.target = np.array([(xmin + xmax) / 2.0, 0.5, (zmin + zmax) / 2.0])
        self.distance = min(MAX_DISTANCE, 0.95 * max(xmax - xmin, zmax - zmin) + 2.0)

    def follow(self, point: Array, heading: float, blend: float = 1.0) -> None:
        """In ``follow`` mode: move the target towards ``point (3,)`` and swing behind the
        lion facing ``heading`` (radians), by ``blend`` of the way (1: at once)."""
        if self.mode != "follow":
            return
        self.target = self.target + blend * (point - self.target)
        # yaw = heading puts the eye behind the lion; turn it round to see the face
        delta = math.remainder(heading + FOLLOW_ANGLE - self.yaw, 2 * math.pi)
        self.yaw += blend * delta

    def eye(self) -> Array:
        """``(3,)`` the eye's position."""
        pitch = math.radians(89.9) if self.mode == "top" else self.pitch
        yaw = 0.0 if self.mode == "top" else self.yaw
        offset = np.array(
            [
                -math.cos(pitch) * math.sin(yaw),
                math.sin(pitch),
                -math.cos(pitch) * math.cos(yaw),
            ]
        )
        eye: Array = self.target + self.distance * offset
        return eye

    def view(self) -> Array:
        """The view matrix."""
        return look_at(self.eye(), self.target)

    def projection(self, aspect: float) -> Array:
        """The projection matrix for a viewport of ``aspect`` width / height."""
        return perspective(self.fov_y, aspect, 0.1, 4.0 * MAX_DISTANCE)

    def floor_point(
        self, x: float, y: float, width: int, height: int
    ) -> tuple[float, float] | None:
        """The floor point ``(x, z)`` under window pixel ``(x, y)`` (origin bottom left, as
        pyglet counts), or None when that ray misses the floor (above the horizon)."""
        ndc = np.array([2.0 * x / width - 1.0, 2.0 * y / height - 1.0])
        inv = np.linalg.inv(self.projection(width / height) @ self.view())
        near = inv @ np.array([ndc[0], ndc[1], -1.0, 1.0])
        far = inv @ np.array([ndc[0], ndc[1], 1.0, 1.0])
        a, b = near[:3] / near[3], far[:3] / far[3]
        d = b - a
        if d[1] >= -1e-9:
            return None
        s = -a[1] / d[1]
        p = a + s * d
        return float(p[0]), float(p[2])

    def pixel(self, point: Array, width: int, height: int) -> tuple[float, float]:
        """Window pixel ``(x, y)`` (origin bottom left) of world ``point (3,)``."""
        clip = self.projection(width / height) @ self.view() @ np.append(point, 1.0)
        ndc = clip[:2] / clip[3]
        return float((ndc[0] + 1.0) * width / 2.0), float((ndc[1] + 1.0) * height / 2.0)
