"""The one-thread time step of this checkout against another git revision, in one process.

Timings from separate processes on a shared host vary by 15-20 % at 10^5 cells (memory
bandwidth) and by several per cent at 1000, which hides the changes that speed work is
made of.  This script extracts the other revision's package from git as a second package,
``vertexflow_other`` (its absolute imports renamed), and times the step kernel of both
(``_kernels.integrate.advance_vectorized``, or with ``--threads`` above 1
``_kernels.parallel.advance_parallel``; direct calls without Python in between) on
the same warmed-up tissues, chunk for chunk in alternation (each going first in every
other round), keeping the best chunk of each.  Both copies follow the same trajectory (a
kernel change that keeps the bits keeps them equal), so every pair of chunks times the
same work, and the script also prints the median over rounds of the two chunks' ratio
(``paired``): the best chunk of each is the one with the least work (at 10^5 cells, the
fewest flips), which understates a change whose gain comes with the flips.  Each side's
tissue is in its own version's memory order where a run would renumber it
(``RENUMBER_MIN_CELLS``).  Timing this checkout against itself gives the
noise floor: +-1.4 % at N = 1000 on the development machine, +-4 % at 10^5 (0.977-1.039;
with the same side first in every round, 1.039 twice in a row).

Usage::

    python benchmarks/versus.py HEAD~3                      # N = 1000, beta 0.1, 0.3, 0.45
    python benchmarks/versus.py 012712c --sizes 1000,100000 --states /tmp/vf-states
    python benchmarks/versus.py HEAD --sizes 100000 --threads 2   # the threaded step kernel

``--states`` shares the warmed-up tissues of ``step_speed.py``.  The other revision's
kernel must take the same arguments as this one's (since the T1 memo became an argument;
the threaded kernel's work arrays of either version: ``thread_memos``).
"""

from __future__ import annotations

import argparse
import io
import os
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

# no process that compiles the kernels of the records beside the timed ones, as the first
# import of a version with a reset kernel cache would start
os.environ["VERTEXFLOW_PRECOMPILE"] = "0"

import numba  # noqa: E402
import numpy as np  # noqa: E402

from step_speed import warmed  # noqa: E402 - the benchmarks folder is the script's own

import vertexflow as vf  # noqa: E402
from vertexflow import defaults  # noqa: E402
from vertexflow.mesh import Geometry  # noqa: E402

OTHER = "vertexflow_other"
_IMPORTS = re.compile(r"\b(from|import) vertexflow\b")


def extract(revision: str, folder: Path) -> Path:
    """Write the package of ``revision`` to ``folder/vertexflow_other``."""
    repo = Path(__file__).resolve().parents[1]
    archive = subprocess.run(["git", "-C", str(repo), "archive", revision, "src/vertexflow"],
                             check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        if hasattr(tarfile, "data_filter"):  # Python >= 3.11.4
            tar.extractall(folder, filter="data")
        else:  # an archive of this repository, made just now by git: nothing to filter
            tar.extractall(folder)
    package = folder / OTHER
    (folder / "src" / "vertexflow").rename(package)
    for source in package.rglob("*.py"):
        source.write_text(_IMPORTS.sub(rf"\1 {OTHER}", source.read_text()))
    return package


def thread_memos(module, t: vf.Tissue, threads: int) -> tuple:
    """The work arrays that the threaded step of the version of ``module`` (its
    ``_kernels.parallel``) keeps from call to call: its split of the edges into one part
    per thread (``split_memos``), or in versions before it the table of every vertex's
    outgoing half-edges."""
    if hasattr(module, "split_memos"):
        return module.split_memos(t.n_verts, t.edges, threads)
    return np.empty(t.n_verts + 1, np.int64), np.empty_like(t.he_src), np.zeros(1, np.int8)


def stepper(kernel, tissue: vf.Tissue, model: vf.VertexModel, steps: int, memos):
    """A function that advances a copy of ``tissue`` by ``steps`` steps with ``kernel``
    (the threaded step takes the work arrays ``memos(copy)`` too; None for another)."""
    t = tissue.copy()
    g = Geometry.empty(t.n_half_edges, t.n_cells)
    box = t.box.vector.copy()
    log = (np.zeros(1 << 16, np.int64), np.zeros((1 << 16, 4), np.int64),
           np.zeros((1 << 16, 2)), np.zeros(1 << 16, np.int64))
    eligible = np.zeros(t.n_half_edges, np.int8)
    table = memos(t) if memos else ()

    def run():
        kernel(t.positions, t.he_src, t.he_tgt, t.he_cell, t.he_next, t.he_prev, t.he_twin,
               t.cell_he, t.edges, box, model.vector, model.shape_code, 0.01, 0.0, steps, 2,
               0.01, 0.015, g.edge_vec, g.edge_len, g.edge_inv, g.area, g.perimeter, g.q_edge,
               g.q_active, g.centre, *log, 0, 0, eligible, *table)

    return run, t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revision", help="the git revision to time against (e.g. HEAD~1)")
    parser.add_argument("--sizes", default="1000", help="comma-separated N")
    parser.add_argument("--betas", default="0.1,0.3,0.45", help="comma-separated beta")
    parser.add_argument("--rounds", type=int, default=9, help="alternating timed chunks")
    parser.add_argument("--threads", type=int, default=1,
                        help="more than 1: the threaded step kernel on that many threads")
    parser.add_argument("--warmup", type=int, default=60_000, help="warm-up steps (N <= 1000)")
    parser.add_argument("--states", type=Path, default=None,
                        help="folder that keeps the warmed-up tissues (as step_speed.py)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        extract(args.revision, Path(folder))
        sys.path.insert(0, folder)
        threaded = args.threads > 1
        name = "parallel" if threaded else "integrate"
        other = __import__(f"{OTHER}._kernels.{name}", fromlist=[name])
        here = __import__(f"vertexflow._kernels.{name}", fromlist=[name])
        kernel = "advance_parallel" if threaded else "advance_vectorized"
        renumbers = (__import__("vertexflow._kernels.order", fromlist=["order"]).renumber_kernel,
                     __import__(f"{OTHER}._kernels.order", fromlist=["order"]).renumber_kernel)
        numba.set_num_threads(args.threads)
        print(f"this checkout against {args.revision}: best of {args.rounds} alternating "
              f"chunks, {args.threads} thread(s), direct calls of {kernel}")
        for n in (int(s) for s in args.sizes.split(",")):
            for beta in (float(b) for b in args.betas.split(",")):
                tissue, model = warmed(n, beta, args.warmup, args.states)
                steps = max(10, 10 ** 6 // n)
                # each version's memory order, as its runs of >= RENUMBER_MIN_CELLS keep it
                layouts = [tissue.copy(), tissue.copy()]
                for renumber, t in zip(renumbers, layouts):
                    if n >= defaults.RENUMBER_MIN_CELLS:
                        renumber(t.positions, t.he_src, t.he_tgt, t.he_cell, t.he_next, t.he_prev,
                                 t.he_twin, t.cell_he)
                memos = [(lambda t, m=m: thread_memos(m, t, args.threads)) if threaded else None
                         for m in (here, other)]
                ours, mine = stepper(getattr(here, kernel), layouts[0], model, steps, memos[0])
                theirs, their = stepper(getattr(other, kernel), layouts[1], model, steps,
                                        memos[1])
                try:
                    ours(), theirs()  # compile, or load the caches
                except Exception as error:  # noqa: BLE001 - a kernel of other arguments
                    raise SystemExit(f"{args.revision}'s step kernel does not take this "
                                     f"version's arguments: {error}") from None
                times = np.empty((args.rounds, 2))
                for r in range(args.rounds):  # each goes first in every other round
                    for k in ((0, 1), (1, 0))[r % 2]:
                        start = time.perf_counter()
                        (ours, theirs)[k]()
                        times[r, k] = time.perf_counter() - start
                best = times.min(axis=0)
                paired = np.median(times[:, 0] / times[:, 1])
                same = np.array_equal(*(t.positions[np.lexsort(t.positions.T)]
                                        for t in (mine, their)))  # in either vertex order
                print(f"N = {n:>6}, beta = {beta:.2f}: {best[0] / steps * 1e6:9.1f} against "
                      f"{best[1] / steps * 1e6:9.1f} us a step, ratio {best[0] / best[1]:.3f}"
                      f", paired {paired:.3f} (same positions: {same})", flush=True)


if __name__ == "__main__":
    main()
