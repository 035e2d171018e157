"""``PoseSolver.solve(rows=...)``: solving some dancers gives them, row for row and bit for
bit, what solving the whole troupe gives (the Director solves a hit's lion again this way
once its accent comes, after the frame was prepared)."""

from __future__ import annotations

import numpy as np
import pytest

from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.director import Director, default_starts
from rhycap_live.core.pose_solver import PoseBatch
from rhycap_live.formats.bundled import PLAY, bundled_file
from rhycap_live.formats.play import load_play

LIONS = 3


@pytest.fixture(scope="module")
def troupe() -> Director:
    director = Director(default_starts(LIONS))
    play = load_play(bundled_file(PLAY, "sneaking_lion"))
    director.schedule(script_commands([play], range(LIONS), PlaySettings())[0])
    for k in range(90):  # into the play: every dancer mid-step
        director.advance(k / 60)
    return director


@pytest.mark.parametrize("rows", [[0, 1], [3], [2, 5], [5, 0, 4], list(range(2 * LIONS))])
def test_some_rows_solve_as_the_whole_troupe_solves_them(troupe: Director, rows: list[int]) -> None:
    lower, upper = troupe._lower.sample(1.5), troupe._upper.sample(1.5)
    rng = np.random.default_rng(7)
    bend = rng.uniform(0.0, 0.3, 2 * LIONS)
    face = rng.uniform(0.0, 1.0, (2 * LIONS, 3))
    whole = troupe.solver.solve(lower, upper, bend, face)
    picked = np.array(rows)
    part = troupe.solver.solve(lower, upper, bend, face, picked)
    for name in ("root", "local", "positions", "world", "clamped", "held_at", "held_rot", "face"):
        np.testing.assert_array_equal(getattr(part, name), getattr(whole, name)[picked], name)
    # and spliced back into a batch solved without them, the whole batch again
    plain = troupe.solver.solve(lower, upper)
    spliced = plain.with_rows(picked, part)
    others = np.setdiff1d(np.arange(2 * LIONS), picked)
    np.testing.assert_array_equal(spliced.positions[picked], whole.positions[picked])
    np.testing.assert_array_equal(spliced.positions[others], plain.positions[others])
    assert isinstance(spliced, PoseBatch) and spliced.face.shape == whole.face.shape
