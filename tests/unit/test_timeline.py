"""The ease between key poses: monotone cubics through a timeline's keys."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from rhycap_live.core.timeline import TimelineBatch


def one_row(times: list[float], values: list[float]) -> TimelineBatch:
    tl = TimelineBatch(np.array([[values[0]]]), max_keys=len(times) + 1)
    tl.set_row(0, np.array(times), np.array(values)[:, None])
    return tl


def sample(tl: TimelineBatch, ts: np.ndarray) -> np.ndarray:
    return np.array([tl.sample(float(t))[0, 0] for t in ts])


def test_passes_through_the_keys_and_holds_outside() -> None:
    tl = one_row([1.0, 2.0, 3.0], [0.0, 1.0, 0.5])
    assert sample(tl, np.array([0.0, 1.0, 2.0, 3.0, 9.0])).tolist() == [0.0, 0.0, 1.0, 0.5, 0.5]


def test_eases_in_and_out_at_the_ends_of_an_action() -> None:
    tl = one_row([0.0, 1.0], [0.0, 1.0])
    h = 1e-6
    assert sample(tl, np.array([h]))[0] / h < 1e-5  # zero velocity leaving the first key
    assert (1.0 - sample(tl, np.array([1.0 - h]))[0]) / h < 1e-5  # and arriving at the last
    assert sample(tl, np.array([0.5]))[0] == 0.5


def test_flows_through_a_run_of_keys_without_stopping() -> None:
    tl = one_row([0.0, 1.0, 2.0], [0.0, 1.0, 2.0])
    h = 1e-4
    v = (sample(tl, np.array([1.0 + h]))[0] - sample(tl, np.array([1.0 - h]))[0]) / (2 * h)
    assert v > 0.9  # no stop at the middle key of a monotone run


def test_a_constant_stays_exactly_constant() -> None:
    tl = one_row([0.0, 0.3, 0.7, 1.0], [0.08, 0.08, 0.08, 0.08])  # a planted ankle
    assert np.all(sample(tl, np.linspace(0.0, 1.0, 101)) == 0.08)


@given(st.lists(st.floats(min_value=-1.0, max_value=1.0), min_size=2, max_size=8))
def test_never_overshoots_a_key(values: list[float]) -> None:
    times = list(range(len(values)))
    tl = one_row([float(t) for t in times], values)
    ts = np.linspace(0.0, len(values) - 1, 40 * len(values))
    y = sample(tl, ts)
    for k in range(len(values) - 1):
        seg = y[(ts >= k) & (ts <= k + 1)]
        lo, hi = min(values[k], values[k + 1]), max(values[k], values[k + 1])
        assert np.all(seg >= lo - 1e-12) and np.all(seg <= hi + 1e-12)


def test_set_rows_keys_many_rows_exactly_as_one_at_a_time() -> None:
    rng = np.random.default_rng(3)
    initial = rng.normal(size=(5, 4))
    times = np.sort(rng.uniform(0.0, 2.0, (3, 6)), axis=1)
    values = rng.normal(size=(3, 6, 4))
    rows = np.array([4, 0, 2])
    one, many = TimelineBatch(initial, max_keys=8), TimelineBatch(initial, max_keys=8)
    for row, ts, vs in zip(rows, times, values, strict=True):
        one.set_row(int(row), ts, vs)
    many.set_rows(rows, times, values)
    for name in ("times", "values", "tangents", "end"):
        assert getattr(one, name).tobytes() == getattr(many, name).tobytes(), name
    for t in (0.0, 0.7, 1.3, 2.5):
        assert one.sample(t).tobytes() == many.sample(t).tobytes()
