"""Protocols: the activity ramp of Movie S1 as an updater, and the ramp of the small
systems (Movies S4-S5) that measures the cell shape at the end of every plateau.

Shearing at a constant rate is not an updater: it acts at every step, so the kernel does
it (``Simulation.run(..., strain_rate=r)``), which keeps the step loop in numba.  The
step strain and the quasi-static shear ramp measure as they go and live in
:mod:`vertexflow.rheology`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import defaults
from ..analysis import edges_per_cell, min_cell_angle, min_edge_length
from ..tissues import perturb
from ..errors import ParameterError, SimulationError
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
    on (Movie S1, Movies S4-S5; beta in units of K_A A0).

    ``kick`` (sqrt(A0)): Gaussian vertex noise added at the start of every plateau k,
    drawn by :func:`vertexflow.tissues.perturb` from ``[seed, k]`` (0: none), as in
    :func:`shape_ramp`.  The ramp is over after ``len(betas) * relax_steps`` steps
    (:attr:`n_steps`); run the simulation that long.  When a run starts, the simulation
    gets the beta of its step (and no kick), so that a resumed ramp continues exactly
    where it stopped: a plateau's kick comes from the updater firing at its first step.
    """

    def __init__(self, betas, relax_steps: int, kick: float = 0.0, seed=None):
        self.betas = np.asarray(betas, dtype=np.float64)
        if self.betas.ndim != 1 or self.betas.size == 0:
            raise ParameterError(f"betas has shape {self.betas.shape}; expected a 1-D list of "
                                 "at least one beta (activity_betas(...) makes one)")
        for b in self.betas:
            require_number("beta", float(b))
        self.relax_steps = require_integer("relax_steps", relax_steps, 1)
        self.kick = require_number("kick", kick, minimum=0)
        if self.kick and seed is None:
            raise ParameterError("a kick needs a seed, so that the ramp can be resumed; pass seed=")
        self.seed = seed
        self.trigger = Periodic(self.relax_steps)

    @property
    def n_steps(self) -> int:
        """Length of the whole ramp in steps."""
        return self.relax_steps * len(self.betas)

    def attach(self, sim) -> None:
        sim.set_beta(float(self.betas[self._plateau(sim.step)]))

    def update(self, sim) -> None:
        k = self._plateau(sim.step)
        sim.set_beta(float(self.betas[k]))
        if self.kick and sim.step % self.relax_steps == 0 and sim.step < self.n_steps:
            perturb(sim.tissue, self.kick, [int(self.seed), k])

    def _plateau(self, step: int) -> int:
        return min(step // self.relax_steps, len(self.betas) - 1)


@dataclass
class ShapeRamp:
    """Result of :func:`shape_ramp`: one entry per beta plateau, measured at its end.

    ``q`` mean elongation, ``L_min`` shortest edge (sqrt(A0)), ``edges_per_cell`` mean
    number of edges longer than the threshold, ``theta_M`` smallest cell angle
    (degrees), ``Z`` mean cluster coordination, ``n_T1`` flips so far; ``tissues`` the
    final state of every plateau (copies) if kept; ``error`` the message of the blow-up
    that ended the ramp early (``stop_on_blow_up``), else None.
    """

    beta: np.ndarray
    q: np.ndarray
    L_min: np.ndarray
    edges_per_cell: np.ndarray
    theta_M: np.ndarray
    Z: np.ndarray
    n_T1: np.ndarray
    tissues: list = field(default_factory=list, repr=False)
    error: str | None = None

    def to_dict(self) -> dict:
        """The series as lists (JSON)."""
        return {k: getattr(self, k).tolist() for k in
                ("beta", "q", "L_min", "edges_per_cell", "theta_M", "Z", "n_T1")}


def shape_ramp(sim, betas, relax_steps: int, threshold: float = defaults.Z_THRESHOLD,
               kick: float = 0.0, seed=None, writers=(), keep_tissues: bool = False,
               stop_on_blow_up: bool = False, progress: bool = False) -> ShapeRamp:
    """The activity ramp of the small systems (supplement Sec. II.C; Movies S4-S5).

    For each beta of ``betas`` in turn (:func:`activity_betas` makes the paper's
    0.1, 0.104, ..., 0.5): set it, add Gaussian vertex noise of standard deviation
    ``kick`` (sqrt(A0); drawn by :func:`vertexflow.tissues.perturb` from ``seed`` and
    the plateau's index), relax ``relax_steps`` steps (the paper's
    t_relax = 20000 is 2e6 steps of dt = 0.01), then measure q, L_min, the edges per
    cell and theta_M (:mod:`vertexflow.analysis.cell_shape`, with edges shorter than
    ``threshold`` counted as vanished) and Z.  ``writers`` receive every record of
    ``sim`` as in :meth:`~vertexflow.dynamics.Simulation.run`.
    """
    betas = np.asarray(betas, dtype=np.float64)
    if betas.ndim != 1 or betas.size == 0:
        raise ParameterError(f"betas has shape {betas.shape}; expected a 1-D list of at least "
                             "one beta (activity_betas(...) makes one)")
    relax_steps = require_integer("relax_steps", relax_steps, 1)
    kick = require_number("kick", kick, minimum=0)
    rows, tissues, error = [], [], None
    for k, beta in enumerate(betas):
        sim.set_beta(require_number("beta", float(beta)))
        perturb(sim.tissue, kick, None if seed is None else [int(seed), k])
        try:
            sim.run(relax_steps, writers=writers, progress=progress)
        except SimulationError as exc:
            if not stop_on_blow_up:
                raise
            error = f"beta = {beta:g}: {exc}"
            break
        rows.append(_plateau_end(beta, sim.tissue, sim.model, sim.measure(), threshold))
        if keep_tissues:
            tissues.append(sim.tissue.copy())
    return _shape_ramp(rows, tissues, error)


def _plateau_end(beta, tissue, model, obs, threshold: float) -> tuple:
    """One row of a :class:`ShapeRamp`: the measurements at the end of a plateau."""
    geom = model.geometry(tissue)
    return (beta, obs["q"], min_edge_length(tissue, geom), edges_per_cell(tissue, threshold, geom),
            min_cell_angle(tissue, threshold, geom), obs["Z"], obs["n_T1"])


def _shape_ramp(rows, tissues=(), error=None) -> ShapeRamp:
    cols = [np.array(c) for c in zip(*rows)] if rows else [np.empty(0)] * 7
    return ShapeRamp(*cols, tissues=list(tissues), error=error)


def shape_ramp_of(trajectory, threshold: float = defaults.Z_THRESHOLD) -> ShapeRamp:
    """The :class:`ShapeRamp` of an activity-ramp trajectory (``vertexflow activity-ramp``,
    an open :class:`~vertexflow.io.Trajectory`): for every plateau, its last stored frame
    (the plateau's end when ``frame_every`` divides the plateau, as by default) measured
    as :func:`shape_ramp` measures, with the observables recorded at that step.  Plateaus
    without a frame are left out."""
    protocol = trajectory.protocol
    if protocol.get("kind") != "activity_ramp":
        raise ParameterError(f"{trajectory.path!r} is not an activity ramp (its protocol is "
                             f"{protocol.get('kind', 'a plain run')!r}); make one with "
                             "vertexflow activity-ramp")
    relax = int(protocol["relax_steps"])
    obs = trajectory.observables
    steps = trajectory.frame_steps
    rows, seen = [], set()
    for index in range(len(steps) - 1, -1, -1):  # the last frame of every plateau
        step = int(steps[index])
        plateau = (step - 1) // relax if step else 0
        if plateau in seen:
            continue
        seen.add(plateau)
        record = int(np.searchsorted(obs["step"], step))
        if record == len(obs["step"]) or obs["step"][record] != step:
            continue
        values = {name: obs[name][record] for name in ("q", "Z", "n_T1")}
        rows.append(_plateau_end(float(obs["beta"][record]), trajectory.frame(index),
                                 trajectory.model_at(step), values, threshold))
    return _shape_ramp(rows[::-1])
