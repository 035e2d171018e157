"""The reach limits (core.reach) and the soft IK reach they give every limb."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rhycap_live.core import ik
from rhycap_live.core import keypose as kp
from rhycap_live.core.body import INDEX, adult
from rhycap_live.core.pose_solver import (
    HEAD_POSTURE,
    NECK_UNDER_HEAD,
    TAIL_POSTURE,
    PoseSolver,
    limb_chains,
)
from rhycap_live.core.reach import (
    REACH,
    ankle_ceiling,
    distance_floor,
    pelvis_ceiling,
    pitch_to_reach,
    soft_lower,
    soft_upper,
)
from rhycap_live.core.rotations import axis_angle, rot_x
from rhycap_live.scene.costume import SKULL
from rhycap_live.scene.dancer import SEGMENTS
from rhycap_live.scene.lion_head import inside_shell

finite = st.floats(-10.0, 10.0, allow_nan=False)
widths = st.floats(0.001, 1.0)


@given(finite, finite, widths)
def test_soft_upper_stays_below_its_limit_and_is_the_identity_under_its_knee(
    x: float, limit: float, width: float
) -> None:
    out = float(soft_upper(x, limit, width))
    assert out <= limit + 1e-12 * (1.0 + abs(limit))  # (met only in rounding)
    if x <= limit - width:
        assert out == x
    assert out <= x  # it only ever lowers


@given(finite, finite, widths)
def test_soft_upper_is_monotone_continuous_and_smooth(x: float, limit: float, width: float) -> None:
    h = 1e-6
    lo, mid, hi = (float(soft_upper(v, limit, width)) for v in (x - h, x, x + h))
    assert lo <= mid <= hi
    # its slope is within (0, 1] on both sides of x: no jump in value or rate
    assert 0.0 <= (hi - mid) / h <= 1.0 + 1e-6
    assert abs((hi - mid) - (mid - lo)) <= 2e-3 * h / width + 1e-12


def test_soft_limits_with_infinite_limits_leave_the_value() -> None:
    x = np.array([-1.0, 0.0, 3.0])
    np.testing.assert_array_equal(soft_upper(x, np.inf, 0.1), x)
    np.testing.assert_array_equal(soft_upper(x, -np.inf, 0.1), x)
    np.testing.assert_array_equal(soft_lower(x, -np.inf, 0.1), x)
    np.testing.assert_array_equal(soft_lower(x, np.inf, 0.1), x)


@given(finite, finite, widths)
def test_soft_lower_mirrors_soft_upper(x: float, limit: float, width: float) -> None:
    assert float(soft_lower(x, limit, width)) == -float(soft_upper(-x, -limit, width))
    assert float(soft_lower(x, limit, width)) >= x


def _legs(m: int) -> ik.LimbChain:
    """``m`` left legs of the adult body."""
    chain = limb_chains(adult(), m)
    rows = 4 * np.arange(m) + 2
    return ik.LimbChain(*(getattr(chain, f)[rows] for f in ik.LimbChain.__dataclass_fields__))


def _solve(chain: ik.LimbChain, target: np.ndarray, soft: bool) -> ik.IKSolution:
    m = target.shape[0]
    eye = np.broadcast_to(np.eye(3), (m, 3, 3))
    pole = np.broadcast_to([0.0, 0.0, 1.0], (m, 3))
    return ik.solve(chain, np.zeros((m, 3)), eye, target, eye, pole, soft=soft)


def test_soft_ik_reaches_targets_within_reach_exactly_and_eases_the_rest() -> None:
    chain = _legs(400)
    lo, hi = chain.reach
    dist = np.linspace(0.5 * lo[0], 1.5 * hi[0], 400)
    target = dist[:, None] * np.array([0.0, -0.6, 0.8])
    soft = _solve(chain, target, soft=True)
    hard = _solve(chain, target, soft=False)
    reached = np.linalg.norm(soft.end, axis=1)
    inside = (dist >= lo / REACH) & (dist <= REACH * hi)
    np.testing.assert_allclose(soft.end[inside], target[inside], atol=1e-9)
    np.testing.assert_allclose(soft.end[inside], hard.end[inside], atol=1e-12)
    # never quite straight or folded shut, and never farther than asked beyond the knee
    assert np.all(reached <= hi + 1e-9) and np.all(reached >= lo - 1e-9)
    # (far past the limit, rounding meets it)
    assert np.all((reached < hi)[dist < 1.05 * hi]) and np.all((reached > lo)[dist > 0.95 * lo])
    assert np.all(np.diff(reached) >= -1e-12)
    # the flag marks what was out of reach, softened or not
    np.testing.assert_array_equal(soft.clamped, (dist > hi + 1e-9) | (dist < lo - 1e-9))
    np.testing.assert_array_equal(soft.clamped, hard.clamped)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.05, 1.6),
    st.floats(-np.pi, np.pi),
    st.floats(-1.2, 1.2),
)
def test_soft_ik_is_continuous_in_the_target(dist: float, yaw: float, pitch: float) -> None:
    """A small move of the target moves the solved ankle and knee by little (no snap at
    the reach's ends), and the solved leg is always within reach."""
    chain = _legs(2)
    direction = np.array([np.sin(yaw) * np.cos(pitch), -np.sin(pitch), np.cos(yaw) * np.cos(pitch)])
    step = 1e-4
    target = np.stack([dist * direction, (dist + step) * direction])
    sol = _solve(chain, target, soft=True)
    lo, hi = chain.reach
    reached = np.linalg.norm(sol.end, axis=1)
    assert np.all(reached <= hi + 1e-12) and np.all(reached >= lo - 1e-12)
    assert np.linalg.norm(sol.end[1] - sol.end[0]) <= 1.01 * step + 1e-9
    assert np.linalg.norm(sol.mid[1] - sol.mid[0]) <= 50 * step


def test_pelvis_ceiling_puts_the_hip_at_the_reach() -> None:
    rng = np.random.default_rng(3)
    hips = rng.uniform(-0.3, 0.3, (50, 2, 3))
    ankles = rng.uniform(-0.4, 0.4, (50, 2, 3))
    ankles[..., 1] = 0.08
    reach = 0.83
    top = pelvis_ceiling(hips, ankles, reach)
    at = hips.copy()
    at[..., 1] += top[:, None]
    dist = np.linalg.norm(at - ankles, axis=-1)
    np.testing.assert_allclose(dist.max(axis=1), reach, atol=1e-9)
    far = pelvis_ceiling(hips, ankles + np.array([2.0, 0.0, 0.0]), reach)
    assert np.all(far == -np.inf)


def test_pitch_to_reach_is_the_first_pitch_within_reach() -> None:
    rng = np.random.default_rng(5)
    shoulders = np.broadcast_to(np.array([[0.18, 0.22, 0.0], [-0.18, 0.22, 0.0]]), (200, 2, 3))
    points = rng.uniform([-0.3, -0.5, 0.2], [0.3, 0.1, 0.8], (200, 2, 3))
    upto = 0.55
    pitch = pitch_to_reach(shoulders, points, upto)

    def dist(p: np.ndarray, rows: np.ndarray | slice = slice(None)) -> np.ndarray:
        at = np.einsum("nij,nkj->nki", rot_x(p), shoulders[rows])
        out: np.ndarray = np.linalg.norm(points[rows] - at, axis=-1).max(axis=1)
        return out

    # where every arm reaches at some pitch: within reach at the answer, not just before it
    best = np.full(200, np.inf)
    grid = np.linspace(-np.pi, np.pi, 4001)
    for p in grid:
        best = np.minimum(best, dist(np.full(200, p)))
    ok = np.isfinite(pitch) & (best < upto - 1e-3)
    assert ok.sum() > 20
    assert np.all(dist(pitch[ok], ok) <= upto + 1e-9)
    assert np.all(dist(pitch[ok] - 1e-3, ok) > upto - 1e-9)


def test_distance_floor_keeps_every_point_out_of_the_nearest_reach() -> None:
    rng = np.random.default_rng(7)
    offsets = rng.uniform(-0.2, 0.2, (100, 2, 3))
    u = rng.normal(size=(100, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    nearest = 0.15
    r = distance_floor(offsets, u, nearest)
    has = np.isfinite(r)
    at = offsets[has] + r[has, None, None] * u[has, None, :]
    np.testing.assert_allclose(np.linalg.norm(at, axis=-1).min(axis=1), nearest, atol=1e-9)
    # where no floor is needed, every distance along u keeps the points out already
    for s in (-1.0, 0.0, 1.0):
        far = offsets[~has] + s * u[~has, None, :]
        assert np.all(np.linalg.norm(far, axis=-1) >= nearest - 1e-9)


def test_an_eased_end_turns_back_into_its_cone_gradually_and_unflagged() -> None:
    """A foot asked to pitch past the ankle's range: eased, it stays within the cone (the
    closer to it the more it was asked), moves little for a small change of the ask, and
    is not flagged; not eased, it is clamped and flagged."""
    m = 300
    chain = _legs(m)
    pitch = np.linspace(0.0, 2.5, m)  # past the ankle's 80 degrees from about 1.4 rad
    eye = np.broadcast_to(np.eye(3), (m, 3, 3))
    target = np.broadcast_to([0.0, -0.7, 0.1], (m, 3))
    pole = np.broadcast_to([0.0, 0.0, 1.0], (m, 3))
    args = (chain, np.zeros((m, 3)), eye, target, rot_x(pitch), pole)
    eased = ik.solve(*args, soft=True, ease_end=np.ones(m, dtype=bool))
    hard = ik.solve(*args, soft=True)

    def angle_of(r: np.ndarray) -> np.ndarray:
        out: np.ndarray = np.arccos(np.clip((np.trace(r, axis1=1, axis2=2) - 1) / 2, -1, 1))
        return out

    shin = eye @ eased.root_local @ eased.hinge_rot
    asked = angle_of(np.swapaxes(shin, 1, 2) @ rot_x(pitch))
    assert asked.max() > chain.end_max[0] + 0.5  # the ask goes well past the cone
    angle = angle_of(eased.end_local)
    assert np.all(angle <= chain.end_max + 1e-9)
    assert not eased.clamped.any()
    np.testing.assert_allclose(angle, soft_upper(asked, chain.end_max, ik.END_EASE), atol=1e-9)
    hard_angle = angle_of(hard.end_local)
    assert hard.clamped.any()
    np.testing.assert_array_equal(hard.clamped, hard_angle >= chain.end_max - 1e-9)
    # well inside the cone the eased and the clamped ends agree
    inside = hard_angle < chain.end_max - ik.END_EASE
    np.testing.assert_allclose(eased.end_local[inside], hard.end_local[inside], atol=1e-12)


def test_a_hand_turns_round_its_bar_only_near_its_wrist_range() -> None:
    """``ik._rolled``: an end far inside its cone is left as it is; one near or past it
    turns about the bar to the least joint angle (a brute-force search agrees), never more
    turned than it was asked."""
    rng = np.random.default_rng(11)
    m = 2000
    axis = rng.normal(size=(m, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    asked = axis_angle(axis, rng.uniform(0.0, np.pi, m))
    bar = rng.normal(size=(m, 3))
    bar /= np.linalg.norm(bar, axis=1, keepdims=True)
    before = ik._angle(asked)
    cone = np.full(m, np.radians(95.0))
    out = ik._rolled(asked, bar, cone)
    after = ik._angle(out)
    assert np.all(after <= before + 1e-12)
    far_inside = before <= cone - 2.0 * ik.END_EASE
    np.testing.assert_array_equal(out[far_inside], asked[far_inside])
    near = before >= cone - ik.END_EASE
    phis = np.linspace(-np.pi, np.pi, 1441)
    least = np.min([ik._angle(asked @ axis_angle(bar, np.full(m, p))) for p in phis], axis=0)
    # (the grid is 0.25 degrees apart; near a half turn arccos magnifies its error)
    np.testing.assert_allclose(after[near], least[near], atol=5e-3)
    np.testing.assert_array_equal(ik._rolled(asked, np.zeros((m, 3)), cone), asked)


def test_ankle_ceiling_keeps_the_ankle_at_the_nearest_fold() -> None:
    rng = np.random.default_rng(4)
    hips = rng.uniform(-0.3, 0.3, (50, 2, 3))
    ankles = hips + rng.uniform(-0.15, 0.15, (50, 2, 3))
    nearest = 0.22
    top = ankle_ceiling(hips, ankles, nearest)
    at = ankles.copy()
    at[..., 1] = top
    np.testing.assert_allclose(np.linalg.norm(at - hips, axis=-1), nearest, atol=1e-9)
    assert np.all(top < hips[..., 1])
    wide = ankle_ceiling(hips, hips + np.array([0.3, 0.0, 0.0]), nearest)
    assert np.all(wide == np.inf)


def test_a_pelvis_sinking_onto_a_lifted_foot_lowers_the_foot_and_clamps_nothing() -> None:
    """The Groove session jazz-swing 215 at 39.87 s: in a quick step the tail dancer's pelvis
    sank (0.84 -> 0.68 m in one frame) faster than his lifted foot came down (0.44 m, under
    his hip), and the knee folded shut. The foot gives way instead; the other stays put."""
    body = adult()
    solver = PoseSolver(body, [HEAD_POSTURE, TAIL_POSTURE], [-1, 0])
    lower = kp.standing(body, np.zeros(2), np.array([0.0, -0.78]), np.zeros(2))
    upper = kp.head_pose(m=2)
    assert not solver.solve(lower, upper).clamped.any()
    low = lower.copy()
    low[1, kp.PELVIS_Y] = 0.682
    right = kp.FOOT_BASE[1]
    low[1, right] = -0.095  # under the right hip
    low[1, right + 1] = 0.436
    poses = solver.solve(low, upper)
    assert not poses.clamped.any()
    ankles = [INDEX["l_ankle"], INDEX["r_ankle"]]
    lifted, planted = poses.positions[1, ankles[1]], poses.positions[1, ankles[0]]
    assert 0.3 < lifted[1] < 0.436  # lowered, not dropped
    np.testing.assert_allclose(lifted[[0, 2]], low[1, [right, right + 2]], atol=1e-9)
    np.testing.assert_allclose(planted, low[1, kp.FOOT_BASE[0] : kp.FOOT_BASE[0] + 3], atol=1e-9)


def test_the_lion_head_is_held_over_the_head_dancers_head_never_on_it() -> None:
    """The Groove session pop 132 at 5.0 s: the lion head, held low and drawn in, sank onto
    the head dancer (his neck 0.27 m up its frame) and his skull came out through its top.
    Over low, drawn-in and tipped key poses his neck now stays at most NECK_UNDER_HEAD (and
    the reach's easing) up the head's frame, the top of his skull inside the shell, and no
    arm clamps."""
    body = adult()
    solver = PoseSolver(body, [HEAD_POSTURE, TAIL_POSTURE], [-1, 0])
    lower = kp.standing(body, np.zeros(2), np.array([0.0, -0.78]), np.zeros(2))
    skull_radius = next(s.radii[0] for s in SEGMENTS if s.name == "head")
    top = SKULL + np.array([0.0, skull_radius, 0.0])
    worst = 0.0
    for elevation, reach, pitch in itertools.product(
        (-0.6, -0.4, -0.2, 0.0), (0.0, 0.1, 0.2, 0.3, 0.4), (-0.3, 0.0)
    ):
        upper = kp.head_pose(m=2)
        upper[:, [kp.ELEVATION, kp.REACH, kp.PITCH]] = elevation, reach, pitch
        poses = solver.solve(lower, upper)
        neck = poses.positions[0, INDEX["head"]] - poses.held_at[0]
        rise = float(neck @ poses.held_rot[0][:, 1])
        worst = max(worst, rise)
        skull_top = neck + poses.world[0, INDEX["head"]] @ top
        assert inside_shell(skull_top @ poses.held_rot[0]), (elevation, reach, pitch)
        assert not poses.clamped.any(), (elevation, reach, pitch)
    assert NECK_UNDER_HEAD - 0.01 < worst <= NECK_UNDER_HEAD + 0.01
