"""The run loop: a tissue, a model, a time step, T1s, observables and writers.

:meth:`Simulation.run` documents its loop order; the numerical step itself is the numba
kernel :func:`vertexflow.integrate.advance`.  Time is in units of gamma/(K_A A0).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from tqdm.auto import tqdm

from . import integrate
from .box import Box, wrap_positions
from .errors import ParameterError, SimulationError
from .forces import distribute_forces, energy_kernel, model_cell_coefficients
from .geometry import Geometry, elongation, fill_geometry
from .model import VertexModel
from .observables import T1RateCounter, coordination, psi6
from .stress import cell_stress_kernel
from .topology import DEFAULT_T1_RULE, t1_rule_code
from .validation import require_integer, require_number

#: Largest accepted ``dt K_A A0 / gamma``.  Explicit Euler inverts cells of a random
#: Voronoi tissue within a step for dt K_A A0/gamma >= 0.4 (measured at the default
#: parameters, beta = 0.3; a hexagonal tissue survives longer but with wrong dynamics);
#: 0.1 leaves a safety factor of 4 while allowing 10 times the paper's dt.
MAX_STABLE_DT = 0.1

#: Flip-log capacity of one :func:`integrate.advance` call.
LOG_CAPACITY = 4096

#: Names of the recorded observables, in the order they are stored.
OBSERVABLES = ("step", "time", "strain", "beta", "q", "psi6", "Z", "k_T1", "n_T1", "energy", "stress",
               "mean_area", "mean_perimeter", "rms_speed")


@dataclass(frozen=True)
class T1Records:
    """A batch of T1 flips: global ``step``, ``time``, the four ``cells`` (C1, C2 lose the
    edge, C3, C4 gain it) and the edge midpoint ``xy`` after the flip."""

    step: np.ndarray
    time: np.ndarray
    cells: np.ndarray
    xy: np.ndarray

    def __len__(self) -> int:
        return int(self.step.shape[0])

    @classmethod
    def empty(cls) -> "T1Records":
        return cls(np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 4), np.int64), np.zeros((0, 2)))

    @classmethod
    def join(cls, batches) -> "T1Records":
        """One batch from several, in order."""
        batches = [b for b in batches if len(b)]
        if not batches:
            return cls.empty()
        if len(batches) == 1:
            return batches[0]
        return cls(*(np.concatenate([getattr(b, f) for b in batches])
                     for f in ("step", "time", "cells", "xy")))


class Simulation:
    """Overdamped dynamics ``gamma dr_i/dt = F_i`` of a tissue under a :class:`VertexModel`.

    Parameters
    ----------
    tissue : Tissue
        Simulated in place (use ``tissue.copy()`` to keep the original).
    model : VertexModel
    dt : float
        Time step in units of gamma/(K_A A0) (default 0.01; at most
        ``MAX_STABLE_DT * gamma / (K_A A0)``).
    gamma : float
        Vertex friction coefficient (default 1).
    t1_threshold : float
        Delta_T1: edges shorter than this are candidates for a T1 (0 disables T1s).
        Default 0.01.
    t1_rule : str
        Which candidates are flipped and how (:data:`vertexflow.topology.T1_RULES`):
        ``fixed``, ``double``, ``lengthening`` or ``energy``.
    t1_new_length : float or None
        Length of a flipped edge (all rules but ``double``); default ``1.5 * t1_threshold``.
    record_every : int
        Observables are measured every this many steps (and at the start).
    t1_window : float
        Window tau of the T1 rate k_T1 (time units, default 100).
    z_threshold : float
        Distance below which vertices form a cluster for Z (default 0.01).
    step : int
        Step number of the initial state (for resumed runs).
    t1_counter : T1RateCounter or None
        Restored T1 history of a resumed run.
    """

    def __init__(self, tissue, model: VertexModel, *, dt: float = 0.01, gamma: float = 1.0,
                 t1_threshold: float = 0.01, t1_rule: str = DEFAULT_T1_RULE,
                 t1_new_length: float | None = None,
                 record_every: int = 100, t1_window: float = 100.0, z_threshold: float = 0.01,
                 step: int = 0, t1_counter: T1RateCounter | None = None):
        if not isinstance(model, VertexModel):
            raise ParameterError(f"model = {model!r}; expected a vertexflow.VertexModel")
        self.dt = require_number("dt", dt, minimum=0, strict=True)
        self.gamma = require_number("gamma", gamma, minimum=0, strict=True)
        limit = MAX_STABLE_DT * self.gamma / (model.K_A * model.A0)
        if self.dt > limit:
            raise ParameterError(
                f"dt = {dt!r} is too large: explicit Euler inverts cells for dt K_A A0/gamma "
                f"of about 0.4; use dt <= {limit:g} (the paper uses 0.01)"
            )
        self.t1_threshold = require_number("t1_threshold", t1_threshold, minimum=0)
        self._t1_code = t1_rule_code(t1_rule)
        self.t1_rule = t1_rule
        self.t1_new_length = (1.5 * self.t1_threshold if t1_new_length is None
                              else require_number("t1_new_length", t1_new_length, minimum=0, strict=True))
        if self.t1_threshold > 0 and self.t1_new_length <= self.t1_threshold:
            raise ParameterError(
                f"t1_new_length = {self.t1_new_length!r} must exceed t1_threshold = "
                f"{self.t1_threshold!r}, or a flipped edge would flip back at once"
            )
        self.record_every = require_integer("record_every", record_every, 1)
        self.t1_window = require_number("t1_window", t1_window, minimum=0, strict=True)
        self.z_threshold = require_number("z_threshold", z_threshold, minimum=0, strict=True)
        tissue.validate()
        self.tissue = tissue
        self.model = model
        self.step = int(step)
        self.t1 = t1_counter or T1RateCounter(tissue.n_cells, window=self.t1_window,
                                              t_start=self.step * self.dt)
        self._geom = Geometry.empty(tissue.n_half_edges, tissue.n_cells)
        self._area_stress = np.zeros((tissue.n_cells, 3))
        self._tension = np.zeros(tissue.n_cells)
        self._forces = np.zeros((tissue.n_verts, 2))
        self._log_edge = np.zeros(LOG_CAPACITY, dtype=np.int64)
        self._log_cells = np.zeros((LOG_CAPACITY, 4), dtype=np.int64)
        self._log_xy = np.zeros((LOG_CAPACITY, 2))
        self._log_step = np.zeros(LOG_CAPACITY, dtype=np.int64)

    @property
    def time(self) -> float:
        """Current time ``step * dt``."""
        return self.step * self.dt

    @property
    def strain(self) -> float:
        """Current Lees-Edwards simple shear strain gamma_xy of the box."""
        return self.tissue.box.strain

    def set_beta(self, beta: float) -> None:
        """Change the activity beta from the next step on (an activity ramp, Movie S1)."""
        self.model = replace(self.model, beta=require_number("beta", beta))

    def set_strain(self, strain: float) -> None:
        """Impose the simple shear strain ``strain`` at once (supplement Sec. I.C.2-3).

        Every vertex is mapped affinely from the unsheared reference,
        ``x = x_ref + strain * y`` with ``x_ref = x - strain_old * y``, and the box gets
        Lees-Edwards strain ``strain``.  Needs a periodic box.
        """
        t = self.tissue
        new = t.box.with_strain(require_number("strain", strain))
        t.positions[:, 0] += (new.strain - t.box.strain) * t.positions[:, 1]
        t.box = new
        wrap_positions(t.positions, new.params)

    # ------------------------------------------------------------------ loop
    def run(self, n_steps: int, writer=None, progress: bool = False,
            strain_rate: float = 0.0) -> dict:
        """Advance ``n_steps`` steps; return the last recorded observables.

        ``strain_rate`` (units 1/time) shears a periodic box continuously during the run:
        after every step the strain grows by ``strain_rate * dt`` and the vertices move
        affinely with it.

        Loop order of every step s -> s + 1: (1) geometry at r(s), stopping with
        :class:`SimulationError` on an inverted or NaN cell; (2) T1 sweep, flips logged
        with step s and time s dt; (3) forces; (4) explicit Euler; step += 1.  After a
        step, if ``step % record_every == 0``, the observables are measured
        (:meth:`measure`) and passed with the T1 flips since the previous record to
        ``writer.record(sim, obs, flips)``; on a blow-up the pending flips go to
        ``writer.record_t1(sim, flips)`` before :class:`SimulationError` is raised.
        Before the first step, a state whose step is a multiple of ``record_every`` and
        that ``writer`` has not stored (``writer.has_step(step)``) is recorded too.
        """
        require_integer("n_steps", n_steps, 0)
        t = self.tissue
        strain_step = require_number("strain_rate", strain_rate) * self.dt
        if strain_step and not t.box.periodic:
            raise ParameterError("a free boundary (no box) cannot be sheared; use a periodic box")
        box = t.box.params  # the kernel updates its strain under a shear rate
        params = self.model.params
        target = self.step + int(n_steps)
        last = None
        if self.step % self.record_every == 0 and (writer is None or not writer.has_step(self.step)):
            last = self._record(writer, T1Records.empty())
        pending = []  # flips since the last record, written with the next one
        bar = tqdm(total=int(n_steps), disable=not progress, unit="step", mininterval=0.5,
                   dynamic_ncols=True, desc="simulating")
        try:
            while self.step < target:
                next_record = (self.step // self.record_every + 1) * self.record_every
                chunk = min(next_record, target) - self.step
                g = self._geom
                done, status, cell, n_logged = integrate.advance(
                    t.positions, t.he_src, t.he_tgt, t.he_cell, t.he_next, t.he_prev, t.he_twin,
                    t.cell_he, t.edges, box, params, self.model.shape_code, self.dt / self.gamma,
                    strain_step, chunk, self._t1_code, self.t1_threshold, self.t1_new_length, g.edge_vec, g.edge_len,
                    g.edge_inv, g.area,
                    g.perimeter, g.q_edge, g.q_active, g.centre, self._area_stress,
                    self._tension, self._forces, self._log_edge, self._log_cells, self._log_xy,
                    self._log_step, 0, self.step)
                failed_at = self.step + done
                self.step += done
                if strain_step:
                    t.box = Box.from_params(box)
                wrap_positions(t.positions, box)
                pending.append(self._drain(n_logged))
                bar.update(done)
                if status == integrate.BAD_CELL:
                    if writer is not None:
                        writer.record_t1(self, T1Records.join(pending))
                    raise self._blow_up(failed_at, cell)
                if self.step % self.record_every == 0:
                    last = self._record(writer, T1Records.join(pending))
                    pending = []
            if writer is not None and pending:  # a run ending between records
                writer.record_t1(self, T1Records.join(pending))
        finally:
            bar.close()
        return last if last is not None else self.measure()

    def _drain(self, n: int) -> T1Records:
        if n == 0:
            return T1Records.empty()
        steps = self._log_step[:n].copy()
        flips = T1Records(steps, steps * self.dt, self._log_cells[:n].copy(), self._log_xy[:n].copy())
        self.t1.add(flips.time, flips.cells)
        return flips

    def _record(self, writer, flips: T1Records) -> dict:
        obs = self.measure()
        if writer is not None:
            writer.record(self, obs, flips)
        return obs

    def _blow_up(self, step: int, cell: int) -> SimulationError:
        area = self._geom.area[cell]
        kind = "a non-finite (NaN) area" if not np.isfinite(area) else f"area {area:.4g} <= 0 (inverted)"
        centre = self.tissue.positions[self.tissue.cell_vertices(cell)].mean(axis=0)
        return SimulationError(
            f"the run blew up at step {step} (time {step * self.dt:g}): cell {cell} near "
            f"({centre[0]:.3g}, {centre[1]:.3g}) has {kind}. Reduce dt (now {self.dt:g}) or check "
            "the parameters; everything recorded before this step is kept.",
            step=step, cell=int(cell))

    # ------------------------------------------------------------------ observables
    def measure(self) -> dict:
        """Observables of the current state (MODEL.md, "Observables").

        ``strain`` the box's Lees-Edwards strain; ``beta`` the activity (it changes in an
        activity ramp); ``q`` mean cell elongation of the model's shape tensor; ``psi6`` hexatic order;
        ``Z`` mean cluster coordination; ``k_T1`` non-repeated T1 rate over the window
        (per cell per unit time); ``n_T1`` all flips so far (repeats included);
        ``energy``; ``stress`` the 2x2 tissue stress; ``mean_area``, ``mean_perimeter``;
        ``rms_speed`` = sqrt(<|F_i|^2>)/gamma at this state.
        """
        t = self.tissue
        g = self._geom
        params = self.model.params
        bad = fill_geometry(t, g, self.model.shape_code)
        if bad >= 0:
            raise self._blow_up(self.step, bad)
        cell_out = np.empty((t.n_cells, 3))
        sxx, sxy, syy = cell_stress_kernel(g.area, g.perimeter, g.q_edge, g.q_active, params, cell_out)
        model_cell_coefficients(g.area, g.perimeter, g.q_active, params, self._area_stress, self._tension)
        forces = np.empty((t.n_verts, 2))
        distribute_forces(t.he_src, t.he_tgt, t.he_cell, t.he_twin, t.edges, g.edge_vec,
                          g.edge_inv, self._area_stress, self._tension, forces)
        return {
            "step": self.step,
            "time": self.time,
            "strain": self.strain,
            "beta": self.model.beta,
            "q": float(elongation(g.q_active).mean()),
            "psi6": psi6(t, g),
            "Z": coordination(t, self.z_threshold, g),
            "k_T1": float(self.t1.rate(self.time)),
            "n_T1": int(self.t1.n_total),
            "energy": float(energy_kernel(g.area, g.perimeter, params)),
            "stress": np.array([[sxx, sxy], [sxy, syy]]),
            "mean_area": float(g.area.mean()),
            "mean_perimeter": float(g.perimeter.mean()),
            "rms_speed": float(np.sqrt(np.mean(np.sum(forces ** 2, axis=1))) / self.gamma),
        }
