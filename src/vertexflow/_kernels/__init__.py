"""Every numba kernel of vertexflow, in one place, over flat arrays and scalars.

Kernels are module-level ``@kernel`` functions (``@inner_kernel`` for those only
kernels call, which have no Python entry point); the public functions of the
rooms above (``mesh``, ``physics``, ``analysis``, ``dynamics``) validate their input and
call them.  Box maths (:mod:`.box`) is here too, so that every kernel sees periodicity
through the same two functions.  In kernel signatures ``box`` is the float64 vector
:attr:`vertexflow.mesh.Box.vector` and ``params`` the vector
:attr:`vertexflow.physics.VertexModel.vector`; everything else is a flat array of the
tissue (:class:`vertexflow.mesh.Tissue`) or of its geometry.

Two rules keep the hot loops free of numba's reference counting (an atomic increment and
decrement per array argument, which cost more than the arithmetic of a T1 trial or a flip):
a helper that a hot loop calls or inlines indexes its arrays in straight-line code, never
inside a branch or a loop over alternatives (load first, then branch on the scalars), and
per-item work that takes many arrays is written as one call per item, not one call per
alternative.  ``_trial_loads`` in :mod:`.t1` and ``_refresh_flip`` show both.

Numba keys a cached kernel on its own source file only, so an edit to a kernel that
another file inlines or calls would leave stale compiled code behind.  At import, this
package therefore hashes the sources of all kernel files and, when the hash differs from
the one stored with the cache, deletes the cache files (``*.nbi``, ``*.nbc``) of this
package before any kernel is loaded: after an edit, everything recompiles once.
"""

from __future__ import annotations

import hashlib
import os
import types
from pathlib import Path

from numba import njit

_HERE = Path(__file__).resolve().parent
_STAMP = "kernels.sha256"


def _cache_dirs() -> list[Path]:
    """Where numba keeps the compiled kernels of this package: next to the sources, or
    under ``NUMBA_CACHE_DIR`` when that is set, in the folder numba names
    ``<folder>_<sha1 of the folder path>`` (``numba.core.caching``,
    ``_CacheLocator.get_suitable_cache_subpath``)."""
    dirs = [_HERE / "__pycache__"]
    root = os.environ.get("NUMBA_CACHE_DIR")
    if root:
        hashed = hashlib.sha1(str(_HERE).encode()).hexdigest()
        dirs.append(Path(root) / f"{_HERE.name}_{hashed}")
    return dirs


def source_hash() -> str:
    """SHA-256 over the names and contents of every kernel source file."""
    digest = hashlib.sha256()
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def invalidate_stale_cache() -> bool:
    """Delete the cached kernels if the kernel sources changed since they were compiled;
    return whether a cache folder was reset: it had no stamp (a new installation or cache
    folder) or a stale one, so that numba compiles every kernel anew.  A cache folder that
    cannot be written (a read-only installation) is left as it is: numba then keeps its
    cache elsewhere."""
    current = source_hash()
    reset = False
    for folder in _cache_dirs():
        stamp = folder / _STAMP
        try:
            if stamp.exists() and stamp.read_text() == current:
                continue
            for cached in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
                cached.unlink(missing_ok=True)
            reset = True
            folder.mkdir(parents=True, exist_ok=True)
            tmp = folder / f"{_STAMP}.{os.getpid()}"
            tmp.write_text(current)
            os.replace(tmp, stamp)  # atomic: parallel workers never see half a stamp
        except OSError:
            continue
    return reset


#: The decorator of every kernel with a Python entry point: cached, numpy's error model
#: (a division by zero gives inf or nan, no exception check per division), and releasing
#: the GIL, so that another thread can compile while a run steps.  One set of options
#: for all: numba compiles a library routine that kernels call (``np.empty``, ``np.zeros``
#: ...) once per set of options and argument types, so kernels with different options
#: each compile their own copy (about 0.1 s of a cold start each).
kernel = njit(cache=True, error_model="numpy", nogil=True)


def inner_kernel(function):
    """``njit(cache=True, error_model="numpy")`` without a CPython entry point, for the
    kernels that only other kernels call (the helpers of the geometry, force and T1
    kernels).  Not compiling the ~30 entry points saves about 1 s of a cold start (an
    entry point unboxes every argument; these kernels take up to 20 arrays).  Such a
    kernel cannot be called from Python: numba then jumps to a missing entry point and
    the interpreter dies, so call (and test) the kernels that call it."""
    return njit(cache=True, error_model="numpy", no_cpython_wrapper=True)(function)


def inline_twins(functions: dict) -> dict:
    """Twins of ``functions`` (name -> Python function) that numba inlines where they are
    called (``inline="always"``), by name.  Each twin sees the globals of its function's
    module with every name of ``functions`` bound to its twin, so that the twins call one
    another's twins.  For the loop bodies that LLVM leaves calls in (a vectorized loop, the
    body of a ``prange``), while the originals stay compiled helpers that LLVM inlines into
    the other kernels.  Not cached on their own (they exist only inlined), so their cache
    entries cannot mix with those of the originals, which share their names and lines."""
    spaces = {name: dict(function.__globals__) for name, function in functions.items()}
    twins = {}
    for name, function in functions.items():
        twin = types.FunctionType(function.__code__, spaces[name], name, function.__defaults__,
                                  function.__closure__)
        twins[name] = njit(inline="always", error_model="numpy")(twin)
    for space in spaces.values():
        space.update(twins)
    return twins


#: Whether this process found the kernel cache reset (:func:`invalidate_stale_cache`): the
#: first import after an installation or an edit of the kernels, whose first run compiles
#: every kernel it calls (:func:`vertexflow.dynamics.background.start_precompiling`).
CACHE_RESET = invalidate_stale_cache()
