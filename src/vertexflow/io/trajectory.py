"""Trajectory files (HDF5 through h5py): schema, incremental writer, reader.

Schema ``vertexflow-trajectory`` version 1 (all datasets chunked and resizable along
their first axis; lengths in sqrt(A0), time in gamma/(K_A A0), stress in K_A A0)::

    /                      attrs: format, schema_version, vertexflow_version, created,
                                  seed, params (JSON: every run parameter),
                                  model (JSON), preparation (JSON), periodic,
                                  protocol (JSON: e.g. a shear ramp; {} for a plain run)
    /frames/step           (F,)        int64   step of each stored frame
    /frames/time           (F,)        float64
    /frames/box            (F, 3)      float64 Lx, Ly, Lees-Edwards strain
    /frames/positions      (F, V, 2)   float64 vertex positions
    /frames/halfedges      (F, H, 5)   int32   src, tgt, cell (-1: none), next, twin
    /observables/<name>    (R, ...)    one series per entry of the observables table
                                       (vertexflow.analysis.OBSERVABLES: its dtype and
                                       shape; e.g. /observables/stress is (R, 2, 2))
    /t1/step, /t1/time     (T,)        every flip: step and time
    /t1/cells              (T, 4)      int32 C1, C2 (lose the edge), C3, C4 (gain it)
    /t1/xy                 (T, 2)      edge midpoint after the flip

Observables (and the T1 flips since the previous record) are written every
``record_every`` steps, frames every ``frame_every`` steps, and the file is flushed
after each record.  The file is written in HDF5's single-writer/multiple-reader mode,
so a killed run leaves a readable file.  :meth:`TrajectoryWriter.resume` continues from
the last frame, dropping the observables and flips recorded after it: the dynamics is
deterministic, so the resumed run recomputes them exactly.
"""

from __future__ import annotations

import datetime
import json
import os
from dataclasses import dataclass, replace
from pathlib import Path

import h5py
import numpy as np

from .._version import __version__
from ..analysis import OBSERVABLES, Observables
from ..dynamics import Writer
from ..errors import FrameIndexError, ParameterError, TrajectoryError
from ..mesh import Box, Tissue
from ..physics import T1Records, VertexModel
from ..validation import require_integer

FORMAT = "vertexflow-trajectory"
SCHEMA_VERSION = 1


def _stored_tissue(frames, index: int, periodic: bool) -> Tissue:
    return Tissue.from_halfedge_table(frames["positions"][index], frames["halfedges"][index],
                                      Box.from_row(frames["box"][index], periodic))


def refuse_existing(path, overwrite: bool = False) -> None:
    """Refuse to replace an existing file unless ``overwrite``."""
    if Path(path).exists() and not overwrite:
        raise TrajectoryError(
            f"{str(path)!r} already exists; choose another --out, replace it with "
            "--overwrite, or continue it with --resume"
        )


def _open_for_reading(path) -> h5py.File:
    """Open read-only; a file still (or last) open for writing, i.e. a live or killed run,
    is read in single-writer/multiple-reader mode.  Plain mode is tried first because it
    checks the end of file, so a truncated file fails at once instead of hanging."""
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        if "already open for write" not in str(exc):
            raise
    return h5py.File(path, "r", libver="latest", swmr=True)


def _open(path, mode: str) -> h5py.File:
    path = Path(path)
    if mode != "w" and not path.exists():
        raise TrajectoryError(f"no trajectory file at {str(path)!r}; check the path")
    try:
        if mode == "r":
            f = _open_for_reading(path)
        else:
            f = h5py.File(path, mode, libver="latest")
    except OSError as exc:
        raise TrajectoryError(
            f"{str(path)!r} cannot be opened as HDF5 ({exc}); the file is corrupt or not a "
            "vertexflow trajectory: rerun the simulation to a new file"
        ) from None
    if mode != "w":
        if f.attrs.get("format") != FORMAT:
            f.close()
            raise TrajectoryError(
                f"{str(path)!r} is an HDF5 file but not a vertexflow trajectory "
                f"(no format = {FORMAT!r} attribute)"
            )
        version = int(f.attrs.get("schema_version", -1))
        if version != SCHEMA_VERSION:
            f.close()
            raise TrajectoryError(
                f"{str(path)!r} has schema version {version}; this vertexflow reads version "
                f"{SCHEMA_VERSION}: use the vertexflow version that wrote it"
            )
        for group in ("frames", "observables", "t1"):
            if group not in f:
                f.close()
                raise TrajectoryError(f"{str(path)!r} lacks the group /{group}: the file is corrupt")
    return f


def _series(group, name, shape, dtype, compress: bool = False):
    rows = max(1, 4096 // max(1, int(np.prod(shape, dtype=int))))
    extra = {"compression": "lzf", "shuffle": True} if compress else {}
    return group.create_dataset(name, shape=(0, *shape), maxshape=(None, *shape), dtype=dtype,
                                chunks=(rows, *shape), **extra)


def _append(dataset, rows) -> None:
    rows = np.asarray(rows)
    n = dataset.shape[0]
    dataset.resize(n + rows.shape[0], axis=0)
    dataset[n:] = rows


@dataclass
class Resumed:
    """What :meth:`TrajectoryWriter.resume` reopens: the writer, the tissue of the last
    frame and its step, the stored run parameters (the seed among them) and the T1 flips
    up to that frame."""

    writer: "TrajectoryWriter"
    tissue: Tissue
    step: int
    params: dict
    t1: T1Records


class TrajectoryWriter(Writer):
    """Writes a run incrementally; pass it to :meth:`Simulation.run` in ``writers``.

    Create with :meth:`create` (new file) or :meth:`resume` (continue a file).  Frames are
    stored at the record steps that are multiples of ``frame_every``, so ``frame_every``
    must be a multiple of the simulation's ``record_every`` (checked when a run starts).
    """

    def __init__(self, file: h5py.File, frame_every: int):
        self._f = file
        self.frame_every = int(frame_every)
        self.path = file.filename
        # dataset handles, looked up once (a lookup costs more than a small append)
        missing = [name for name in OBSERVABLES if name not in file["observables"]]
        if missing:
            file.close()
            raise TrajectoryError(
                f"{self.path!r} has no series for the observable(s) {', '.join(missing)}, "
                "registered after it was written; continue it with the observables it was "
                "written with (unregister those)"
            )
        self._obs = {name: file["observables"][name] for name in OBSERVABLES}
        self._t1 = {name: file["t1"][name] for name in T1Records.FIELDS}
        self._frames = {name: file["frames"][name]
                        for name in ("step", "time", "box", "positions", "halfedges")}

    def attach(self, sim) -> None:
        """Refuse a simulation whose records do not fall on the frame steps."""
        if self.frame_every % sim.record_every:
            raise ParameterError(
                f"frame_every = {self.frame_every} is not a multiple of the simulation's "
                f"record_every = {sim.record_every}: frames are taken at record steps, so "
                f"some would be lost; use frame_every = "
                f"{-(-self.frame_every // sim.record_every) * sim.record_every}"
            )

    # ------------------------------------------------------------------ opening
    @classmethod
    def create(cls, path, tissue: Tissue, model: VertexModel, params: dict, seed: int,
               frame_every: int, preparation: dict | None = None,
               overwrite: bool = False, protocol: dict | None = None) -> "TrajectoryWriter":
        """A new trajectory file; refuses to replace an existing one unless ``overwrite``.

        ``protocol`` describes a protocol beyond plain dynamics (e.g. a shear ramp), stored
        as JSON so that it can be resumed."""
        frame_every = require_integer("frame_every", frame_every, 1)
        path = Path(path)
        refuse_existing(path, overwrite)
        if path.parent and not path.parent.exists():
            raise TrajectoryError(f"the folder {str(path.parent)!r} does not exist; create it first")
        f = _open(path, "w")
        f.attrs.update({
            "format": FORMAT, "schema_version": SCHEMA_VERSION, "vertexflow_version": __version__,
            "created": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "seed": int(seed), "params": json.dumps(params), "model": json.dumps(model.to_dict()),
            "preparation": json.dumps(preparation or {}), "periodic": bool(tissue.box.periodic),
            "protocol": json.dumps(protocol or {}),
        })
        V, H = tissue.n_verts, tissue.n_half_edges
        frames = f.create_group("frames")
        frames.create_dataset("step", shape=(0,), maxshape=(None,), dtype="i8", chunks=(256,))
        frames.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
        frames.create_dataset("box", shape=(0, 3), maxshape=(None, 3), dtype="f8", chunks=(256, 3))
        frames.create_dataset("positions", shape=(0, V, 2), maxshape=(None, V, 2), dtype="f8",
                              chunks=(1, V, 2))
        frames.create_dataset("halfedges", shape=(0, H, 5), maxshape=(None, H, 5), dtype="i4",
                              chunks=(1, H, 5), compression="lzf", shuffle=True)
        obs = f.create_group("observables")
        for entry in OBSERVABLES.values():
            _series(obs, entry.name, entry.shape, entry.dtype)
        t1 = f.create_group("t1")
        # repeated T1s (rhombile regime) make this log long and very compressible
        _series(t1, "step", (), "i8", compress=True)
        _series(t1, "time", (), "f8", compress=True)
        _series(t1, "cells", (4,), "i4", compress=True)
        _series(t1, "xy", (2,), "f8", compress=True)
        f.swmr_mode = True
        return cls(f, frame_every)

    @classmethod
    def resume(cls, path, steps: int | None = None) -> Resumed:
        """Reopen ``path`` for appending, to run up to ``steps`` total steps (stored in the
        parameters; default: the stored value).

        Returns a :class:`Resumed`: the state of the last frame, its step, the stored run
        parameters and the T1 log up to it.  Observables and flips recorded
        after that frame are dropped (the resumed run recomputes them identically).
        """
        f = _reopen_for_append(path)
        try:
            frames = f["frames"]
            if frames["step"].shape[0] == 0:
                raise TrajectoryError(
                    f"{str(path)!r} holds no frame yet (killed before the first record); "
                    "start a new run"
                )
            step = int(frames["step"][-1])
            params = json.loads(f.attrs["params"])
            recorded = int(f["observables/step"][-1]) if f["observables/step"].shape[0] else step
            if steps is not None:
                if steps < recorded:
                    raise TrajectoryError(
                        f"{str(path)!r} is already at step {recorded}; ask for --steps >= "
                        f"{recorded} to continue it"
                    )
                params["steps"] = int(steps)
                f.attrs["params"] = json.dumps(params)
            tissue = _stored_tissue(frames, -1, bool(f.attrs["periodic"]))
            _truncate(path, f["observables"], f["observables/step"][...] <= step)
            _truncate(path, f["t1"], f["t1/step"][...] < step)
            t1 = T1Records(*(f["t1"][name][...] for name in T1Records.FIELDS))
        except (KeyError, ValueError) as exc:
            f.close()
            raise TrajectoryError(f"{str(path)!r} is corrupt ({exc}); start a new run") from None
        except TrajectoryError:
            f.close()
            raise
        f.swmr_mode = True
        return Resumed(cls(f, int(params["frame_every"])), tissue, step, params, t1)

    # ------------------------------------------------------------------ writing
    def series(self, name: str) -> np.ndarray:
        """The stored values of the observable ``name`` (e.g. to continue a curve)."""
        return self._obs[name][...]

    def has_step(self, step: int) -> bool:
        """Whether observables of ``step`` are already stored."""
        steps = self._obs["step"]
        return steps.shape[0] > 0 and int(steps[-1]) >= step

    def record_t1(self, flips: T1Records) -> None:
        """Append a batch of flips."""
        if len(flips) == 0:
            return
        for name in T1Records.FIELDS:
            _append(self._t1[name], getattr(flips, name))

    def record(self, observables, flips: T1Records, tissue: Tissue) -> None:
        """Append the flips since the last record, the observables and, every
        ``frame_every`` steps, a frame of ``tissue``; flush."""
        self.record_t1(flips)
        for name, dataset in self._obs.items():
            _append(dataset, [observables[name]])
        step = observables["step"]
        if step % self.frame_every == 0:
            fr = self._frames
            _append(fr["step"], [step])
            _append(fr["time"], [observables["time"]])
            _append(fr["box"], [tissue.box.row])
            _append(fr["positions"], [tissue.positions])
            _append(fr["halfedges"], [tissue.halfedge_table()])
        self._f.flush()

    def close(self) -> None:
        if self._f.id.valid:
            self._f.flush()
            self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _reopen_for_append(path) -> h5py.File:
    """Open a trajectory for appending, also after its writer was killed.

    A writer killed in single-writer/multiple-reader mode leaves the file marked "open
    for writing", which HDF5 refuses to reopen for writing (its h5clear tool would clear
    the mark).  The file is still readable, so it is copied to a fresh file that then
    replaces it; this costs one copy of the file per resume.
    """
    path = Path(path)
    tmp = path.with_name(path.name + ".resume-tmp")
    src = _open(path, "r")
    try:
        with h5py.File(tmp, "w", libver="latest") as dst:
            dst.attrs.update(dict(src.attrs))
            for group in ("frames", "observables", "t1"):
                src.copy(src[group], dst, name=group)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise TrajectoryError(f"{str(path)!r} could not be copied for resuming ({exc})") from None
    finally:
        src.close()
    os.replace(tmp, path)
    return _open(path, "r+")


def _truncate(path, group, keep: np.ndarray) -> None:
    """Drop the rows of every series of ``group`` after the ``keep`` ones."""
    n = int(np.count_nonzero(keep))
    if not np.all(keep[:n]):
        raise TrajectoryError(f"{str(path)!r} is corrupt ({group.name} is not in step order); "
                              "start a new run")
    for ds in group.values():
        if isinstance(ds, h5py.Dataset) and ds.shape[0] > n:
            ds.resize(n, axis=0)


class Trajectory:
    """Read access to a trajectory file (use as a context manager or call :meth:`close`).

    Example
    -------
    >>> with vf.open_trajectory("run.h5") as traj:          # doctest: +SKIP
    ...     q = traj.observables["q"]; tissue = traj.frame(-1)
    """

    def __init__(self, path):
        self.path = str(path)
        self._f = _open(path, "r")
        try:
            self.params = json.loads(self._f.attrs["params"])
            self.model = VertexModel(**json.loads(self._f.attrs["model"]))
            self.preparation = json.loads(self._f.attrs["preparation"])
            self.protocol = json.loads(self._f.attrs.get("protocol", "{}"))
        except (KeyError, ValueError, TypeError) as exc:
            self._f.close()
            raise TrajectoryError(f"{self.path!r} has corrupt metadata ({exc})") from None
        self.seed = int(self._f.attrs["seed"])
        self.version = str(self._f.attrs["vertexflow_version"])
        self.periodic = bool(self._f.attrs["periodic"])

    @property
    def n_frames(self) -> int:
        return int(self._f["frames/step"].shape[0])

    @property
    def frame_steps(self) -> np.ndarray:
        return self._f["frames/step"][...]

    @property
    def frame_times(self) -> np.ndarray:
        return self._f["frames/time"][...]

    def frame(self, index: int = -1) -> Tissue:
        """The stored frame ``index`` (negative counts from the end) as a :class:`Tissue`."""
        n = self.n_frames
        if n == 0:
            raise TrajectoryError(f"{self.path!r} holds no frames yet")
        if not -n <= index < n:
            raise FrameIndexError(f"frame {index} out of range: the file has {n} frames; use "
                                  f"0..{n - 1} (or -1 for the last)")
        return _stored_tissue(self._f["frames"], index, self.periodic)

    def beta_at(self, step: int) -> float:
        """The activity beta recorded at ``step`` (it changes during an activity ramp)."""
        g = self._f["observables"]
        steps = g["step"][...]
        k = int(np.searchsorted(steps, step, side="right")) - 1
        return float(g["beta"][max(k, 0)]) if steps.size else self.model.beta

    def model_at(self, step: int) -> VertexModel:
        """The model at ``step``, with the beta recorded then (activity ramps)."""
        beta = self.beta_at(int(step))
        return self.model if beta == self.model.beta else replace(self.model, beta=beta)

    @property
    def observable_names(self) -> list[str]:
        """The observables stored in the file: those of the table first, in its order."""
        stored = list(self._f["observables"])
        return [n for n in OBSERVABLES if n in stored] + [n for n in stored if n not in OBSERVABLES]

    @property
    def observables(self) -> dict:
        """Every stored observable series as a numpy array, by name (``stress`` is
        (R, 2, 2))."""
        g = self._f["observables"]
        return {name: g[name][...] for name in self.observable_names}

    def last_observables(self) -> Observables:
        """The last recorded observables (ints, floats and lists)."""
        g = self._f["observables"]
        if g["step"].shape[0] == 0:
            raise TrajectoryError(f"{self.path!r} holds no recorded observables yet")
        out = {}
        for name in self.observable_names:
            value = g[name][-1]
            out[name] = (value.tolist() if value.ndim else
                         int(value) if value.dtype.kind == "i" else float(value))
        return Observables(out)

    @property
    def t1_log(self) -> T1Records:
        """Every T1 flip: ``step``, ``time``, ``cells`` (T, 4), ``xy`` (T, 2)."""
        g = self._f["t1"]
        return T1Records(*(g[name][...] for name in T1Records.FIELDS))

    def close(self) -> None:
        if self._f.id.valid:
            self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_trajectory(path) -> Trajectory:
    """Open a trajectory file for reading; a clear :class:`TrajectoryError` if it is not one."""
    return Trajectory(os.fspath(path))
