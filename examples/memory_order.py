"""Does the memory order of a large tissue change its physics?  A study of the pair order
of ``Tissue.renumber`` (docs/speed.md, "Memory order").

Runs of at least ``RENUMBER_MIN_CELLS`` cells renumber their half-edges and vertices every
``RENUMBER_EVERY`` steps (and before their first step).  Since the seventh session of the
speed issue the renumbering puts the two half-edges of every edge side by side
(``2k``, ``2k + 1``) and starts every cell's walk at its smallest half-edge; before, it
put every cell's half-edges in one block, in the order of the walk (the *block order*,
written out below in numpy as the reference).  A tissue is the same in either order, and
so are its forces up to round-off: the order changes where each cell's sums start and in
which order the forces of a vertex's edges are added.  A chaotic run then departs from
the other after some steps, so the two orders are compared by the statistics of long
runs, not by their trajectories:

- ``pairs``: the run as vertexflow makes it (``vertexflow run --cells N --beta B``);
- ``blocks``: the same run, renumbered into the block order instead;
- ``pairs, 1 ulp``: the ``pairs`` run from vertex positions moved by one unit in the last
  place, the chaos control: how far two runs that differ by round-off only drift apart.

For each, q, Z, the energy and the number of T1s are recorded every ``--record-every``
steps and averaged over the last ``--average`` steps.  The order passes if the
``blocks`` run differs from the ``pairs`` run no more than the control does.

Usage::

    python examples/memory_order.py --out memory_order               # N = 10^4, beta 0.45
    python examples/memory_order.py --cells 10000 --beta 0.3 --steps 100000

Writes ``memory_order.csv`` (one row per record and run) and ``memory_order.png`` (the
time series) into ``--out`` and prints the averages.  Recorded in docs/speed.md.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

SERIES = ("q", "Z", "energy", "n_T1")
RUNS = ("pairs", "blocks", "pairs, 1 ulp")


def block_order(tissue) -> bool:
    """Renumber ``tissue`` in place into the block order (the renumbering of vertexflow
    before the pair order): the half-edges of cell 0 in walk order from its ``cell_he``,
    then those of cell 1, ..., then the boundary half-edges of a free sheet in their old
    order; vertices in the order in which they first leave a half-edge.  Returns whether
    anything moved, as ``Tissue.renumber`` does."""
    t = tissue
    order = []
    for c in range(t.n_cells):
        h = start = int(t.cell_he[c])
        while True:
            order.append(h)
            h = int(t.he_next[h])
            if h == start:
                break
    seen = np.zeros(t.n_half_edges, dtype=bool)
    seen[order] = True
    old_of = np.concatenate([order, np.flatnonzero(~seen)])  # old half-edge of each new one
    new_he = np.empty_like(old_of)
    new_he[old_of] = np.arange(old_of.size)
    firsts = np.unique(t.he_src[old_of], return_index=True)[1]  # first leaving, per vertex
    old_v = t.he_src[old_of][np.sort(firsts)]  # old vertex of each new one
    new_v = np.empty_like(old_v)
    new_v[old_v] = np.arange(old_v.size)
    if np.array_equal(old_of, np.arange(old_of.size)) and np.array_equal(old_v, new_v):
        return False
    t.positions[:] = t.positions[old_v]
    t.he_src[:], t.he_tgt[:] = new_v[t.he_src[old_of]], new_v[t.he_tgt[old_of]]
    t.he_next[:], t.he_prev[:] = new_he[t.he_next[old_of]], new_he[t.he_prev[old_of]]
    t.he_twin[:], t.he_cell[:] = new_he[t.he_twin[old_of]], t.he_cell[old_of]
    t.cell_he[:] = new_he[t.cell_he]
    t.__dict__.pop("_edges", None)  # the cached list of edges follows the numbers
    return True


def run(name: str, cells: int, beta: float, seed: int, steps: int, record_every: int,
        threads: int) -> list[dict]:
    """The records of one run of :data:`RUNS` (see the module docstring)."""
    import vertexflow as vf
    from vertexflow.mesh import Tissue
    from vertexflow.runner import prepared_tissue, simulation_from_config

    config = vf.RunConfig(cells=cells, beta=beta, seed=seed, steps=steps,
                          record_every=record_every)
    tissue, _ = prepared_tissue(config)
    if name == "pairs, 1 ulp":
        tissue.positions[:] = np.nextafter(tissue.positions, np.inf)
    pairs = Tissue.renumber
    if name == "blocks":
        Tissue.renumber = block_order
    try:
        sim = simulation_from_config(tissue, config, threads=threads)
        records = []
        for _ in range(steps // record_every):
            r = sim.run(record_every)
            records.append({"run": name, "step": int(r["step"]),
                            **{k: float(r[k]) for k in SERIES}})
    finally:
        Tissue.renumber = pairs
    return records


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="memory_order")
    parser.add_argument("--cells", type=int, default=10_000)
    parser.add_argument("--beta", type=float, default=0.45)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--steps", type=int, default=60_000)
    parser.add_argument("--average", type=int, default=30_000)
    parser.add_argument("--record-every", type=int, default=500)
    parser.add_argument("--threads", type=int, default=0, help="0: all of numba's")
    args = parser.parse_args()
    from vertexflow import defaults
    if args.cells < defaults.RENUMBER_MIN_CELLS:
        raise SystemExit(f"--cells must be at least RENUMBER_MIN_CELLS = "
                         f"{defaults.RENUMBER_MIN_CELLS}: smaller runs are never renumbered")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in RUNS:
        start = time.perf_counter()
        rows += run(name, args.cells, args.beta, args.seed, args.steps, args.record_every,
                    args.threads)
        print(f"{name}: {time.perf_counter() - start:.0f} s", flush=True)
    with open(out / "memory_order.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["run", "step", *SERIES])
        writer.writeheader()
        writer.writerows(rows)
    tail = {name: {k: np.array([r[k] for r in rows if r["run"] == name
                                and r["step"] > args.steps - args.average]) for k in SERIES}
            for name in RUNS}
    print(f"N = {args.cells}, beta = {args.beta}, steps {args.steps}, averages over the "
          f"last {args.average} (+- standard deviation of the records):")
    for name in RUNS:
        print(f"  {name:>13}: " + ", ".join(
            f"{k} {tail[name][k].mean():.5g} +- {tail[name][k].std():.2g}" for k in SERIES[:3])
            + f", T1s in the window {tail[name]['n_T1'][-1] - tail[name]['n_T1'][0]:.0f}")
    plot(rows, out / "memory_order.png", args)


def plot(rows: list[dict], path: Path, args) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(SERIES), figsize=(3.2 * len(SERIES), 2.8))
    for name, style in zip(RUNS, ("-", "--", ":")):
        mine = [r for r in rows if r["run"] == name]
        for ax, k in zip(axes, SERIES):
            ax.plot([r["step"] for r in mine], [r[k] for r in mine], style, label=name, lw=1)
    for ax, k in zip(axes, SERIES):
        ax.set_xlabel("step")
        ax.set_title(k)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"memory order, N = {args.cells}, beta = {args.beta}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)


if __name__ == "__main__":
    main()
