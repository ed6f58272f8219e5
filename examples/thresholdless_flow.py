"""Thresholdless flow at P0 > P0* (supplement Sec. VI, Fig. S12b-c): the T1 rate k_T1, q and Z
against small beta at P0 = 4.2, for several system sizes.

For every size N (``--cells``), activity (``--betas``) and seed (``--seeds``), a
hexagonal tissue is built, prepared stress-free, perturbed by the 0.01 vertex noise and
run for ``--steps`` steps at P0 = ``--p0`` under ``--t1-rule`` (the paper's other
defaults), exactly as
``vertexflow run --p0 4.2 --beta B --cells N --seed S`` does.  k_T1 (non-repeated T1s per
cell per unit time over the window tau = 100), q and Z are averaged over the last
``--average`` steps.  The paper finds T1s already at beta = 0.001 and an activity
threshold of spontaneous T1s that moves toward zero as N grows; it also finds q and Z to
jump at beta = 0.

Usage::

    python examples/thresholdless_flow.py --out thresholdless          # N = 100, 400, 1000
    python examples/thresholdless_flow.py --cells 100 --betas 0 0.001 0.01 --steps 20000

Writes ``thresholdless.csv`` (one row per run, appended as runs finish; a killed study
resumes where it stopped) and ``thresholdless.png`` (k_T1, q and Z against beta, one curve
per N) into ``--out``.  Discussed in docs/theory.md.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from _resumable import load_rows, run_and_append

COLUMNS = ("cells", "beta", "seed", "steps", "k_T1", "q", "Z", "n_T1", "seconds")
DEFAULT_BETAS = (0.0, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05)


def run_point(cells: int, beta: float, seed: int, steps: int, average: int, p0: float,
              t1_rule: str) -> dict:
    import vertexflow as vf
    from vertexflow.runner import prepared_tissue, simulation_from_config

    start = time.perf_counter()
    config = vf.RunConfig(cells=cells, beta=beta, P0=p0, seed=seed, steps=steps, t1_rule=t1_rule)
    tissue, _ = prepared_tissue(config)
    sim = simulation_from_config(tissue, config)
    records = [sim.run(config.record_every) for _ in range(steps // config.record_every)]
    tail = [r for r in records if r["step"] > steps - average]
    mean = {k: float(np.mean([r[k] for r in tail])) for k in ("k_T1", "q", "Z")}
    return {"cells": cells, "beta": beta, "seed": seed, "steps": steps, **mean,
            "n_T1": int(records[-1]["n_T1"]), "seconds": round(time.perf_counter() - start, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="thresholdless")
    parser.add_argument("--cells", nargs="+", type=int, default=[100, 400, 1000])
    parser.add_argument("--betas", nargs="+", type=float, default=list(DEFAULT_BETAS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[1])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--average", type=int, default=50_000)
    parser.add_argument("--p0", type=float, default=4.2)
    parser.add_argument("--t1-rule", default="lengthening",
                        help="T1 rule (default lengthening); use one --out per rule")
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = out / "thresholdless.csv"
    done = load_rows(table)
    have = {(int(r["cells"]), r["beta"], int(r["seed"]), int(r["steps"])) for r in done}
    todo = [(n, b, s, args.steps, args.average, args.p0, args.t1_rule)
            for n in args.cells for b in args.betas
            for s in args.seeds if (n, b, s, args.steps) not in have]
    run_and_append(table, COLUMNS, done, args.jobs, run_point, todo, lambda row: (
        f"N = {row['cells']}, beta = {row['beta']:g}, seed {row['seed']}: k_T1 = "
        f"{row['k_T1']:.2e}, q = {row['q']:.3f}, Z = {row['Z']:.3f} ({row['seconds']:.0f} s)"))

    rows = [r for r in done if r["steps"] == args.steps and int(r["cells"]) in args.cells]
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.4))
    axes = fig.subplots(1, 3)
    print(f"\n{'N':>5} {'beta':>7} {'k_T1':>10} {'q':>6} {'Z':>6}  (mean over seeds)")
    for n in args.cells:
        betas = sorted({r["beta"] for r in rows if int(r["cells"]) == n})
        mean = {k: [np.mean([r[k] for r in rows if int(r["cells"]) == n and r["beta"] == b])
                    for b in betas] for k in ("k_T1", "q", "Z")}
        for b, k, q, z in zip(betas, mean["k_T1"], mean["q"], mean["Z"]):
            print(f"{n:>5} {b:>7.4f} {k:>10.2e} {q:>6.3f} {z:>6.3f}")
        x = np.maximum(betas, 1e-4)  # beta = 0 drawn at 1e-4 on the log axis
        axes[0].plot(x, np.maximum(mean["k_T1"], 1e-7), "o-", ms=4, label=f"N = {n}")
        axes[1].plot(x, mean["q"], "o-", ms=4, label=f"N = {n}")
        axes[2].plot(x, mean["Z"], "o-", ms=4, label=f"N = {n}")
    for ax, label in zip(axes, (r"$k_{T1}$ (per cell per unit time)", "q", "Z")):
        ax.set_xscale("log")
        ax.set_xlabel(r"activity $\beta$ ($\beta = 0$ drawn at $10^{-4}$)")
        ax.set_ylabel(label)
    axes[0].set_yscale("log")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"P0 = {args.p0:g}, hexagonal start, T1 rule {args.t1_rule}, {args.steps} "
                 f"steps, mean of the last "
                 f"{args.average}; k_T1 = 0 drawn at 1e-7", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "thresholdless.png", dpi=110)
    print(f"wrote {table} and {out / 'thresholdless.png'}")


if __name__ == "__main__":
    main()
