"""The main job: build the tissue a :class:`RunConfig` describes, prepare it, run it and
write its trajectory; or continue (resume) a trajectory file."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .builders import hexagonal, single_cell, voronoi
from .config import RunConfig
from .errors import ParameterError, TrajectoryError
from .model import VertexModel
from .observables import T1RateCounter
from .preparation import prepare_stress_free
from .simulation import Simulation
from .trajectory import TrajectoryWriter, open_trajectory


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
    """The initial tissue of ``config`` (its ``seed`` must be set)."""
    if config.init == "hexagonal":
        return hexagonal(config.cells, noise=config.noise, seed=config.seed)
    if config.init == "voronoi":
        return voronoi(config.cells, noise=config.noise, seed=config.seed)
    return single_cell(noise=config.noise, seed=config.seed)


def with_seed(config: RunConfig) -> RunConfig:
    """``config`` with a fresh random seed if it has none (so that it can be stored)."""
    if config.seed is not None:
        return config
    return config.replace(seed=int(np.random.SeedSequence().entropy % (2 ** 63)))


def _simulation(tissue, config: RunConfig, step: int = 0, t1_counter=None) -> Simulation:
    return Simulation(tissue, model_from_config(config), dt=config.dt, gamma=config.gamma,
                      t1_threshold=config.t1_threshold, t1_new_length=config.t1_new_length,
                      record_every=config.record_every, t1_window=config.t1_window,
                      z_threshold=config.z_threshold, step=step, t1_counter=t1_counter)


def start_run(config: RunConfig, out, progress: bool = True, overwrite: bool = False,
              log=print) -> RunResult:
    """Build, prepare (periodic tissues, if ``config.prepare``) and run ``config`` to ``out``."""
    if Path(out).exists() and not overwrite:  # refuse before the (slow) preparation
        raise TrajectoryError(
            f"{str(out)!r} already exists; choose another --out, replace it with --overwrite, "
            "or continue it with --resume"
        )
    config = with_seed(config)
    model = model_from_config(config)
    tissue = build_tissue(config)
    preparation = {}
    if config.prepare and tissue.box.periodic:
        report = prepare_stress_free(tissue, model, dt=config.dt, t1_threshold=config.t1_threshold)
        preparation = report.to_dict()
        log(f"stress-free preparation: {report.rounds} round(s), scale factors "
            f"{', '.join(f'{s:.4f}' for s in report.scale_factors)}, max |sigma| = "
            f"{np.abs(report.stress).max():.2e}")
    sim = _simulation(tissue, config)
    with TrajectoryWriter.create(out, tissue, model, config.to_dict(), config.seed,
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
    writer, tissue, step, params, seed, t1_log = TrajectoryWriter.resume(path, steps)
    try:
        config = RunConfig.from_dict(params)
        counter = T1RateCounter.from_log(t1_log["time"], t1_log["cells"], tissue.n_cells,
                                         window=config.t1_window, t_start=0.0)
        sim = _simulation(tissue, config, step=step, t1_counter=counter)
        observables = sim.run(config.steps - step, writer=writer, progress=progress)
    finally:
        writer.close()
    return RunResult(str(path), config, observables, {})
