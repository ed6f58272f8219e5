"""The T1 rate k_T1 over a trailing window, repeated T1s excluded (supplement Eq. for
k_T1; docs/model.md, "Observables")."""

from __future__ import annotations

import numbers

import numpy as np

from ..defaults import T1_WINDOW
from ..errors import ParameterError
from ..validation import require_number


class T1RateCounter:
    """T1 rate over a trailing window, repeated T1s excluded.

    .. math::

        k_{T1}(t) = \\frac{N_{T1}(t - \\tau, t]}{N_{cells} \\, \\min(\\tau, t - t_0)}

    (supplement Eq. for k_T1 and "Method for counting T1 transitions"; docs/model.md
    "Observables").  Units: 1 / (gamma/(K_A A0)) per cell.

    A T1 is *repeated*, and never counted in :meth:`rate`, when its set of four cells
    equals that of an earlier T1 of the run, however long ago.

    Early-time rule: before a full window has elapsed since ``t_start`` (t_0) the rate is
    normalized by the elapsed time ``t - t_0`` instead of ``tau``; at ``t = t_0`` (no
    elapsed time) the rate is 0.0.

    Parameters
    ----------
    n_cells : int
        Number of cells N_cells.
    window : float
        Observation window tau (time units, default 100 as in the paper's Fig. 1).
    t_start : float
        Start time t_0 of the run (no T1 may be earlier).

    Example
    -------
    >>> c = T1RateCounter(n_cells=100, window=100.0)
    >>> c.add([1.0, 2.0], [[0, 1, 2, 3], [3, 2, 1, 0]])   # the second one is a repeat
    array([ True, False])
    >>> c.rate(50.0) == 1 / (100 * 50.0)
    True
    """

    def __init__(self, n_cells: int, window: float = T1_WINDOW, t_start: float = 0.0):
        if isinstance(n_cells, bool) or not isinstance(n_cells, numbers.Integral) or n_cells < 1:
            raise ParameterError(f"n_cells = {n_cells!r}; expected an integer >= 1")
        self.n_cells = int(n_cells)
        self.window = require_number("window", window, minimum=0, strict=True)
        if isinstance(t_start, bool) or not isinstance(t_start, numbers.Real) \
                or not np.isfinite(t_start):
            raise ParameterError(f"t_start = {t_start!r}; expected a finite time")
        self.t_start = float(t_start)
        self._seen: set = set()
        self._times = np.empty(64)
        self._n_unique = 0
        self._n_total = 0
        self._t_last = self.t_start

    @classmethod
    def from_log(cls, times, cells, n_cells: int, window: float = T1_WINDOW,
                 t_start: float = 0.0) -> "T1RateCounter":
        """Rebuild a counter from a stored T1 log (``times`` (n,), ``cells`` (n, 4), in time
        order, repeats included), e.g. to resume a run.  Equal to having called :meth:`add`
        with the same flips in any batches."""
        counter = cls(n_cells, window, t_start)
        counter.add(times, cells)
        return counter

    # ------------------------------------------------------------------ input
    def add(self, times, cells) -> np.ndarray:
        """Record a batch of T1s (in time order, not earlier than the previous batch).

        Parameters
        ----------
        times : (n,) float array
            Times of the flips.
        cells : (n, 4) int array
            The four cells of every flip (the two that stop and the two that start being
            neighbours, in any order).

        Returns
        -------
        (n,) bool array: True for a flip whose cell set is new (counted), False for a repeat.
        """
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        cells = np.asarray(cells)
        if cells.size == 0 and times.size == 0:
            return np.zeros(0, dtype=bool)
        if cells.ndim != 2 or cells.shape[1] != 4:
            raise ParameterError(f"cells.shape = {cells.shape}; expected (n, 4) (four cells a T1)")
        if cells.shape[0] != times.shape[0]:
            raise ParameterError(
                f"times has {times.shape[0]} entries but cells has {cells.shape[0]} rows; "
                "expected one time per T1"
            )
        if not np.issubdtype(cells.dtype, np.integer):
            raise ParameterError(f"cells.dtype = {cells.dtype}; expected integer cell indices")
        if cells.min() < 0 or cells.max() >= self.n_cells:
            raise ParameterError(
                f"cells holds indices {cells.min()}..{cells.max()}; valid cells are "
                f"0..{self.n_cells - 1}"
            )
        if not np.all(np.isfinite(times)):
            raise ParameterError("times holds non-finite values; expected finite T1 times")
        if np.any(np.diff(times) < 0):
            raise ParameterError("times are not in increasing order; add T1s in time order")
        if times[0] < self._t_last:
            where = "t_start" if self._n_total == 0 else "the last T1 added"
            raise ParameterError(
                f"T1 at time {times[0]!r} is earlier than {where} ({self._t_last!r}); "
                "add T1s in time order, none before t_start"
            )
        new = np.zeros(times.shape[0], dtype=bool)
        seen = self._seen
        for i, key in enumerate(self._keys(cells)):
            if key not in seen:
                seen.add(key)
                new[i] = True
        self._append(times[new])
        self._n_total += times.shape[0]
        self._t_last = float(times[-1])
        return new

    def _keys(self, cells: np.ndarray) -> list:
        """One hashable key per set of four cells: the sorted cells packed into one
        integer (base n_cells) while that fits in int64, else the sorted tuple."""
        ordered = np.sort(cells.astype(np.int64), axis=1)
        n = self.n_cells
        if n ** 4 < 2 ** 63:
            return (((ordered[:, 0] * n + ordered[:, 1]) * n + ordered[:, 2]) * n
                    + ordered[:, 3]).tolist()
        return list(map(tuple, ordered.tolist()))

    def _append(self, values: np.ndarray) -> None:
        need = self._n_unique + values.shape[0]
        if need > self._times.shape[0]:
            grown = np.empty(max(need, 2 * self._times.shape[0]))
            grown[:self._n_unique] = self._times[:self._n_unique]
            self._times = grown
        self._times[self._n_unique:need] = values
        self._n_unique = need

    # ------------------------------------------------------------------ output
    @property
    def n_total(self) -> int:
        """Number of all T1s added, repeats included."""
        return self._n_total

    @property
    def n_unique(self) -> int:
        """Number of non-repeated T1s added."""
        return self._n_unique

    @property
    def unique_times(self) -> np.ndarray:
        """Times of the non-repeated T1s (a copy)."""
        return self._times[:self._n_unique].copy()

    def count(self, t_now: float) -> int:
        """N_T1: non-repeated T1s with time in ``(t_now - window, t_now]``."""
        t_now = self._check_time(t_now)
        times = self._times[:self._n_unique]
        lo = np.searchsorted(times, t_now - self.window, side="right")
        hi = np.searchsorted(times, t_now, side="right")
        return int(hi - lo)

    def rate(self, t_now: float) -> float:
        """k_T1 at ``t_now``: ``count(t_now) / (n_cells * min(window, t_now - t_start))``,
        0.0 when ``t_now == t_start`` (units: per cell per unit time)."""
        t_now = self._check_time(t_now)
        span = min(self.window, t_now - self.t_start)
        if span <= 0.0:
            return 0.0
        return self.count(t_now) / (self.n_cells * span)

    def _check_time(self, t_now) -> float:
        if isinstance(t_now, bool) or not isinstance(t_now, numbers.Real) or not np.isfinite(t_now):
            raise ParameterError(f"t_now = {t_now!r}; expected a finite time")
        if t_now < self.t_start:
            raise ParameterError(f"t_now = {t_now!r} is before t_start = {self.t_start!r}")
        return float(t_now)

    def __repr__(self) -> str:
        return (f"T1RateCounter(n_cells={self.n_cells}, window={self.window}, "
                f"t_start={self.t_start}, n_total={self.n_total}, n_unique={self.n_unique})")
