"""One point of a sweep: a run, its steady-state observables, and the shear measurements.

:func:`run_point` is what a Dask worker executes.  It writes the point's trajectory
(:func:`vertexflow.runner.start_run`) and returns a plain dict of numbers: the mean of
every scalar observable of :data:`~vertexflow.analysis.OBSERVABLES` over the last
``window`` time units (the steady state, supplement Sec. I.D), the components of the
tissue stress, and G_xy (and its standard error) and the yield stress from the final
state if asked.  Nothing is printed.
"""

from __future__ import annotations

import numpy as np

from ..analysis import OBSERVABLES
from ..config import RunConfig
from .spec import Measure

#: Observables of the table that are the run's clock or controls, not a property of the
#: tissue's steady state (they are not averaged).
CONTROLS = ("step", "time", "strain", "beta", "n_T1")

#: The symbol under which a tensor observable's components are stored (stress -> sigma_xy).
TENSOR_SYMBOLS = {"stress": "sigma"}
COMPONENTS = {"xx": (0, 0), "xy": (0, 1), "yy": (1, 1)}

#: Measured by the shear protocols of [measure], in the order they are stored.
SHEAR_NAMES = {"shear_modulus": ("G_xy", "G_xy_err"), "yield_stress": ("yield_stress",)}


def _steady_entries():
    """(stored name, observable, component index or None) of every steady-state
    quantity: every float observable of :data:`OBSERVABLES` but the controls, a 2x2
    tensor as its xx, xy, yy components."""
    for name, entry in OBSERVABLES.items():
        if name in CONTROLS or entry.dtype != "f8":
            continue
        if entry.shape == (2, 2):
            symbol = TENSOR_SYMBOLS.get(name, name)
            for comp, index in COMPONENTS.items():
                yield f"{symbol}_{comp}", name, index
        elif entry.shape == ():
            yield name, name, None


def steady_names() -> tuple[str, ...]:
    """The names of the steady-state quantities of a point (q, psi6, ..., sigma_xy)."""
    return tuple(stored for stored, _, _ in _steady_entries())


def result_names(measure: Measure) -> tuple[str, ...]:
    """Every number a point of a sweep with ``measure`` returns."""
    extra = [n for flag, names in SHEAR_NAMES.items() if getattr(measure, flag) for n in names]
    return steady_names() + tuple(extra)


def steady_state(series: dict, window: float) -> dict:
    """Means of the recorded ``series`` (name -> array, as
    :attr:`vertexflow.io.Trajectory.observables`) over the records with
    ``time >= time[-1] - window``."""
    time = np.asarray(series["time"])
    keep = time >= time[-1] - window - 1e-9 * max(1.0, abs(time[-1]))
    out = {}
    for stored, name, index in _steady_entries():
        values = np.asarray(series[name])[keep]
        out[stored] = float((values if index is None else values[:, index[0], index[1]]).mean())
    return out


def run_point(config: RunConfig, measure: Measure, path: str) -> dict:
    """Run ``config`` (its seed set) to the trajectory ``path`` (replaced if there) and
    return the point's numbers (:func:`result_names`)."""
    from ..io import open_trajectory
    from ..runner import run_shear_ramp, run_step_shear, start_run

    start_run(config, path, overwrite=True)
    with open_trajectory(path) as traj:
        out = steady_state(traj.observables, measure.window)
    if measure.shear_modulus:
        shear = run_step_shear(source=path, strain=measure.strain, relax=measure.relax,
                               window=measure.shear_window)
        out.update(G_xy=float(shear.G_xy), G_xy_err=float(shear.G_xy_err))
    if measure.yield_stress:
        ramp = run_shear_ramp(source=path, strain_step=measure.strain_step,
                              relax=measure.relax, max_strain=measure.max_strain)
        out["yield_stress"] = float(ramp.yield_stress)
    return out
