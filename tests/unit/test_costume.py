"""The costume (``scene.costume``): a valid skinned cloth mesh bound to one lion at rest, that
reproduces itself at the bind pose, clears the dancers, and stays sewn to the head, above the
floor and over the tail dancer through a real play, batched over a troupe.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from rhycap_live.core.body import INDEX
from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.director import Director, LionStart, default_starts
from rhycap_live.core.pose_solver import PoseBatch
from rhycap_live.formats.play import load_play
from rhycap_live.scene.costume import (
    COSTUME_JOINTS,
    DERIVED_JOINTS,
    SkinnedMesh,
    costume_joint_matrices,
    costume_model,
    derived_matrices,
    skin,
)
from rhycap_live.scene.dancer import SEGMENTS
from rhycap_live.scene.lion_head import back_rim, head_matrices
from rhycap_live.scene.palette import PALETTES

Array = NDArray[np.float64]
PLAYS = Path(__file__).resolve().parents[2] / "plays"
K = len(COSTUME_JOINTS)


@pytest.fixture(scope="module")
def bind() -> PoseBatch:
    return Director(default_starts(1)).advance(0.0).poses


@pytest.fixture(scope="module")
def model() -> SkinnedMesh:
    return costume_model(PALETTES[0])


def _dense(model: SkinnedMesh) -> Array:
    """``(V, K)`` the weights as a dense table."""
    v = model.mesh.vertices
    out = np.zeros((v, K))
    np.add.at(out, (np.repeat(np.arange(v), 4), model.influences.ravel()), model.weights.ravel())
    return out


def _capsules(poses: PoseBatch, row: int) -> list[tuple[Array, Array, float, float, str]]:
    """The dancer's body as capsules ``(a, b, radius at a, radius at b, name)`` (the tubes
    and spheres of ``scene.dancer``; shoes left out, the hips as a capsule)."""
    p, w = poses.positions[row], poses.world[row]
    out = []
    for seg in SEGMENTS:
        if seg.name.endswith("shoe") or seg.name == "hips":
            continue
        a = p[seg.joint]
        if seg.child >= 0:
            out.append((a, p[seg.child], seg.radii[0], seg.radii[1], seg.name))
        else:
            if seg.name == "head":
                a = a + w[seg.joint] @ np.array([0.0, 0.1, 0.02])
            out.append((a, a, seg.radii[0], seg.radii[0], seg.name))
    out.append((p[INDEX["l_hip"]], p[INDEX["r_hip"]], 0.11, 0.11, "hips"))
    return out


def _depth(points: Array, poses: PoseBatch, rows: list[int]) -> tuple[float, str]:
    """How deep the deepest of ``points (V, 3)`` is inside a dancer (< 0: all outside)."""
    caps = [c for row in rows for c in _capsules(poses, row)]
    a = np.array([c[0] for c in caps])[:, None]
    ab = np.array([c[1] for c in caps])[:, None] - a
    ra = np.array([c[2] for c in caps])[:, None]
    rb = np.array([c[3] for c in caps])[:, None]
    t = np.clip(
        np.sum((points - a) * ab, axis=2) / np.maximum(np.sum(ab * ab, axis=2), 1e-12), 0.0, 1.0
    )
    depth = ra + (rb - ra) * t - np.linalg.norm(points - (a + t[..., None] * ab), axis=2)
    worst = np.unravel_index(np.argmax(depth), depth.shape)
    return float(depth[worst]), caps[int(worst[0])][4]


def _to_rim(points: Array, rim: Array) -> Array:
    """``(P,)`` distance from each point to the polyline ``rim (R, 3)``."""
    a, ab = rim[:-1], np.diff(rim, axis=0)
    t = np.clip(
        np.einsum("prk,rk->pr", points[:, None] - a, ab) / np.sum(ab * ab, axis=1), 0.0, 1.0
    )
    near = a + t[..., None] * ab
    return np.asarray(np.linalg.norm(points[:, None] - near, axis=2).min(axis=1), np.float64)


def _sewn(model: SkinnedMesh) -> NDArray[np.bool_]:
    """The vertices the head holds alone: the cloth sewn to its rim."""
    return np.asarray(_dense(model)[:, COSTUME_JOINTS.index("lion_head")] > 0.999)


# -- the model ----------------------------------------------------------------------------


def test_skinned_mesh_is_valid(model: SkinnedMesh) -> None:
    mesh = model.mesh
    v = mesh.vertices
    assert model.joints == COSTUME_JOINTS
    assert COSTUME_JOINTS[0] == "lion_head"
    for name in COSTUME_JOINTS[1:]:
        role, joint = name.split(".")
        assert role in ("head", "tail") and (joint in INDEX) != (name in DERIVED_JOINTS)
    assert mesh.positions.dtype == np.float32 and mesh.positions.shape == (v, 3)
    assert mesh.indices.dtype == np.uint32 and int(mesh.indices.max()) < v
    assert np.isfinite(mesh.positions).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-4)
    assert model.weights.dtype == np.float32 and model.weights.shape == (v, 4)
    assert model.influences.dtype == np.uint16 and model.influences.shape == (v, 4)
    assert int(model.influences.max()) < K
    assert model.weights.min() >= 0.0
    np.testing.assert_allclose(model.weights.sum(axis=1), 1.0, atol=1e-5)
    assert model.inverse_bind.shape == (K, 4, 4) and model.inverse_bind.dtype == np.float64
    assert 1500 < v < 6000
    # no degenerate triangles, wound to face the way the normals do
    p = mesh.positions.astype(np.float64)
    t = mesh.indices
    face = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    area = np.linalg.norm(face, axis=1)
    assert area.min() > 0.0
    agree = np.einsum("ij,ij->i", face, mesh.normals[t].astype(np.float64).sum(axis=1)) > 0
    assert area[agree].sum() / area.sum() > 0.97
    # the cloth (main colour) faces out, away from the dancers; its lining (darker) faces in
    centre = p[t].mean(axis=1)
    out = np.einsum("ij,ij->i", face, centre - [0.0, 0.9, -0.5]) > 0
    for rgb, outwards in ((PALETTES[0].main, True), (0.45 * np.asarray(PALETTES[0].main), False)):
        mine = np.all(np.abs(mesh.colours[t[:, 0]] - rgb) < 1e-3, axis=1)
        assert mine.sum() > 100
        share = area[mine & out].sum() / area[mine].sum()
        assert (share > 0.95) if outwards else (share < 0.05), (rgb, share)


def test_weights_blend_smoothly(model: SkinnedMesh) -> None:
    w = _dense(model)
    t = model.mesh.indices.astype(np.int64)
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    per = np.abs(w[edges[:, 0]] - w[edges[:, 1]])
    change = per.sum(axis=1)
    # (the sum over K influences: a little more with more of them; each one alone small)
    assert np.percentile(change, 99) < 1.2
    assert np.all(np.percentile(per, 99, axis=0) < 0.5)
    assert np.median(change) < 0.15
    # every influence holds some of the cloth
    assert np.all(w.max(axis=0) > 0.5)
    # along the spine: the head's rim, the head dancer, then the tail dancer to the rear
    p = model.mesh.positions
    top = p[:, 1] > 1.2
    front, rear = top & (p[:, 2] > -0.25), top & (p[:, 2] < -0.7)
    head_part = w[:, 0:3].sum(axis=1)
    assert head_part[front].mean() > 0.5 and head_part[rear].mean() < 0.1


def test_colours(model: SkinnedMesh) -> None:
    p = model.mesh.positions.astype(np.float64)
    t = model.mesh.indices
    face = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    # seen from outside: facing away from the body's middle (not the lining)
    centre = p[t].mean(axis=1)
    outward = np.einsum("ij,ij->i", face, centre - [0.0, 0.9, centre[:, 2].mean()]) > 0
    area = np.linalg.norm(face, axis=1) * outward
    rgb = np.round(model.mesh.colours[t[:, 0]], 3)
    keys, inverse = np.unique(rgb, axis=0, return_inverse=True)
    per = np.bincount(inverse.ravel(), weights=area)
    np.testing.assert_allclose(keys[np.argmax(per)], PALETTES[0].main, atol=1e-3)
    for c in (PALETTES[0].accent, PALETTES[0].trim):
        assert np.any(np.all(np.abs(model.mesh.colours - c) < 1e-3, axis=1))
    other = costume_model(PALETTES[2])
    np.testing.assert_allclose(other.mesh.positions, model.mesh.positions, atol=1e-6)
    assert not np.allclose(other.mesh.colours, model.mesh.colours)


def test_shape_over_both_dancers(model: SkinnedMesh, bind: PoseBatch) -> None:
    p = model.mesh.positions
    knee = bind.positions[:, INDEX["l_knee"], 1].mean()
    # a skirt to about knee height, the trousered legs and the shoes below it
    assert knee - 0.15 < p[:, 1].min() < knee + 0.2
    assert p[:, 1].min() > 0.3
    # from under the head's back rim to behind the tail dancer's pelvis
    tail_pelvis = bind.positions[1, INDEX["pelvis"]]
    assert p[:, 2].min() < tail_pelvis[2] - 0.25
    assert p[:, 2].max() < bind.held_at[0, 2]
    # wide enough for both (elbows, knees), not too wide
    assert 0.4 < p[:, 0].max() < 0.65 and np.allclose(p[:, 0].max(), -p[:, 0].min(), atol=1e-3)
    # a tail above and behind the tail dancer's pelvis
    behind = p[:, 2] < tail_pelvis[2] - 0.3
    assert p[behind, 1].max() > tail_pelvis[1] + 0.2


def test_clear_of_the_dancers_at_rest(model: SkinnedMesh, bind: PoseBatch) -> None:
    depth, where = _depth(model.mesh.positions.astype(np.float64), bind, [0, 1])
    assert depth < -0.02, where


def test_sewn_to_the_heads_back_rim(model: SkinnedMesh, bind: PoseBatch) -> None:
    sewn = _sewn(model)
    assert sewn.sum() >= 10
    head = head_matrices(bind, np.array([0]))[0]
    rim = back_rim(65, np.radians(150.0)) @ head[:3, :3].T + head[:3, 3]
    points = model.mesh.positions[sewn].astype(np.float64)
    assert _to_rim(points, rim).max() < 0.01
    assert np.ptp(points[:, 0]) > 0.5  # all along it, from one side to the other


def test_bind_pose_reproduces_the_mesh(model: SkinnedMesh, bind: PoseBatch) -> None:
    matrices = costume_joint_matrices(bind, np.array([0]))
    assert matrices.shape == (1, K, 4, 4)
    np.testing.assert_allclose(
        matrices[0] @ model.inverse_bind, np.broadcast_to(np.eye(4), (K, 4, 4)), atol=1e-9
    )
    pos, nrm = skin(model, matrices)
    assert pos.shape == nrm.shape == (1, model.mesh.vertices, 3)
    assert pos.dtype == nrm.dtype == np.float32
    np.testing.assert_allclose(pos[0], model.mesh.positions, atol=1e-5)
    np.testing.assert_allclose(nrm[0], model.mesh.normals, atol=1e-4)


def test_bound_to_another_start(model: SkinnedMesh) -> None:
    # a lion bound where it stands elsewhere, turned: the same costume moved with it
    poses = Director([LionStart(1.5, -2.0, 0.7)]).advance(0.0).poses
    moved = costume_model(PALETTES[0], poses)
    c, s = np.cos(0.7), np.sin(0.7)
    turn = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    expected = model.mesh.positions @ turn.T + [1.5, 0.0, -2.0]
    np.testing.assert_allclose(moved.mesh.positions, expected, atol=2e-3)
    pos, _ = skin(moved, costume_joint_matrices(poses, np.array([0])))
    np.testing.assert_allclose(pos[0], moved.mesh.positions, atol=1e-5)


def test_batched_over_lions(model: SkinnedMesh) -> None:
    director = Director(default_starts(3))
    poses = director.advance(0.0).poses
    heads = np.array([0, 2, 4])
    matrices = costume_joint_matrices(poses, heads)
    assert matrices.shape == (3, K, 4, 4)
    np.testing.assert_allclose(matrices[1], costume_joint_matrices(poses, np.array([2]))[0])
    np.testing.assert_allclose(matrices[:, 0], head_matrices(poses, heads))
    pelvis = COSTUME_JOINTS.index("tail.hips")
    np.testing.assert_allclose(matrices[:, pelvis, :3, 3], poses.positions[heads + 1, 0])
    pos, _ = skin(model, matrices)
    one, _ = skin(model, matrices[2:3])
    np.testing.assert_allclose(pos[2], one[0], atol=1e-6)
    # lions side by side: each costume where its lion is
    np.testing.assert_allclose(pos[:, :, 0].mean(axis=1), poses.held_at[heads, 0], atol=0.05)


def test_follows_a_real_play() -> None:
    """Three lions dance the Sneaking Lion at 30 fps: every frame the costumes stay sewn to
    the heads, above the floor, over the tail dancers' backs and clear of the dancers."""
    lions = 3
    director = Director(default_starts(lions))
    play = load_play(PLAYS / "sneaking_lion.toml")
    commands, _ = script_commands([play], list(range(lions)), PlaySettings())
    director.schedule(commands)
    heads = np.arange(0, 2 * lions, 2)
    model = costume_model(PALETTES[1])
    sewn = _sewn(model)
    rim_local = back_rim(65, np.radians(150.0))
    fps = 30
    moved = 0.0
    for k in range(int(3.5 * fps)):
        poses = director.advance(k / fps).poses
        pos, nrm = skin(model, costume_joint_matrices(poses, heads))
        assert np.isfinite(pos).all() and np.isfinite(nrm).all()
        np.testing.assert_allclose(np.linalg.norm(nrm, axis=2), 1.0, atol=1e-4)
        heads_m = head_matrices(poses, heads)
        for lion in range(lions):
            p = pos[lion].astype(np.float64)
            rim = rim_local @ heads_m[lion, :3, :3].T + heads_m[lion, :3, 3]
            assert _to_rim(p[sewn], rim).max() < 0.03
            assert p[:, 1].min() > 0.2
            chest = poses.positions[heads[lion] + 1, INDEX["chest"]]
            over = np.hypot(p[:, 0] - chest[0], p[:, 2] - chest[2]) < 0.12
            # (the tail bends as far as his hands need to keep hold of the belt: the
            # costume over his chest lies lower then, 0.24 m above it in this play)
            assert over.any() and p[over, 1].max() > chest[1] + 0.2
            if k % 10 == 0:
                depth, where = _depth(p, poses, [heads[lion], heads[lion] + 1])
                assert depth < 0.0, (k, lion, where, depth)
        if k == 0:
            start = pos.copy()
        moved = max(moved, float(np.abs(pos - start).max()))
    assert moved > 0.1  # it really danced


def test_derived_frames_are_rigid_and_follow_the_tail_dancers_skull() -> None:
    director = Director(default_starts(2))
    poses = director.advance(0.0).poses
    heads = np.array([0, 2])
    m = derived_matrices(poses, heads)
    assert m.shape == (2, len(DERIVED_JOINTS), 4, 4)
    rot = m[..., :3, :3]
    np.testing.assert_allclose(
        rot @ np.swapaxes(rot, -1, -2), np.broadcast_to(np.eye(3), rot.shape), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)
    skull = m[:, DERIVED_JOINTS.index("tail.skull"), :3, 3]
    head = poses.positions[heads + 1, INDEX["head"]]
    np.testing.assert_allclose(np.linalg.norm(skull - head, axis=1), np.hypot(0.1, 0.02), atol=1e-9)


def test_dancers_stay_inside_the_lion_awakes() -> None:
    """The Lion Awakes at 10 fps (the head dancer turning while the tail dancer lags aside,
    wide stances): the dancers hardly ever poke through the cloth, and never far."""
    director = Director(default_starts(1))
    play = load_play(PLAYS / "lion_awakes.toml")
    commands, seconds = script_commands([play], [0], PlaySettings())
    director.schedule(commands)
    model = costume_model(PALETTES[0])
    heads = np.array([0])
    fps = 10
    depths = []
    for k in range(int(seconds * fps) + 1):
        poses = director.advance(k / fps).poses
        pos, _ = skin(model, costume_joint_matrices(poses, heads))
        depths.append(_depth(pos[0].astype(np.float64), poses, [0, 1])[0])
    d = np.array(depths)
    assert np.mean(d > 0.02) < 0.03, np.mean(d > 0.02)
    assert d.max() < 0.05, d.max()
