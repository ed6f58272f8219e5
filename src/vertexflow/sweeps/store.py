"""Where a sweep keeps its results: one small JSON file per finished point, and the
xarray Dataset ``results.nc`` assembled from them.

Layout of a sweep folder ``DIR``::

    DIR/sweep.json          the sweep's [run] and [measure] (a resume must repeat them)
    DIR/points/NAME.json    one per finished point: status done or failed, numbers or error
    DIR/runs/NAME.h5        each point's trajectory
    DIR/results.nc          the Dataset, one dimension per grid key

A point's file is written (atomically) as soon as the point finishes, so nothing
finished is lost when a sweep is stopped; ``results.nc`` is rewritten from the point
files at the end of every sweep, stopped or not.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import ParameterError
from .point import result_names
from .spec import Sweep

DONE, FAILED, PENDING = "done", "failed", "pending"
RESULTS = "results.nc"


def point_name(point: dict) -> str:
    """A point's file name: ``beta=0.05,P0=1.0,seed=1``."""
    return ",".join(f"{key}={value}" for key, value in point.items())


def _write_atomically(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class PointStore:
    """The folder of a sweep: point records in, the Dataset out."""

    def __init__(self, folder, sweep: Sweep):
        self.folder = Path(folder)
        self.sweep = sweep
        self.points_dir = self.folder / "points"
        self.runs_dir = self.folder / "runs"

    def open(self) -> "PointStore":
        """Create the folder, or check that it holds this sweep (same [run] and [measure])."""
        manifest = self.folder / "sweep.json"
        if manifest.exists():
            stored = json.loads(manifest.read_text(encoding="utf-8"))
            if stored != json.loads(self.sweep.identity()):
                raise ParameterError(
                    f"{str(self.folder)!r} holds a sweep with other [run] or [measure] values "
                    f"({json.dumps(stored, sort_keys=True)}); rerun with the same file to "
                    "resume it, or give another --out")
        else:
            self.folder.mkdir(parents=True, exist_ok=True)
            _write_atomically(manifest, self.sweep.identity())
        self.points_dir.mkdir(exist_ok=True)
        self.runs_dir.mkdir(exist_ok=True)
        return self

    def trajectory(self, point: dict) -> str:
        return str(self.runs_dir / f"{point_name(point)}.h5")

    def record(self, point: dict) -> dict | None:
        """The stored record of ``point`` (None: not run yet)."""
        path = self.points_dir / f"{point_name(point)}.json"
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None

    def save(self, point: dict, status: str, results: dict | None = None,
             error: str = "") -> dict:
        """Store the outcome of ``point`` at once (results may hold NaN)."""
        record = {"point": point, "status": status, "results": results or {}, "error": error}
        _write_atomically(self.points_dir / f"{point_name(point)}.json", json.dumps(record))
        return record

    def todo(self) -> list[dict]:
        """The points not done yet (never run, or failed: those are retried)."""
        return [p for p in self.sweep.points() if (self.record(p) or {}).get("status") != DONE]

    def dataset(self):
        """The xarray Dataset of every stored record (see the module docstring)."""
        import xarray as xr

        sweep = self.sweep
        names = result_names(sweep.measure)
        shape = sweep.shape
        values = {name: np.full(shape, np.nan) for name in names}
        status = np.full(shape, PENDING, dtype=object)
        error = np.full(shape, "", dtype=object)
        for index, point in zip(np.ndindex(*shape), sweep.points()):
            record = self.record(point)
            if record is None:
                continue
            status[index] = record["status"]
            error[index] = record["error"]
            for name in names:
                value = record["results"].get(name)
                values[name][index] = np.nan if value is None else value
        dims = tuple(sweep.grid)
        coords = {key: np.asarray(v) for key, v in sweep.grid.items()}
        data = {name: (dims, v) for name, v in values.items()}
        data["status"] = (dims, status.astype(str))
        data["error"] = (dims, error.astype(str))
        ds = xr.Dataset(data, coords=coords)
        if "seed" in sweep.grid:
            for name in names:
                da = ds[name]
                n = da.count("seed")
                ds[f"{name}_mean"] = da.mean("seed", skipna=True)
                ds[f"{name}_sem"] = (da.std("seed", ddof=1, skipna=True) / np.sqrt(n)
                                     ).where(n >= 2)
        ds.attrs.update(sweep=sweep.text, vertexflow_version=__version__,
                        n_points=sweep.n_points, n_done=int((status == DONE).sum()),
                        n_failed=int((status == FAILED).sum()))
        return ds

    def write_dataset(self) -> Path:
        """Write :meth:`dataset` to ``DIR/results.nc`` (netCDF4 through h5netcdf)."""
        import dask

        path = self.folder / RESULTS
        tmp = path.with_name(path.name + ".tmp")
        with dask.config.set(scheduler="synchronous"):  # in memory: no Dask client involved
            self.dataset().to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, path)
        return path
