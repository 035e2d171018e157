"""A foot on the floor never slides: the key poses of every stance action (issue 12).

Between two key poses the timelines follow a monotone cubic (``core.timeline``), which stays
between the two keys' values. So a foot whose ankle is above the score's plant height at both
keys of a pair is in the air all the way between them, and a foot with the same place at both
keys stays exactly there. These tests check, for every transition of the stance graph, that
a foot moves horizontally between two keys only while it is clear of the floor at both.
"""

from __future__ import annotations

import numpy as np
import pytest

from rhycap_live.core import behaviours
from rhycap_live.core import keypose as kp
from rhycap_live.core.action_graph import STANCE_GRAPH
from rhycap_live.core.body import adult
from rhycap_live.core.forms import STANCES, STEP
from rhycap_live.core.posers import STANCE_POSERS, StepContext, landing_index
from rhycap_live.core.score import PLANT_TOLERANCE_M

FORMS = tuple(sorted(STANCES))
#: The roles' postures as the director gives them: (height offset, pelvis pitch).
ROLES = ((0.0, 0.04), (-0.05, 0.55))


def _keys(pose: np.ndarray, ctx: StepContext, from_form: int, to_form: int) -> np.ndarray:
    """Key poses ``(M, K + 1, LOWER)`` of the step from ``from_form`` to ``to_form``."""
    keys = [pose]
    for node in STANCE_GRAPH.compose(from_form, to_form):
        keys.append(STANCE_POSERS[node.poser](keys[-1], ctx, node))
    return np.stack(keys, axis=1)


def _step(
    pose: np.ndarray, stance: np.ndarray, form: int, e: np.ndarray, role: tuple[float, float]
) -> StepContext:
    m = pose.shape[0]
    return behaviours.lead(
        adult(),
        pose,
        stance,
        np.full(m, form),
        e,
        pose[:, kp.FACING],
        np.full(m, role[0]),
        np.full(m, role[1]),
    )


@pytest.mark.parametrize("role", ROLES, ids=("head", "tail"))
@pytest.mark.parametrize("to_form", FORMS)
@pytest.mark.parametrize("from_form", FORMS)
def test_a_foot_moves_along_the_floor_only_in_the_air(
    from_form: int, to_form: int, role: tuple[float, float]
) -> None:
    body = adult()
    e = np.linspace(0.0, 1.0, 11).repeat(2)
    m = e.size
    rng = np.random.default_rng(12)
    pose = kp.standing(body, rng.uniform(-2, 2, m), rng.uniform(-2, 2, m), rng.uniform(-3, 3, m))
    first = np.tile([kp.LEFT, kp.RIGHT], m // 2)
    # into from_form on one leg, then to to_form on the other: the step under test starts
    # where a dancer in from_form stands
    pose = _keys(pose, _step(pose, first, from_form, e, role), 1, from_form)[:, -1]
    stance = 1 - first
    ctx = _step(pose, stance, to_form, e, role)
    keys = _keys(pose, ctx, from_form, to_form)
    floor = body.ankle_height + PLANT_TOLERANCE_M
    for foot in (kp.LEFT, kp.RIGHT):
        xz = keys[:, :, kp.foot_xz(foot)]
        height = keys[:, :, kp.foot(foot, kp.FOOT_Y)]
        moves = np.any(xz[:, 1:] != xz[:, :-1], axis=2)  # (M, K)
        aloft = (height[:, 1:] > floor) & (height[:, :-1] > floor)
        bad = moves & ~aloft
        assert not bad.any(), (
            f"({from_form},{to_form}) foot {foot}: moves along the floor between keys "
            f"{np.argwhere(bad)[:3].tolist()} (row, key); heights {height[bad.any(axis=1)][0]}"
        )
        planted = stance == foot
        assert np.array_equal(xz[planted], np.repeat(xz[planted][:, :1], xz.shape[1], axis=1))


def test_the_triangle_step_sweeps_its_free_foot_a_skim_above_the_floor() -> None:
    """(4,4): the free foot comes down beside the stance foot only to skim the floor, the
    sweep carries it to its place at that height, and the settle sets it down there."""
    body = adult()
    e = np.array([0.0, 0.5, 1.0])
    pose = kp.standing(body, np.zeros(3), np.zeros(3), np.zeros(3))
    stance = np.full(3, kp.RIGHT)
    ctx = _step(pose, stance, 4, e, ROLES[0])
    keys = _keys(pose, ctx, 4, 4)
    ids = [n.id for n in STANCE_GRAPH.compose(4, 4)]
    touch, sweep, settle = (1 + ids.index(i) for i in ("touch", "sweep", "settle"))
    free_y = keys[:, :, kp.foot(kp.LEFT, kp.FOOT_Y)]
    free_xz = keys[:, :, kp.foot_xz(kp.LEFT)]
    assert np.all(free_y[:, touch] >= body.ankle_height + STEP.skim)
    assert np.array_equal(free_y[:, sweep], free_y[:, touch])
    assert np.allclose(free_xz[:, sweep], ctx.free_target[:, [0, 2]])
    assert np.array_equal(free_xz[:, settle], free_xz[:, sweep])
    assert np.allclose(free_y[:, settle], ctx.free_target[:, 1])


@pytest.mark.parametrize("role", ROLES, ids=("head", "tail"))
@pytest.mark.parametrize("to_form", FORMS)
@pytest.mark.parametrize("from_form", FORMS)
def test_the_landing_key_is_where_the_posers_set_the_free_foot_down_on_its_place(
    from_form: int, to_form: int, role: tuple[float, float]
) -> None:
    """``landing_index`` (the score's landing) is the first key pose at which the free foot,
    over its place, comes down (lower than the key before), and it stays on its place."""
    body = adult()
    e = np.linspace(0.0, 1.0, 5)
    pose = kp.standing(body, np.zeros(5), np.zeros(5), np.zeros(5))
    stance = np.full(5, kp.RIGHT)
    ctx = _step(pose, stance, to_form, e, role)
    keys = _keys(pose, ctx, from_form, to_form)
    xz = keys[:, :, kp.foot_xz(kp.LEFT)]
    y = keys[:, :, kp.foot(kp.LEFT, kp.FOOT_Y)]
    placed = np.all(np.abs(xz - ctx.free_target[:, None, [0, 2]]) < 1e-9, axis=2)  # (M, K+1)
    comes_down = placed[:, 1:] & (y[:, 1:] < y[:, :-1] - 1e-6)
    first = np.argmax(comes_down, axis=1) + 1
    assert comes_down.any(axis=1).all()
    landing = 1 + landing_index(STANCE_GRAPH.compose(from_form, to_form))
    assert np.all(first == landing), (first, landing)
    assert placed[:, landing:].all()
