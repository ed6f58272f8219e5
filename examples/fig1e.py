"""Fig. 1e of the paper at reduced size: long-time shear modulus G_xy and yield stress
sigma_yield against the activity beta, P0 = 1, hexagonal start.

For every beta: hexagonal tissues are prepared stress-free and run to steady state
(``--steady`` time units); G_xy is measured by a step strain of 0.01 (relaxation and
averaging windows ``--relax``) and averaged over ``--runs`` independent tissues (mean and
standard error, as the paper's inset uses several runs: single small active tissues
fluctuate strongly); sigma_yield is the maximum of a quasi-static shear ramp (strain
steps 0.01, relaxation ``--relax`` after each, up to ``--max-strain``) from the steady
state of the first tissue (supplement Sec. I.C).

Usage::

    python examples/fig1e.py                  # N = 100 cells, 21 values of beta
    python examples/fig1e.py --cells 1000     # the paper's size (hours on two cores)

Writes ``fig1e.csv`` (the table, also printed) and ``fig1e.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np


def steady_state(beta: float, cells: int, steady: float, seed: int):
    import vertexflow as vf

    model = vf.VertexModel(K_P=0.02, P0=1.0, beta=beta)
    tissue = vf.hexagonal(cells, seed=seed)
    vf.prepare_stress_free(tissue, model)
    sim = vf.Simulation(tissue, model, record_every=100)
    sim.run(int(round(steady / sim.dt)))
    return sim


def measure(beta: float, cells: int, steady: float, relax: float, max_strain: float,
            seed: int, runs: int) -> dict:
    """G_xy averaged over ``runs`` independent tissues (seeds seed, seed + 1, ...), and the
    yield stress from the shear ramp of the first one."""
    import vertexflow as vf
    from vertexflow.rheology import ramp_shear, step_shear

    moduli = []
    for k in range(runs):
        sim = steady_state(beta, cells, steady, seed + k)
        if k == 0:
            steady_obs = sim.measure()
            start = sim.tissue.copy()
            step0 = sim.step
        moduli.append(step_shear(sim, strain=0.01, relax=relax, window=relax).G_xy)
    ramp_sim = vf.Simulation(start, sim.model, record_every=100, step=step0)
    ramp = ramp_shear(ramp_sim, strain_step=0.01, relax=relax, max_strain=max_strain)
    moduli = np.array(moduli)
    err = moduli.std(ddof=1) / np.sqrt(runs) if runs > 1 else 0.0
    return {"beta": beta, "G_xy": float(moduli.mean()), "G_xy_err": float(err),
            "G_xy_runs": runs, "yield_stress": ramp.yield_stress,
            "yield_strain": ramp.yield_strain, "G_ramp": ramp.G_xy, "q": steady_obs["q"],
            "psi6": steady_obs["psi6"], "Z": steady_obs["Z"], "k_T1": steady_obs["k_T1"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=100)
    parser.add_argument("--betas", type=float, nargs="+",
                        default=[round(b, 3) for b in np.arange(0.0, 0.5001, 0.025)])
    parser.add_argument("--steady", type=float, default=1000.0,
                        help="time to steady state before shearing (default 1000 = 1e5 steps)")
    parser.add_argument("--relax", type=float, default=100.0)
    parser.add_argument("--max-strain", type=float, default=3.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--runs", type=int, default=8,
                        help="independent tissues averaged for G_xy (mean +- standard error)")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--out", default=".", help="folder for fig1e.csv and fig1e.png")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    start = time.time()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        jobs = [pool.submit(measure, b, args.cells, args.steady, args.relax, args.max_strain,
                            args.seed, args.runs) for b in args.betas]
        rows = []
        for job in jobs:
            rows.append(job.result())
            r = rows[-1]
            print(f"beta {r['beta']:.3f}: G_xy = {r['G_xy']:.5f} +- {r['G_xy_err']:.5f}, "
                  f"sigma_yield = {r['yield_stress']:.5f}  ({time.time() - start:.0f} s)",
                  flush=True)

    with open(out / "fig1e.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"\n{'beta':>6} {'G_xy':>10} {'err':>9} {'sigma_yield':>12} {'q':>7} {'psi6':>6} {'Z':>6}")
    for r in rows:
        print(f"{r['beta']:>6.3f} {r['G_xy']:>10.5f} {r['G_xy_err']:>9.5f} "
              f"{r['yield_stress']:>12.5f} {r['q']:>7.3f} {r['psi6']:>6.3f} {r['Z']:>6.3f}")

    from matplotlib.figure import Figure

    beta = np.array([r["beta"] for r in rows])
    fig = Figure(figsize=(5, 3.5), dpi=120)
    ax = fig.subplots()
    ax.errorbar(beta, [r["G_xy"] for r in rows], yerr=[r["G_xy_err"] for r in rows],
                marker="o", ms=4, capsize=2,
                label=rf"$G_{{xy}}$ (step strain 0.01, {args.runs} runs)")
    ax.plot(beta, [r["yield_stress"] for r in rows], "s-", ms=4,
            label=r"$\sigma_{\rm yield}$ (ramp maximum)")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0.37, color="gray", ls=":", label=r"paper: $\beta_3 \approx 0.37$")
    ax.set_xlabel(r"activity $\beta$")
    ax.set_ylabel(r"$G_{xy}$, $\sigma_{\rm yield}$  ($K_A A_0$)")
    ax.set_title(f"Fig. 1e, hexagonal start, $P_0 = 1$, N = {args.cells}", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig1e.png")
    print(f"\nwrote {out / 'fig1e.csv'} and {out / 'fig1e.png'} in {time.time() - start:.0f} s")


if __name__ == "__main__":
    main()
