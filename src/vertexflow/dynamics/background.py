"""Kernels compiled on a thread of their own while a run goes on.

The one-thread time step has two kernels that make the same flips bit for bit:
:func:`vertexflow._kernels.integrate.advance`, which every run compiles (or loads from
numba's cache) when it starts, and :func:`~vertexflow._kernels.integrate.advance_vectorized`,
whose T1 trials are decided a chunk of candidates at a time in a vectorized loop: about
15 % faster in the rhombile and fluid regimes at 1000 cells, but seconds more to compile.
A :class:`~vertexflow.dynamics.Simulation` that would gain from it steps with the first
kernel and asks :func:`ready` for the second at its records: the first question starts
the compilation on a daemon thread, and once it is done the run switches kernels at the
next record.  The kernels release the GIL (``nogil``), so the compilation runs on another
core while the run steps; numba caches the result, so later runs switch at their first
record.  Nothing in the results depends on when the switch happens.

The first import after an installation, or after an edit of the kernels, finds numba's
cache reset (:data:`vertexflow._kernels.CACHE_RESET`), and its first run compiles every
kernel it calls, one after the other: numba compiles under one lock per process.
:func:`start_precompiling` therefore starts, on a machine of two cores or more, a second
Python process that compiles the kernels of the forces and of a record
(:func:`compile_record_kernels`) into the shared cache while this one compiles the time
step, which it needs first; by the run's first record they are there to load.  About 2 s
less of a cold start (docs/speed.md, "Start-up").  ``VERTEXFLOW_PRECOMPILE=0`` in the
environment turns that process off.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import numba

from .. import _kernels

#: One compilation per kernel and signature: (kernel, signature) -> its thread.
_JOBS: dict = {}
_LOCK = threading.Lock()


def _compile(kernel, signature) -> None:
    try:
        kernel.compile(signature)
    except Exception:  # noqa: BLE001 - the run keeps its first kernel; nothing is lost
        pass


def ready(kernel, args) -> bool:
    """Whether ``kernel`` is compiled for the arguments ``args``; if not, compile it on a
    daemon thread (started on the first call for this kernel and signature) and return
    False until that is done."""
    signature = tuple(numba.typeof(a) for a in args)
    if signature in kernel.overloads:
        return True
    with _LOCK:
        job = _JOBS.get((kernel, signature))
        if job is None:
            job = threading.Thread(target=_compile, args=(kernel, signature), daemon=True,
                                   name=f"vertexflow compiles {kernel.__name__}")
            _JOBS[(kernel, signature)] = job
            job.start()
    return not job.is_alive() and signature in kernel.overloads


def failed(kernel) -> bool:
    """Whether a compilation of ``kernel`` started by :func:`ready` has ended without
    compiling it (an error, which the run survives by keeping its first kernel)."""
    with _LOCK:
        jobs = [(signature, job) for (k, signature), job in _JOBS.items() if k is kernel]
    return any(not job.is_alive() and signature not in kernel.overloads
               for signature, job in jobs)


#: The environment variable that turns the precompiling process off (``0``); that process
#: itself runs with it set to ``0``, so that its own import starts none.
PRECOMPILE_VARIABLE = "VERTEXFLOW_PRECOMPILE"

#: The precompiling process this one started (:func:`start_precompiling`), or None.
_PRECOMPILER: subprocess.Popen | None = None


def compile_record_kernels() -> None:
    """Compile (or load from numba's cache) the kernels of the geometry, the forces and
    every recorded observable, by computing them on a small tissue with the default model
    as a run does: so they have exactly the types a run's calls give them.  The forces
    come first, since the time step of the other process calls them too."""
    from ..physics import VertexModel
    from ..tissues import hexagonal
    from .simulation import Simulation

    tissue = hexagonal(16, seed=1)
    model = VertexModel()
    model.forces(tissue)
    Simulation(tissue, model).measure()


def start_precompiling() -> subprocess.Popen | None:
    """Start a process that runs :func:`compile_record_kernels`, if this process found the
    kernel cache reset, numba compiles (no ``NUMBA_DISABLE_JIT``), at least two cores are
    there to use and ``VERTEXFLOW_PRECOMPILE`` is not ``0``; return it (None if not
    started).  Once per process; silent (its output goes nowhere): if it fails, the run
    compiles those kernels itself, as it would without it."""
    global _PRECOMPILER
    if (_PRECOMPILER is not None or not _kernels.CACHE_RESET or numba.config.DISABLE_JIT
            or os.environ.get(PRECOMPILE_VARIABLE) == "0"
            or numba.config.NUMBA_DEFAULT_NUM_THREADS < 2  # the cores this process may use
            or not sys.executable):
        return None
    # the folder this package was imported from first on the path: the same package,
    # wherever it lies (an installation, a source tree, a copy under another name)
    here = str(Path(__file__).resolve().parents[2])
    path = os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH")) if p)
    try:
        _PRECOMPILER = subprocess.Popen(
            [sys.executable, "-c", f"import {__name__} as b; b.compile_record_kernels()"],
            env={**os.environ, PRECOMPILE_VARIABLE: "0", "PYTHONPATH": path},
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:  # no process to be had (limits of the system): compile here, as before
        return None
    return _PRECOMPILER


def wait(timeout: float | None = None) -> None:
    """Wait for every compilation started here (at most ``timeout`` seconds each), the
    precompiling process included."""
    with _LOCK:
        jobs = list(_JOBS.values())
    for job in jobs:
        job.join(timeout)
    if _PRECOMPILER is not None:
        try:
            _PRECOMPILER.wait(timeout)
        except subprocess.TimeoutExpired:
            pass
