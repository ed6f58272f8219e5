"""Rheology in a Lees-Edwards box: shear modulus and yield stress (supplement Sec. I.C, III).

* :func:`step_shear`: the long-time shear modulus
  ``G_xy = (<sigma_xy>_after - <sigma_xy>_before) / strain``: average the tissue shear
  stress over a window, impose a small simple shear at once, relax, average again.
* :func:`ramp_shear`: quasi-static simple shear, strain steps ``strain_step`` each
  followed by a relaxation, up to ``max_strain``; the stress-strain curve, the yield stress
  (its maximum) and the modulus from its initial slope.

Strains are dimensionless, times in gamma/(K_A A0), stresses in K_A A0.  Both work on a
:class:`~vertexflow.dynamics.Simulation`, so any tissue, model and shape tensor can be
sheared; the box must be periodic.  Each collects the stress through a writer of its own
beside the caller's ``writers`` (e.g. a trajectory file).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import defaults
from ._progress import progress_bar
from .dynamics import Simulation, Writer
from .errors import ParameterError
from .validation import require_integer, require_number

#: Number of blocks for the block-averaged standard error of a window's mean stress.
N_BLOCKS = 10


def block_mean(values: np.ndarray, n_blocks: int = N_BLOCKS) -> tuple[float, float]:
    """Mean of a stress series and its standard error from ``n_blocks`` block means
    (block averaging accounts for correlated samples); the error is NaN (unknown) for
    fewer than 2 samples."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        raise ParameterError("no stress samples in the averaging window; lengthen the window")
    n = min(n_blocks, values.size)
    if n < 2:
        return float(values.mean()), float("nan")
    blocks = np.array([b.mean() for b in np.array_split(values, n)])
    return float(values.mean()), float(blocks.std(ddof=1) / np.sqrt(n))


class _Series(Writer):
    """A writer that keeps (time, strain, sigma_xy, n_T1) of every record."""

    def __init__(self):
        self.last_step = -1
        self.time: list[float] = []
        self.strain: list[float] = []
        self.sigma_xy: list[float] = []
        self.n_T1: list[int] = []

    def has_step(self, step):
        return step <= self.last_step

    def record(self, observables, flips, tissue):
        self.last_step = observables["step"]
        self.time.append(observables["time"])
        self.strain.append(observables["strain"])
        self.sigma_xy.append(float(observables["stress"][0, 1]))
        self.n_T1.append(observables["n_T1"])

    def since(self, k: int) -> np.ndarray:
        return np.asarray(self.sigma_xy[k:])


def _steps(sim: Simulation, name: str, duration: float) -> int:
    """Whole numbers of record intervals covering ``duration`` (at least one)."""
    require_number(name, duration, minimum=0, strict=True)
    records = max(1, int(round(duration / (sim.dt * sim.record_every))))
    return records * sim.record_every


@dataclass
class StepShearResult:
    """Result of :func:`step_shear` (stresses in K_A A0)."""

    strain: float
    G_xy: float
    G_xy_err: float
    sigma_before: float
    sigma_before_err: float
    sigma_after: float
    sigma_after_err: float
    time: np.ndarray = field(repr=False)
    sigma_xy: np.ndarray = field(repr=False)
    phase: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        out = {k: float(getattr(self, k)) for k in ("strain", "G_xy", "G_xy_err", "sigma_before",
                                                     "sigma_before_err", "sigma_after",
                                                     "sigma_after_err")}
        out["series"] = {"time": self.time.tolist(), "sigma_xy": self.sigma_xy.tolist(),
                         "phase": self.phase.tolist()}
        return out


def step_shear(sim: Simulation, strain: float = defaults.SHEAR_STRAIN,
               relax: float = defaults.SHEAR_RELAX, window: float = defaults.SHEAR_WINDOW,
               writers=(), progress: bool = False) -> StepShearResult:
    """Long-time shear modulus by a step strain (supplement Sec. I.C.2).

    Protocol, from the simulation's current state (relaxed beforehand by the caller):
    (1) record sigma_xy for ``window``: the *before* mean; (2) add ``strain`` to the box's
    Lees-Edwards strain, mapping the vertices affinely; (3) relax for ``relax``;
    (4) record sigma_xy for ``window``: the *after* mean.  Then

    .. math::  G_{xy} = (\\langle\\sigma_{xy}\\rangle_A - \\langle\\sigma_{xy}\\rangle_B)/\\gamma_{xy},

    with the error propagated from the block-averaged standard errors of both means.
    Samples are the observables recorded every ``sim.record_every`` steps.  ``phase``
    labels every sample: 0 before, 1 relaxing, 2 after.
    """
    strain = require_number("strain", strain)
    if strain == 0:
        raise ParameterError("strain = 0; a step shear needs a nonzero strain (e.g. 0.01)")
    series = _Series()
    writers = (series, *writers)
    n_window = _steps(sim, "window", window)
    n_relax = _steps(sim, "relax", relax)
    sim.run(n_window, writers=writers, progress=progress and "before the step")
    k_before = len(series.sigma_xy) - n_window // sim.record_every
    before = series.since(k_before)
    sim.set_strain(sim.strain + strain)
    k_relax = len(series.sigma_xy)
    sim.run(n_relax, writers=writers, progress=progress and "relaxing")
    k_after = len(series.sigma_xy)
    sim.run(n_window, writers=writers, progress=progress and "after the step")
    after = series.since(k_after)
    mean_b, err_b = block_mean(before)
    mean_a, err_a = block_mean(after)
    phase = np.zeros(len(series.sigma_xy), dtype=np.int64)
    phase[:k_before] = -1
    phase[k_relax:k_after] = 1
    phase[k_after:] = 2
    keep = phase >= 0
    return StepShearResult(strain, (mean_a - mean_b) / strain, np.hypot(err_a, err_b) / abs(strain),
                           mean_b, err_b, mean_a, err_a, np.asarray(series.time)[keep],
                           np.asarray(series.sigma_xy)[keep], phase[keep])


@dataclass
class RampResult:
    """Stress-strain curve of :func:`ramp_shear` and what is read off it."""

    strain: np.ndarray
    sigma_xy: np.ndarray
    n_T1: np.ndarray
    yield_stress: float
    yield_strain: float
    G_xy: float

    @property
    def yielded(self) -> bool:
        """Whether sigma_xy peaked within the ramp (its maximum is not the last point);
        otherwise :attr:`yield_stress` is only a lower bound."""
        return int(np.argmax(self.sigma_xy)) < self.sigma_xy.size - 1

    def to_dict(self) -> dict:
        return {"yielded": self.yielded,
                "yield_stress": self.yield_stress, "yield_strain": self.yield_strain,
                "G_xy": self.G_xy, "strain": self.strain.tolist(),
                "sigma_xy": self.sigma_xy.tolist(), "n_T1": self.n_T1.tolist()}


def analyse_curve(strain, sigma_xy, n_T1=None, fit_strain: float = 0.05) -> RampResult:
    """Yield stress (the maximum of sigma_xy, supplement Sec. I.D.4), its strain, and the
    modulus from the initial slope: a least-squares line through the points with
    ``strain - strain[0] <= fit_strain`` (at least the first two)."""
    strain = np.asarray(strain, dtype=float)
    sigma_xy = np.asarray(sigma_xy, dtype=float)
    if strain.size < 2:
        raise ParameterError("a stress-strain curve needs at least two points")
    k = int(np.argmax(sigma_xy))
    n_fit = max(2, int(np.count_nonzero(strain - strain[0] <= fit_strain + 1e-12)))
    slope = float(np.polyfit(strain[:n_fit], sigma_xy[:n_fit], 1)[0])
    n_T1 = np.zeros(strain.size, dtype=np.int64) if n_T1 is None else np.asarray(n_T1)
    return RampResult(strain, sigma_xy, n_T1, float(sigma_xy[k]), float(strain[k]), slope)


def ramp_shear(sim: Simulation, strain_step: float = defaults.SHEAR_STRAIN_STEP,
               relax: float = defaults.SHEAR_RELAX, max_strain: float = defaults.SHEAR_MAX_STRAIN,
               writers=(), progress: bool = False, curve: tuple | None = None) -> RampResult:
    """Quasi-static simple shear (supplement Sec. I.C.3).

    Starting from the current strain gamma_0, repeat: set the strain to
    ``gamma_0 + k * strain_step`` (vertices mapped affinely from the unsheared reference),
    relax for ``relax``, record sigma_xy; up to ``max_strain`` total strain.  The first
    point is the current state (strain gamma_0).  A trajectory among ``writers`` should
    store a frame at every point (``frame_every`` equal to the relaxation steps), so that
    :func:`vertexflow.runner.resume_shear_ramp` can continue an interrupted ramp.

    ``curve = (strains, sigmas, n_T1s)`` continues a curve whose last point is the
    current state (used when resuming).
    """
    strain_step = require_number("strain_step", strain_step, minimum=0, strict=True)
    max_strain = require_number("max_strain", max_strain, minimum=0, strict=True)
    n_relax = _steps(sim, "relax", relax)
    if n_relax % sim.record_every:
        raise ParameterError("relax must be a whole number of record intervals")
    n_points = int(round(max_strain / strain_step))
    require_integer("max_strain / strain_step", n_points, 1)
    series = _Series()
    writers = (series, *writers)
    if curve is None:
        gamma0 = sim.strain
        obs = sim.run(0, writers=writers)
        strains, sigmas, flips = [sim.strain], [float(obs["stress"][0, 1])], [obs["n_T1"]]
    else:
        strains, sigmas, flips = (list(map(float, curve[0])), list(map(float, curve[1])),
                                  list(map(int, curve[2])))
        gamma0 = strains[0]
    done = len(strains) - 1
    bar = progress_bar(n_points, progress, initial=done, unit="strain step", desc="shear ramp")
    try:
        for k in range(done + 1, n_points + 1):
            sim.set_strain(gamma0 + k * strain_step)
            obs = sim.run(n_relax, writers=writers)
            strains.append(sim.strain)
            sigmas.append(float(obs["stress"][0, 1]))
            flips.append(obs["n_T1"])
            bar.update(1)
    finally:
        bar.close()
    return analyse_curve(np.asarray(strains) - gamma0, sigmas, flips)
