"""Microseconds per time step of vertexflow at N = 100, 1000 and 10000 cells.

A step is the full time step of a run: geometry, T1 check and flips, forces and the
explicit Euler update; observables (q, psi6, Z, k_T1, energy, stress, ...) are measured
every 100 steps as in a default run, and their cost is included.  Compilation is done
before timing (and cached on disk by numba, so a second run starts at once).

Usage::

    python benchmarks/step_speed.py [--steps-per-cell-count 20000] [--beta 0.3]

The tissue is a hexagonal one prepared stress-free and run at beta = 0.3 (rhombile
regime, T1s happen), timed on a single core (NUMBA_NUM_THREADS=1).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import vertexflow as vf  # noqa: E402
from vertexflow.dynamics import Simulation, prepare_stress_free  # noqa: E402


def time_steps(n_cells: int, steps: int, beta: float, repeats: int = 3) -> tuple[float, int]:
    """Best wall time per step (microseconds) over ``repeats`` runs of ``steps`` steps."""
    tissue = vf.hexagonal(n_cells, seed=1)
    model = vf.VertexModel(beta=beta)
    prepare_stress_free(tissue, model)
    sim = Simulation(tissue, model, record_every=100)
    sim.run(200)  # compile (or load the cache) and leave the start-up transient
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        sim.run(steps)
        best = min(best, (time.perf_counter() - start) / steps)
    return best * 1e6, sim.t1.n_total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000,
                        help="timed steps at N = 1000 (scaled by 1000/N for other sizes)")
    parser.add_argument("--beta", type=float, default=0.3)
    args = parser.parse_args()
    print(f"vertexflow {vf.__version__}: microseconds per time step "
          f"(observables every 100 steps, beta = {args.beta}, one core)")
    print(f"{'N cells':>8} {'us/step':>10} {'us/step/cell':>13} {'T1 flips':>9}")
    per_cell = {}
    for n in (100, 1000, 10000):
        steps = max(200, args.steps * 1000 // n)
        us, flips = time_steps(n, steps, args.beta)
        per_cell[n] = us / n
        print(f"{n:>8} {us:>10.1f} {us / n:>13.4f} {flips:>9}")
    print(f"cost per cell at N=10000 / at N=1000: {per_cell[10000] / per_cell[1000]:.2f}")


if __name__ == "__main__":
    main()
