"""The jobs behind the command line: build the tissue a :class:`RunConfig` describes,
prepare it, run it and write its trajectory, or continue (resume) a trajectory file; the
same for the shear protocols and the activity ramp."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .builders import hexagonal, perturb, single_cell, voronoi
from .config import RunConfig
from .errors import ParameterError
from .model import VertexModel
from .observables import T1RateCounter
from .preparation import prepare_stress_free
from .rheology import ramp_shear, step_shear
from .simulation import Simulation
from .trajectory import TrajectoryWriter, open_trajectory, refuse_existing


@dataclass
class RunResult:
    """Where a run wrote, what it ended with, and its stress-free preparation report."""

    path: str
    config: RunConfig
    observables: dict
    preparation: dict


def model_from_config(config: RunConfig) -> VertexModel:
    return VertexModel(K_A=config.ka, A0=config.a0, K_P=config.kp, P0=config.p0,
                       beta=config.beta, shape_tensor=config.shape_tensor)


def build_tissue(config: RunConfig):
    """The initial tissue of ``config`` (its ``seed`` must be set), without vertex noise
    (:func:`prepared_tissue` adds it after the preparation)."""
    if config.init == "hexagonal":
        return hexagonal(config.cells, noise=0.0, seed=config.seed)
    if config.init == "voronoi":
        return voronoi(config.cells, noise=0.0, seed=config.seed)
    return single_cell(noise=0.0, seed=config.seed)


def with_seed(config: RunConfig) -> RunConfig:
    """``config`` with a fresh random seed if it has none (so that it can be stored)."""
    if config.seed is not None:
        return config
    return config.replace(seed=int(np.random.SeedSequence().entropy % (2 ** 63)))


def _simulation(tissue, config: RunConfig, step: int = 0, t1_counter=None) -> Simulation:
    return Simulation(tissue, model_from_config(config), dt=config.dt, gamma=config.gamma,
                      t1_threshold=config.t1_threshold, t1_rule=config.t1_rule,
                      t1_new_length=config.t1_new_length,
                      record_every=config.record_every, t1_window=config.t1_window,
                      z_threshold=config.z_threshold, step=step, t1_counter=t1_counter)


def prepared_tissue(config: RunConfig, log=print):
    """The initial tissue of ``config`` (seed set): built without noise, prepared
    stress-free if it is periodic and ``config.prepare``, then perturbed by the vertex
    noise (supplement Sec. I.A: the noise is applied at t = 0, after the preparation);
    returns ``(tissue, preparation report as a dict)``."""
    tissue = build_tissue(config)
    report = {}
    if config.prepare and tissue.box.periodic:
        prep = prepare_stress_free(tissue, model_from_config(config), dt=config.dt,
                                   t1_threshold=config.t1_threshold)
        log(f"stress-free preparation: {prep.rounds} round(s), scale factors "
            f"{', '.join(f'{s:.4f}' for s in prep.scale_factors)}, max |sigma| = "
            f"{np.abs(prep.stress).max():.2e}")
        report = prep.to_dict()
    perturb(tissue, config.noise, config.seed)
    return tissue, report


def _resumed(path, steps: int | None = None, kind: str | None = None):
    """Reopen ``path`` for appending: ``(writer, simulation, config, protocol)``, the
    simulation at the last frame with its T1 history.  ``kind`` is the protocol the file
    must hold (None: a plain run)."""
    with open_trajectory(path) as traj:  # check before anything in the file changes
        protocol = traj.protocol
    if protocol.get("kind") != kind:
        raise ParameterError(
            f"{str(path)!r} holds {protocol.get('kind') or 'a plain run'}, not "
            f"{kind or 'a plain run'}: continue it with the command that made it"
        )
    writer, tissue, step, params, seed, t1_log = TrajectoryWriter.resume(path, steps)
    try:
        config = RunConfig.from_dict(params)
        counter = T1RateCounter.from_log(t1_log["time"], t1_log["cells"], tissue.n_cells,
                                         window=config.t1_window, t_start=0.0)
        sim = _simulation(tissue, config, step=step, t1_counter=counter)
    except BaseException:
        writer.close()
        raise
    return writer, sim, config, protocol


def start_run(config: RunConfig, out, progress: bool = True, overwrite: bool = False,
              log=print) -> RunResult:
    """Build, prepare (periodic tissues, if ``config.prepare``) and run ``config`` to ``out``."""
    refuse_existing(out, overwrite)  # before the (slow) preparation
    config = with_seed(config)
    tissue, preparation = prepared_tissue(config, log)
    sim = _simulation(tissue, config)
    with TrajectoryWriter.create(out, tissue, sim.model, config.to_dict(), config.seed,
                                 config.frame_every, preparation, overwrite=overwrite) as writer:
        observables = sim.run(config.steps, writer=writer, progress=progress)
    return RunResult(str(out), config, observables, preparation)


def resume_run(path, steps: int | None = None, progress: bool = True,
               overrides: dict | None = None) -> RunResult:
    """Continue the run stored in ``path`` to ``steps`` total steps (default: its own).

    ``overrides`` may only repeat the stored values: a resumed run cannot change its
    physics.  Returns the last observables.
    """
    with open_trajectory(path) as traj:  # check before anything in the file changes
        stored = traj.params
    for key, value in (overrides or {}).items():
        if stored.get(key) != value:
            raise ParameterError(
                f"--resume continues the stored run, which has {key} = {stored.get(key)!r}; "
                f"it cannot be changed to {value!r} (only --steps may differ)"
            )
    writer, sim, config, _ = _resumed(path, steps)
    with writer:
        observables = sim.run(config.steps - sim.step, writer=writer, progress=progress)
    return RunResult(str(path), config, observables, {})


# ---------------------------------------------------------------------- shear protocols
def shear_source(source=None, config: RunConfig | None = None, progress: bool = True,
                 log=print):
    """The relaxed state a shear protocol starts from, as ``(tissue, config, preparation)``.

    ``source``: a trajectory file, whose last frame and parameters are used; otherwise
    ``config`` describes a new tissue, which is prepared stress-free and run for
    ``config.steps`` steps first.  The tissue must be periodic.
    """
    if source is not None:
        with open_trajectory(source) as traj:
            tissue, preparation = traj.frame(-1), traj.preparation
            config = RunConfig.from_dict(traj.params)
        if not tissue.box.periodic:
            raise ParameterError("shearing needs a periodic box; a single free cell has none")
        return tissue, config, preparation
    config = with_seed(config or RunConfig())
    if config.init == "single":
        raise ParameterError("shearing needs a periodic box; a single free cell has none")
    tissue, preparation = prepared_tissue(config, log)
    if config.steps:
        log(f"relaxing the new tissue for {config.steps} steps before shearing")
        _simulation(tissue, config).run(config.steps, progress=progress)
    return tissue, config, preparation


def run_step_shear(source=None, config: RunConfig | None = None, strain: float = 0.01,
                   relax: float = 100.0, window: float = 100.0, out=None,
                   progress: bool = True, overwrite: bool = False, log=print):
    """:func:`vertexflow.rheology.step_shear` from a file or new parameters; the stress
    time series goes to ``out`` (a trajectory) if given.  Time restarts at 0."""
    tissue, config, preparation = shear_source(source, config, progress, log)
    sim = _simulation(tissue, config)
    protocol = {"kind": "shear_step", "strain": strain, "relax": relax, "window": window,
                "source": None if source is None else str(source)}
    if out is None:
        return step_shear(sim, strain, relax, window, progress=progress)
    with TrajectoryWriter.create(out, tissue, sim.model, config.to_dict(), config.seed,
                                 config.frame_every, preparation, overwrite, protocol) as writer:
        return step_shear(sim, strain, relax, window, writer=writer, progress=progress)


def run_ramp(source=None, config: RunConfig | None = None, strain_step: float = 0.01,
             relax: float = 100.0, max_strain: float = 3.0, out=None, progress: bool = True,
             overwrite: bool = False, log=print):
    """:func:`vertexflow.rheology.ramp_shear` from a file or new parameters, written to the
    trajectory ``out`` with one record and one frame per strain step (so that
    :func:`resume_ramp` can continue it).  Time restarts at 0."""
    tissue, config, preparation = shear_source(source, config, progress, log)
    relax_steps = max(1, int(round(relax / config.dt)))
    config = config.replace(record_every=relax_steps, frame_every=relax_steps,
                            steps=relax_steps * int(round(max_strain / strain_step)))
    sim = _simulation(tissue, config)
    protocol = {"kind": "shear_ramp", "strain_step": strain_step, "relax": relax,
                "max_strain": max_strain, "source": None if source is None else str(source)}
    if out is None:
        return ramp_shear(sim, strain_step, relax, max_strain, progress=progress)
    with TrajectoryWriter.create(out, tissue, sim.model, config.to_dict(), config.seed,
                                 config.frame_every, preparation, overwrite, protocol) as writer:
        return ramp_shear(sim, strain_step, relax, max_strain, writer=writer, progress=progress)


def resume_ramp(path, progress: bool = True):
    """Continue the interrupted shear ramp stored in ``path`` to its maximal strain."""
    writer, sim, config, protocol = _resumed(path, kind="shear_ramp")
    with writer:
        curve = (writer.series("strain"), writer.series("stress")[:, 0, 1], writer.series("n_T1"))
        return ramp_shear(sim, protocol["strain_step"], protocol["relax"], protocol["max_strain"],
                          writer=writer, progress=progress, curve=curve)


# ---------------------------------------------------------------------- activity ramp
def activity_betas(beta_start: float, beta_end: float, dbeta: float) -> np.ndarray:
    """beta_start, beta_start + dbeta, ... up to beta_end (included within rounding)."""
    if not dbeta > 0 or beta_end < beta_start:
        raise ParameterError(
            f"beta from {beta_start} to {beta_end} in steps of {dbeta}: expected dbeta > 0 "
            "and beta_end >= beta_start"
        )
    n = int(np.floor((beta_end - beta_start) / dbeta + 1e-9)) + 1
    return beta_start + dbeta * np.arange(n)


def _activity_loop(sim, writer, betas, relax_steps: int, progress: bool) -> dict:
    """Run the ramp from ``sim.step``: beta_k = betas[step // relax_steps]."""
    total = relax_steps * len(betas)
    obs = None
    while sim.step < total:
        k = sim.step // relax_steps
        sim.set_beta(float(betas[k]))
        if progress:
            print(f"beta = {betas[k]:.4f} ({k + 1}/{len(betas)})", flush=True)
        obs = sim.run(min((k + 1) * relax_steps, total) - sim.step, writer=writer,
                      progress=progress)
    return obs if obs is not None else sim.measure()


def run_activity_ramp(config: RunConfig, out, beta_start: float = 0.17, beta_end: float = 0.5,
                      dbeta: float = 0.003, t_relax: float = 1000.0, progress: bool = True,
                      overwrite: bool = False, log=print) -> RunResult:
    """The activity ramp of Movie S1: beta raised by ``dbeta`` from ``beta_start`` to
    ``beta_end``, relaxing ``t_relax`` after each step, all in one trajectory (the
    recorded ``beta`` series says which beta every record has).  ``config.steps`` is
    replaced by the ramp's length."""
    betas = activity_betas(beta_start, beta_end, dbeta)
    relax_steps = max(1, int(round(t_relax / config.dt)))
    if relax_steps % config.record_every:
        raise ParameterError(
            f"t_relax = {t_relax} is {relax_steps} steps, not a multiple of record_every = "
            f"{config.record_every}"
        )
    config = config.replace(beta=float(betas[0]), steps=relax_steps * len(betas))
    protocol = {"kind": "activity_ramp", "beta_start": beta_start, "beta_end": beta_end,
                "dbeta": dbeta, "t_relax": t_relax, "relax_steps": relax_steps}
    refuse_existing(out, overwrite)
    config = with_seed(config)
    tissue, preparation = prepared_tissue(config, log)
    sim = _simulation(tissue, config)
    with TrajectoryWriter.create(out, tissue, sim.model, config.to_dict(), config.seed,
                                 config.frame_every, preparation, overwrite, protocol) as writer:
        obs = _activity_loop(sim, writer, betas, relax_steps, progress)
    return RunResult(str(out), config, obs, preparation)


def resume_activity_ramp(path, progress: bool = True) -> RunResult:
    """Continue an interrupted activity ramp stored in ``path``."""
    writer, sim, config, protocol = _resumed(path, kind="activity_ramp")
    with writer:
        betas = activity_betas(protocol["beta_start"], protocol["beta_end"], protocol["dbeta"])
        obs = _activity_loop(sim, writer, betas, protocol["relax_steps"], progress)
    return RunResult(str(path), config, obs, {})
