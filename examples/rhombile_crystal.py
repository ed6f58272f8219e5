"""Stability of a perfect rhombile crystal (supplement Sec. III, "Stability of a perfect
rhombile pattern", Fig. S10): q, psi6, Z, the 6-fold vertices and G_xy against beta.

For every activity (``--betas``) and seed (``--seeds``) the calisson tiling of
``vertexflow.rhombile(--shape)`` (3 nx ny cells, 3-fold and genuine 6-fold vertices) is
prepared stress-free, perturbed by the 0.01 vertex noise (the supplement's sigma = 0.01)
and run for ``--steps`` steps under the default T1 rule (which never splits a 6-fold
vertex).  q, psi6 and Z are averaged over the last ``--average`` steps; then a step strain
of ``--strain`` gives the long-time shear modulus G_xy
(:func:`vertexflow.rheology.step_shear`, relaxation and windows of ``--relax``).  The
paper finds the crystal unstable beyond beta of about 0.38, with a finite modulus below.

Usage::

    python examples/rhombile_crystal.py --out crystal                  # 972 cells, 12 betas
    python examples/rhombile_crystal.py --shape 6 6 --betas 0.3 0.38 0.42 --steps 20000

Writes ``crystal.csv`` (one row per run, appended as runs finish; a killed study resumes)
and ``crystal.png`` (q, psi6, Z and G_xy against beta; mean and standard error over the
seeds) into ``--out``.  Discussed in docs/theory.md.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from _resumable import load_rows, run_and_append

COLUMNS = ("beta", "seed", "cells", "steps", "q", "psi6", "Z", "six_fold", "six_fold_start",
           "n_T1", "G_xy", "G_xy_err", "seconds")
DEFAULT_BETAS = (0.30, 0.32, 0.34, 0.35, 0.36, 0.37, 0.38, 0.39, 0.40, 0.42, 0.45)


def run_point(beta: float, seed: int, shape, steps: int, average: int, strain: float,
              relax: float) -> dict:
    import vertexflow as vf
    from vertexflow.rheology import step_shear
    from vertexflow.runner import model_from_config, simulation_from_config
    from vertexflow.tissues import perturb

    start = time.perf_counter()
    config = vf.RunConfig(beta=beta, seed=seed, steps=steps)
    tissue = vf.rhombile(tuple(shape))
    six_start = int(np.count_nonzero(tissue.vertex_degrees() == 6))
    vf.prepare_stress_free(tissue, model_from_config(config))
    perturb(tissue, config.noise, seed)
    sim = simulation_from_config(tissue, config)
    records = [sim.run(config.record_every) for _ in range(steps // config.record_every)]
    tail = [r for r in records if r["step"] > steps - average]
    mean = {k: float(np.mean([r[k] for r in tail])) for k in ("q", "psi6", "Z")}
    six = int(np.count_nonzero(tissue.vertex_degrees() == 6))
    n_T1 = int(records[-1]["n_T1"])
    shear = step_shear(sim, strain=strain, relax=relax, window=relax)
    return {"beta": beta, "seed": seed, "cells": tissue.n_cells, "steps": steps, **mean,
            "six_fold": six, "six_fold_start": six_start, "n_T1": n_T1, "G_xy": shear.G_xy,
            "G_xy_err": shear.G_xy_err, "seconds": round(time.perf_counter() - start, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="crystal")
    parser.add_argument("--shape", nargs=2, type=int, default=[18, 18])
    parser.add_argument("--betas", nargs="+", type=float, default=list(DEFAULT_BETAS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[1])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--average", type=int, default=20_000)
    parser.add_argument("--strain", type=float, default=0.01)
    parser.add_argument("--relax", type=float, default=200.0)
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = out / "crystal.csv"
    done = load_rows(table)
    cells = 3 * args.shape[0] * args.shape[1]
    have = {(r["beta"], int(r["seed"]), int(r["cells"]), int(r["steps"])) for r in done}
    todo = [(b, s, args.shape, args.steps, args.average, args.strain, args.relax)
            for b in args.betas for s in args.seeds if (b, s, cells, args.steps) not in have]
    run_and_append(table, COLUMNS, done, args.jobs, run_point, todo, lambda row: (
        f"beta = {row['beta']:g}, seed {row['seed']}: q = {row['q']:.3f}, psi6 = "
        f"{row['psi6']:.3f}, Z = {row['Z']:.3f}, 6-fold {row['six_fold']}/"
        f"{row['six_fold_start']}, G_xy = {row['G_xy']:.4f} +- {row['G_xy_err']:.4f} "
        f"({row['seconds']:.0f} s)"))

    rows = [r for r in done if int(r["cells"]) == cells and int(r["steps"]) == args.steps]
    betas = sorted({r["beta"] for r in rows})
    keys = ("q", "psi6", "Z", "G_xy")
    stats = {k: [] for k in keys}
    print(f"\n{'beta':>6} " + " ".join(f"{k:>15}" for k in keys) + "   (mean +- s.e. over seeds)")
    for b in betas:
        group = [r for r in rows if r["beta"] == b]
        line = f"{b:>6.3f} "
        for k in keys:
            v = np.array([r[k] for r in group])
            err = v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else (
                group[0]["G_xy_err"] if k == "G_xy" else 0.0)
            stats[k].append((v.mean(), err))
            line += f"{v.mean():>7.4f} +- {err:.4f}".rjust(15) + " "
        print(line)

    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.2))
    axes = fig.subplots(1, 4)
    for ax, k, label in zip(axes, keys, ("q", r"$\psi_6$", "Z", r"$G_{xy}$ ($K_A A_0$)")):
        m, e = np.array(stats[k]).T
        ax.errorbar(betas, m, yerr=e, marker="o", ms=4, capsize=2)
        ax.axvline(0.38, color="gray", ls=":", label=r"paper: $\beta \approx 0.38$")
        ax.set_xlabel(r"activity $\beta$")
        ax.set_ylabel(label)
    axes[3].axhline(0, color="k", lw=0.5)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"perfect rhombile crystal, {cells} cells, P0 = 1, {args.steps} steps, "
                 f"{len(args.seeds)} seed(s); G_xy from a step strain {args.strain:g}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "crystal.png", dpi=110)
    print(f"wrote {table} and {out / 'crystal.png'}")


if __name__ == "__main__":
    main()
