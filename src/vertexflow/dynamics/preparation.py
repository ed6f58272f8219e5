"""Stress-free preparation of a periodic tissue (supplement, Sec. I.B).

Repeat until every component of the passive tissue stress is below ``tol`` (0.01):

1. rescale positions and box, ``r -> lambda r``, with lambda the positive root of the
   traceless-stress condition (supplement Eq. S2, general K_A, A0)

   .. math::

      2 K_A \\Big(\\sum_J A_J^2\\Big) \\lambda^3
      + \\Big(K_P \\sum_J P_J^2 - 2 K_A A_0 \\sum_J A_J\\Big) \\lambda
      - K_P P_0 \\sum_J P_J = 0;

2. relax with the passive model (beta = 0) for ``relax_time``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import defaults
from ..errors import ParameterError
from ..mesh import compute_geometry
from ..physics import VertexModel
from ..validation import require_number
from .simulation import Simulation


@dataclass
class PreparationReport:
    """What :func:`prepare_stress_free` did: the scale factor of each round, the relaxation
    steps of each round and the final passive tissue stress (units K_A A0)."""

    scale_factors: list = field(default_factory=list)
    relax_steps: int = 0
    stress: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))
    converged: bool = False

    @property
    def rounds(self) -> int:
        return len(self.scale_factors)

    def summary(self) -> str:
        """One line for a log."""
        return (f"stress-free preparation: {self.rounds} round(s), scale factors "
                f"{', '.join(f'{s:.4f}' for s in self.scale_factors)}, max |sigma| = "
                f"{np.abs(self.stress).max():.2e}")

    @classmethod
    def from_dict(cls, values: dict) -> "PreparationReport":
        """Inverse of :meth:`to_dict` (a report stored in a trajectory file)."""
        return cls(list(values["scale_factors"]), int(values["relax_steps"]),
                   np.asarray(values["stress"], dtype=float), bool(values["converged"]))

    def to_dict(self) -> dict:
        return {"rounds": self.rounds, "scale_factors": [float(s) for s in self.scale_factors],
                "relax_steps": int(self.relax_steps), "stress": self.stress.tolist(),
                "max_abs_stress": float(np.abs(self.stress).max()), "converged": self.converged}


def traceless_scale_factor(tissue, model: VertexModel) -> float:
    """The positive real root lambda of the cubic above (closest to 1 if several)."""
    geom = compute_geometry(tissue)
    A, P = geom.area, geom.perimeter
    coefficients = [2.0 * model.K_A * np.sum(A ** 2), 0.0,
                    model.K_P * np.sum(P ** 2) - 2.0 * model.K_A * model.A0 * np.sum(A),
                    -model.K_P * model.P0 * np.sum(P)]
    roots = np.roots(coefficients)
    real = roots[(np.abs(roots.imag) < 1e-9) & (roots.real > 0)].real
    if real.size == 0:
        raise ParameterError("the stress-free rescaling has no positive root; check K_P and P0")
    return float(real[np.argmin(np.abs(real - 1.0))])


def rescale(tissue, factor: float) -> None:
    """Scale all positions and the box by ``factor`` (in place)."""
    tissue.positions *= factor
    tissue.box = tissue.box.scaled(factor)


def prepare_stress_free(tissue, model: VertexModel, *, dt: float = defaults.DT,
                        tol: float = defaults.PREPARE_TOL,
                        relax_time: float = defaults.PREPARE_RELAX_TIME, max_rounds: int = 50,
                        t1_threshold: float = defaults.T1_THRESHOLD,
                        progress: bool = False) -> PreparationReport:
    """Bring a periodic ``tissue`` to a state of passive tissue stress below ``tol``, in place.

    Parameters
    ----------
    tissue : Tissue (periodic)
    model : VertexModel
        Its passive part (beta = 0) is used.
    dt, t1_threshold : float
        Time step and T1 threshold of the relaxation.
    tol : float
        Threshold sigma_0 on max |sigma_ab| (units K_A A0), 0.01 in the paper.
    relax_time : float
        Relaxation time per round (units gamma/(K_A A0)).
    max_rounds : int
        Give up (ParameterError) after this many rounds.
    progress : bool
        Show a progress bar of each relaxation.
    """
    if not tissue.box.periodic:
        raise ParameterError("stress-free preparation needs a periodic box (the paper's Sec. I.B)")
    passive = model.passive()
    report = PreparationReport()
    relax_time = require_number("relax_time", relax_time, minimum=0, strict=True)
    dt = require_number("dt", dt, minimum=0, strict=True)
    steps = max(1, int(round(min(relax_time / dt, 2.0**62))))
    if steps > defaults.MAX_STEPS:
        raise ParameterError(
            f"dt = {dt:g} makes a round of the stress-free preparation {steps:.3g} steps "
            f"(relaxation time {relax_time:g}); use a larger --dt (at least "
            f"{relax_time / defaults.MAX_STEPS:.2g}) or skip the preparation (--no-prepare)"
        )
    for _ in range(max_rounds):
        factor = traceless_scale_factor(tissue, passive)
        rescale(tissue, factor)
        report.scale_factors.append(factor)
        sim = Simulation(tissue, passive, dt=dt, t1_threshold=t1_threshold, record_every=steps)
        sim.run(steps, progress=progress)
        report.relax_steps += steps
        report.stress = passive.tissue_stress(tissue)
        if np.abs(report.stress).max() < tol:
            report.converged = True
            return report
    raise ParameterError(
        f"the stress-free preparation did not reach max |sigma| < {tol} in {max_rounds} rounds "
        f"(last: {np.abs(report.stress).max():.3g}): the passive tissue does not relax "
        "to a stress-free state with these parameters; check --kp and --p0, or skip the "
        "preparation (--no-prepare; from Python: raise max_rounds or relax_time)"
    )
