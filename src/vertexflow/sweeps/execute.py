"""Running a sweep on Dask distributed: one task per point, each stored when it finishes.

By default a ``LocalCluster`` with one single-threaded worker process per core runs the
points; ``scheduler="tcp://host:port"`` runs them on an existing cluster (``dask
scheduler`` and ``dask worker`` on one machine, or dask-jobqueue on SLURM; README,
"Sweeps").  Workers and client must see the same sweep folder.

What is kept: a point's record is written as soon as its task returns
(:class:`~vertexflow.sweeps.store.PointStore`); a rerun of the same sweep skips the
points done and retries the failed ones; a task that raises stores its error message
and the sweep goes on; the scheduler reruns the task of a worker that dies mid-task
elsewhere, and the worker's nanny starts a new one.  Every point's seed is part of its
parameters, so the numbers do not depend on the number of workers, their order or a
resume.
"""

from __future__ import annotations

import logging
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from .._progress import progress_bar
from ..config import RunConfig
from ..errors import ParameterError, VertexflowError
from .point import run_point
from .spec import Measure, Sweep
from .store import DONE, FAILED, PointStore


#: How long to wait for a scheduler given by address.
CONNECT_TIMEOUT = "20s"


@dataclass
class SweepReport:
    """What a call of :func:`run_sweep` did: points ``done`` and ``failed`` in total (this
    call's and earlier ones), ``ran`` in this call, the Dataset's ``path`` and the wall
    time in ``seconds``."""

    done: int
    failed: int
    ran: int
    path: Path
    seconds: float


def warm_kernels() -> None:
    """Compile (or load from numba's disk cache) every kernel a point uses, with a tiny
    run and step shear, so that no task compiles them."""
    with tempfile.TemporaryDirectory() as folder:
        config = RunConfig(cells=12, steps=20, record_every=10, seed=0)
        run_point(config, Measure(shear_modulus=True, relax=0.1, shear_window=0.1),
                  os.path.join(folder, "warm.h5"))


def _client(scheduler: str | None, workers: int | None):
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT), None
        except (OSError, ValueError, TypeError) as exc:  # unreachable, or not an address
            raise ParameterError(
                f"cannot reach a Dask scheduler at {scheduler!r} ({type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else ''}); start one with `dask "
                "scheduler` and give the address it prints (tcp://HOST:PORT), or leave "
                "--scheduler out for a local cluster") from None
    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                           processes=True, dashboard_address=":0",
                           silence_logs=logging.CRITICAL)  # a failed point is in its record
    return Client(cluster), cluster


def _error(exc: BaseException) -> str:
    """A failed point's message: the error's class and text, e.g.
    ``ParameterError: frame_every = 30 must be a multiple of record_every = 20 ...``."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def run_sweep(sweep: Sweep, out, scheduler: str | None = None, workers: int | None = None,
              progress: bool = False) -> SweepReport:
    """Run every point of ``sweep`` not done yet in the folder ``out`` and write
    ``out/results.nc``; ``progress`` shows a bar of points done, failed and left."""
    start = time.perf_counter()
    store = PointStore(out, sweep).open()
    todo = store.todo()
    n_done = sweep.n_points - len(todo)
    n_failed = ran = 0
    bar = progress_bar(sweep.n_points, progress, initial=n_done, unit="point", desc="sweep")
    bar.set_postfix_str(f"failed 0, left {len(todo)}")

    def finished(point: dict, status: str, results=None, error: str = "") -> None:
        nonlocal n_done, n_failed, ran
        store.save(point, status, results, error)
        n_done += status == DONE
        n_failed += status == FAILED
        ran += 1
        bar.update(1)
        bar.set_postfix_str(f"failed {n_failed}, left {sweep.n_points - n_done - n_failed}")

    client = cluster = None
    try:
        tasks = []
        for point in todo:
            try:
                config = sweep.config(point)
            except VertexflowError as exc:  # an invalid combination: reported, not run
                finished(point, FAILED, error=_error(exc))
                continue
            tasks.append((point, config))
        if tasks:
            from distributed import as_completed

            client, cluster = _client(scheduler, workers)
            client.submit(warm_kernels, pure=False).result()
            futures = {client.submit(run_point, config, sweep.measure,
                                     store.trajectory(point), pure=False): point
                       for point, config in tasks}
            for future in as_completed(futures):
                try:
                    finished(futures[future], DONE, future.result())
                except Exception as exc:  # the task's own error, or KilledWorker
                    finished(futures[future], FAILED, error=_error(exc))
    finally:
        bar.close()
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        path = store.write_dataset()
    n_failed = sum((store.record(p) or {}).get("status") == FAILED for p in sweep.points())
    return SweepReport(n_done, n_failed, ran, path, time.perf_counter() - start)
