"""Sweeps over run parameters on Dask distributed, and what is read off them.

* :mod:`.spec`: the sweep file ([run], [grid], [measure]) and its checks;
* :mod:`.point`: one point: run, steady-state observables, shear measurements;
* :mod:`.store`: a point's record on disk and the Dataset ``results.nc``;
* :mod:`.execute`: :func:`run_sweep`, the points as Dask tasks;
* :mod:`.phases`: the phase of each point (Fig. 2f) and the transitions along beta.

Dask, xarray and h5netcdf are imported when a sweep runs or is read.
"""

from .execute import SweepReport, run_sweep, warm_kernels
from .phases import PHASES, classify, open_results, summary, transitions
from .point import result_names, run_point, steady_names, steady_state
from .spec import Measure, Sweep, load_sweep
from .store import PointStore, point_name

__all__ = ["Measure", "PHASES", "PointStore", "Sweep", "SweepReport", "classify", "load_sweep",
           "open_results", "point_name", "result_names", "run_point", "run_sweep",
           "steady_names", "steady_state", "summary", "transitions", "warm_kernels"]
