"""BVH export: round trip through an independent parser (PyPI ``bvh``) and scipy rotations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bvh import Bvh
from bvh_reference import end_site_offset, parsed_fk
from scipy.spatial.transform import Rotation

from rhycap_live.core.body import DOF, INDEX, JOINTS, LIMBS, PARENTS, adult
from rhycap_live.core.fk import end_sites, forward
from rhycap_live.formats.bvh import bvh_paths, format_bvh, write_bvh

FPS = 60.0
FRAMES = 12
#: Channels per frame: the root's 6 and 3 rotations for each of the other 14 joints.
CHANNELS = 6 + 3 * (len(JOINTS) - 1)


def _random_motion(seed: int, frames: int = FRAMES) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    root = rng.uniform([-5.0, 0.3, -5.0], [5.0, 1.5, 5.0], size=(frames, 3))
    local = np.empty((frames, len(JOINTS), 3, 3))
    hinge_axis = {limb.mid: np.array(limb.hinge_axis) for limb in LIMBS}
    for j in range(len(JOINTS)):
        if DOF[j] == 1:
            angle = rng.uniform(0.0, np.radians(150.0), size=frames)
            local[:, j] = Rotation.from_rotvec(angle[:, None] * hinge_axis[j]).as_matrix()
        else:
            local[:, j] = Rotation.random(frames, rng=rng).as_matrix()
    return root, local


def _single_axis(axis: str, degrees: float) -> np.ndarray:
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    return {
        "X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
        "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
        "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
    }[axis]


def test_scipy_intrinsic_zxy_is_rz_rx_ry() -> None:
    z, x, y = 30.0, -50.0, 110.0
    expected = _single_axis("Z", z) @ _single_axis("X", x) @ _single_axis("Y", y)
    got = Rotation.from_euler("ZXY", [z, x, y], degrees=True).as_matrix()
    np.testing.assert_allclose(got, expected, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_round_trip_through_independent_parser(tmp_path: Path, seed: int) -> None:
    body = adult(1.68)
    root, local = _random_motion(seed)
    path = tmp_path / "dancer.bvh"
    write_bvh(path, body, root, local, FPS)
    mocap = Bvh(path.read_text())

    assert mocap.get_joints_names() == list(JOINTS)
    for j, name in enumerate(JOINTS):
        parent = mocap.joint_parent(name)
        assert (parent.name if parent is not None else None) == (
            JOINTS[PARENTS[j]] if PARENTS[j] >= 0 else None
        )
        np.testing.assert_allclose(mocap.joint_offset(name), body.offsets[j] * 100.0, atol=1e-6)
    # every joint has three rotation channels (DCC tools need them), the root three more
    assert sum(len(mocap.joint_channels(n)) for n in JOINTS) == CHANNELS
    assert mocap.joint_channels("pelvis") == [
        "Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation",
    ]  # fmt: skip
    for name in JOINTS[1:]:
        assert mocap.joint_channels(name) == ["Zrotation", "Xrotation", "Yrotation"]
    assert mocap.nframes == FRAMES
    assert len(mocap.frames) == FRAMES
    assert all(len(frame) == CHANNELS for frame in mocap.frames)
    # the body's 40 degrees of freedom: the hinges turn about x only
    assert sum(DOF) == 40
    for j, name in enumerate(JOINTS):
        if DOF[j] == 1:
            for f in range(FRAMES):
                z, y = mocap.frame_joint_channels(f, name, ["Zrotation", "Yrotation"])
                assert z == 0.0 and y == 0.0, (name, f)
    assert mocap.frame_time == pytest.approx(1.0 / FPS, abs=1e-8)

    sites = {"head": body.head_top, "l_wrist": body.hand, "r_wrist": body.hand,
             "l_ankle": body.toe, "r_ankle": body.toe}  # fmt: skip
    for name in JOINTS:
        site = end_site_offset(mocap, name)
        if name in sites:
            assert site is not None, name
            np.testing.assert_allclose(site, sites[name] * 100.0, atol=1e-6)
        else:
            assert site is None, name

    expected_pos, expected_world = forward(body, root, local)
    parsed_pos, parsed_world = parsed_fk(mocap)
    for j, name in enumerate(JOINTS):
        error_m = np.abs(parsed_pos[name] / 100.0 - expected_pos[:, j])
        assert error_m.max() < 1e-3, (name, error_m.max())
        np.testing.assert_allclose(parsed_world[name], expected_world[:, j], atol=1e-5)

    expected_sites = end_sites(body, expected_pos, expected_world)
    for joint, key in [("head", "head_top"), ("l_wrist", "l_hand"), ("r_wrist", "r_hand"),
                       ("l_ankle", "l_toe"), ("r_ankle", "r_toe")]:  # fmt: skip
        offset = np.array(end_site_offset(mocap, joint))
        tip = parsed_pos[joint] + parsed_world[joint] @ offset
        assert np.abs(tip / 100.0 - expected_sites[key]).max() < 1e-3


def test_formatting_is_deterministic(tmp_path: Path) -> None:
    body = adult()
    root, local = _random_motion(7)
    text = format_bvh(body, root, local, FPS)
    assert format_bvh(body, root.copy(), local.copy(), FPS) == text
    path = tmp_path / "x.bvh"
    write_bvh(path, body, root, local, FPS)
    assert path.read_bytes() == text.encode("ascii")
    assert "\r" not in text and text.endswith("\n")
    assert "-0.000000" not in text


def test_hand_made_pose_hinge_signs() -> None:
    body = adult()
    root = np.array([[0.0, 0.9, 0.0]])
    local = np.tile(np.eye(3), (1, len(JOINTS), 1, 1))
    knee = Rotation.from_rotvec([np.pi / 2, 0.0, 0.0]).as_matrix()  # flexion about +x
    elbow = Rotation.from_rotvec([-np.pi / 3, 0.0, 0.0]).as_matrix()  # flexion about -x
    local[0, INDEX["l_knee"]] = knee
    local[0, INDEX["r_elbow"]] = elbow
    text = format_bvh(body, root, local, 30.0)
    mocap = Bvh(text)
    assert mocap.frame_joint_channel(0, "l_knee", "Xrotation") == pytest.approx(90.0, abs=1e-6)
    assert mocap.frame_joint_channel(0, "r_elbow", "Xrotation") == pytest.approx(-60.0, abs=1e-6)
    assert mocap.frame_joint_channel(0, "r_knee", "Xrotation") == 0.0
    assert mocap.frame_joint_channels(0, "l_knee", ["Zrotation", "Yrotation"]) == [0.0, 0.0]
    assert mocap.frame_joint_channels(0, "pelvis", ["Xposition", "Yposition", "Zposition"]) == [
        0.0,
        90.0,
        0.0,
    ]
    assert "Frame Time: 0.0333333333\n" in text
    # l_knee in frame order: after pelvis 6, chest 3, head 3, both arms 9 + 9, l_hip 3; its
    # channels are Z X Y.
    frame = text.rstrip("\n").split("\n")[-1].split(" ")
    assert len(frame) == CHANNELS
    knee = 6 + 3 + 3 + 9 + 9 + 3
    assert frame[knee : knee + 3] == ["0.000000", "90.000000", "0.000000"]


def test_hinge_keeps_its_whole_angle() -> None:
    """A knee flexed past 90 degrees is written as X = the angle, not folded by ZXY's range."""
    body = adult()
    root = np.array([[0.0, 0.9, 0.0]])
    local = np.tile(np.eye(3), (1, len(JOINTS), 1, 1))
    local[0, INDEX["r_knee"]] = Rotation.from_rotvec([np.radians(140.0), 0.0, 0.0]).as_matrix()
    mocap = Bvh(format_bvh(body, root, local, 30.0))
    assert mocap.frame_joint_channels(0, "r_knee", ["Zrotation", "Xrotation", "Yrotation"]) == [
        0.0,
        pytest.approx(140.0, abs=1e-6),
        0.0,
    ]


def test_bvh_paths_naming() -> None:
    dancers = [(0, "head"), (0, "tail"), (1, "head")]
    expected = [Path("out/dance-0-head.bvh"), Path("out/dance-0-tail.bvh"),
                Path("out/dance-1-head.bvh")]  # fmt: skip
    assert bvh_paths("out/dance.bvh", dancers) == expected
    assert bvh_paths(Path("out/dance.bvh"), dancers) == expected
    assert bvh_paths("out/dance", dancers) == expected
    assert bvh_paths("out/dance.BVH", dancers[:1]) == expected[:1]
    assert bvh_paths("dance.bvh", [(2, "tail")]) == [Path("dance-2-tail.bvh")]
    assert bvh_paths("out/my.take.bvh", [(0, "head")]) == [Path("out/my.take-0-head.bvh")]
    assert bvh_paths("out/dance.bvh", []) == []


@pytest.mark.parametrize(
    ("stem", "dancers"),
    [
        ("out/.bvh", [(0, "head")]),
        ("out/dance.bvh", [(-1, "head")]),
        ("out/dance.bvh", [(0, "")]),
        ("out/dance.bvh", [(0, "a/b")]),
        ("out/dance.bvh", [(0, "head"), (0, "head")]),
    ],
)
def test_bvh_paths_rejects_bad_input(stem: str, dancers: list[tuple[int, str]]) -> None:
    with pytest.raises(ValueError):
        bvh_paths(stem, dancers)


def test_shape_and_fps_validation() -> None:
    body = adult()
    root, local = _random_motion(3, frames=2)
    with pytest.raises(ValueError, match="root"):
        format_bvh(body, root[:, :2], local, FPS)
    with pytest.raises(ValueError, match="local"):
        format_bvh(body, root, local[:1], FPS)
    with pytest.raises(ValueError, match="local"):
        format_bvh(body, root, local[:, :-1], FPS)
    with pytest.raises(ValueError, match="frames"):
        format_bvh(body, root[:0], local[:0], FPS)
    with pytest.raises(ValueError, match="fps"):
        format_bvh(body, root, local, 0.0)
    with pytest.raises(ValueError, match="finite"):
        format_bvh(body, root * np.nan, local, FPS)
