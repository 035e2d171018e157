"""The cloth's two measures: how far the dancers poke through the costume
(``scene.poke_through``) and where the sheet folds (``scene.cloth_fold``), on made-up sheets
whose answers are known, at rest, on a calm play and on a sharp turn on the spot."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pytest
from numpy.typing import NDArray

from rhycap_live.app import RunOptions, Show, replay, run_plays
from rhycap_live.bench.cloth import (
    GROOVE,
    LIMIT,
    ClothMeter,
    ClothRun,
    groove_sessions,
    measure_play,
    measure_sharp_turn,
    plays_dir,
    sharp_turn,
)
from rhycap_live.core.body import PARENTS, adult
from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.conductor import HitRecord
from rhycap_live.core.director import Director, Frame, default_starts
from rhycap_live.formats.mapping import default_mapping
from rhycap_live.formats.play import load_play
from rhycap_live.formats.smf import load_midi
from rhycap_live.scene.cloth_fold import folds
from rhycap_live.scene.costume import (
    COLUMNS,
    ROWS,
    costume_joint_matrices,
    costume_model,
    sheet,
    skin,
)
from rhycap_live.scene.dancer import SEGMENTS, surface_samples
from rhycap_live.scene.palette import PALETTES
from rhycap_live.scene.poke_through import (
    body_points,
    crossings,
    hidden_by_head,
    layers_above,
    poke_through,
    signed_depths,
)

Array = NDArray[np.float64]


def _flat_sheet() -> tuple[Array, Array]:
    """A flat sheet in the plane y = 1, rows along z and columns along x, 5 cm apart,
    its outside up (``(1, ROWS, COLUMNS, 3)`` positions and normals)."""
    z, x = np.meshgrid(np.arange(ROWS) * 0.05, np.arange(COLUMNS) * 0.05, indexing="ij")
    grid = np.stack([x, np.ones_like(x), z], axis=-1)[None]
    normals = np.broadcast_to([0.0, 1.0, 0.0], grid.shape).copy()
    return grid, normals


def test_depth_on_a_flat_sheet() -> None:
    grid, normals = _flat_sheet()
    mid = np.array([0.5 * 0.05 * (COLUMNS - 1), 1.0, 0.5 * 0.05 * (ROWS - 1)])
    points = np.array(
        [
            mid + np.array([0.012, 0.02, 0.013]),  # 2 cm out, between vertices
            mid + np.array([0.0, -0.3, 0.0]),  # inside
            [-0.2, 0.5, mid[2]],  # beyond the sheet's edge: past it, not through it
        ]
    )[None]
    depth, row, col = signed_depths(grid, normals, points)
    np.testing.assert_allclose(depth[0, :2], [0.02, -0.3], atol=1e-9)
    assert depth[0, 2] == -np.inf
    np.testing.assert_allclose(row[0, 0], (mid[2] + 0.013) / 0.05, atol=1e-9)
    np.testing.assert_allclose(col[0, 0], (mid[0] + 0.012) / 0.05, atol=1e-9)
    owner = np.array([3.0, 2.0, len(SEGMENTS) + 10.0])
    poke = poke_through(grid, normals, points, owner)
    np.testing.assert_allclose(poke.depth, [0.02])
    assert poke.dancer[0] == 0 and SEGMENTS[int(poke.segment[0])].name == "l_upper_arm"
    assert "on top" in poke.where(0) and "head dancer's l_upper_arm" in poke.where(0)


def test_surface_samples_cover_the_drawn_body() -> None:
    body = adult()
    local, segment = surface_samples(body)
    assert local.shape == (len(segment), 3) and set(segment) == set(range(len(SEGMENTS)))
    thigh = [s.name for s in SEGMENTS].index("l_thigh")
    radii = np.linalg.norm(local[segment == thigh][:, [0, 2]], axis=1)
    # the thigh's tube from 9.5 cm at the hip to 7.5 at the knee, samples all along it
    assert radii.min() > 0.07 and radii.max() < 0.1
    along = np.sort(np.abs(local[segment == thigh][:, 1]))
    assert np.diff(np.unique(np.round(along, 4))).max() <= 0.03 + 1e-9


def test_nothing_through_or_folded_at_rest() -> None:
    poses = Director(default_starts(2)).advance(0.0).poses
    heads = np.array([0, 2])
    model = costume_model(PALETTES[0])
    pos, nrm = skin(model, costume_joint_matrices(poses, heads))
    points, owner = body_points(poses, heads, surface_samples(adult()))
    assert points.shape[:2] == (2, len(owner))
    poke = poke_through(sheet(pos), sheet(nrm), points, owner)
    np.testing.assert_array_equal(poke.depth, 0.0)
    f = folds(sheet(model.mesh.positions[None])[0], sheet(pos), sheet(nrm))
    np.testing.assert_array_equal(f.count, 0)
    np.testing.assert_allclose(f.smallest, 1.0, atol=1e-4)


def test_a_row_pushed_back_over_the_next_is_folded() -> None:
    grid, normals = _flat_sheet()
    folded = grid.copy()
    folded[0, 10, 5:9, 2] += 0.09  # past row 11: the cloth crosses itself there
    f = folds(grid[0], folded, normals)
    assert f.turned[0] > 0 and f.count[0] >= f.turned[0]
    squashed = grid.copy()
    squashed[0, 10:, :, 2] = grid[0, 10, 0, 2] + 0.2 * (grid[0, 10:, :, 2] - grid[0, 10, 0, 2])
    f = folds(grid[0], squashed, normals)
    assert f.turned[0] == 0 and f.count[0] == 2 * (ROWS - 11) * (COLUMNS - 1)
    np.testing.assert_allclose(f.smallest[0], 0.2, atol=1e-9)


def test_a_calm_play_keeps_the_dancers_inside() -> None:
    """The Sneaking Lion at 10 fps: no dancer through the cloth by more than 1 cm."""
    run = measure_play(plays_dir() / "sneaking_lion.toml", 10.0)
    assert run.frames > 100
    assert run.worst <= LIMIT, (run.worst, run.where, run.worst_t)


def test_a_head_dancer_turned_far_on_the_spot_keeps_both_dancers_inside() -> None:
    """The head dancer (and the lion head) turned on the spot up to 110 degrees either way,
    the tail dancer still: no dancer through the cloth by more than 1 cm. The frame over the
    tail dancer's skull takes half the turn (``costume.SKULL_TURN``), so the cloth twists
    from the rim to him; turned as the lion's line, the cloth behind the rim swung across
    him, 45 cm through at 90 degrees."""
    run = measure_sharp_turn(12, 110.0)
    assert run.frames == 24
    assert run.worst <= LIMIT, (run.worst, run.where, run.worst_t)


@pytest.mark.xfail(strict=True, reason="issue 12: the cloth still folds on a sharp turn")
def test_no_folds_on_a_sharp_turn() -> None:
    meter = ClothMeter("turn")
    worst = 0
    for _, poses in sharp_turn(7, 120.0):
        pos, nrm = skin(meter.model, costume_joint_matrices(poses, np.array([0])))
        worst = max(worst, int(folds(meter.bind, sheet(pos), sheet(nrm)).count[0]))
    assert worst == 0


def _pleated_sheet() -> tuple[Array, Array]:
    """The flat sheet with a pleat hanging down into the body between rows 12 and 17: rows
    13 to 15 go 30 cm straight down, rows 16 and 17 come back up (a fold, its walls' skinned
    normals facing along the rows), as the cloth folds when skinning squashes it."""
    grid, normals = _flat_sheet()
    z0 = grid[0, 12, 0, 2]
    for k, drop in zip(range(13, 18), (0.1, 0.2, 0.3, 0.2, 0.1), strict=True):
        grid[0, k, :, 1] = 1.0 - drop
        grid[0, k, :, 2] = z0 + (0.01 if k > 15 else 0.0) + (0.01 if k == 15 else 0.0)
    grid[0, 18:, :, 2] -= 5 * 0.05 - 0.02
    normals[0, 13:15] = [0.0, 0.0, -1.0]
    normals[0, 15] = [0.0, -1.0, 0.0]
    normals[0, 16:18] = [0.0, 0.0, 1.0]
    return grid, normals


def test_a_fold_facing_the_body_does_not_read_as_through() -> None:
    """Under the cloth, beside a pleat hanging into the body: the nearest cloth is the
    pleat's wall, whose outside faces the point, so by the nearest point alone it is 2 cm
    out; along the body from the pelvis under the sheet it crosses no cloth, so it is in.
    A point 2 cm above the sheet is through either way."""
    grid, normals = _pleated_sheet()
    x = 0.5 * 0.05 * (COLUMNS - 1) + 0.013
    z0 = grid[0, 12, 0, 2]
    beside = np.array([x, 0.8, z0 - 0.02])
    above = np.array([x, 1.02, 0.2])
    points = np.stack([beside, above])[None]
    # both points on the head dancer's torso; every joint on the pelvis, under the sheet
    torso = [s.name for s in SEGMENTS].index("torso")
    owner = np.array([torso, torso], np.float64)
    joints = np.broadcast_to([x + 0.013, 0.3, 0.52], (1, 2, len(PARENTS), 3)).copy()
    depth, _, _ = signed_depths(grid, normals, points)
    assert depth[0, 0] == pytest.approx(0.02, abs=1e-6)  # the misreading
    np.testing.assert_allclose(poke_through(grid, normals, points[:, :1], owner[:1]).depth, 0.02)
    inside = poke_through(grid, normals, points[:, :1], owner[:1], joints)
    np.testing.assert_array_equal(inside.depth, 0.0)
    np.testing.assert_allclose(poke_through(grid, normals, points, owner, joints).depth, 0.02)


def test_crossings_count_every_layer() -> None:
    grid, _ = _pleated_sheet()
    flat = grid[0].reshape(-1, 3)
    x = 0.5 * 0.05 * (COLUMNS - 1) + 0.013
    z0 = grid[0, 12, 0, 2]
    start = np.array([[x, 0.5, 0.22], [x, 0.5, 0.22], [x, 0.8, z0 - 0.1], [-0.3, 0.5, 0.22]])
    end = np.array([[x, 1.5, 0.22], [x, 0.9, 0.22], [x, 0.8, z0 + 0.1], [-0.3, 1.5, 0.22]])
    # up through the sheet; short of it; across the pleat's two walls; beside the sheet
    np.testing.assert_array_equal(crossings(flat, start, end), [1, 0, 2, 0])
    np.testing.assert_array_equal(layers_above(start, flat), [1, 1, 1, 0])


def test_the_head_dancers_head_is_hidden_by_the_lion_head() -> None:
    """At rest the head dancer's head is inside the lion head's shell (what a fold by the
    rim seems to push out through the cloth there is hidden by the head); the tail
    dancer's is not."""
    poses = Director(default_starts(1)).advance(0.0).poses
    points, owner = body_points(poses, np.array([0]), surface_samples(adult()))
    hidden = hidden_by_head(poses, np.array([0]), points)[0]
    head = [s.name for s in SEGMENTS].index("head")
    assert hidden[owner == head].all()
    assert not hidden[owner == len(SEGMENTS) + head].any()
    torso = [s.name for s in SEGMENTS].index("torso")
    assert not hidden[owner == torso].any()


def test_the_skirt_goes_out_with_a_wide_stance() -> None:
    """The Procession at 10 s (5 fps): the head dancer's left knee 46 cm out to his side.
    The skirt beside a thigh rides on the knee (``thigh`` frames), so his leg stays under
    it; turned with the thigh about the hip, it left his shin and shoe 50 cm through."""
    director = Director(default_starts(1))
    play = load_play(plays_dir() / "procession.toml")
    director.schedule(script_commands([play], [0], PlaySettings())[0])
    for k in range(51):
        poses = director.advance(k / 5.0).poses
    heads = np.array([0])
    model = costume_model(PALETTES[0])
    pos, nrm = skin(model, costume_joint_matrices(poses, heads))
    points, owner = body_points(poses, heads, surface_samples(adult()))
    joints = np.stack([poses.positions[heads], poses.positions[heads + 1]], axis=1)
    hidden = hidden_by_head(poses, heads, points)
    poke = poke_through(sheet(pos), sheet(nrm), points, owner, joints, hidden)
    assert poke.depth[0] <= LIMIT, (poke.depth[0], poke.where(0))


class _Window(ClothMeter):
    """A cloth meter that measures only the frames from ``start`` to ``end``, seconds."""

    def __init__(self, name: str, start: float, end: float) -> None:
        super().__init__(name)
        self.start, self.end = start, end

    def observe(self, frame: Frame, hits: Sequence[HitRecord] = ()) -> None:
        if self.start - 1e-9 <= frame.t <= self.end + 1e-9:
            super().observe(frame, hits)


def _worst_in(session: str, start: float) -> ClothRun:
    """The cloth over the Groove session ``session`` (its name's start) at 10 fps, measured
    from ``start`` for 0.8 s (skips where the excerpt is absent)."""
    found = [p for p in groove_sessions() if p.stem.startswith(session)]
    if not found:
        pytest.skip(f"the Groove MIDI excerpt is not beside the checkout ({GROOVE})")
    recording = load_midi(found[0])
    return _metered_window(
        session, start, lambda options, view: replay(recording, default_mapping(), options, view)
    )


def _metered_window(
    name: str, start: float, run: Callable[[RunOptions, Callable[[Show], ClothMeter]], object]
) -> ClothRun:
    """The cloth over ``run(options, view)`` at 10 fps, measured from ``start`` for 0.8 s."""
    meter = _Window(name, start, start + 0.8)

    def view(show: Show) -> ClothMeter:
        return meter

    run(RunOptions(fps=10.0, seconds=start + 0.85), view)
    assert meter.result.frames == 9
    return meter.result


@pytest.mark.parametrize(
    ("session", "start"), [("4_latin-brazilian_92", 14.8), ("150_soul_105", 18.0)]
)
def test_a_head_dancer_turned_against_his_lion_stays_under_its_flank(
    session: str, start: float
) -> None:
    """Groove sessions where the head dancer lunges turned 18 degrees (and more) against
    his lion's line: his thigh and hips stay under the flank beside him. The cloth beside
    his hips and knees rides on frames turned as the lion's line (``hips``, ``thigh``);
    turned with his pelvis, the flank half a metre out swung across his own thigh, 34 cm
    (latin, 15.2 s) and 27 cm (soul, 18.4 s) through."""
    run = _worst_in(session, start)
    assert run.worst <= LIMIT, (run.worst, run.where)


def test_an_arm_swung_back_with_the_head_stays_under_the_cloth() -> None:
    """Groove funk 112 from 16 s: the lion head (and the head dancer's arms, which hold it)
    turned far against the lion's body, so his left forearm swung back against the flank
    behind the rim. The sleeve frames push the cloth there out over it; without them the
    forearm was 13 cm through at 16.4 s."""
    run = _worst_in("49_funk_112", 16.0)
    assert run.worst <= LIMIT, (run.worst, run.where)


def test_the_head_dancers_elbows_stay_inside_when_he_raises_the_head() -> None:
    """Groove jazz 215 from 10.4 s: the head dancer raises the lion head high. His elbows
    point out less than the tail dancer's (``CARRIER_ELBOW_POLES``), so they stay inside
    the costume sewn to the head's back rim; pointing out as far as the tail dancer's,
    his upper arm came out past the rim's end, 12 cm at 10.8 s."""
    run = _worst_in("3_jazz-swing_215", 10.4)
    assert run.worst <= LIMIT, (run.worst, run.where)


@pytest.mark.parametrize("start", [16.0, 18.8])
def test_a_head_turned_square_to_its_lion_keeps_the_arms_inside(start: float) -> None:
    """Groove breakbeat 170 from 16 s: the head dancer (and the lion head he holds) turned
    about 90 degrees against his lion. The cloth from the head's rim twists to the tail
    dancer's skull, whose frame takes half the turn (``costume.SKULL_TURN``); turned as the
    lion's line, it twisted all at the rim and his upper arm was 16 cm through at 19.2 s."""
    run = _worst_in("81_dance-breakbeat_170", start)
    assert run.worst <= LIMIT, (run.worst, run.where, run.worst_t)


def test_the_tail_dancers_hands_stay_under_the_flank_when_the_head_turns() -> None:
    """The Lion Awakes from 6 s: the head dancer turns 67 degrees against his lion and the
    cloth behind the rim twists with him (``costume.SKULL_TURN``), over the tail dancer's
    hands at his waist. The cloth over those hands rides on the sleeve on that side, which
    they push out too; without that push his right forearm was 2.2 cm through at 6.6 s."""
    play = load_play(plays_dir() / "lion_awakes.toml")
    run = _metered_window(
        "lion_awakes", 6.0, lambda options, view: run_plays([play], options, view)
    )
    assert run.worst <= LIMIT, (run.worst, run.where, run.worst_t)


@pytest.mark.parametrize(("session", "start"), [("104_pop_132", 11.3), ("91_neworleans", 10.4)])
def test_a_head_dancer_ducks_under_the_rim_of_a_head_held_far_out(
    session: str, start: float
) -> None:
    """Groove pop 132 from 11.3 s and neworleans 93 from 10.4 s: the lion head held far out
    in front, the head dancer's neck about half a metre behind its centre, where the shell
    has come down to its back rim. He ducks his head (``pose_solver.DUCK``), so his skull
    stays under the rim; upright, it came out through the cloth sewn there, 5.1 cm at 11.4 s
    and 8.4 cm at 10.7 s."""
    run = _worst_in(session, start)
    assert run.worst <= LIMIT, (run.worst, run.where, run.worst_t)
