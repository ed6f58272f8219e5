"""Fig. 1e of the paper at reduced size: long-time shear modulus G_xy and yield stress
sigma_yield against the activity beta, P0 = 1, hexagonal start.

Two sweeps (``vertexflow sweep``, on Dask, resumable): ``sweeps/fig1e_modulus.toml``
(G_xy of ``--runs`` independent tissues per beta, mean and standard error over them: single
small active tissues fluctuate strongly) and ``sweeps/fig1e_yield.toml`` (the yield stress,
the maximum of a quasi-static shear ramp from the steady state of the first tissue;
supplement Sec. I.C).  The options below override the files' values.

Usage::

    python examples/fig1e.py                  # N = 100 cells, 21 values of beta
    python examples/fig1e.py --cells 1000     # the paper's size (hours on two cores)

Writes the two sweep folders, ``fig1e.csv`` (the table, also printed) and ``fig1e.png``
into ``--out``; rerun the same command to continue an interrupted study.
"""

from __future__ import annotations

import argparse
import csv
import tomllib
from pathlib import Path

from vertexflow.sweeps import Sweep, open_results, run_sweep

HERE = Path(__file__).parent / "sweeps"


def sweep(name: str, args) -> Sweep:
    """The sweep file ``name`` with the values given on the command line."""
    data = tomllib.loads((HERE / name).read_text())
    run, grid, measure = data["run"], data["grid"], data["measure"]
    for key in ("cells", "steps"):
        if getattr(args, key) is not None:
            run[key] = getattr(args, key)
    if args.betas:
        grid["beta"] = args.betas
    if "seed" in grid:
        if args.runs is not None or args.seed != 1:
            grid["seed"] = list(range(args.seed, args.seed + (args.runs or len(grid["seed"]))))
    else:
        run["seed"] = args.seed
    for key, value in (("relax", args.relax), ("shear_window", args.relax),
                       ("max_strain", args.max_strain)):
        if value is not None and key in measure:
            measure[key] = value
    return Sweep.from_dict(data)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=None)
    parser.add_argument("--betas", type=float, nargs="+", default=None)
    parser.add_argument("--steps", type=int, default=None,
                        help="steps to steady state before shearing (default 1e5, t = 1000)")
    parser.add_argument("--relax", type=float, default=None)
    parser.add_argument("--max-strain", type=float, default=None)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--runs", type=int, default=None,
                        help="independent tissues averaged for G_xy (default 8)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--out", default=".", help="folder for the sweeps, fig1e.csv, fig1e.png")
    args = parser.parse_args()
    out = Path(args.out)

    for name, folder in (("fig1e_modulus.toml", "modulus"), ("fig1e_yield.toml", "yield")):
        report = run_sweep(sweep(name, args), out / folder, workers=args.workers, progress=True)
        print(f"{folder}: {report.done} points done, {report.failed} failed, {report.seconds:.0f} s")
    modulus, yielding = open_results(out / "modulus"), open_results(out / "yield")

    beta = modulus["beta"].values
    rows = [{"beta": float(b), "G_xy": float(modulus["G_xy_mean"].sel(beta=b)),
             "G_xy_err": float(modulus["G_xy_sem"].sel(beta=b)),
             "G_xy_runs": int(modulus["G_xy"].sel(beta=b).count()),
             "yield_stress": float(yielding["yield_stress"].sel(beta=b)),
             **{k: float(modulus[k].sel(beta=b).isel(seed=0)) for k in ("q", "psi6", "Z", "k_T1")}}
            for b in beta]
    with open(out / "fig1e.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"\n{'beta':>6} {'G_xy':>10} {'err':>9} {'sigma_yield':>12} {'q':>7} {'psi6':>6} {'Z':>6}")
    for r in rows:
        print(f"{r['beta']:>6.3f} {r['G_xy']:>10.5f} {r['G_xy_err']:>9.5f} "
              f"{r['yield_stress']:>12.5f} {r['q']:>7.3f} {r['psi6']:>6.3f} {r['Z']:>6.3f}")

    from matplotlib.figure import Figure

    fig = Figure(figsize=(5, 3.5), dpi=120)
    ax = fig.subplots()
    ax.errorbar(beta, [r["G_xy"] for r in rows], yerr=[r["G_xy_err"] for r in rows],
                marker="o", ms=4, capsize=2,
                label=rf"$G_{{xy}}$ (step strain 0.01, {rows[0]['G_xy_runs']} runs)")
    ax.plot(beta, [r["yield_stress"] for r in rows], "s-", ms=4,
            label=r"$\sigma_{\rm yield}$ (ramp maximum)")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0.37, color="gray", ls=":", label=r"paper: $\beta_3 \approx 0.37$")
    ax.set_xlabel(r"activity $\beta$")
    ax.set_ylabel(r"$G_{xy}$, $\sigma_{\rm yield}$  ($K_A A_0$)")
    cells = tomllib.loads(modulus.attrs["sweep"])["run"]["cells"]
    ax.set_title(f"Fig. 1e, hexagonal start, $P_0 = 1$, N = {cells}", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig1e.png")
    print(f"\nwrote {out / 'fig1e.csv'} and {out / 'fig1e.png'}")


if __name__ == "__main__":
    main()
