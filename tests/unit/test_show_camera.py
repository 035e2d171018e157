"""The show's camera (pure numpy): projection and picking agree, views and limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rhycap_live.show.camera import MAX_PITCH, MIN_DISTANCE, MIN_PITCH, MODES, Camera


@given(
    x=st.floats(-5, 5), z=st.floats(-5, 5), yaw=st.floats(-math.pi, math.pi),
    pitch=st.floats(0.2, 1.5), mode=st.sampled_from(MODES),
)  # fmt: skip
def test_a_floor_point_picked_back_from_its_pixel_is_itself(
    x: float, z: float, yaw: float, pitch: float, mode: str
) -> None:
    camera = Camera(mode=mode, yaw=yaw, pitch=pitch, distance=12.0)
    px, py = camera.pixel(np.array([x, 0.0, z]), 1280, 720)
    picked = camera.floor_point(px, py, 1280, 720)
    assert picked is not None
    assert picked == pytest.approx((x, z), abs=1e-6)


def test_above_the_horizon_picks_nothing() -> None:
    camera = Camera(pitch=math.radians(10.0))
    assert camera.floor_point(640, 719, 1280, 720) is None


def test_the_top_view_looks_straight_down_with_plus_x_on_the_left() -> None:
    camera = Camera(mode="top")
    eye = camera.eye()
    assert eye[1] > 8.0 and abs(eye[0] - camera.target[0]) < 0.05
    left = camera.pixel(np.array([1.0, 0.0, 0.0]), 800, 600)
    right = camera.pixel(np.array([-1.0, 0.0, 0.0]), 800, 600)
    assert left[0] < right[0]  # seen from above with +z up the screen, +x is on the left


def test_orbit_and_zoom_stay_in_their_limits_and_tab_cycles() -> None:
    camera = Camera()
    camera.orbit(0.0, 10.0)
    assert camera.pitch == MAX_PITCH
    camera.orbit(0.0, -10.0)
    assert camera.pitch == MIN_PITCH
    camera.zoom(1000)
    assert camera.distance == MIN_DISTANCE
    assert [camera.cycle() for _ in MODES] == [*MODES[1:], MODES[0]]


def test_the_follow_view_swings_round_to_the_lions_face() -> None:
    camera = Camera(mode="follow")
    lion = np.array([2.0, 0.8, 3.0])
    camera.follow(lion, heading=0.0)  # the lion faces +z
    assert camera.target == pytest.approx(lion)
    eye = camera.eye()
    assert eye[2] > lion[2]  # in front of the lion, looking back at its face
    still = Camera(mode="orbit")
    before = still.target.copy()
    still.follow(lion, 0.0)
    assert still.target == pytest.approx(before)  # only the follow mode follows
