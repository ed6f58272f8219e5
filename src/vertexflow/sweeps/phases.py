"""The phase of each point of a sweep (Fig. 2f) and the transitions along beta.

Rules, applied in this order to a point's steady-state values (means over seeds where
seed is a grid key; thresholds in :mod:`vertexflow.defaults`; docs/sweeps.md, "Phases"):

1. **fluid**: the T1 rate ``k_T1 >= FLUID_K_T1`` and, where G_xy was measured, G_xy is
   not significantly positive (``G_xy <= SOLID_G_SIGMAS * err``): cells keep exchanging
   neighbours and the tissue does not resist shear (main text, beta > beta_3);
2. **rhombile solid**: a solid whose mean vertex coordination ``Z > RHOMBILE_Z``:
   many-fold vertices (main text, beta_2 < beta < beta_3);
3. **anisotropic solid**: a solid whose cells are elongated by the activity: its mean q
   exceeds the q at the sweep's smallest beta (the same other parameters: P0, init, ...)
   by more than ``ANISOTROPIC_DQ`` (beta_1 < beta < beta_2; the reference is needed since
   an irregular Voronoi start has q = 0.16 to 0.19 without any activity); without beta
   in the grid the reference is q = 0, the regular hexagon's;
4. **isotropic solid**: every other point with values.

A point without values (failed, or not run) has the phase "" (unknown).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import defaults
from ..errors import ParameterError
from .store import RESULTS

#: The phases of Fig. 2f, in the order of growing activity.
PHASES = ("isotropic solid", "anisotropic solid", "rhombile solid", "fluid")


def open_results(folder):
    """The Dataset of a sweep folder (or of a ``results.nc`` file), loaded into memory."""
    import xarray as xr

    path = Path(folder)
    if path.is_dir():
        path = path / RESULTS
    if not path.exists():
        raise ParameterError(f"{str(path)!r} does not exist; run `vertexflow sweep FILE --out "
                             "DIR` first and give its DIR")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except Exception as exc:  # whatever the netCDF reader says of a file that is not one
        raise ParameterError(f"{str(path)!r} is not a netCDF file ({type(exc).__name__}); "
                             "give the folder of a sweep or its results.nc") from None
    if "sweep" not in ds.attrs:
        raise ParameterError(f"{str(path)!r} is not the results of `vertexflow sweep` (it has "
                             "no sweep attribute); give the folder of a sweep")
    return ds


def value(ds, name: str):
    """``<name>_mean`` (over seeds) if the Dataset has it, else ``<name>``."""
    for key in (f"{name}_mean", name):
        if key in ds:
            return ds[key]
    raise ParameterError(f"the sweep results hold no {name!r}; "
                         f"they hold: {', '.join(map(str, ds.data_vars))}")


def summary(ds):
    """The Dataset the pictures draw: every quantity ``name`` of ``ds`` once (its mean
    over seeds where seed is a grid key) with ``name_err`` (the standard error over seeds,
    or G_xy's step-strain error without seeds), and ``phase`` (:func:`classify`)."""
    import xarray as xr

    out = {}
    stored = [str(n) for n in ds.data_vars if str(n) not in ("status", "error")]
    names = dict.fromkeys(n.removesuffix("_mean") for n in stored if not n.endswith("_sem"))
    for name in names:
        if f"{name}_mean" in ds:
            if name != "G_xy_err":
                out[name], out[f"{name}_err"] = ds[f"{name}_mean"], ds[f"{name}_sem"]
        elif "seed" not in ds.dims and name != "G_xy_err":
            out[name] = ds[name]
            if f"{name}_err" in ds:
                out[f"{name}_err"] = ds[f"{name}_err"]
    out["phase"] = classify(ds)
    return xr.Dataset(out, attrs=ds.attrs)


def _shear_error(ds):
    """The uncertainty of G_xy: the larger of the step-strain error and, over seeds, the
    standard error of the mean."""
    err = value(ds, "G_xy_err")
    if "G_xy_sem" in ds:
        err = np.fmax(err, ds["G_xy_sem"])
    return err


def classify(ds):
    """The phase name (one of :data:`PHASES`, or "") of every point of ``ds``, as a
    DataArray over its grid dimensions (seed averaged out where it is one)."""
    q, Z, k_T1 = value(ds, "q"), value(ds, "Z"), value(ds, "k_T1")
    flowing = k_T1 >= defaults.FLUID_K_T1
    if "G_xy" in ds or "G_xy_mean" in ds:
        G = value(ds, "G_xy")
        flowing = flowing & ~(G > defaults.SOLID_G_SIGMAS * _shear_error(ds))
    known = q.notnull() & Z.notnull() & k_T1.notnull()
    q_ref = q.isel(beta=0) if "beta" in q.dims else 0.0
    elongated = (q - q_ref > defaults.ANISOTROPIC_DQ).transpose(*q.dims)
    phase = np.where(flowing, PHASES[3], np.where(Z > defaults.RHOMBILE_Z, PHASES[2],
                     np.where(elongated, PHASES[1], PHASES[0])))
    return q.copy(data=np.where(known, phase, "")).rename("phase")


def transitions(phase) -> dict:
    """beta_1, beta_2, beta_3 of a phase sequence along beta (a 1-D DataArray of
    :func:`classify` over the dimension ``beta``): the first beta that is not isotropic,
    the first rhombile or fluid one, the first fluid one (NaN: never)."""
    if phase.dims != ("beta",):
        raise ParameterError(f"transitions need phases along beta alone, not {phase.dims}; "
                             "select the other dimensions first (e.g. phase.sel(init=...))")
    beta = phase["beta"].values
    labels = phase.values

    def first(names) -> float:
        hits = np.flatnonzero(np.isin(labels, names))
        return float(beta[hits[0]]) if hits.size else float("nan")

    return {"beta_1": first(PHASES[1:]), "beta_2": first(PHASES[2:]), "beta_3": first(PHASES[3:])}


def beta_1_curve(ds, P0) -> np.ndarray:
    """The theoretical beta_1(P0) (main text Eq. 7, in the exact form of
    :func:`vertexflow.theory.beta_1`) for the model parameters of the sweep behind
    ``ds`` (its [run] table; the paper's defaults otherwise); 0.1987 at P0 = 1 with the
    defaults."""
    import tomllib

    from .. import theory
    from ..config import RunConfig, normal_keys

    run = normal_keys(tomllib.loads(ds.attrs.get("sweep", "")).get("run", {}))
    config = RunConfig.from_dict(run)
    return np.array([theory.beta_1(K_P=config.K_P, P0=float(p), K_A=config.K_A, A0=config.A0)
                     for p in np.atleast_1d(P0)])
