"""The run loop: a tissue, a model, a time step, T1s, writers and updaters.

:meth:`Simulation.run` documents its loop order; the numerical step itself is the numba
kernel :func:`vertexflow._kernels.integrate.advance`.  Time is in units of gamma/(K_A A0).
"""

from __future__ import annotations

from dataclasses import replace

import numba
import numpy as np

from .. import defaults
from .._kernels import integrate, parallel
from .._kernels.t1 import trials_in_place
from .._progress import progress_bar
from ..analysis import State, T1RateCounter, measure
from ..analysis.observables import Observables
from ..errors import ParameterError, SimulationError
from ..mesh import Box, Geometry
from ..mesh.geometry import fill_geometry
from ..physics import T1Records, VertexModel, t1_rule_code
from ..validation import require_integer, require_number
from . import background
from .triggers import Updater, Writer


def check_threads(threads) -> int:
    """``threads`` if a run can use that many (0: all of numba's), else a ParameterError."""
    threads = require_integer("threads", threads, 0)
    if threads > numba.config.NUMBA_NUM_THREADS:
        raise ParameterError(
            f"threads = {threads} but numba has {numba.config.NUMBA_NUM_THREADS}; use at "
            "most that many, or set NUMBA_NUM_THREADS before starting Python")
    return threads


#: Flip-log capacity of one :func:`~vertexflow._kernels.integrate.advance` call.
LOG_CAPACITY = 4096
#: The kernel returns to Python after at most this many vertex updates (steps times
#: vertices; about 0.1 s), so that Ctrl-C is handled within a fraction of a second.
#: These extra returns change nothing: positions are wrapped into the box only where
#: the run would have stopped anyway (records, updaters, the end, a full flip log).
CHUNK_VERTEX_STEPS = 2_000_000


class Simulation:
    """Overdamped dynamics ``gamma dr_i/dt = F_i`` of a tissue under a :class:`VertexModel`
    (main text Eq. 2; docs/model.md, "Dynamics").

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
        Which candidates are flipped and how (:data:`vertexflow.physics.T1_RULES`):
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
    threads : int
        Threads of a tissue of at least ``PARALLEL_MIN_CELLS`` cells (0: all of numba's);
        smaller tissues always step on one.  The trajectory is the same bit for bit for any
        number of threads: the kernel of several threads
        (:mod:`vertexflow._kernels.parallel`) makes the one-thread kernel's arithmetic.

    Defaults are those of :mod:`vertexflow.defaults`.
    """

    def __init__(self, tissue, model: VertexModel, *, dt: float = defaults.DT,
                 gamma: float = defaults.GAMMA, t1_threshold: float = defaults.T1_THRESHOLD,
                 t1_rule: str = defaults.DEFAULT_T1_RULE, t1_new_length: float | None = None,
                 record_every: int = defaults.RECORD_EVERY, t1_window: float = defaults.T1_WINDOW,
                 z_threshold: float = defaults.Z_THRESHOLD, step: int = 0,
                 t1_counter: T1RateCounter | None = None, threads: int = defaults.THREADS):
        if not isinstance(model, VertexModel):
            raise ParameterError(f"model = {model!r}; expected a vertexflow.VertexModel")
        self.dt = require_number("dt", dt, minimum=0, strict=True)
        self.gamma = require_number("gamma", gamma, minimum=0, strict=True)
        limit = defaults.MAX_STABLE_DT * self.gamma / (model.K_A * model.A0)
        if self.dt > limit:
            raise ParameterError(
                f"dt = {dt!r} is too large: explicit Euler inverts cells for dt K_A A0/gamma "
                f"of about 0.4; use dt <= {limit:g} (the paper uses 0.01)"
            )
        self.t1_threshold = require_number("t1_threshold", t1_threshold, minimum=0)
        self._t1_code = t1_rule_code(t1_rule)
        self.t1_rule = t1_rule
        self.t1_new_length = (
            defaults.T1_NEW_LENGTH_FACTOR * self.t1_threshold if t1_new_length is None
            else require_number("t1_new_length", t1_new_length, minimum=0, strict=True))
        if self.t1_threshold > 0 and self.t1_new_length <= self.t1_threshold:
            raise ParameterError(
                f"t1_new_length = {self.t1_new_length!r} must exceed t1_threshold = "
                f"{self.t1_threshold!r}, or a flipped edge would flip back at once"
            )
        if tissue.box.periodic and self.t1_new_length >= 0.5 * min(tissue.box.Lx, tissue.box.Ly):
            raise ParameterError(
                f"t1_new_length = {self.t1_new_length:g} (by default 1.5 t1_threshold) is not "
                f"below half the box ({tissue.box.Lx:.4g} x {tissue.box.Ly:.4g}): a flipped "
                "edge would reach its own image; use a smaller --t1-new-length or "
                f"--t1-threshold (defaults {defaults.T1_NEW_LENGTH_FACTOR * defaults.T1_THRESHOLD:g} "
                f"and {defaults.T1_THRESHOLD:g})"
            )
        self.record_every = require_integer("record_every", record_every, 1)
        self.t1_window = require_number("t1_window", t1_window, minimum=0, strict=True)
        self.z_threshold = require_number("z_threshold", z_threshold, minimum=0, strict=True)
        self.threads = check_threads(threads)
        self._one_thread = integrate.advance  # advance_vectorized once a run switches
        tissue.validate()
        self.tissue = tissue
        self.model = model
        self.step = int(step)
        self.t1 = t1_counter or T1RateCounter(tissue.n_cells, window=self.t1_window,
                                              t_start=self.step * self.dt)
        self._geom = Geometry.empty(tissue.n_half_edges, tissue.n_cells)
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
        strain = require_number("strain", strain)
        if abs(strain) > defaults.MAX_STRAIN:
            raise ParameterError(
                f"strain = {strain:g}; expected |strain| <= {defaults.MAX_STRAIN:g} (larger "
                "Lees-Edwards shifts lose the precision of the positions)"
            )
        new = t.box.with_strain(strain)
        t.positions[:, 0] += (new.strain - t.box.strain) * t.positions[:, 1]
        t.box = new
        new.wrap(t.positions)

    # ------------------------------------------------------------------ loop
    def run(self, n_steps: int, writers=(), updaters=(), progress: bool = False,
            strain_rate: float = 0.0) -> Observables:
        """Advance ``n_steps`` steps; return the :class:`Observables` of the final state.

        Loop order.  Before the first step, the current state is recorded if its step is
        a multiple of ``record_every`` and some writer has not stored it
        (``writer.has_step``); writers and updaters are attached before that.  Then
        every step s -> s + 1 is: (1) every updater whose
        trigger fires at s acts (:class:`~vertexflow.dynamics.triggers.Updater`), in
        order; (2) geometry at r(s), stopping with :class:`SimulationError` on an
        inverted or NaN cell; (3) T1 sweep, flips logged with step s and time s dt;
        (4) forces; (5) explicit Euler; step += 1; (6) if ``step % record_every == 0``,
        a tissue of at least ``RENUMBER_MIN_CELLS`` cells is renumbered if the step is a
        multiple of ``RENUMBER_EVERY`` (:meth:`Tissue.renumber`; also before the first
        step), then the observables are measured (:meth:`measure`) and passed with the
        T1 flips since the previous record to every writer's ``record``.  On a blow-up the
        pending flips go to every writer's ``record_t1`` before :class:`SimulationError`
        is raised.  A run that ends between record steps records its final state too
        (step ``n_steps`` after the start), so that it is never lost.

        ``writers`` is a sequence of :class:`~vertexflow.dynamics.triggers.Writer`
        (each is attached first, which refuses an incompatible one), ``updaters`` a
        sequence of updaters.  ``strain_rate`` (units 1/time) shears a periodic box
        continuously, inside the kernel: after every step the strain grows by
        ``strain_rate * dt`` and the vertices move affinely with it.  ``progress`` shows
        a progress bar (a string: one with that label).
        """
        require_integer("n_steps", n_steps, 0)
        for name, given, kind in (("writers", writers, Writer), ("updaters", updaters, Updater)):
            if isinstance(given, kind):
                raise ParameterError(f"{name} takes a list; pass {name}=[{given!r}]")
        writers, updaters = tuple(writers), tuple(updaters)
        if self.step % self.record_every == 0:
            self._renumber()  # before writers attach: they see the renumbered tissue
        for writer in writers:
            if not isinstance(writer, Writer):
                raise ParameterError(f"writers holds {writer!r}; expected Writer objects "
                                     "(e.g. a vertexflow.TrajectoryWriter)")
            writer.attach(self)
        for updater in updaters:
            if not isinstance(updater, Updater):
                raise ParameterError(f"updaters holds {updater!r}; expected Updater objects "
                                     "(e.g. vertexflow.dynamics.ActivityRamp)")
            updater.attach(self)
        t = self.tissue
        strain_step = require_number("strain_rate", strain_rate) * self.dt
        if strain_step and not t.box.periodic:
            raise ParameterError("a free boundary (no box) cannot be sheared; use a periodic box")
        t.check_arrays()  # once, before any kernel: the run loop writes the arrays itself
        box = t.box.vector  # the kernel updates its strain under a shear rate
        target = self.step + int(n_steps)
        last = None
        if self.step % self.record_every == 0:
            missing = [w for w in writers if not w.has_step(self.step)]
            if missing:  # with no writer, the run's first record is the one after its steps
                last = self._record(missing, T1Records.empty())
        pending = []  # flips since the last record, written with the next one
        threads_before = numba.get_num_threads()
        numba.set_num_threads(self.threads or numba.config.NUMBA_NUM_THREADS)
        advance = self._kernel()
        # the one-thread kernel with vectorized T1 trials, compiled on another core while the
        # run steps and taken at a record once ready (vertexflow.dynamics.background)
        vectorize = (advance is integrate.advance
                     and t.n_cells >= defaults.VECTORIZED_TRIALS_MIN_CELLS
                     and trials_in_place.py_func(self._t1_code, self.model.shape_code))
        ask_at_record = False
        # the T1 sweep's eligibility memo and the threaded kernel's split of the edges into
        # one part per thread, kept from kernel call to kernel call; they depend on the
        # topology, so renumbering and updaters reset them
        eligible, split = self._topology_memos(advance)
        bar = progress_bar(int(n_steps), bool(progress), unit="step",
                           desc=progress if isinstance(progress, str) else "simulating")
        try:
            while self.step < target:
                for updater in updaters:
                    if updater.trigger(self.step):
                        updater.update(self)
                        t.check_arrays()  # an updater may have changed the tissue
                        eligible, split = self._topology_memos(advance)
                natural = min(target, (self.step // self.record_every + 1) * self.record_every,
                              *(u.trigger.next_step(self.step + 1) for u in updaters))
                stop = min(natural, self.step + max(1, CHUNK_VERTEX_STEPS // t.n_verts))
                g = self._geom
                args = (t.positions, t.he_src, t.he_tgt, t.he_cell, t.he_next, t.he_prev,
                        t.he_twin, t.cell_he, t.edges, box, self.model.vector,
                        self.model.shape_code, self.dt / self.gamma, strain_step,
                        stop - self.step, self._t1_code, self.t1_threshold, self.t1_new_length,
                        g.edge_vec, g.edge_len, g.edge_inv, g.area, g.perimeter, g.q_edge,
                        g.q_active, g.centre, self._log_edge, self._log_cells, self._log_xy,
                        self._log_step, 0, self.step, eligible, *split)
                if ask_at_record:  # after a record that followed steps of this run
                    ask_at_record = False
                    if background.ready(integrate.advance_vectorized, args):
                        advance = self._one_thread = integrate.advance_vectorized
                        vectorize = False  # switched: stop asking
                    elif background.failed(integrate.advance_vectorized):
                        vectorize = False  # keep the first kernel: stop asking
                done, status, cell, n_logged = advance(*args)
                failed_at = self.step + done
                self.step += done
                if strain_step:
                    t.box = Box.from_vector(box)
                if self.step == natural or status != integrate.OK:
                    t.box.wrap(t.positions)
                pending.append(self._drain(n_logged))
                bar.update(done)
                if status == integrate.BAD_CELL:
                    flips = T1Records.join(pending)
                    for writer in writers:
                        writer.record_t1(flips)
                    raise self._blow_up(failed_at, cell)
                if self.step % self.record_every == 0:
                    if self._renumber():
                        eligible, split = self._topology_memos(advance)
                    last = self._record(writers, T1Records.join(pending))
                    pending = []
                    ask_at_record = vectorize
            if last is None or last["step"] != self.step:  # a run ending between records
                last = self._record([w for w in writers if not w.has_step(self.step)],
                                    T1Records.join(pending))
        finally:
            numba.set_num_threads(threads_before)
            bar.close()
        return last

    def _kernel(self):
        """The time step for numba's current thread count and the model: the threaded
        kernel for a tissue of at least ``PARALLEL_MIN_CELLS`` cells on more than one
        thread, else a one-thread kernel (the one for inertia shape tensors, or the default
        one of the edge tensor, vectorized once the run has switched).  All make the same
        arithmetic, so the choice changes no bit."""
        if self.tissue.n_cells >= defaults.PARALLEL_MIN_CELLS and numba.get_num_threads() > 1:
            return parallel.advance_parallel
        if self.model.shape_code != 0:
            return integrate.advance_inertia
        return self._one_thread

    def _topology_memos(self, advance) -> tuple:
        """Fresh work arrays that a kernel fills and keeps up to date through its flips:
        the T1 eligibility memo and, for the threaded kernel, its split of the edges into
        one part per thread of numba's current count
        (:func:`~vertexflow._kernels.parallel.split_memos`; made by its first call)."""
        t = self.tissue
        eligible = np.zeros(t.n_half_edges, dtype=np.int8)
        if advance is not parallel.advance_parallel:
            return eligible, ()
        return eligible, parallel.split_memos(t.n_verts, t.edges, numba.get_num_threads())

    def _renumber(self) -> bool:
        """Keep a large tissue's memory order coherent (see ``Tissue.renumber``): at the
        record steps that are multiples of ``RENUMBER_EVERY``, so that a resumed run
        renumbers where the uninterrupted one did.  Returns whether anything moved."""
        return (self.tissue.n_cells >= defaults.RENUMBER_MIN_CELLS
                and self.step % defaults.RENUMBER_EVERY == 0 and self.tissue.renumber())

    def _drain(self, n: int) -> T1Records:
        if n == 0:
            return T1Records.empty()
        steps = self._log_step[:n].copy()
        flips = T1Records(steps, steps * self.dt, self._log_cells[:n].copy(), self._log_xy[:n].copy())
        self.t1.add(flips.time, flips.cells)
        return flips

    def _record(self, writers, flips: T1Records) -> Observables:
        obs = self._measure(check=False)  # run() checked the arrays
        for writer in writers:
            writer.record(obs, flips, self.tissue)
        return obs

    def _blow_up(self, step: int, cell: int) -> SimulationError:
        area = self._geom.area[cell]
        kind = "a non-finite (NaN) area" if not np.isfinite(area) else f"area {area:.4g} <= 0 (inverted)"
        centre = self.tissue.positions[self.tissue.cell_vertices(cell)].mean(axis=0)
        m = self.model
        cause = (f"The parameters (--beta {m.beta:g}, --kp {m.K_P:g}, --p0 {m.P0:g}, --ka "
                 f"{m.K_A:g}) may have no stable state, or the time step (--dt {self.dt:g}) is "
                 "too large for them: check them, or try a smaller --dt.")
        if self._edge_reaches_half_box():
            cause = ("An edge has grown to half the periodic box, where its nearest periodic "
                     "image (through which every edge is measured) changes: the box is too "
                     "small for these cell shapes; use a tissue of more cells.")
        return SimulationError(
            f"the run blew up at step {step} (time {step * self.dt:g}): cell {cell} near "
            f"({centre[0]:.3g}, {centre[1]:.3g}) has {kind}. {cause} Everything recorded "
            "before is kept, the last good state as the last frame.",
            step=step, cell=int(cell))

    def _edge_reaches_half_box(self, fraction: float = 0.9, cells_across: float = 8.0) -> bool:
        """Whether, in a box less than ``cells_across`` (sqrt(A0)) wide, some edge spans at
        least ``fraction`` of half the box along x or y (in a wide box an edge that long
        is the blow-up itself, not its cause)."""
        box = self.tissue.box
        if not box.periodic or min(box.Lx, box.Ly) >= cells_across:
            return False
        t = self.tissue
        d = np.abs(box.displacement(t.positions[t.he_src[t.edges]], t.positions[t.he_tgt[t.edges]]))
        return bool(np.any(d[:, 0] >= 0.5 * fraction * box.Lx) or
                    np.any(d[:, 1] >= 0.5 * fraction * box.Ly))

    # ------------------------------------------------------------------ observables
    def measure(self) -> Observables:
        """Every observable of :data:`vertexflow.analysis.OBSERVABLES` at the current state
        (docs/model.md, "Observables")."""
        return self._measure(check=True)

    def _measure(self, check: bool) -> Observables:
        g = self._geom
        bad = fill_geometry(self.tissue, g, self.model.shape_code, check)
        if bad >= 0:
            raise self._blow_up(self.step, bad)
        return measure(State(self.tissue, self.model, g, self.step, self.time, self.gamma,
                             self.z_threshold, self.t1))
