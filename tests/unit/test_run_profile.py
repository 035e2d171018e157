"""``--profile``'s per-stage histogram reads p50/p99/max to within a bin (1 %)."""

from __future__ import annotations

import numpy as np
import pytest

from rhycap_live.run.profile import RATIO, Profile


def test_quantiles_and_max_of_known_durations() -> None:
    rng = np.random.default_rng(3)
    seconds = rng.lognormal(np.log(2e-3), 0.6, 20000)
    profile = Profile()
    for s in seconds:
        profile.add("advance", float(s))
    (row,) = profile.stages()
    assert row.stage == "advance" and row.count == seconds.size
    for got, q in ((row.p50_ms, 50), (row.p99_ms, 99)):
        want = 1e3 * np.percentile(seconds, q)
        assert want / RATIO**2 <= got <= want * RATIO**2
    assert row.max_ms == pytest.approx(1e3 * seconds.max())
