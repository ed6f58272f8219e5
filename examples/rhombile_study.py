"""The rhombile regime (Fig. 1b-d of the paper) under each T1 rule, and a rhombile-crystal control.

For every T1 rule (``--rules``), activity beta (``--betas``) and seed (``--seeds``), a
hexagonal tissue of ``--cells`` cells at P0 = 1 (the paper's defaults otherwise) is
prepared stress-free, perturbed by the 0.01 vertex noise and run for ``--steps`` steps,
exactly as ``vertexflow run --t1-rule RULE --beta B --seed S`` does.  Observables are
recorded every ``--record-every`` steps; the table gives their means over the last
``--average`` steps (the steady state) and the values of the last record.  The rule name
``crystal`` is the control: a perfect rhombile crystal (3-fold and genuine 6-fold
vertices, ``vertexflow.rhombile``), prepared stress-free, perturbed by the same noise and
run at the same betas under the default T1 rule.

Usage::

    python examples/rhombile_study.py --out study            # every rule, 13 betas, N = 1000
    python examples/rhombile_study.py --rules lengthening --betas 0.26 0.3 0.32 0.4 --seeds 1 2 3 4 5

Writes into ``--out``: ``study.csv`` (one row per run, appended as runs finish, so that a
killed study resumes where it stopped), ``summary.csv`` (mean and standard error over
the seeds of each point), ``series_<rule>_<beta>_seed<S>.npz`` (time series and the final
tissue of each run), ``study.png`` (q, psi6, Z and k_T1 against beta, one curve per rule,
like Fig. 1c-d) and ``snapshot_<rule>_<beta>_seed<S>.png`` (the final tissue at
``--snapshot-beta`` for the first seed, the vertices of many-fold clusters in red).  The
numbers are discussed in docs/rhombile.md.
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from pathlib import Path

import numpy as np
from _resumable import load_rows, run_and_append

SERIES = ("q", "psi6", "Z", "k_T1")
COLUMNS = ("rule", "beta", "cells", "steps", "seed", *[f"{k}_mean" for k in SERIES],
           *[f"{k}_last" for k in SERIES], "psi6_merged_last", "flips", "flips_per_step",
           "seconds")
DEFAULT_BETAS = (0.20, 0.22, 0.24, 0.26, 0.28, 0.30, 0.32, 0.34, 0.36, 0.38, 0.40, 0.45, 0.50)


def run_point(rule: str, beta: float, cells: int, steps: int, seed: int, record_every: int,
              average: int, out: str, snapshot: bool) -> dict:
    """One (rule, beta) point: the run of ``vertexflow run``; returns its table row."""
    import vertexflow as vf
    from vertexflow.tissues import perturb
    from vertexflow.runner import model_from_config, prepared_tissue

    start = time.perf_counter()
    if rule == "crystal":  # the control: a perfect rhombile crystal, the default T1 rule
        config = vf.RunConfig(beta=beta, seed=seed, steps=steps, record_every=record_every)
        tissue = vf.rhombile(_crystal_shape(cells))
        vf.prepare_stress_free(tissue, model_from_config(config))
        perturb(tissue, config.noise, seed)
    else:
        config = vf.RunConfig(cells=cells, beta=beta, t1_rule=rule, seed=seed, steps=steps,
                              record_every=record_every)
        tissue, _ = prepared_tissue(config)
    sim = vf.Simulation(tissue, model_from_config(config), dt=config.dt,
                        t1_threshold=config.t1_threshold, t1_rule=config.t1_rule,
                        record_every=record_every, z_threshold=config.z_threshold)
    records = []
    for _ in range(steps // record_every):
        records.append(sim.run(record_every))
    series = {k: np.array([r[k] for r in records]) for k in (*SERIES, "time", "n_T1")}
    tail = series["time"] >= series["time"][-1] - average * config.dt
    name = f"{rule}_{beta:.3f}_seed{seed}"
    np.savez_compressed(Path(out) / f"series_{name}.npz", **series, positions=tissue.positions,
                        halfedges=np.stack([tissue.he_src, tissue.he_tgt, tissue.he_cell,
                                            tissue.he_next, tissue.he_twin], 1),
                        box=tissue.box.vector[:3])
    if snapshot:
        draw_snapshot(tissue, Path(out) / f"snapshot_{name}.png", f"{rule}, beta = {beta:g}")
    flips = int(series["n_T1"][-1])
    # psi6 of the final tissue without the bonds across collapsed edges (shorter than the
    # Z cluster distance): cells meeting only at a many-fold cluster are not neighbours
    merged = vf.psi6(tissue, min_bond_length=config.z_threshold)
    return {"rule": rule, "beta": beta, "cells": tissue.n_cells, "steps": steps, "seed": seed,
            **{f"{k}_mean": float(series[k][tail].mean()) for k in SERIES},
            **{f"{k}_last": float(series[k][-1]) for k in SERIES},
            "psi6_merged_last": merged, "flips": flips, "flips_per_step": flips / steps,
            "seconds": round(time.perf_counter() - start, 1)}


def _crystal_shape(cells: int) -> tuple[int, int]:
    """Honeycomb shape (nx, ny even) whose rhombile tiling has about ``cells`` cells."""
    n = max(2, int(round(np.sqrt(cells / 3.0))))
    return n, n + n % 2


def summarise(rows: list[dict]) -> list[dict]:
    """Per (rule, beta): the mean and standard error over seeds of every ``*_mean`` column
    (``sem`` is 0 for a single seed)."""
    out = []
    for rule, beta in sorted({(r["rule"], r["beta"]) for r in rows}):
        runs = [r for r in rows if r["rule"] == rule and r["beta"] == beta]
        row = {"rule": rule, "beta": beta, "seeds": len(runs)}
        for key in SERIES:
            values = np.array([r[f"{key}_mean"] for r in runs])
            row[key] = float(values.mean())
            row[f"{key}_sem"] = float(values.std(ddof=1) / np.sqrt(len(values))) if len(values) > 1 else 0.0
        out.append(row)
    return out


def plot(summary: list[dict], path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 6.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True).ravel()
    labels = {"q": "elongation q", "psi6": "hexatic order psi6", "Z": "coordination Z",
              "k_T1": "T1 rate k_T1 (non-repeated)"}
    for rule in sorted({r["rule"] for r in summary}):
        sub = [r for r in summary if r["rule"] == rule]
        seeds = max(r["seeds"] for r in sub)
        for ax, key in zip(axes, SERIES):
            ax.errorbar([r["beta"] for r in sub], [r[key] for r in sub],
                        yerr=[r[f"{key}_sem"] for r in sub], fmt="o-", ms=3, capsize=2,
                        label=rule if seeds == 1 else f"{rule} ({seeds} seeds)")
    for ax, key in zip(axes, SERIES):
        ax.set_ylabel(labels[key])
        for b in (0.20, 0.24, 0.37):  # the paper's beta_1, beta_2, beta_3
            ax.axvline(b, color="0.8", lw=0.8, zorder=0)
    axes[3].set_yscale("symlog", linthresh=1e-5)
    axes[3].set_ylim(bottom=0)
    for ax in axes[2:]:
        ax.set_xlabel("activity beta")
    axes[0].legend(fontsize=8)
    fig.suptitle("hexagonal start, P0 = 1, grey lines: the paper's beta_1, beta_2, beta_3", fontsize=9)
    fig.savefig(path, dpi=70)


def draw_snapshot(tissue, path: Path, title: str) -> None:
    """The tissue with orientation bars and the vertices of many-fold clusters in red."""
    from matplotlib.figure import Figure
    from vertexflow.plot import draw_tissue

    fig = Figure(figsize=(5, 5), layout="constrained")
    draw_tissue(tissue, ax=fig.add_subplot(), bars=True, colorbar=False, title=title)
    fig.savefig(path, dpi=60)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rules", nargs="+",
                        default=["fixed", "double", "lengthening", "energy", "crystal"],
                        help="T1 rules to compare; 'crystal' is the rhombile-crystal control")
    parser.add_argument("--betas", type=float, nargs="+", default=list(DEFAULT_BETAS))
    parser.add_argument("--cells", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--record-every", type=int, default=1000)
    parser.add_argument("--average", type=int, default=20_000,
                        help="steps at the end over which the table averages (default 20000)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1],
                        help="independent runs per point; the figure shows mean +- standard error")
    parser.add_argument("--snapshot-beta", type=float, default=0.30)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--out", default="rhombile_study")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = out / "study.csv"
    rows = load_rows(table, text_columns=("rule",))
    done = {(r["rule"], round(r["beta"], 6), int(r["seed"])) for r in rows}
    todo = [(rule, beta, seed) for seed in args.seeds for rule in args.rules for beta in args.betas
            if (rule, round(beta, 6), seed) not in done]
    todo.sort(key=lambda p: -p[1])  # the slow, flowing points first
    jobs = [(rule, beta, args.cells, args.steps, seed, args.record_every, args.average, str(out),
             abs(beta - args.snapshot_beta) < 1e-9 and seed == args.seeds[0])
            for rule, beta, seed in todo]
    run_and_append(table, COLUMNS, rows, args.workers, run_point, jobs, lambda row: (
        f"{row['rule']:12s} beta={row['beta']:.3f} seed={row['seed']}  "
        + "  ".join(f"{s}={row[f'{s}_mean']:.4g}" for s in SERIES)
        + f"  flips/step={row['flips_per_step']:.3g}  ({row['seconds']} s)"))
    summary = summarise(rows)
    with (out / "summary.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    plot(summary, out / "study.png")
    print(f"table: {table}\nsummary over seeds: {out / 'summary.csv'}\nfigure: {out / 'study.png'}")


if __name__ == "__main__":
    main()
