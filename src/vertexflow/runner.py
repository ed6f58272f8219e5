"""Runs from a :class:`RunConfig` to a trajectory file: what the command line does.

Build the tissue a config describes (the ``--init`` registry), prepare it stress-free,
run it and write its trajectory, or continue (resume) a trajectory file; the same for the
shear protocols (:mod:`vertexflow.rheology`) and the activity ramp
(:class:`vertexflow.dynamics.ActivityRamp`).  Nothing here prints or shows progress
unless asked: ``progress=True`` shows bars, ``log`` (a function of one string) receives
the messages the command line prints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import defaults
from .analysis import Observables, T1RateCounter
from .config import RunConfig
from .dynamics import ActivityRamp, PreparationReport, Simulation, activity_betas, prepare_stress_free
from .errors import MeshError, ParameterError
from .io import TrajectoryWriter, check_output, open_trajectory
from .physics import VertexModel
from .rheology import RampResult, StepShearResult, ramp_shear, step_shear
from .tissues import builder, perturb
from .validation import require_integer, require_number

Log = Callable[[str], None] | None


@dataclass
class RunResult:
    """Where a run wrote, its parameters, what it ended with, and its stress-free
    preparation (None if there was none, e.g. for a resumed run)."""

    path: str
    config: RunConfig
    observables: Observables
    preparation: PreparationReport | None


def model_from_config(config: RunConfig) -> VertexModel:
    """The :class:`VertexModel` of ``config``."""
    return VertexModel(K_A=config.K_A, A0=config.A0, K_P=config.K_P, P0=config.P0,
                       beta=config.beta, shape_tensor=config.shape_tensor)


def simulation_from_config(tissue, config: RunConfig, step: int = 0,
                           t1_counter: T1RateCounter | None = None,
                           threads: int = defaults.THREADS) -> Simulation:
    """A :class:`Simulation` of ``tissue`` with the parameters of ``config``; ``threads``
    of a large tissue (:class:`Simulation`; not a parameter of the run: any number gives
    the same results bit for bit)."""
    return Simulation(tissue, model_from_config(config), dt=config.dt, gamma=config.gamma,
                      t1_threshold=config.t1_threshold, t1_rule=config.t1_rule,
                      t1_new_length=config.t1_new_length, record_every=config.record_every,
                      t1_window=config.t1_window, z_threshold=config.z_threshold, step=step,
                      t1_counter=t1_counter, threads=threads)


def build_tissue(config: RunConfig):
    """The initial tissue of ``config`` (its ``seed`` must be set), without vertex noise
    (:func:`prepared_tissue` adds it after the preparation)."""
    return builder(config.init).make(config.cells, config.seed)


def with_seed(config: RunConfig) -> RunConfig:
    """``config`` with a fresh random seed if it has none (so that it can be stored)."""
    if config.seed is not None:
        return config
    return config.replace(seed=int(np.random.SeedSequence().entropy % (2 ** 63)))


def _say(log: Log, message: str) -> None:
    if log is not None:
        log(message)


def prepared_tissue(config: RunConfig, log: Log = None, progress: bool = False):
    """The initial tissue of ``config`` (seed set): built without noise, prepared
    stress-free if it is periodic and ``config.prepare``, then perturbed by the vertex
    noise (supplement Sec. I.A: the noise is applied at t = 0, after the preparation).
    Returns ``(tissue, report)``, the :class:`PreparationReport` or None."""
    tissue = build_tissue(config)
    simulation_from_config(tissue, config)  # every parameter checked before the preparation
    report = None
    if config.prepare and tissue.box.periodic:
        report = prepare_stress_free(tissue, model_from_config(config), dt=config.dt,
                                     t1_threshold=config.t1_threshold, progress=progress)
        _say(log, report.summary())
    perturb(tissue, config.noise, config.seed)
    try:
        tissue.validate()
    except MeshError:
        raise ParameterError(f"noise = {config.noise:g} inverts cells of the initial tissue; "
                             f"use a smaller --noise (default {defaults.NOISE:g})") from None
    return tissue, report


def _create(out, tissue, sim: Simulation, config: RunConfig, preparation, overwrite: bool,
            protocol: dict | None = None, inputs=()) -> TrajectoryWriter:
    return TrajectoryWriter.create(out, tissue, sim.model, config.to_dict(), config.seed,
                                   config.frame_every,
                                   preparation.to_dict() if preparation else None,
                                   overwrite=overwrite, protocol=protocol, inputs=inputs)


def refuse_changes(path, stored: dict, given: dict | None, what: str = "run") -> None:
    """Refuse to resume ``path`` with options ``given`` that differ from the ``stored`` ones
    (a resumed run or protocol continues exactly what the file holds)."""
    for key, value in (given or {}).items():
        if stored.get(key) != value:
            option = "--" + key.replace("_", "-")
            raise ParameterError(
                f"--resume continues the stored {what}, which has {key} = {stored.get(key)!r}; "
                f"it cannot be changed to {value!r}: drop {option}, or start a new run "
                "with another --out"
            )


def _resumed(path, steps: int | None = None, kind: str | None = None,
             overrides: dict | None = None, protocol_overrides: dict | None = None,
             threads: int = defaults.THREADS):
    """Reopen ``path`` for appending: ``(writer, simulation, config, protocol)``, the
    simulation at the last frame with its T1 history.  ``kind`` is the protocol the file
    must hold (None: a plain run); ``overrides`` (run parameters) and
    ``protocol_overrides`` may only repeat the stored values."""
    def check(params: dict, protocol: dict) -> None:  # before anything in the file changes
        if protocol.get("kind") != kind:
            raise ParameterError(
                f"{str(path)!r} holds {protocol.get('kind') or 'a plain run'}, not "
                f"{kind or 'a plain run'}: continue it with the command that made it"
            )
        refuse_changes(path, RunConfig.from_dict(params).to_dict(), overrides)
        refuse_changes(path, protocol, protocol_overrides, (kind or "run").replace("_", " "))

    resumed = TrajectoryWriter.resume(path, steps, check)
    try:
        config = RunConfig.from_dict(resumed.params)
        counter = T1RateCounter.from_log(resumed.t1.time, resumed.t1.cells,
                                         resumed.tissue.n_cells, window=config.t1_window,
                                         t_start=0.0)
        sim = simulation_from_config(resumed.tissue, config, step=resumed.step,
                                     t1_counter=counter, threads=threads)
    except BaseException:
        resumed.writer.close()
        raise
    return resumed.writer, sim, config, resumed.protocol


def start_run(config: RunConfig, out, progress: bool = False, overwrite: bool = False,
              log: Log = None, threads: int = defaults.THREADS) -> RunResult:
    """Build, prepare (periodic tissues, if ``config.prepare``) and run ``config`` to ``out``
    (``threads``: see :func:`simulation_from_config`)."""
    check_output(out, overwrite)  # before the (slow) preparation
    config = with_seed(config)
    tissue, preparation = prepared_tissue(config, log)
    sim = simulation_from_config(tissue, config, threads=threads)
    with _create(out, tissue, sim, config, preparation, overwrite) as writer:
        observables = sim.run(config.steps, writers=[writer], progress=progress)
    return RunResult(str(out), config, observables, preparation)


def resume_run(path, steps: int | None = None, progress: bool = False,
               overrides: dict | None = None, threads: int = defaults.THREADS) -> RunResult:
    """Continue the run stored in ``path`` to ``steps`` total steps (default: its own).

    ``overrides`` may only repeat the stored values: a resumed run cannot change its
    physics.  Files of older versions, whose parameters have the keys of
    :data:`vertexflow.config.LEGACY_KEYS`, resume too.
    """
    if steps is not None:
        RunConfig(steps=steps)  # the limits of a run
    writer, sim, config, _ = _resumed(path, steps, overrides=overrides, threads=threads)
    with writer:
        observables = sim.run(config.steps - sim.step, writers=[writer], progress=progress)
    return RunResult(str(path), config, observables, None)


# ---------------------------------------------------------------------- shear protocols
def shear_source(source=None, config: RunConfig | None = None, progress: bool = False,
                 log: Log = None):
    """The relaxed state a shear protocol starts from, as ``(tissue, config, preparation)``.

    ``source``: a trajectory file, whose last frame and parameters are used, with the
    beta in force at that frame (an activity ramp changes it); otherwise ``config``
    describes a new tissue, which is prepared stress-free and run for ``config.steps``
    steps first.  The tissue must be periodic.
    """
    if source is not None:
        with open_trajectory(source) as traj:
            tissue = traj.frame(-1)
            beta = traj.beta_at(int(traj.frame_steps[-1]))
            config = RunConfig.from_dict(traj.params).replace(beta=beta)
            preparation = (PreparationReport.from_dict(traj.preparation)
                           if traj.preparation else None)
    else:
        config = with_seed(config or RunConfig())
        tissue = None
    if not builder(config.init).periodic:
        raise ParameterError(f"shearing needs a periodic box; init = {config.init!r} has none "
                             "(use --init hexagonal or voronoi)")
    if source is not None:
        return tissue, config, preparation
    tissue, preparation = prepared_tissue(config, log, progress)
    if config.steps:
        _say(log, f"relaxing the new tissue for {config.steps} steps before shearing")
        simulation_from_config(tissue, config).run(config.steps, progress=progress)
    return tissue, config, preparation


def _protocol_steps(name: str, duration: float, dt: float) -> int:
    """``duration`` (time units, > 0) in whole steps of ``dt`` (at least one)."""
    duration = require_number(name, duration, minimum=0, strict=True)
    return require_integer(f"{name}/dt", max(1, int(round(min(duration / dt, 2.0**62)))), 1,
                           defaults.MAX_STEPS, "the most steps of a run")


def _strain(name: str, value: float) -> float:
    """A strain of at most :data:`~vertexflow.defaults.MAX_STRAIN` in size."""
    value = require_number(name, value)
    if abs(value) > defaults.MAX_STRAIN:
        raise ParameterError(f"{name} = {value:g}; expected at most {defaults.MAX_STRAIN:g} "
                             "in size (larger Lees-Edwards shifts lose the precision of the "
                             "positions)")
    return value


def _ramp_points(strain_step: float, max_strain: float) -> int:
    """Points of a shear ramp: max_strain/strain_step, checked."""
    strain_step = require_number("strain_step", strain_step, minimum=0, strict=True)
    max_strain = require_number("max_strain", _strain("max_strain", max_strain), minimum=0,
                                strict=True)
    n = round(min(max_strain / strain_step, 2.0**62))
    if n < 1:
        raise ParameterError(f"max_strain = {max_strain:g} is below strain_step = "
                             f"{strain_step:g}; raise --max-strain or lower --strain-step")
    return require_integer("max_strain/strain_step", int(n), 1, defaults.MAX_PROTOCOL_POINTS,
                           "one record and frame per point; use a larger --strain-step")


def _ramp_steps(n_points: int, relax_steps: int) -> int:
    return require_integer("the steps of the ramp, max_strain/strain_step * relax/dt",
                           n_points * relax_steps, 1, defaults.MAX_STEPS,
                           "the most steps of a run; use a larger --strain-step or a shorter "
                           "--relax")


def run_step_shear(source=None, config: RunConfig | None = None,
                   strain: float = defaults.SHEAR_STRAIN, relax: float = defaults.SHEAR_RELAX,
                   window: float = defaults.SHEAR_WINDOW, out=None, progress: bool = False,
                   overwrite: bool = False, log: Log = None) -> StepShearResult:
    """:func:`vertexflow.rheology.step_shear` from a file or new parameters; the stress
    time series goes to ``out`` (a trajectory) if given.  Time restarts at 0."""
    _strain("strain", strain)
    dt = (config or RunConfig()).dt
    _protocol_steps("relax", relax, dt)
    _protocol_steps("window", window, dt)
    if out is not None:
        check_output(out, overwrite, inputs=(source,), resumable=False)
    tissue, config, preparation = shear_source(source, config, progress, log)
    sim = simulation_from_config(tissue, config)
    protocol = {"kind": "shear_step", "strain": strain, "relax": relax, "window": window,
                "source": None if source is None else str(source)}
    if out is None:
        return step_shear(sim, strain, relax, window, progress=progress)
    with _create(out, tissue, sim, config, preparation, overwrite, protocol,
                 inputs=(source,)) as writer:
        return step_shear(sim, strain, relax, window, writers=[writer], progress=progress)


def run_shear_ramp(source=None, config: RunConfig | None = None,
                   strain_step: float = defaults.SHEAR_STRAIN_STEP,
                   relax: float = defaults.SHEAR_RELAX,
                   max_strain: float = defaults.SHEAR_MAX_STRAIN, out=None,
                   progress: bool = False, overwrite: bool = False, log: Log = None) -> RampResult:
    """:func:`vertexflow.rheology.ramp_shear` from a file or new parameters, written to the
    trajectory ``out`` with one record and one frame per strain step (so that
    :func:`resume_shear_ramp` can continue it).  Time restarts at 0.  Every parameter
    and ``out`` are checked before any work."""
    n_points = _ramp_points(strain_step, max_strain)
    if source is None:  # (from a file, dt is known once the file is read, below)
        _ramp_steps(n_points, _protocol_steps("relax", relax, (config or RunConfig()).dt))
    if out is not None:
        check_output(out, overwrite, inputs=(source,))
    tissue, config, preparation = shear_source(source, config, progress, log)
    relax_steps = _protocol_steps("relax", relax, config.dt)
    config = config.replace(record_every=relax_steps, frame_every=relax_steps,
                            steps=_ramp_steps(n_points, relax_steps))
    sim = simulation_from_config(tissue, config)
    protocol = {"kind": "shear_ramp", "strain_step": strain_step, "relax": relax,
                "max_strain": max_strain, "source": None if source is None else str(source)}
    if out is None:
        return ramp_shear(sim, strain_step, relax, max_strain, progress=progress)
    with _create(out, tissue, sim, config, preparation, overwrite, protocol,
                 inputs=(source,)) as writer:
        return ramp_shear(sim, strain_step, relax, max_strain, writers=[writer],
                          progress=progress)


def resume_shear_ramp(path, progress: bool = False, protocol: dict | None = None) -> RampResult:
    """Continue the interrupted shear ramp stored in ``path`` to its maximal strain;
    ``protocol`` (``strain_step``, ``relax``, ``max_strain``) may only repeat the stored
    values."""
    writer, sim, config, stored = _resumed(path, kind="shear_ramp", protocol_overrides=protocol)
    with writer:
        curve = (writer.series("strain"), writer.series("stress")[:, 0, 1], writer.series("n_T1"))
        return ramp_shear(sim, stored["strain_step"], stored["relax"], stored["max_strain"],
                          writers=[writer], progress=progress, curve=curve)


# ---------------------------------------------------------------------- activity ramp
def run_activity_ramp(config: RunConfig, out, beta_start: float | None = None,
                      beta_end: float | None = None, dbeta: float | None = None,
                      t_relax: float | None = None, kick: float | None = None,
                      progress: bool = False, overwrite: bool = False,
                      log: Log = None, sparse_records: bool = False) -> RunResult:
    """The activity ramp: beta raised by ``dbeta`` from ``beta_start`` to ``beta_end``,
    relaxing ``t_relax`` after each step, with a vertex ``kick`` at the start of every
    plateau (:class:`~vertexflow.dynamics.ActivityRamp`), all in one trajectory (the
    recorded ``beta`` series says which beta every record has).  What is not given comes
    from :func:`vertexflow.defaults.activity_ramp_defaults`: Movies S4-S5 for a small
    system, Movie S1 for a sheet.  ``config.beta`` and ``config.steps`` are replaced by
    the ramp's first beta and its length.  ``sparse_records`` replaces the record and
    frame intervals by the largest divisors of the plateau up to
    :data:`~vertexflow.defaults.SHAPE_RAMP_RECORD_EVERY` and ``SHAPE_RAMP_FRAME_EVERY``
    (the command line does so for a small system when neither is given).  Every
    parameter and ``out`` are checked before any work."""
    given = {"beta_start": beta_start, "beta_end": beta_end, "dbeta": dbeta,
             "t_relax": t_relax, "kick": kick}
    values = defaults.activity_ramp_defaults(builder(config.init).small_system)
    values.update({k: v for k, v in given.items() if v is not None})
    betas = activity_betas(values["beta_start"], values["beta_end"], values["dbeta"])
    relax_steps = _protocol_steps("t_relax", values["t_relax"], config.dt)
    if sparse_records:
        config = config.replace(
            record_every=math.gcd(relax_steps, defaults.SHAPE_RAMP_RECORD_EVERY),
            frame_every=math.gcd(relax_steps, defaults.SHAPE_RAMP_FRAME_EVERY))
    if relax_steps % config.record_every:
        raise ParameterError(
            f"t_relax = {values['t_relax']} is {relax_steps} steps, not a multiple of "
            f"record_every = {config.record_every}; choose t_relax or --record-every so that it is"
        )
    config = with_seed(config)
    ramp = ActivityRamp(betas, relax_steps, values["kick"], config.seed)
    config = config.replace(beta=float(betas[0]), steps=ramp.n_steps)
    protocol = {"kind": "activity_ramp", **values, "relax_steps": relax_steps}
    check_output(out, overwrite)
    tissue, preparation = prepared_tissue(config, log)
    sim = simulation_from_config(tissue, config)
    with _create(out, tissue, sim, config, preparation, overwrite, protocol) as writer:
        obs = sim.run(ramp.n_steps, writers=[writer], updaters=[ramp], progress=progress)
    return RunResult(str(out), config, obs, preparation)


def resume_activity_ramp(path, progress: bool = False, protocol: dict | None = None,
                         overrides: dict | None = None) -> RunResult:
    """Continue an interrupted activity ramp stored in ``path``; ``protocol``
    (``beta_start``, ``beta_end``, ``dbeta``, ``t_relax``) and ``overrides`` (run
    parameters) may only repeat the stored values."""
    writer, sim, config, stored = _resumed(path, kind="activity_ramp", overrides=overrides,
                                           protocol_overrides=protocol)
    ramp = ActivityRamp(activity_betas(stored["beta_start"], stored["beta_end"],
                                       stored["dbeta"]), stored["relax_steps"],
                        stored.get("kick", 0.0), config.seed)
    with writer:
        obs = sim.run(max(0, ramp.n_steps - sim.step), writers=[writer], updaters=[ramp],
                      progress=progress)
    return RunResult(str(path), config, obs, None)
