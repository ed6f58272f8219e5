"""Protocols as updaters: the activity ramp of Movie S1.

Shearing at a constant rate is not an updater: it acts at every step, so the kernel does
it (``Simulation.run(..., strain_rate=r)``), which keeps the step loop in numba.  The
step strain and the quasi-static shear ramp measure as they go and live in
:mod:`vertexflow.rheology`.
"""

from __future__ import annotations

import numpy as np

from .. import defaults
from ..errors import ParameterError
from ..validation import require_integer, require_number
from .triggers import Periodic, Updater


def activity_betas(beta_start: float = defaults.RAMP_BETA_START,
                   beta_end: float = defaults.RAMP_BETA_END,
                   dbeta: float = defaults.RAMP_DBETA) -> np.ndarray:
    """beta_start, beta_start + dbeta, ... up to beta_end (included within rounding);
    at most :data:`~vertexflow.defaults.MAX_PROTOCOL_POINTS` values."""
    for name, value in (("beta_start", beta_start), ("beta_end", beta_end), ("dbeta", dbeta)):
        require_number(name, value)
    if not dbeta > 0 or beta_end < beta_start:
        raise ParameterError(
            f"beta from {beta_start} to {beta_end} in steps of {dbeta}: expected dbeta > 0 "
            "and beta_end >= beta_start"
        )
    n = np.floor((beta_end - beta_start) / dbeta + 1e-9) + 1
    require_integer("the number of betas (beta_end - beta_start)/dbeta + 1", int(min(n, 2**62)),
                    1, defaults.MAX_PROTOCOL_POINTS, "one record and frame each; use a larger --dbeta")
    n = int(n)
    return beta_start + dbeta * np.arange(n)


class ActivityRamp(Updater):
    """Raise the activity step by step: ``beta = betas[k]`` from step ``k * relax_steps``
    on (Movie S1; beta in units of K_A A0).

    The ramp is over after ``len(betas) * relax_steps`` steps (:attr:`n_steps`); run the
    simulation that long.  When a run starts, the simulation gets the beta of its step,
    so that a resumed ramp continues where it stopped.
    """

    def __init__(self, betas, relax_steps: int):
        self.betas = np.asarray(betas, dtype=np.float64)
        if self.betas.ndim != 1 or self.betas.size == 0:
            raise ParameterError(f"betas has shape {self.betas.shape}; expected a 1-D list of "
                                 "at least one beta (activity_betas(...) makes one)")
        for b in self.betas:
            require_number("beta", float(b))
        self.relax_steps = require_integer("relax_steps", relax_steps, 1)
        self.trigger = Periodic(self.relax_steps)

    @property
    def n_steps(self) -> int:
        """Length of the whole ramp in steps."""
        return self.relax_steps * len(self.betas)

    def attach(self, sim) -> None:
        self.update(sim)

    def update(self, sim) -> None:
        k = min(sim.step // self.relax_steps, len(self.betas) - 1)
        sim.set_beta(float(self.betas[k]))
