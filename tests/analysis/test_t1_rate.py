"""The T1 rate k_T1: repeats, the window, restoring from a log, bad input."""

import numpy as np
import pytest

from vertexflow import analysis as ob
from vertexflow.errors import ParameterError



# ---------------------------------------------------------------------- T1 rate
def test_t1_repeats_excluded():
    c = ob.T1RateCounter(n_cells=10, window=100.0)
    new = c.add([1.0, 2.0, 3.0], [[0, 1, 2, 3], [3, 2, 1, 0], [4, 5, 6, 7]])
    np.testing.assert_array_equal(new, [True, False, True])
    new = c.add([4.0], [[1, 0, 3, 2]])  # the same set again, much later batch
    np.testing.assert_array_equal(new, [False])
    assert c.n_total == 4 and c.n_unique == 2
    assert c.count(10.0) == 2
    assert c.rate(10.0) == pytest.approx(2 / (10 * 10.0))


def test_t1_window_respected():
    c = ob.T1RateCounter(n_cells=5, window=10.0, t_start=5.0)
    assert c.rate(5.0) == 0.0  # no elapsed time
    c.add([6.0, 8.0, 15.0, 15.0, 20.0],
          [[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 3, 4], [0, 2, 3, 4], [1, 2, 3, 4]])
    assert c.rate(7.0) == pytest.approx(1 / (5 * 2.0))  # early time: elapsed 2 < window
    assert c.count(15.0) == 4  # (5, 15]
    assert c.rate(15.0) == pytest.approx(4 / (5 * 10.0))
    assert c.count(16.0) == 3  # (6, 16]: the T1 at exactly t = 6 has left
    assert c.count(18.0) == 2  # (8, 18]
    assert c.count(25.0) == 1  # (15, 25]: the two T1s at exactly t = 15 have left
    assert c.count(24.9) == 3
    assert c.rate(25.0) == pytest.approx(1 / (5 * 10.0))
    assert c.count(40.0) == 0


def test_t1_restore_from_log_equals_incremental():
    rng = np.random.default_rng(0)
    n_cells = 20
    times = np.sort(rng.uniform(0.0, 500.0, 300))
    cells = np.array([rng.choice(6, 4, replace=False) for _ in range(300)])  # many repeats
    inc = ob.T1RateCounter(n_cells, window=100.0)
    flags = []
    for lo in range(0, 300, 37):
        flags.append(inc.add(times[lo:lo + 37], cells[lo:lo + 37]))
    inc.add([], np.empty((0, 4), dtype=np.int64))
    restored = ob.T1RateCounter.from_log(times, cells, n_cells, window=100.0)
    assert restored.n_total == inc.n_total == 300
    assert restored.n_unique == inc.n_unique == 15  # C(6, 4) distinct sets
    np.testing.assert_array_equal(restored.unique_times, inc.unique_times)
    for t in (0.0, 1.0, 50.0, 100.0, 250.0, 500.0, 700.0):
        assert restored.rate(t) == inc.rate(t)
    # slow reference: first occurrence of every frozenset, counted in (t - tau, t]
    seen, first = set(), []
    for t, row in zip(times, cells):
        if frozenset(row.tolist()) not in seen:
            seen.add(frozenset(row.tolist()))
            first.append(t)
    first = np.array(first)
    np.testing.assert_array_equal(np.concatenate(flags), np.isin(times, first))
    for t in (50.0, 250.0, 500.0):
        n = np.sum((first > t - 100.0) & (first <= t))
        assert inc.rate(t) == pytest.approx(n / (n_cells * min(100.0, t)))


def test_t1_rejects_bad_input():
    with pytest.raises(ParameterError, match="n_cells"):
        ob.T1RateCounter(0)
    with pytest.raises(ParameterError, match="window"):
        ob.T1RateCounter(10, window=0.0)
    c = ob.T1RateCounter(10, t_start=1.0)
    with pytest.raises(ParameterError, match=r"\(n, 4\)"):
        c.add([2.0], [[0, 1, 2]])
    with pytest.raises(ParameterError, match="one time per T1"):
        c.add([2.0, 3.0], [[0, 1, 2, 3]])
    with pytest.raises(ParameterError, match="0..9"):
        c.add([2.0], [[0, 1, 2, 10]])
    with pytest.raises(ParameterError, match="integer"):
        c.add([2.0], [[0.0, 1.0, 2.0, 3.0]])
    with pytest.raises(ParameterError, match="t_start"):
        c.add([0.5], [[0, 1, 2, 3]])
    with pytest.raises(ParameterError, match="increasing"):
        c.add([3.0, 2.0], [[0, 1, 2, 3], [4, 5, 6, 7]])
    c.add([3.0], [[0, 1, 2, 3]])
    with pytest.raises(ParameterError, match="last T1"):
        c.add([2.0], [[4, 5, 6, 7]])
    with pytest.raises(ParameterError, match="before t_start"):
        c.rate(0.0)
    assert c.n_total == 1  # failed batches change nothing
