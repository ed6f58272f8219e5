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
"""

from __future__ import annotations

import threading

import numba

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


def wait(timeout: float | None = None) -> None:
    """Wait for every compilation started here (at most ``timeout`` seconds each)."""
    with _LOCK:
        jobs = list(_JOBS.values())
    for job in jobs:
        job.join(timeout)
