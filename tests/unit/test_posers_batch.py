"""Posers work row by row: key poses made for a joined batch are those of its parts."""

from __future__ import annotations

import numpy as np

from rhycap_live.core import behaviours
from rhycap_live.core import keypose as kp
from rhycap_live.core.action_graph import STANCE_GRAPH
from rhycap_live.core.body import adult
from rhycap_live.core.posers import STANCE_POSERS, StepContext, join_contexts


def _keys(pose: np.ndarray, ctx: StepContext, path: tuple) -> np.ndarray:
    keys = [pose]
    for node in path:
        keys.append(STANCE_POSERS[node.poser](keys[-1], ctx, node))
    return np.stack(keys, axis=1)


def test_joined_contexts_give_the_key_poses_of_each_batch_bit_for_bit() -> None:
    body = adult()
    rng = np.random.default_rng(7)
    batches = []
    for m, form in ((3, 2), (2, 2)):
        pose = kp.standing(
            body, rng.uniform(-2, 2, m), rng.uniform(-2, 2, m), rng.uniform(-3, 3, m)
        )
        ctx = behaviours.lead(
            body,
            pose,
            rng.integers(0, 2, m),
            np.full(m, form),
            rng.uniform(0, 1, m),
            rng.uniform(-3, 3, m),
            np.zeros(m),
            np.full(m, 0.04),
        )
        batches.append((pose, ctx))
    path = STANCE_GRAPH.compose(1, 2)
    joined = join_contexts(batches[0][1], batches[1][1])
    assert joined.free.shape == (5,) and joined.hip_offsets.shape == (2, 3)
    together = _keys(np.concatenate([batches[0][0], batches[1][0]]), joined, path)
    apart = np.concatenate([_keys(pose, ctx, path) for pose, ctx in batches])
    assert together.tobytes() == apart.tobytes()
