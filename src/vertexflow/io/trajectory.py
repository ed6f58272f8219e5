"""Trajectory files (HDF5 through h5py): schema, incremental writer, reader.

Schema ``vertexflow-trajectory`` version 2 (all datasets chunked and resizable along
their first axis; lengths in sqrt(A0), time in gamma/(K_A A0), stress in K_A A0; a
tissue segmented from images has its lengths in the image's units)::

    /                      attrs: format, schema_version, vertexflow_version, created,
                                  seed, params (JSON: every run parameter),
                                  model (JSON), preparation (JSON), periodic,
                                  protocol (JSON: e.g. a shear ramp; {} for a plain run)
    /frames/step           (F,)        int64   step of each stored frame
    /frames/time           (F,)        float64
    /frames/box            (F, 3)      float64 Lx, Ly, Lees-Edwards strain
    /frames/counts         (F, 3)      int64   n_verts, n_half_edges, n_cells of each frame
    /frames/positions      (F, V, 2)   float64 vertex positions (rows past n_verts: NaN)
    /frames/halfedges      (F, H, 5)   int32   src, tgt, cell (-1: none), next, twin
                                               (rows past n_half_edges: -1)
    /frames/cell_ids       (F, C)      int32   track id of every cell (a simulation's cells
                                               keep their index: 0..n_cells-1; past n_cells: -1)
    /observables/<name>    (R, ...)    one series per entry of the observables table
                                       (vertexflow.analysis.OBSERVABLES: its dtype and
                                       shape; e.g. /observables/stress is (R, 2, 2))
    /t1/step, /t1/time     (T,)        every flip: step and time
    /t1/cells              (T, 4)      int32 C1, C2 (lose the edge), C3, C4 (gain it)
    /t1/xy                 (T, 2)      edge midpoint after the flip

V, H and C grow (the datasets are resizable along their second axis too) to the largest
frame: a simulation's frames all have the same size and are not padded, while the frames
of a segmented movie (:mod:`vertexflow.tissues.tracking`) differ in size.  Version 1
(without ``counts`` and ``cell_ids``, fixed V and H) is still read, with cell ids
0..n_cells-1, and a resumed version-1 run is upgraded in place to version 2.

Observables (and the T1 flips since the previous record) are recorded every
``record_every`` steps, frames every ``frame_every`` steps, and the last record of a run
is also stored as a frame (the final state, or the last good state of a run that blew
up).  Records are buffered and written every :data:`FLUSH_SECONDS`.  Every dataset
carries a fletcher32 checksum, so damaged bytes are reported by dataset name instead of
being read.  The file is written in HDF5's single-writer/multiple-reader mode, so a
killed run leaves a readable file, and :mod:`vertexflow.io.files` keeps other writers
out, checks the output first and leaves no stub.  :meth:`TrajectoryWriter.resume`
continues from the last frame, in place, dropping the observables and flips recorded
after it: the dynamics is deterministic, so the resumed run recomputes them exactly.
"""

from __future__ import annotations

import datetime
import errno
import json
import os
import time
from dataclasses import dataclass, replace

import h5py
import numpy as np

from .._version import __version__
from ..analysis import OBSERVABLES, Observables
from ..dynamics import Writer
from ..errors import (FrameIndexError, Interrupted, ParameterError, TrajectoryError,
                      VertexflowError)
from ..mesh import Box, Tissue
from ..physics import T1Records, VertexModel
from ..validation import require_integer
from .files import (FORMAT, StagedFile, WriteLock, check_output, check_writable, open_hdf5,
                    reason, reopen_in_place)

SCHEMA_VERSION = 2
#: Schema versions this vertexflow reads (version 1: fixed-size frames, no cell ids).
READABLE_VERSIONS = (1, 2)

#: Records are buffered in memory and written (and the file flushed) at least this often,
#: in seconds, and when a run ends: a killed run loses at most this much, which its
#: resume recomputes identically.  The first record is written at once.
FLUSH_SECONDS = 2.0
#: ... or when this many records are buffered.
MAX_BUFFERED_RECORDS = 1000


#: The frame datasets whose rows are padded to the largest frame, and their fill values.
PADDED = {"positions": np.nan, "halfedges": -1, "cell_ids": -1}


def _frame_counts(frames, index) -> np.ndarray:
    """``(n_verts, n_half_edges, n_cells)`` of a stored frame (version 1: from the shapes)."""
    if "counts" in frames:
        return np.asarray(frames["counts"][index], dtype=np.int64)
    he = frames["halfedges"][index]
    return np.array([frames["positions"].shape[1], he.shape[0], int(he[:, 2].max()) + 1])


def _stored_frame(frames, index: int) -> tuple:
    """The fields of :data:`FRAME_FIELDS` of a stored frame, unpadded."""
    nv, nh, nc = _frame_counts(frames, index)
    ids = (frames["cell_ids"][index][:nc] if "cell_ids" in frames
           else np.arange(nc, dtype=np.int32))
    return (frames["step"][index], frames["time"][index], frames["box"][index],
            frames["positions"][index][:nv], frames["halfedges"][index][:nh],
            np.array([nv, nh, nc]), ids)


def _stored_tissue(frames, index: int, periodic: bool) -> Tissue:
    _, _, box, positions, halfedges, _, _ = _stored_frame(frames, index)
    return Tissue.from_halfedge_table(positions, halfedges, Box.from_row(box, periodic))


def _checked(f: h5py.File, path) -> h5py.File:
    """``f`` if it is a vertexflow trajectory of this schema (else closed, and an error)."""
    problem = None
    if f.attrs.get("format") != FORMAT:
        problem = (f"{str(path)!r} is an HDF5 file but not a vertexflow trajectory "
                   f"(no format = {FORMAT!r} attribute)")
    elif int(f.attrs.get("schema_version", -1)) not in READABLE_VERSIONS:
        problem = (f"{str(path)!r} has schema version {int(f.attrs.get('schema_version', -1))}; "
                   f"this vertexflow reads versions "
                   f"{', '.join(map(str, READABLE_VERSIONS))}: use the vertexflow version "
                   "that wrote it")
    else:
        missing = [g for g in ("frames", "observables", "t1") if g not in f]
        if missing:
            problem = f"{str(path)!r} lacks the group /{missing[0]}: the file is damaged"
    if problem:
        f.close()
        raise TrajectoryError(problem)
    return f


def damaged(path, name: str, exc: Exception) -> TrajectoryError:
    """The error for a dataset whose stored bytes fail their checksum (or cannot be read)."""
    return TrajectoryError(
        f"{str(path)!r}: the dataset {name} is damaged ({reason(exc) if isinstance(exc, OSError) else exc}); "
        "its values cannot be trusted: restore a copy of the file or rerun the simulation"
    )


def verify(f: h5py.File, path) -> None:
    """Read every dataset of ``f`` once, so that its checksums (fletcher32) are checked;
    a :class:`TrajectoryError` names the first damaged dataset."""
    names = []
    f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    for name in names:
        ds = f[name]
        try:
            if ds.ndim == 0:
                ds[()]
                continue
            rows = max(1, (16 << 20) // max(1, ds.dtype.itemsize * int(np.prod(ds.shape[1:]))))
            for start in range(0, ds.shape[0], rows):  # 16 MB at a time
                ds[start:start + rows]
        except (OSError, RuntimeError, KeyError) as exc:
            raise damaged(path, "/" + name, exc) from None


def _series(group, name, shape, dtype, rows: int | None = None, compress: bool = False,
            fill=None):
    """A resizable series of rows of ``shape``, chunked, with fletcher32 checksums;
    with a ``fill`` value, rows are padded with it and may grow along their first axis."""
    if rows is None:
        rows = max(1, CHUNK_VALUES // max(1, int(np.prod(shape, dtype=int))))
    extra = {"compression": "lzf", "shuffle": True} if compress else {}
    maxshape = (None, *shape)
    if fill is not None:
        extra["fillvalue"] = fill
        maxshape = (None, None, *shape[1:])
    return group.create_dataset(name, shape=(0, *shape), maxshape=maxshape, dtype=dtype,
                                chunks=(rows, *(max(1, n) for n in shape)), fletcher32=True,
                                **extra)


def _padded(rows: list, width: int, fill) -> np.ndarray:
    """Rows of different lengths as one array of ``width`` (at least) padded with ``fill``."""
    width = max([width] + [len(r) for r in rows])
    first = np.asarray(rows[0])
    out = np.full((len(rows), width, *first.shape[1:]), fill, dtype=first.dtype)
    for k, r in enumerate(rows):
        out[k, :len(r)] = r
    return out


def _append(dataset, rows) -> None:
    rows = np.asarray(rows)
    if rows.shape[0] == 0:
        return
    n = dataset.shape[0]
    dataset.resize(n + rows.shape[0], axis=0)
    if rows.ndim > 1 and rows.shape[1] > dataset.shape[1]:  # a larger frame: pad the others
        dataset.resize(rows.shape[1], axis=1)
    if rows.ndim > 1:
        dataset[n:, :rows.shape[1]] = rows
    else:
        dataset[n:] = rows


#: Values per chunk of a series (a small file allocates one chunk of each series).
CHUNK_VALUES = 512
#: Free space kept beyond what a flush writes, for HDF5's own metadata (bytes).
SPACE_MARGIN = 256 * 1024


def _new_bytes(dataset, rows: np.ndarray) -> int:
    """The bytes that appending ``rows`` to ``dataset`` allocates at most (its new
    chunks, uncompressed; padded rows wider than a chunk take several)."""
    n_rows = len(rows)
    if n_rows == 0:
        return 0
    per = dataset.chunks[0]
    n = dataset.shape[0]
    chunks = -(-(n + n_rows) // per) - -(-n // per)
    if dataset.ndim > 1 and dataset.chunks[1]:
        width = max(dataset.shape[1], np.shape(rows)[1])
        chunks *= -(-width // dataset.chunks[1])
    return chunks * per * int(np.prod(dataset.chunks[1:], dtype=np.int64)) * dataset.dtype.itemsize


def _free_bytes(path) -> int:
    st = os.statvfs(os.path.dirname(os.path.realpath(path)) or ".")
    return st.f_bavail * st.f_frsize


def _keep_rows(path, group, keep: np.ndarray) -> None:
    """Drop the rows of every series of ``group`` after the ``keep`` ones."""
    n = int(np.count_nonzero(keep))
    if not np.all(keep[:n]):
        raise TrajectoryError(f"{str(path)!r} is damaged ({group.name} is not in step order); "
                              "start a new run")
    for ds in group.values():
        if isinstance(ds, h5py.Dataset) and ds.shape[0] > n:
            ds.resize(n, axis=0)


@dataclass
class Resumed:
    """What :meth:`TrajectoryWriter.resume` reopens: the writer, the tissue of the last
    frame and its step, the stored run parameters (the seed among them), the T1 flips
    up to that frame and the stored protocol."""

    writer: "TrajectoryWriter"
    tissue: Tissue
    step: int
    params: dict
    t1: T1Records
    protocol: dict


FRAME_FIELDS = ("step", "time", "box", "positions", "halfedges", "counts", "cell_ids")


class TrajectoryWriter(Writer):
    """Writes a run incrementally; pass it to :meth:`Simulation.run` in ``writers``.

    Create with :meth:`create` (new file) or :meth:`resume` (continue a file); close it
    (or use it as a context manager).  Frames are stored at the record steps that are
    multiples of ``frame_every``, so ``frame_every`` must be a multiple of the
    simulation's ``record_every`` (checked when a run starts).  When the writer closes,
    the last record is also stored as a frame (an *end frame*) if it is not one already:
    the file always ends with the final state of its run, or the last good state of a
    run that blew up.  Resuming drops that end frame again (the continued run stores its
    own), so that a resumed run is identical to an uninterrupted one.

    While it is open the writer holds the file's :class:`~vertexflow.io.files.WriteLock`;
    records are buffered and written every :data:`FLUSH_SECONDS`.  A failed write (a full
    disk) closes the file and raises a :class:`TrajectoryError` that says what is kept.
    """

    def __init__(self, file: h5py.File, frame_every: int, path, lock: WriteLock,
                 staged: StagedFile | None = None, kind: str | None = None):
        self._f = file
        self._closed = False
        self.frame_every = int(frame_every)
        self.path = str(path)
        self.kind = kind
        self._lock = lock
        self._staged = staged
        # dataset handles, looked up once (a lookup costs more than a small append)
        self._obs = {name: file["observables"][name] for name in OBSERVABLES
                     if name in file["observables"]}
        self._t1 = {name: file["t1"][name] for name in T1Records.FIELDS}
        self._frames = {name: file["frames"][name] for name in FRAME_FIELDS}
        steps = self._obs["step"]
        self._stored_step = int(steps[-1]) if steps.shape[0] else -1  # written to the file
        self._last_step = self._stored_step                          # received
        self._buffer: list = []        # (observables, flips) per record
        self._t1_buffer: list = []     # flips without a record
        self._frame_buffer: list = []  # (step, time, box row, positions, halfedges)
        self._end_frame = None         # the last record's state, if it is not a frame
        self._flushed_at = time.monotonic()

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
               overwrite: bool = False, protocol: dict | None = None,
               inputs=(), observables=None) -> "TrajectoryWriter":
        """A new trajectory file at ``path`` (checked by
        :func:`~vertexflow.io.files.check_output` with ``overwrite`` and ``inputs``).

        The file appears at ``path`` with its first frame; until then (and if the run
        fails before it) an existing file there is untouched.  ``protocol`` describes a
        protocol beyond plain dynamics (e.g. a shear ramp), stored as JSON so that it can
        be resumed.  ``observables`` names the entries of the observables table to store
        (default all; a segmented movie has no model stress or energy), and each record
        must hold those."""
        frame_every = require_integer("frame_every", frame_every, 1)
        observables = list(OBSERVABLES) if observables is None else list(observables)
        for name in observables:
            if name not in OBSERVABLES:
                raise ParameterError(f"no observable named {name!r}; registered: "
                                     f"{', '.join(OBSERVABLES)}")
        protocol = protocol or {}
        real = check_output(path, overwrite, inputs)
        lock = WriteLock(real).acquire()
        staged = StagedFile(real)
        try:
            f = h5py.File(staged.tmp, "w", libver="latest")
        except OSError as exc:
            lock.release()
            raise TrajectoryError(f"cannot create {str(path)!r} ({reason(exc)})") from None
        try:
            f.attrs.update({
                "format": FORMAT, "schema_version": SCHEMA_VERSION,
                "vertexflow_version": __version__,
                "created": datetime.datetime.now(datetime.timezone.utc).isoformat(),
                "seed": int(seed), "params": json.dumps(params),
                "model": json.dumps(model.to_dict()),
                "preparation": json.dumps(preparation or {}),
                "periodic": bool(tissue.box.periodic), "protocol": json.dumps(protocol),
            })
            frames = f.create_group("frames")
            _frame_series(frames, tissue)
            obs = f.create_group("observables")
            for name in observables:
                _series(obs, name, OBSERVABLES[name].shape, OBSERVABLES[name].dtype)
            t1 = f.create_group("t1")
            # repeated T1s (rhombile regime) make this log long and very compressible
            _series(t1, "step", (), "i8", compress=True)
            _series(t1, "time", (), "f8", compress=True)
            _series(t1, "cells", (4,), "i4", compress=True)
            _series(t1, "xy", (2,), "f8", compress=True)
            f.swmr_mode = True
        except OSError as exc:
            _close_quietly(f)
            staged.discard()
            lock.release()
            raise TrajectoryError(f"cannot write {str(path)!r} ({reason(exc)}); nothing was "
                                  "kept") from None
        return cls(f, frame_every, path, lock, staged, protocol.get("kind"))

    @staticmethod
    def _upgrade(f: h5py.File) -> None:
        """Make a version-1 file (fixed-size frames) a version-2 one in place: the frame
        counts and the cell ids (0..n_cells-1) of its frames are added."""
        frames = f["frames"]
        n = frames["step"].shape[0]
        counts = np.array([_frame_counts(frames, i) for i in range(n)]).reshape(n, 3)
        n_cells = int(counts[:, 2].max()) if n else 0
        _append(_series(frames, "counts", (3,), "i8", rows=256), counts)
        ids = _series(frames, "cell_ids", (n_cells,), "i4", rows=1, compress=True, fill=-1)
        _append(ids, np.tile(np.arange(n_cells, dtype=np.int32), (n, 1)))
        f.attrs["schema_version"] = SCHEMA_VERSION

    @classmethod
    def resume(cls, path, steps: int | None = None, check=None) -> Resumed:
        """Reopen ``path`` for appending, in place, to run up to ``steps`` total steps
        (stored in the parameters; default: the stored value).

        Every dataset's checksum is checked first.  Returns a :class:`Resumed`: the state
        of the last frame, its step, the stored run parameters and the T1 log up to it.
        Observables and flips recorded after that frame are dropped (the resumed run
        recomputes them identically), and so is an end frame.  ``check(params, protocol)``
        may refuse the stored run (by raising) before anything in the file changes.
        """
        real = check_writable(path)
        lock = WriteLock(real).acquire()
        try:
            f = _checked(reopen_in_place(real), path)
        except BaseException:
            lock.release()
            raise
        try:
            verify(f, path)
            if check is not None:
                check(json.loads(f.attrs["params"]), json.loads(f.attrs.get("protocol", "{}")))
            if int(f.attrs["schema_version"]) < SCHEMA_VERSION:
                cls._upgrade(f)
            missing = [name for name in OBSERVABLES if name not in f["observables"]]
            if missing:
                raise TrajectoryError(
                    f"{str(path)!r} has no series for the observable(s) {', '.join(missing)}, "
                    "registered after it was written; continue it with the observables it was "
                    "written with (unregister those)"
                )
            frames = f["frames"]
            if frames["step"].shape[0] == 0:
                raise TrajectoryError(
                    f"{str(path)!r} holds no frame (its run stopped before the first one); "
                    "start a new run with --overwrite"
                )
            step = int(frames["step"][-1])
            params = json.loads(f.attrs["params"])
            protocol = json.loads(f.attrs.get("protocol", "{}"))
            frame_every, record_every = int(params["frame_every"]), int(params["record_every"])
            obs_steps = f["observables/step"][...]
            recorded = int(obs_steps[-1]) if obs_steps.size else step
            if steps is not None:
                if steps < recorded:
                    raise TrajectoryError(
                        f"{str(path)!r} is already at step {recorded}; ask for --steps >= "
                        f"{recorded} to continue it"
                    )
                params["steps"] = int(steps)
                f.attrs["params"] = json.dumps(params)
            tissue = _stored_tissue(frames, -1, bool(f.attrs["periodic"]))
            end_frame = None
            if step % frame_every:  # an end frame: stored again if the run adds no record
                end_frame = _stored_frame(frames, -1)
                n = frames["step"].shape[0]
                _keep_rows(path, frames, np.arange(n) < n - 1)
            on_grid = step % record_every == 0
            _keep_rows(path, f["observables"], (obs_steps < step) | ((obs_steps == step) & on_grid))
            _keep_rows(path, f["t1"], f["t1/step"][...] < step)
            t1 = T1Records(*(f["t1"][name][...] for name in T1Records.FIELDS))
        except VertexflowError:
            _close_quietly(f)
            lock.release()
            raise
        except (KeyError, ValueError, TypeError) as exc:
            _close_quietly(f)
            lock.release()
            raise TrajectoryError(f"{str(path)!r} is damaged ({exc}); start a new run") from None
        except BaseException:
            _close_quietly(f)
            lock.release()
            raise
        f.swmr_mode = True
        writer = cls(f, frame_every, path, lock, kind=protocol.get("kind"))
        writer._end_frame = end_frame
        return Resumed(writer, tissue, step, params, t1, protocol)

    # ------------------------------------------------------------------ writing
    def series(self, name: str) -> np.ndarray:
        """The stored values of the observable ``name`` (e.g. to continue a curve)."""
        self.flush()
        return self._obs[name][...]

    def has_step(self, step: int) -> bool:
        """Whether observables of ``step`` are already stored."""
        return self._last_step >= step

    @property
    def stored_step(self) -> int:
        """The last step whose record is written to the file (-1: none)."""
        return self._stored_step

    def record_t1(self, flips: T1Records) -> None:
        """Store a batch of flips that comes without a record."""
        if len(flips):
            self._t1_buffer.append(flips)

    def record(self, observables, flips: T1Records, tissue: Tissue, cell_ids=None) -> None:
        """Store the flips since the last record, the observables and, every
        ``frame_every`` steps, a frame of ``tissue`` with the track id of every cell
        (``cell_ids``, default 0..n_cells-1: a simulation's cells keep their index)."""
        step = int(observables["step"])
        if cell_ids is None:
            cell_ids = np.arange(tissue.n_cells, dtype=np.int32)
        cell_ids = np.asarray(cell_ids)
        if cell_ids.shape != (tissue.n_cells,) or cell_ids.dtype.kind not in "iu":
            raise ParameterError(f"cell_ids.shape = {cell_ids.shape} of dtype {cell_ids.dtype}; "
                                 f"expected ({tissue.n_cells},) integers, one id per cell")
        counts = np.array([tissue.n_verts, tissue.n_half_edges, tissue.n_cells])
        state = (step, observables["time"], tissue.box.row, tissue.positions.copy(),
                 tissue.halfedge_table(), counts, cell_ids.astype(np.int32))
        if step % self.frame_every == 0:
            self._frame_buffer.append(state)
            self._end_frame = None
        else:
            self._end_frame = state
        self._buffer.append((observables, T1Records.join([*self._t1_buffer, flips])))
        self._t1_buffer = []
        self._last_step = step
        if (self._staged is not None and not self._staged.promoted
                or len(self._buffer) >= MAX_BUFFERED_RECORDS
                or time.monotonic() - self._flushed_at >= FLUSH_SECONDS):
            self.flush()

    def flush(self) -> None:
        """Write every buffered record, flip and frame, and flush the file.

        Free space is checked first, since after a failed write HDF5 can leave the file
        unreadable and crash the process: if not all fits, the records that fit are
        written and a :class:`TrajectoryError` says what is kept."""
        if self._closed:
            return
        n = len(self._buffer)
        if not self._fits(n):
            lo, hi = 0, n  # the longest prefix of records that fits
            while lo < hi:
                mid = (lo + hi + 1) // 2
                lo, hi = (mid, hi) if self._fits(mid) else (lo, mid - 1)
            if lo:
                self._write(lo)
            self._fail(OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)))
        self._write(n)

    def _rows(self, k: int) -> list:
        """(dataset, rows) to append for the first ``k`` buffered records, their flips
        and frames (all of the buffer, flips without a record included, if ``k`` is all)."""
        records = self._buffer[:k]
        everything = k == len(self._buffer)
        last = records[-1][0]["step"] if records else -1
        frames = [fr for fr in self._frame_buffer if everything or fr[0] <= last]
        flips = T1Records.join([fl for _, fl in records] + (self._t1_buffer if everything else []))
        rows = [(self._t1[name], getattr(flips, name)) for name in T1Records.FIELDS]
        if records:
            rows += [(ds, np.asarray([obs[name] for obs, _ in records]))
                     for name, ds in self._obs.items()]
        if frames:
            for j, name in enumerate(FRAME_FIELDS):
                ds, values = self._frames[name], [fr[j] for fr in frames]
                rows.append((ds, _padded(values, ds.shape[1], PADDED[name]) if name in PADDED
                             else np.asarray(values)))
        return rows

    def _fits(self, k: int) -> bool:
        need = sum(_new_bytes(ds, r) for ds, r in self._rows(k)) + SPACE_MARGIN
        try:
            return _free_bytes(self._f.filename) >= need
        except OSError:
            return True

    def _write(self, k: int) -> None:
        try:
            for ds, r in self._rows(k):
                _append(ds, r)
            self._f.flush()
        except OSError as exc:
            self._fail(exc)
        if k:
            self._stored_step = int(self._buffer[k - 1][0]["step"])
        if k == len(self._buffer):
            self._buffer, self._t1_buffer, self._frame_buffer = [], [], []
        else:
            self._buffer = self._buffer[k:]
            self._frame_buffer = [fr for fr in self._frame_buffer if fr[0] > self._stored_step]
        self._flushed_at = time.monotonic()
        if self._staged is not None and not self._staged.promoted and self._frames["step"].shape[0]:
            self._staged.promote()

    def _fail(self, exc: OSError):
        kept = self._staged is None or self._staged.promoted
        self._abandon()
        what = (f"it keeps every step up to {self._stored_step}; free space, then continue it "
                "(--resume)" if kept else "nothing was kept")
        raise TrajectoryError(f"writing {self.path!r} failed ({reason(exc)}); {what}") from None

    def _abandon(self) -> None:
        self._closed = True  # the file is never touched again (after a failed write,
        _close_quietly(self._f)  # HDF5 may crash on it)
        if self._staged is not None:
            self._staged.discard()
        self._lock.release()

    def close(self) -> None:
        """Store the end frame, write what is buffered, close the file, release the lock."""
        if self._closed:
            return
        if self._end_frame is not None:
            self._frame_buffer.append(self._end_frame)
            self._end_frame = None
        self.flush()
        self._abandon()

    @property
    def written(self) -> str | None:
        """The path of the file if it exists there (it appears with its first frame)."""
        return self.path if self._staged is None or self._staged.promoted else None

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        self.close()
        if exc_type is KeyboardInterrupt:
            raise Interrupted(self.written, self._stored_step, self.kind) from None


def _frame_series(frames, tissue: Tissue) -> None:
    """The frame datasets, sized for ``tissue`` (larger frames widen them)."""
    V, H, C = tissue.n_verts, tissue.n_half_edges, tissue.n_cells
    _series(frames, "step", (), "i8", rows=256)
    _series(frames, "time", (), "f8", rows=256)
    _series(frames, "box", (3,), "f8", rows=256)
    _series(frames, "counts", (3,), "i8", rows=256)
    _series(frames, "positions", (V, 2), "f8", rows=1, fill=PADDED["positions"])
    _series(frames, "halfedges", (H, 5), "i4", rows=1, compress=True, fill=PADDED["halfedges"])
    _series(frames, "cell_ids", (C,), "i4", rows=1, compress=True, fill=PADDED["cell_ids"])


def _close_quietly(f: h5py.File) -> None:
    try:
        if f.id.valid:
            f.close()
    except Exception:  # a file whose last write failed may not close cleanly
        pass


class Trajectory:
    """Read access to a trajectory file (use as a context manager or call :meth:`close`).

    Every read checks the checksums of what it reads; a damaged dataset raises a
    :class:`TrajectoryError` that names it (:meth:`verify` checks the whole file).

    Example
    -------
    >>> with vf.open_trajectory("run.h5") as traj:          # doctest: +SKIP
    ...     q = traj.observables["q"]; tissue = traj.frame(-1)
    """

    def __init__(self, path):
        self.path = str(path)
        self._f = _checked(open_hdf5(path), path)
        try:
            attrs = self._f.attrs
            self.params = json.loads(attrs["params"])
            self.model = VertexModel(**json.loads(attrs["model"]))
            self.preparation = json.loads(attrs["preparation"])
            self.protocol = json.loads(attrs.get("protocol", "{}"))
            self.seed = int(attrs["seed"])
            self.version = str(attrs["vertexflow_version"])
            self.periodic = bool(attrs["periodic"])
        except (KeyError, ValueError, TypeError, OSError) as exc:
            self._f.close()
            raise TrajectoryError(f"{self.path!r} has damaged metadata ({exc}); restore a "
                                  "copy or rerun the simulation") from None

    def _read(self, name: str, index=()):
        """``self._f[name][index]``, a damaged dataset reported by name."""
        try:
            return self._f[name][index]
        except (OSError, RuntimeError, KeyError) as exc:
            raise damaged(self.path, "/" + name, exc) from None

    def verify(self) -> "Trajectory":
        """Check the checksum of every stored dataset; returns itself."""
        verify(self._f, self.path)
        return self

    @property
    def n_frames(self) -> int:
        return int(self._f["frames/step"].shape[0])

    @property
    def frame_steps(self) -> np.ndarray:
        return self._read("frames/step")

    @property
    def frame_times(self) -> np.ndarray:
        return self._read("frames/time")

    def frame(self, index: int = -1) -> Tissue:
        """The stored frame ``index`` (negative counts from the end) as a :class:`Tissue`."""
        self._check_index(index)
        nv, nh, _ = self._counts(index)
        box = Box.from_row(self._read("frames/box", index), self.periodic)
        return Tissue.from_halfedge_table(self._read("frames/positions", index)[:nv],
                                          self._read("frames/halfedges", index)[:nh], box)

    def _check_index(self, index: int) -> None:
        n = self.n_frames
        if n == 0:
            raise TrajectoryError(f"{self.path!r} holds no frames yet")
        if not -n <= index < n:
            raise FrameIndexError(f"frame {index} out of range: the file has {n} frames; use "
                                  f"0..{n - 1} (or -1 for the last)")

    def _counts(self, index: int) -> np.ndarray:
        try:
            return _frame_counts(self._f["frames"], index)
        except (OSError, RuntimeError, KeyError) as exc:
            raise damaged(self.path, "/frames/counts", exc) from None

    def cell_ids(self, index: int = -1) -> np.ndarray:
        """The track id of every cell of frame ``index`` (n_cells,) int64: the same id is
        the same cell in every frame.  A simulation's cells keep their index
        (``arange(n_cells)``); a segmented movie's ids come from its tracking
        (:func:`vertexflow.tissues.tracking.track_cells`)."""
        self._check_index(index)
        n_cells = int(self._counts(index)[2])
        if "cell_ids" not in self._f["frames"]:  # schema version 1
            return np.arange(n_cells, dtype=np.int64)
        return self._read("frames/cell_ids", index)[:n_cells].astype(np.int64)

    def beta_at(self, step: int) -> float:
        """The activity beta recorded at ``step`` (it changes during an activity ramp); the
        model's if none is recorded."""
        steps = self._read("observables/step")
        if steps.size == 0 or "beta" not in self._f["observables"]:
            return self.model.beta
        k = int(np.searchsorted(steps, step, side="right")) - 1
        return float(self._read("observables/beta", max(k, 0)))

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
        return {name: self._read("observables/" + name) for name in self.observable_names}

    @property
    def n_records(self) -> int:
        return int(self._f["observables/step"].shape[0])

    def last_observables(self) -> Observables:
        """The last recorded observables (ints, floats and lists)."""
        if self.n_records == 0:
            raise TrajectoryError(f"{self.path!r} holds no recorded observables yet")
        out = {}
        for name in self.observable_names:
            value = self._read("observables/" + name, -1)
            out[name] = (value.tolist() if value.ndim else
                         int(value) if value.dtype.kind == "i" else float(value))
        return Observables(out)

    @property
    def t1_log(self) -> T1Records:
        """Every T1 flip: ``step``, ``time``, ``cells`` (T, 4), ``xy`` (T, 2)."""
        return T1Records(*(self._read("t1/" + name) for name in T1Records.FIELDS))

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
