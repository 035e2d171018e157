"""The lion head's geometry (``scene.lion_head``): valid meshes, the palette's colours, the
head dancer's head and hands inside it, the jaw and the eyelids on their hinges, and the
expression (blinks and mouth) from time and pose.

The head dancer's pose is a real frame of the Director: one lion at rest, at t = 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray

from rhycap_live.core.body import INDEX
from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.director import Director, default_starts
from rhycap_live.core.pose_solver import HANDLES, PoseBatch
from rhycap_live.formats.play import load_play
from rhycap_live.scene.lion_head import (
    HingedPart,
    LionHeadModel,
    back_rim,
    blink_amount,
    expression,
    head_matrices,
    hinge_matrix,
    lion_head_model,
)
from rhycap_live.scene.mesh import Mesh, spikes, surface, swept_tube, vertex_normals
from rhycap_live.scene.palette import EYE_WHITE, MIRROR, PALETTES, PUPIL

Array = NDArray[np.float64]
PLAYS = Path(__file__).resolve().parents[2] / "plays"
#: The dancer's skull: drawn this far above the head joint (its frame), this big (metres).
SKULL_OFFSET = np.array([0.0, 0.1, 0.02])
SKULL_RADIUS = 0.11


@pytest.fixture(scope="module")
def model() -> LionHeadModel:
    return lion_head_model(PALETTES[0])


@pytest.fixture(scope="module")
def bind() -> PoseBatch:
    return Director(default_starts(1)).advance(0.0).poses


def _meshes(model: LionHeadModel) -> dict[str, Mesh]:
    return {"shell": model.shell, "jaw": model.jaw.mesh, "eyelids": model.eyelids.mesh}


def _face_normals(mesh: Mesh) -> Array:
    p = mesh.positions.astype(np.float64)
    t = mesh.indices
    return np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])


def _winding_agreement(mesh: Mesh) -> float:
    """Area fraction of the triangles whose winding faces the way their vertex normals do."""
    face = _face_normals(mesh)
    vertex = mesh.normals[mesh.indices].astype(np.float64).sum(axis=1)
    area = np.linalg.norm(face, axis=1)
    agree = np.einsum("ij,ij->i", face, vertex) > 0
    return float(area[agree].sum() / area.sum())


def _signed_volume(mesh: Mesh) -> float:
    p = mesh.positions.astype(np.float64)
    t = mesh.indices
    return float(np.einsum("ij,ij->i", p[t[:, 0]], np.cross(p[t[:, 1]], p[t[:, 2]])).sum() / 6)


def _boundary_edges(mesh: Mesh) -> tuple[int, int]:
    """``(open, total)`` edges after welding coincident vertices (1e-5 m)."""
    key = np.round(mesh.positions.astype(np.float64) / 1e-5).astype(np.int64)
    _, weld = np.unique(key, axis=0, return_inverse=True)
    t = weld.ravel()[mesh.indices]
    t = t[(t[:, 0] != t[:, 1]) & (t[:, 1] != t[:, 2]) & (t[:, 0] != t[:, 2])]
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    _, count = np.unique(edges, axis=0, return_counts=True)
    return int((count == 1).sum()), len(count)


def _ray_hits(mesh: Mesh, origin: Array, direction: Array) -> Array:
    """Distances along the ray at which it crosses ``mesh``'s triangles (Moller-Trumbore)."""
    p = mesh.positions.astype(np.float64)
    a, b, c = (p[mesh.indices[:, k]] for k in range(3))
    e1, e2 = b - a, c - a
    h = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origin - a
    u = inv * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    v = inv * (q @ direction)
    t = inv * np.einsum("ij,ij->i", e2, q)
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9)
    return np.sort(t[hit])


def _to_head(bind: PoseBatch, world: Array) -> Array:
    """World points ``(..., 3)`` in the head dancer's lion-head frame."""
    return np.asarray((world - bind.held_at[0]) @ bind.held_rot[0], np.float64)


def _skull(poses: PoseBatch, row: int) -> Array:
    head = INDEX["head"]
    return np.asarray(
        poses.positions[row, head] + poses.world[row, head] @ SKULL_OFFSET, np.float64
    )


def _area_colours(mesh: Mesh) -> dict[tuple[float, ...], float]:
    """Triangle area per (rounded) colour of the triangle's first vertex."""
    area = np.linalg.norm(_face_normals(mesh), axis=1)
    out: dict[tuple[float, ...], float] = {}
    for rgb, a in zip(np.round(mesh.colours[mesh.indices[:, 0]], 3), area, strict=True):
        key = tuple(float(c) for c in rgb)
        out[key] = out.get(key, 0.0) + float(a)
    return out


def _has_colour(mesh: Mesh, rgb: tuple[float, float, float]) -> bool:
    return bool(np.any(np.all(np.abs(mesh.colours - np.asarray(rgb)) < 1e-3, axis=1)))


# -- meshes -------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["shell", "jaw", "eyelids"])
def test_meshes_are_valid(model: LionHeadModel, name: str) -> None:
    mesh = _meshes(model)[name]
    assert mesh.positions.dtype == np.float32 and mesh.positions.shape[1] == 3
    assert mesh.normals.shape == mesh.positions.shape == mesh.colours.shape
    assert mesh.indices.dtype == np.uint32 and mesh.indices.shape[1] == 3
    assert int(mesh.indices.max()) < mesh.vertices
    assert np.isfinite(mesh.positions).all() and np.isfinite(mesh.normals).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-4)
    assert mesh.colours.min() >= 0.0 and mesh.colours.max() <= 1.0
    # wound counter-clockwise from outside: the normals agree with the winding (the base
    # caps of the fur tufts, whose corners carry the side normals, are the only exception)
    assert _winding_agreement(mesh) > 0.97


def test_new_primitives_wind_with_their_normals() -> None:
    t = np.linspace(0.0, 1.0, 7)[:, None]
    centres = np.concatenate([0 * t, t, 0.3 * t**2], axis=1)
    tube = swept_tube(centres, 0.1 * (1.0 - t[:, 0]) + 0.01)
    cones = spikes(np.zeros((3, 3)), np.eye(3), 0.1)
    theta = np.linspace(0.1, 3.0, 9)[:, None]
    phi = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)[None, :]
    sphere = np.stack(
        np.broadcast_arrays(
            np.sin(theta) * np.sin(phi), np.cos(theta), np.sin(theta) * np.cos(phi)
        ),
        axis=-1,
    )
    cap = surface(sphere, wrap=True)
    for mesh in (tube, cones, cap):
        assert _winding_agreement(mesh) > 0.97
    # outward: the normals point away from the axis / the centre
    assert np.all(np.einsum("ij,ij->i", cap.normals, cap.positions) > 0)
    side = tube.positions - np.repeat(centres, 10, axis=0)
    assert np.mean(np.einsum("ij,ij->i", tube.normals, side) > 0) > 0.95
    assert _signed_volume(cones) > 0
    np.testing.assert_allclose(vertex_normals(cap.positions, cap.indices), cap.normals, atol=1e-6)


def test_head_is_closed_ish_and_faces_out(model: LionHeadModel) -> None:
    # the jaw is a closed solid; the shell (with its lining) is closed but for the mirror
    # and a few pieces; both enclose a positive volume, so they face out
    open_edges, edges = _boundary_edges(model.jaw.mesh)
    assert open_edges == 0
    open_edges, edges = _boundary_edges(model.shell)
    assert open_edges < 0.01 * edges
    assert _signed_volume(model.shell) > 0.01
    assert _signed_volume(model.jaw.mesh) > 0.01


def test_vertex_count_is_moderate(model: LionHeadModel) -> None:
    assert 1500 < model.vertices < 6000


def test_size_and_shape(model: LionHeadModel) -> None:
    p = np.concatenate([m.positions for m in _meshes(model).values()])
    width = float(np.ptp(p[:, 0]))
    assert 0.7 <= width <= 0.95
    assert 0.7 <= float(np.ptp(p[:, 1])) <= 1.2
    # left-right symmetric
    mirrored = np.sort(np.round(p * [-1.0, 1.0, 1.0], 3), axis=0)
    np.testing.assert_allclose(mirrored, np.sort(np.round(p, 3), axis=0), atol=2e-3)
    # the face is in front (+z): the eyes and the mirror are forward of the middle
    eyes = model.shell.positions[np.all(np.abs(model.shell.colours - EYE_WHITE) < 1e-3, axis=1)]
    mirror = model.shell.positions[np.all(np.abs(model.shell.colours - MIRROR) < 1e-3, axis=1)]
    assert eyes[:, 2].min() > 0.2 and mirror[:, 2].min() > 0.1
    # the horn tops the head, the mirror sits between it and the eyes
    assert mirror[:, 1].mean() > eyes[:, 1].max()
    top = model.shell.positions[np.argmax(model.shell.positions[:, 1])]
    assert abs(top[0]) < 0.05 and top[1] > mirror[:, 1].max()


# -- colours ------------------------------------------------------------------------------


def test_main_colour_is_the_palettes(model: LionHeadModel) -> None:
    areas = _area_colours(model.shell)
    biggest = max(areas, key=lambda k: areas[k])
    np.testing.assert_allclose(biggest, PALETTES[0].main, atol=1e-3)
    for rgb in (PALETTES[0].accent, PALETTES[0].trim, PALETTES[0].face, MIRROR, EYE_WHITE, PUPIL):
        assert _has_colour(model.shell, rgb), rgb
    assert _has_colour(model.jaw.mesh, PALETTES[0].trim)  # the beard
    assert _has_colour(model.eyelids.mesh, PALETTES[0].main)


def test_two_palettes_give_two_heads() -> None:
    gold, red = lion_head_model(PALETTES[0]), lion_head_model(PALETTES[1])
    # the same geometry, other colours
    np.testing.assert_array_equal(gold.shell.positions, red.shell.positions)
    assert not np.allclose(gold.shell.colours, red.shell.colours)
    assert not np.allclose(gold.jaw.mesh.colours, red.jaw.mesh.colours)
    assert _has_colour(red.shell, PALETTES[1].main) and not _has_colour(red.shell, PALETTES[0].main)


# -- the dancer inside --------------------------------------------------------------------


def test_head_encloses_the_dancers_skull(model: LionHeadModel, bind: PoseBatch) -> None:
    skull = _to_head(bind, _skull(bind, 0))
    # shell all round it: up, forward, both sides, back-up (the opening is below and behind)
    for direction in ([0, 1, 0], [0, 0, 1], [1, 0, 0], [-1, 0, 0], [0, 1, -1], [1, 1, 1]):
        d = np.asarray(direction, np.float64)
        hits = _ray_hits(model.shell, skull, d / np.linalg.norm(d))
        assert len(hits) > 0, direction
        assert hits[0] > SKULL_RADIUS, direction
    # and no part of the shell cuts into the skull
    assert np.linalg.norm(model.shell.positions - skull, axis=1).min() > SKULL_RADIUS + 0.01


def test_hands_grip_inside_the_head(model: LionHeadModel, bind: PoseBatch) -> None:
    wrists = _to_head(bind, bind.positions[0, [INDEX["l_wrist"], INDEX["r_wrist"]]])
    np.testing.assert_allclose(wrists, HANDLES, atol=1e-3)
    for hand in wrists:
        out = np.array([np.sign(hand[0]), 0.0, 0.0])
        for direction in (np.array([0.0, 1.0, 0.0]), out, np.array([0.0, 0.0, 1.0])):
            assert len(_ray_hits(model.shell, hand, direction)) > 0


def test_head_matrices_place_the_handles_at_the_wrists(bind: PoseBatch) -> None:
    poses = Director(default_starts(3)).advance(0.0).poses
    heads = np.array([0, 2, 4])
    m = head_matrices(poses, heads)
    assert m.shape == (3, 4, 4)
    np.testing.assert_allclose(m[:, 3], [[0, 0, 0, 1]] * 3)
    for k, h in enumerate(heads):
        grips = HANDLES @ m[k, :3, :3].T + m[k, :3, 3]
        wrists = poses.positions[h, [INDEX["l_wrist"], INDEX["r_wrist"]]]
        np.testing.assert_allclose(grips, wrists, atol=1e-3)


def test_back_rim_is_on_the_shell_behind_the_head(model: LionHeadModel) -> None:
    rim = back_rim(9)
    near = np.linalg.norm(model.shell.positions[None] - rim[:, None], axis=2).min(axis=1)
    assert near.max() < 0.03
    assert rim[4, 2] < -0.4  # the top of the rim is at the back
    assert rim[0, 0] > 0.2 and rim[-1, 0] < -0.2  # from the left over the top to the right


# -- hinges -------------------------------------------------------------------------------


def _moved(part: HingedPart, amount: float) -> Array:
    m = hinge_matrix(part, np.array([amount]))[0]
    return np.asarray(part.mesh.positions @ m[:3, :3].T + m[:3, 3], np.float64)


def test_hinge_matrix(model: LionHeadModel) -> None:
    m = hinge_matrix(model.jaw, np.array([0.0, 0.5, 1.0, 2.0]))
    assert m.shape == (4, 4, 4)
    np.testing.assert_allclose(m[0], np.eye(4), atol=1e-12)
    np.testing.assert_allclose(m[3], m[2])  # clamped at 1
    # a rotation by amount * max_angle about the axis, keeping the pivot
    angle = np.arccos(np.clip((np.trace(m[2, :3, :3]) - 1) / 2, -1, 1))
    assert angle == pytest.approx(model.jaw.max_angle)
    np.testing.assert_allclose(m[1, :3, :3] @ model.jaw.pivot + m[1, :3, 3], model.jaw.pivot)
    np.testing.assert_allclose(m[1, :3, :3] @ model.jaw.axis, model.jaw.axis, atol=1e-12)


def test_jaw_opens_the_mouth(model: LionHeadModel) -> None:
    lows = [_moved(model.jaw, a)[:, 1].min() for a in (0.0, 0.5, 1.0)]
    assert lows[0] > lows[1] > lows[2]
    assert lows[0] - lows[2] > 0.05
    # the lower teeth drop away from the upper lip: the front of the jaw opens a gap
    closed, opened = _moved(model.jaw, 0.0), _moved(model.jaw, 1.0)
    front = closed[:, 2] > closed[:, 2].max() - 0.08
    top_closed = closed[front, 1].max()
    top_open = opened[front, 1].max()
    assert top_closed - top_open > 0.08
    assert model.jaw.pivot[2] < closed[:, 2].mean()  # hinged at the back


def _eyes(model: LionHeadModel) -> Array:
    white = np.all(np.abs(model.shell.colours - EYE_WHITE) < 1e-3, axis=1)
    p = model.shell.positions[white].astype(np.float64)
    return np.stack([p[p[:, 0] > 0].mean(axis=0), p[p[:, 0] < 0].mean(axis=0)])


def test_eyelids_cover_the_eyes_when_closed(model: LionHeadModel) -> None:
    for eye in _eyes(model):
        start = eye + np.array([0.0, 0.0, 0.4])
        back = np.array([0.0, 0.0, -1.0])
        for amount, covered in ((0.0, False), (1.0, True)):
            m = hinge_matrix(model.eyelids, np.array([amount]))[0]
            lids = model.eyelids.mesh.transformed(m)
            hits = _ray_hits(lids, start, back)
            eyeball = _ray_hits(model.shell, start, back)
            assert len(eyeball) > 0
            lid_first = len(hits) > 0 and hits[0] < eyeball[0]
            assert lid_first == covered, (eye, amount)


# -- expression ---------------------------------------------------------------------------


def test_blink_is_deterministic_short_and_per_lion() -> None:
    lions = np.arange(3)
    t = np.arange(0.0, 60.0, 1.0 / 60.0)
    series = np.array([blink_amount(float(x), lions) for x in t])  # (T, 3)
    again = np.array([blink_amount(float(x), lions) for x in t[::97]])
    np.testing.assert_array_equal(series[::97], again)
    assert series.min() >= 0.0 and series.max() <= 1.0
    closed = series > 0.5
    assert np.all(closed.mean(axis=0) > 0.002) and np.all(closed.mean(axis=0) < 0.05)
    # each lion blinks every few seconds, each blink about 0.15 s long
    for k in lions:
        moving = series[:, k] > 0
        starts = np.flatnonzero(moving[1:] & ~moving[:-1]) + 1
        ends = np.flatnonzero(~moving[1:] & moving[:-1]) + 1
        assert 8 <= len(starts) <= 40
        gaps = np.diff(t[starts])
        assert gaps.max() < 8.0
        lengths = (ends[: len(starts)] - starts[: len(ends)]) / 60.0
        assert np.all(np.abs(lengths - 0.15) < 0.03)
    # on their own schedules
    assert not np.array_equal(closed[:, 0], closed[:, 1])
    assert not np.array_equal(closed[:, 1], closed[:, 2])


def test_expression_from_a_real_dance() -> None:
    director = Director(default_starts(2))
    play = load_play(PLAYS / "procession.toml")
    commands, _ = script_commands([play], [0, 1], PlaySettings())
    director.schedule(commands)
    heads = np.array([0, 2])
    blinks, mouths = [], []
    for k in range(0, 6 * 60):
        t = k / 60.0
        poses = director.advance(t).poses
        blink, mouth = expression(t, poses, heads)
        assert blink.shape == mouth.shape == (2,)
        if k == 0:
            assert np.all(mouth < 0.1)  # at rest the mouth is (nearly) shut
            np.testing.assert_array_equal(expression(t, poses, heads)[1], mouth)
        blinks.append(blink)
        mouths.append(mouth)
    b, m = np.array(blinks), np.array(mouths)
    assert b.min() >= 0 and b.max() <= 1 and m.min() >= 0 and m.max() <= 1
    # the same dance for both lions: the same mouth (up to its chew), their own blinks
    assert m.max() > 0.4  # (the followed mouth, ``core.face``, opens less than the pose asks)
    assert np.corrcoef(m[:, 0], m[:, 1])[0, 1] > 0.9
    assert not np.array_equal(b[:, 0] > 0.5, b[:, 1] > 0.5)
    # smooth: the mouth follows the pose with its own dynamics (0.28 a frame before it had)
    assert np.abs(np.diff(m, axis=0)).max() < 0.1
