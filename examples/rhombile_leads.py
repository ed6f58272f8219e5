"""The leads of the rhombile investigation (docs/rhombile.md), each as a small experiment.

1. ``noise``: vertex noise applied before or after the stress-free preparation, and q
   near the elongation onset (beta = 0.21 and 0.23, no T1s happen there).
2. ``z``: the Z cluster distance against the T1 rule: Z at cluster distances 0.01 and
   0.015 of the same final states, for the fixed rule (new length 1.5 Delta_T1) and the
   lengthening rule.
3. ``threshold``: Delta_T1 = 0.001 instead of 0.01 under the fixed rule.

Usage::

    python examples/rhombile_leads.py                 # all leads, N = 1000, about 10 min
    python examples/rhombile_leads.py --leads noise --cells 400

Prints one line per run and writes ``leads.csv`` into ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path


def run(lead: str, beta: float, cells: int, steps: int, seed: int, **options) -> dict:
    import vertexflow as vf
    from vertexflow.tissues import perturb
    from vertexflow.runner import model_from_config, prepared_tissue

    config = vf.RunConfig(cells=cells, beta=beta, seed=seed, steps=steps,
                          **{k: v for k, v in options.items() if k != "noise_first"})
    if options.get("noise_first"):  # the old order: noise, then the preparation
        tissue = vf.hexagonal(cells, noise=0.0)
        perturb(tissue, config.noise, seed)
        vf.prepare_stress_free(tissue, model_from_config(config))
    else:
        tissue, _ = prepared_tissue(config)
    sim = vf.Simulation(tissue, model_from_config(config), t1_rule=config.t1_rule,
                        t1_threshold=config.t1_threshold, record_every=1000)
    obs = sim.run(steps)
    return {"lead": lead, "beta": beta, "cells": cells, "steps": steps,
            "options": ";".join(f"{k}={v}" for k, v in sorted(options.items())),
            "q": obs["q"], "psi6": obs["psi6"], "Z_0.010": vf.coordination(tissue, 0.01),
            "Z_0.015": vf.coordination(tissue, 0.015), "flips": obs["n_T1"]}


def experiments(leads, cells: int, steps: int, seed: int):
    if "noise" in leads:
        for beta in (0.21, 0.23):
            for first in (True, False):
                yield "noise", beta, dict(noise_first=first)
    if "z" in leads:
        for beta in (0.25, 0.30, 0.40):
            for rule in ("fixed", "lengthening"):
                yield "z", beta, dict(t1_rule=rule)
    if "threshold" in leads:
        yield "threshold", 0.30, dict(t1_rule="fixed", t1_threshold=0.001)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--leads", nargs="+", default=["noise", "z", "threshold"])
    parser.add_argument("--cells", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--out", default="rhombile_leads")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    todo = list(experiments(args.leads, args.cells, args.steps, args.seed))
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(run, lead, beta, args.cells, args.steps, args.seed, **opts)
                   for lead, beta, opts in todo]
        rows = []
        for future in futures:
            row = future.result()
            rows.append(row)
            print("  ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                            for k, v in row.items()), flush=True)
    with (out / "leads.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"table: {out / 'leads.csv'}")


if __name__ == "__main__":
    main()
