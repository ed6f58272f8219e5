"""Cost of a vertexflow time step against a naive yardstick kernel timed in the same process.

A step is the full time step of a run: geometry, T1 check and flips (default rule,
``lengthening``), forces and the explicit Euler update, with the observables measured
every 100 steps as in a default run.  For every size N and activity beta the benchmark
prints, in one run:

* ``us/step``: the best of the timed chunks (at least ``--repeats``, over at least
  ``--seconds``), after a warm-up;
* ``flips`` per step and ``short``, the number of edges below Delta_T1 (the candidates the
  T1 rule tests at every step);
* ``yard``: microseconds per step of a naive numba kernel written here (passive area and
  perimeter forces by two walks over every cell, minimum images by ``round``, Euler; no
  T1, no observables), timed interleaved with the step on a tissue of the same size, and
  ``ratio`` = step / yard.  Shared machines vary by up to 2x from minute to minute, so
  only such ratios are stable;
* ``cell/1e3``: the step ratio per cell relative to N = 1000 at the same beta
  (memory locality);
* ``writer``: the step with a :class:`~vertexflow.TrajectoryWriter` attached, as a
  default command-line run writes (records every 100 steps, frames every 1000), at
  N = 1000;
* ``2 thr``: the speed-up of the step on two threads over one (N >= 10^4), the best
  chunks of at least ``--thread-repeats`` rounds (and ``--seconds``): a step on two
  threads waits for the slower of them at every parallel pass, so a busy host spoils
  more of its chunks than of the one-thread chunks (in two series of 8 rounds at 10^5
  cells, the median two-thread chunk took 1.35 and 1.56 times the best one, the median
  one-thread chunk 1.09 and 1.42 times);
* ``host``: the control of ``2 thr``, timed in the same rounds: the yardstick on one copy
  of the tissue against two copies at once, one per thread (:func:`yardstick_pair`), as
  ``2 * one / two``.  Two independent runs that share only the cores and the memory
  bandwidth give 2.00 on a host that lends both cores; well below that, the host, not the
  step, bounded ``2 thr`` in those minutes.

Then the start-up: ``import vertexflow``, a cold start (empty numba cache: import, a
100-cell tissue prepared stress-free and 100 steps; the process that compiles the kernels
of the records beside it, ``vertexflow.dynamics.background.start_precompiling``, runs on
the other core, and its CPU time is not in the CPU column) and the same warm, each in a
fresh interpreter; and the peak memory per cell of a 10^5-cell run above the interpreter with
vertexflow loaded.

Steady state.  At beta = 0.3 the honeycomb (seed 1, noise 0.01) takes about 6 * 10^4
steps (t = 600) to reach the rhombile regime's steady number of collapsed edges (about
600 of 3000 at N = 1000); at 0.45, about 10^4.  N = 100 and 1000 are therefore warmed
up for ``--warmup`` steps; the larger tissues are periodic tilings (5 x 2 and 10 x 10)
of the warmed-up 1000-cell tissue, so they start in the same state per cell.  The tiles
of a tiling are copies, which would flip at the same steps (a burst of 100 flips at
10^5 cells every 50 steps or so, where a run flips about twice a step): every vertex is
therefore moved by independent noise of ``TILE_NOISE`` (a third of Delta_T1) and the
tiling run for ``TILE_STEPS`` steps, after which its flips are spread over the steps as a
run's (at 10^4 cells and beta = 0.45: at most 3 flips a step, about 0.2 a step, and the
number of short edges back to that of the tiles within 1000 steps).
``--states DIR`` keeps the warmed-up tissues (pickles) for the next run.

Usage::

    python benchmarks/step_speed.py                 # N = 100, 1e3, 1e4; ~3 minutes
    python benchmarks/step_speed.py --large         # adds N = 1e5
    python benchmarks/step_speed.py --states /tmp/vf-states --no-startup
"""

from __future__ import annotations

import argparse
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", str(min(2, os.cpu_count() or 1)))

import numba  # noqa: E402
import numpy as np  # noqa: E402
from numba import njit, prange  # noqa: E402

import vertexflow as vf  # noqa: E402
from vertexflow.defaults import PARALLEL_MIN_CELLS, frame_every_for  # noqa: E402
from vertexflow.dynamics import Simulation, background, prepare_stress_free  # noqa: E402

#: Tilings of the 1000-cell tissue that give the larger sizes.
TILINGS = {10_000: (5, 2), 100_000: (10, 10)}

#: Noise on every vertex of a tiling and the steps it then runs, so that its tiles stop
#: flipping at the same steps (see the module docstring).
TILE_NOISE, TILE_STEPS = 3e-3, 2000


@njit(cache=True, error_model="numpy")
def yardstick(positions, he_src, he_tgt, he_next, cell_he, lx, ly, K_A, A0, K_P, P0, dt,
              n_steps, forces):
    """``n_steps`` explicit Euler steps of the passive vertex model, written plainly:
    per cell, one walk for A and P and one for the forces
    ``-K_A (A - A0) dA/dr - K_P (P - P0) dP/dr``."""
    for _ in range(n_steps):
        forces[:, :] = 0.0
        for c in range(cell_he.shape[0]):
            area = 0.0
            perimeter = 0.0
            x = 0.0
            y = 0.0
            h = cell_he[c]
            while True:
                dx = positions[he_tgt[h], 0] - positions[he_src[h], 0]
                dy = positions[he_tgt[h], 1] - positions[he_src[h], 1]
                dx -= lx * np.round(dx / lx)
                dy -= ly * np.round(dy / ly)
                area += 0.5 * (x * (y + dy) - (x + dx) * y)
                perimeter += np.sqrt(dx * dx + dy * dy)
                x += dx
                y += dy
                h = he_next[h]
                if h == cell_he[c]:
                    break
            pressure = K_A * (area - A0)
            tension = K_P * (perimeter - P0)
            h = cell_he[c]
            while True:
                i = he_src[h]
                j = he_tgt[h]
                dx = positions[j, 0] - positions[i, 0]
                dy = positions[j, 1] - positions[i, 1]
                dx -= lx * np.round(dx / lx)
                dy -= ly * np.round(dy / ly)
                inv = 1.0 / np.sqrt(dx * dx + dy * dy)
                # dA/dr_i and dA/dr_j each get perp(e)/2, dP/dr_i -t and dP/dr_j +t
                ax = -0.5 * pressure * dy
                ay = 0.5 * pressure * dx
                forces[i, 0] += ax + tension * dx * inv
                forces[i, 1] += ay + tension * dy * inv
                forces[j, 0] += ax - tension * dx * inv
                forces[j, 1] += ay - tension * dy * inv
                h = he_next[h]
                if h == cell_he[c]:
                    break
        for v in range(positions.shape[0]):
            positions[v, 0] += dt * forces[v, 0]
            positions[v, 1] += dt * forces[v, 1]


@njit(cache=True, error_model="numpy", parallel=True)
def yardstick_pair(positions, he_src, he_tgt, he_next, cell_he, lx, ly, K_A, A0, K_P, P0, dt,
                   n_steps, forces):
    """:func:`yardstick` on two copies of a tissue at once (``positions`` and ``forces``
    of shape (2, V, 2)), one copy per thread: two independent runs, which share nothing
    but the host's two cores and its memory bandwidth."""
    for copy in prange(2):
        yardstick(positions[copy], he_src, he_tgt, he_next, cell_he, lx, ly, K_A, A0, K_P, P0,
                  dt, n_steps, forces[copy])


def tile(tissue: vf.Tissue, kx: int, ky: int) -> vf.Tissue:
    """The periodic ``kx`` x ``ky`` tiling of ``tissue`` (an unsheared periodic box)."""
    box = tissue.box
    lx, ly = box.Lx, box.Ly
    n_v = tissue.n_verts
    geom = vf.compute_geometry(tissue)
    polygons = []  # per cell: base vertices and their image shifts from the cell's first vertex
    for c in range(tissue.n_cells):
        h0 = h = int(tissue.cell_he[c])
        verts, shifts = [], []
        x = tissue.positions[tissue.he_src[h0]].copy()
        while True:
            v = int(tissue.he_src[h])
            verts.append(v)
            shifts.append(np.rint((x - tissue.positions[v]) / (lx, ly)).astype(int))
            x = x + geom.edge_vec[h]
            h = int(tissue.he_next[h])
            if h == h0:
                break
        polygons.append((verts, shifts))
    positions = np.concatenate([tissue.positions + (i * lx, j * ly)
                                for j in range(ky) for i in range(kx)])
    cells = []
    for j in range(ky):
        for i in range(kx):
            for verts, shifts in polygons:
                cells.append([v + n_v * (((j + s[1]) % ky) * kx + (i + s[0]) % kx)
                              for v, s in zip(verts, shifts)])
    return vf.Tissue.from_polygons(positions, cells, vf.Box.periodic_box(kx * lx, ky * ly))


def warmed(n: int, beta: float, steps: int,
           states: Path | None) -> tuple[vf.Tissue, vf.VertexModel]:
    """The tissue of ``n`` cells at ``beta`` after ``steps`` warm-up steps (see the module
    docstring), loaded from ``states`` when it holds it."""
    model = vf.VertexModel(beta=beta)
    name = f"n{n}_beta{beta}_w{steps}" + (f"_t{TILE_STEPS}" if n in TILINGS else "")
    path = states / f"{name}.pkl" if states else None
    if path and path.exists():
        return pickle.loads(path.read_bytes()), model
    if n in TILINGS:
        tissue = tile(warmed(1000, beta, steps, states)[0], *TILINGS[n])
        rng = np.random.default_rng(1)
        tissue.positions += TILE_NOISE * rng.standard_normal(tissue.positions.shape)
        Simulation(tissue, model).run(TILE_STEPS)
    else:
        tissue = vf.hexagonal(n, seed=1)
        prepare_stress_free(tissue, model)
        Simulation(tissue, model).run(steps)
    if path:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(pickle.dumps(tissue))
    return tissue, model


def n_short(tissue: vf.Tissue, threshold: float = 0.01) -> int:
    return int((vf.compute_geometry(tissue).edge_len[tissue.edges] < threshold).sum())


def interleaved_best(functions, repeats: int, seconds: float) -> list[float]:
    """Least seconds of each of ``functions`` (called in turn, round after round) over at
    least ``repeats`` rounds and at least ``seconds`` of rounds: a burst of load on a
    shared host that lasts longer than a few rounds then spoils a few samples, not all."""
    best = [np.inf] * len(functions)
    start = time.perf_counter()
    rounds = 0
    while rounds < repeats or time.perf_counter() - start < seconds:
        for k, function in enumerate(functions):
            begin = time.perf_counter()
            function()
            best[k] = min(best[k], time.perf_counter() - begin)
        rounds += 1
    return best


def measure_point(n: int, beta: float, args) -> dict:
    """Step and yardstick of one (N, beta), interleaved (:func:`interleaved_best`)."""
    tissue, model = warmed(n, beta, args.warmup, args.states)
    sim = Simulation(tissue, model, threads=1)
    sim.run(200)  # compile (or load the cache); leaves any transient of a tiling
    background.wait()  # a run of 1000 cells switches to the vectorized trials at a record:
    sim.run(200)  # time the kernel it then keeps (vertexflow.dynamics.background)
    ref = vf.hexagonal(n, seed=1)
    ref_forces = np.zeros_like(ref.positions)
    box = ref.box
    # 64-bit indices, as the yardstick had when issue 10 was filed (tissues have 32 since)
    links = [a.astype(np.int64) for a in (ref.he_src, ref.he_tgt, ref.he_next, ref.cell_he)]

    def yard(k):
        yardstick(ref.positions, *links, box.Lx, box.Ly,
                  model.K_A, model.A0, model.K_P, model.P0, 0.01, k, ref_forces)

    yard(1)
    # chunks of about 10^6 cell steps, so that what a call of run() costs beyond its steps
    # (checking the arrays, the first record) stays out of the step's cost, as in one long
    # run of the command line
    steps = max(100, int(round(2e6 / n / 100)) * 100)
    flips0, steps0 = sim.t1.n_total, sim.step
    best_step, best_yard = (t / steps for t in interleaved_best(
        [lambda: sim.run(steps), lambda: yard(steps)], args.repeats, args.seconds))
    row = {"n": n, "beta": beta, "us": best_step * 1e6, "yard": best_yard * 1e6,
           "flips": (sim.t1.n_total - flips0) / (sim.step - steps0), "short": n_short(tissue)}
    if n == 1000:
        row["writer"] = time_with_writer(sim, steps, args) / best_yard
    if n >= PARALLEL_MIN_CELLS and numba.config.NUMBA_NUM_THREADS >= 2:

        def on(threads):
            sim.threads = threads
            sim.run(steps)

        # the host's own two-thread capacity in the same minutes: the yardstick on one
        # copy of the tissue against two copies at once, one per thread
        pair = np.stack([ref.positions, ref.positions])
        pair_forces = np.zeros_like(pair)
        yard_steps = max(1, steps // 2)

        def yard_one():
            yard(yard_steps)

        def yard_two():
            yardstick_pair(pair, *links, box.Lx, box.Ly, model.K_A, model.A0, model.K_P,
                           model.P0, 0.01, yard_steps, pair_forces)

        yard_two()  # compile (or load the cache)
        one, two, single, double = interleaved_best(
            [lambda: on(1), lambda: on(2), yard_one, yard_two], args.thread_repeats,
            args.seconds)
        sim.threads = 1
        row["threads"] = one / two
        row["host"] = 2.0 * single / double
    return row


def time_with_writer(sim: Simulation, steps: int, args) -> float:
    """Best seconds per step with a trajectory writer attached (default frame interval)."""
    with tempfile.TemporaryDirectory() as folder:
        writer = vf.TrajectoryWriter.create(Path(folder) / "run.h5", sim.tissue, sim.model, {}, 1,
                                            frame_every_for(sim.record_every))
        with writer:
            sim.run(100, writers=[writer])
            best, = interleaved_best([lambda: sim.run(steps, writers=[writer])], args.repeats,
                                     args.seconds)
    return best / steps


STARTUP = """
import time
t, c = time.perf_counter(), time.process_time()
import vertexflow as vf
tissue = vf.hexagonal(100, seed=1)
model = vf.VertexModel(beta=0.3)
vf.prepare_stress_free(tissue, model)
vf.Simulation(tissue, model).run(100)
print(time.perf_counter() - t, time.process_time() - c)
from vertexflow.dynamics import background
background.wait()  # a cold start's precompiling process, untimed: it must not load the next
"""

IMPORT = """
import time
t, c = time.perf_counter(), time.process_time()
import {module}
print(time.perf_counter() - t, time.process_time() - c)
"""

MEMORY = """
import gc
import vertexflow as vf
for n in (100, 10_000):  # load the kernels of both paths (serial, parallel and renumbering)
    vf.Simulation(vf.hexagonal(n, seed=1), vf.VertexModel(beta=0.3)).run(100)
gc.collect()
def kb(key):
    return next(int(line.split()[1]) for line in open("/proc/self/status")
                if line.startswith(key))
base = kb("VmRSS")
tissue = vf.hexagonal({n}, seed=1)
built = kb("VmHWM")
open("/proc/self/clear_refs", "w").write("5")  # reset the peak to the current resident size
vf.Simulation(tissue, vf.VertexModel(beta=0.3)).run(200)
print(base, built, kb("VmHWM"))
"""


def run_python(code: str, env: dict | None = None) -> str:
    return subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                          text=True, env={**os.environ, **(env or {})}).stdout


def _best(code: str, repeats: int, env: dict | None = None) -> tuple[float, float]:
    """Least wall-clock and CPU seconds of ``code`` (which prints both) over fresh
    interpreters.  CPU time is the steadier measure on a shared machine."""
    runs = [tuple(map(float, run_python(code, env).split())) for _ in range(repeats)]
    return min(r[0] for r in runs), min(r[1] for r in runs)


def startup() -> dict:
    out = {"numba": _best(IMPORT.format(module="numba"), 5),
           "import": _best(IMPORT.format(module="vertexflow"), 5)}
    with tempfile.TemporaryDirectory() as root:
        caches = [{"NUMBA_CACHE_DIR": str(Path(root) / str(k))} for k in range(3)]
        out["cold"] = min(_best(STARTUP, 1, env) for env in caches)  # each cache empty
        out["warm"] = _best(STARTUP, 3, caches[-1])
    return out


def memory(n: int = 100_000) -> dict:
    base, built, peak = map(int, run_python(MEMORY.format(n=n)).split())
    return {"n": n, "built": (built - base) * 1024 / n, "run": (peak - base) * 1024 / n}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="100,1000,10000", help="comma-separated N")
    parser.add_argument("--large", action="store_true", help="add N = 100000")
    parser.add_argument("--betas", default="0.1,0.3,0.45", help="comma-separated beta")
    parser.add_argument("--warmup", type=int, default=60_000, help="warm-up steps (N <= 1000)")
    parser.add_argument("--repeats", type=int, default=5,
                        help="least number of interleaved timed chunks")
    parser.add_argument("--thread-repeats", type=int, default=9,
                        help="least number of interleaved chunks on one and two threads")
    parser.add_argument("--seconds", type=float, default=3.0,
                        help="least seconds over which the chunks of a point are timed")
    parser.add_argument("--states", type=Path, default=None,
                        help="folder that keeps the warmed-up tissues between runs")
    parser.add_argument("--no-startup", action="store_true", help="skip start-up and memory")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")] + ([100_000] if args.large else [])
    betas = [float(b) for b in args.betas.split(",")]
    if any(n in TILINGS for n in sizes) and 1000 not in sizes:
        sizes.insert(0, 1000)  # the tilings are per-cell ratios to it
    print(f"vertexflow {vf.__version__}, numba {numba.__version__}, "
          f"{os.cpu_count()} cores; one thread unless stated; warm-up {args.warmup} steps")
    rows = []
    for n in sizes:
        for beta in betas:
            rows.append(measure_point(n, beta, args))
            print(f"  measured N = {n}, beta = {beta}", file=sys.stderr, flush=True)
    print(f"{'N':>7} {'beta':>5} {'flips':>7} {'short':>6} {'us/step':>9} {'yard':>8} "
          f"{'ratio':>6} {'cell/1e3':>8} {'writer':>7} {'2 thr':>6} {'host':>5}")
    ratio_1000 = {row["beta"]: row["us"] / row["yard"] for row in rows if row["n"] == 1000}
    for row in rows:
        n, beta = row["n"], row["beta"]
        ratio = row["us"] / row["yard"]
        per_cell = f"{ratio / ratio_1000[beta]:.2f}" if beta in ratio_1000 else "-"
        writer = f"{row['writer']:.2f}" if "writer" in row else "-"
        threads = f"{row['threads']:.2f}" if "threads" in row else "-"
        host = f"{row['host']:.2f}" if "host" in row else "-"
        print(f"{n:>7} {beta:>5.2f} {row['flips']:>7.3f} {row['short']:>6} {row['us']:>9.1f} "
              f"{row['yard']:>8.1f} {ratio:>6.2f} {per_cell:>8} {writer:>7} {threads:>6} "
              f"{host:>5}")
    print("ratio = step / yardstick; cell/1e3 = ratio / ratio at N = 1000; writer = step with a "
          "trajectory writer / yardstick; 2 thr = speed-up on 2 threads; host = the same for "
          "two yardsticks at once (2.00: the host gave two full cores)")
    if not args.no_startup:
        s = startup()
        print("start-up, wall (CPU) seconds, best of fresh interpreters: "
              f"import numba {s['numba'][0]:.2f} ({s['numba'][1]:.2f}); import vertexflow "
              f"{s['import'][0]:.2f} ({s['import'][1]:.2f}); cold start {s['cold'][0]:.1f} "
              f"({s['cold'][1]:.1f}); warm start {s['warm'][0]:.2f} ({s['warm'][1]:.2f}) "
              "(start: import, 100 cells prepared, 100 steps)", flush=True)
        m = memory()
        print(f"memory at N = {m['n']}: {m['built']:.0f} B/cell to build, peak {m['run']:.0f} "
              "B/cell during 200 steps (above the resident size of the interpreter with "
              "vertexflow and its kernels loaded)")


if __name__ == "__main__":
    main()
