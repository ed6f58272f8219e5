"""Activity ramps of the small systems beside the theory (supplement Sec. II.C, Fig. S5;
Movies S4-S5).

Each system is built as ``vertexflow run --init NAME`` builds it (prepared stress-free if
periodic, then perturbed by the 0.01 vertex noise of ``--seed``), and beta is raised from
``--beta-start`` to ``--beta-end`` in steps of ``--dbeta``, relaxing ``--t-relax`` after
each step (the paper: 0.1 to 0.5, 0.004, 20000), with a vertex kick of ``--kick`` at the
start of every plateau (see :func:`vertexflow.dynamics.shape_ramp`: without it the
isotropic state survives past beta_1), and measuring q, L_min, the edges per cell,
theta_M and Z at the end of every plateau (:func:`vertexflow.dynamics.shape_ramp`).
Systems: ``single`` (one free cell), ``four`` (a free 2 x 2 cluster), ``four-periodic``
(the 2 x 2 periodic honeycomb) and ``sheet`` (a hexagonal sheet of ``--sheet-cells``,
relaxed ``--sheet-t-relax`` per plateau, by default 1000 as in Movie S1, since 20000 is
too long for a sheet here).

Usage::

    python examples/small_systems.py --out small            # everything, about 25 min on one core
    python examples/small_systems.py --out small --replot   # redraw from small/ramps.csv
    python examples/small_systems.py --systems single --seeds 1 2 3 --t-relax 2000

Writes into ``--out``: ``ramps.csv`` (one row per system, seed and beta, appended as
ramps finish), ``small_systems.png`` (q, L_min, edges per cell and theta_M against beta,
the first seed of each system, with the theory curves) and ``thresholds.csv`` (for every
ramp the first beta where q > 0.05, the elongation onset, and where the edges per cell
first fall below their starting value, the edge loss).  Discussed in docs/theory.md.
"""

from __future__ import annotations

import argparse
import csv
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from vertexflow import defaults

FIELDS = ("beta", "q", "L_min", "edges_per_cell", "theta_M", "Z", "n_T1")
SYSTEMS = {"single": ("single", 1), "four": ("four", 4), "four-periodic": ("four-periodic", 4),
           "sheet": ("hexagonal", None)}


def run_ramp(system: str, seed: int, betas, t_relax: float, cells: int, kick: float) -> dict:
    import vertexflow as vf
    from vertexflow.dynamics import shape_ramp
    from vertexflow.runner import prepared_tissue, simulation_from_config

    init, n = SYSTEMS[system]
    relax_steps = int(round(t_relax / defaults.DT))
    config = vf.RunConfig(init=init, cells=n or cells, beta=float(betas[0]), seed=seed,
                          record_every=relax_steps)
    tissue, _ = prepared_tissue(config)
    start = time.perf_counter()
    ramp = shape_ramp(simulation_from_config(tissue, config), betas, relax_steps, kick=kick,
                      seed=seed, stop_on_blow_up=True)
    return {"system": system, "seed": seed, "ramp": ramp, "seconds": time.perf_counter() - start}


def thresholds(ramp) -> tuple[float, float]:
    """(elongation onset, edge loss): the first beta with q > 0.05 and the first with
    fewer edges per cell than at the start of the ramp (nan if none)."""
    def first(mask):
        return float(ramp.beta[np.argmax(mask)]) if mask.any() else float("nan")
    return first(ramp.q > 0.05), first(ramp.edges_per_cell < ramp.edges_per_cell[0] - 1e-9)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="small_systems")
    parser.add_argument("--systems", nargs="+", default=list(SYSTEMS), choices=list(SYSTEMS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[1])
    parser.add_argument("--beta-start", type=float, default=defaults.SHAPE_RAMP_BETA_START)
    parser.add_argument("--beta-end", type=float, default=defaults.SHAPE_RAMP_BETA_END)
    parser.add_argument("--dbeta", type=float, default=defaults.SHAPE_RAMP_DBETA)
    parser.add_argument("--t-relax", type=float, default=defaults.SHAPE_RAMP_T_RELAX)
    parser.add_argument("--sheet-cells", type=int, default=100)
    parser.add_argument("--sheet-t-relax", type=float, default=1000.0)
    parser.add_argument("--kick", type=float, default=1e-3,
                        help="vertex noise added at the start of every plateau (default 1e-3)")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--replot", action="store_true",
                        help="run nothing: redraw the figure and thresholds from --out/ramps.csv")
    args = parser.parse_args()

    from vertexflow.dynamics import activity_betas

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    betas = activity_betas(args.beta_start, args.beta_end, args.dbeta)
    jobs = [(s, seed, betas, args.sheet_t_relax if s == "sheet" else args.t_relax, args.sheet_cells,
             args.kick)
            for s in args.systems for seed in args.seeds]
    results = load_ramps(out / "ramps.csv") if args.replot else run_all(args, jobs, out)
    report(args, results, out)


def load_ramps(path: Path) -> list[dict]:
    """The ramps stored in ``ramps.csv``, as run_all returns them."""
    from vertexflow.dynamics import ShapeRamp

    with path.open() as f:
        rows = list(csv.DictReader(f))
    keys = sorted({(r["system"], int(r["seed"])) for r in rows})
    results = []
    for system, seed in keys:
        mine = [r for r in rows if r["system"] == system and int(r["seed"]) == seed]
        ramp = ShapeRamp(*[np.array([float(r[k]) for r in mine]) for k in FIELDS])
        results.append({"system": system, "seed": seed, "ramp": ramp})
    return results


def run_all(args, jobs, out: Path) -> list[dict]:
    results = []
    with open(out / "ramps.csv", "w", newline="") as f, \
            ProcessPoolExecutor(max_workers=args.jobs) as pool:
        writer = csv.writer(f)
        writer.writerow(("system", "seed", *FIELDS))
        for future in as_completed([pool.submit(run_ramp, *job) for job in jobs]):
            r = future.result()
            results.append(r)
            for row in zip(*(getattr(r["ramp"], k) for k in FIELDS)):
                writer.writerow((r["system"], r["seed"], *row))
            f.flush()
            print(f"{r['system']} seed {r['seed']}: {r['seconds']:.0f} s"
                  + (f"; stopped: {r['ramp'].error}" if r["ramp"].error else ""), flush=True)
    return results


def report(args, results: list[dict], out: Path) -> None:
    results = [r for r in results if r["system"] in args.systems]
    results.sort(key=lambda r: (args.systems.index(r["system"]), r["seed"]))
    with open(out / "thresholds.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(("system", "seed", "elongation_onset", "edge_loss"))
        print(f"\n{'system':>14} {'seed':>4} {'q > 0.05 at':>12} {'edges lost at':>14}")
        for r in results:
            onset, loss = thresholds(r["ramp"])
            writer.writerow((r["system"], r["seed"], onset, loss))
            print(f"{r['system']:>14} {r['seed']:>4} {onset:>12.3f} {loss:>14.3f}")

    from vertexflow.plot import plot_shape_ramps

    first = {}
    for r in results:
        first.setdefault(r["system"], r["ramp"])
    labels = {"single": "single cell", "four": "four cells (free)",
              "four-periodic": "four cells (periodic)", "sheet": f"sheet, N = {args.sheet_cells}"}
    fig = plot_shape_ramps({labels[k]: v for k, v in first.items()})
    fig.savefig(out / "small_systems.png", dpi=110)
    print(f"wrote {out / 'ramps.csv'}, {out / 'thresholds.csv'} and {out / 'small_systems.png'}")


if __name__ == "__main__":
    main()
