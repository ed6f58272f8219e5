"""``vertexflow theory``: the paper's theory for one parameter set, as a table or JSON
(:func:`vertexflow.theory.table`)."""

from __future__ import annotations

import json

from .. import defaults, theory


def add_parsers(sub) -> dict:
    cmd = sub.add_parser(
        "theory", help="the single-cell and mean-field theory: R_h, beta_1, E_eff, q_min, G_aff",
        description="Print the stress-free hexagon, beta_1 (exact and incompressible), G_aff, "
                    "the free cell's edge collapse, and at --betas its equilibrium q, shortest "
                    "edge and smallest angle and q_min of E_eff (docs/theory.md).")
    cmd.add_argument("--p0", dest="P0", type=float, default=defaults.P0,
                     help=f"preferred perimeter P0 in sqrt(A0) (default {defaults.P0:g})")
    cmd.add_argument("--kp", dest="K_P", type=float, default=defaults.K_P,
                     help=f"perimeter modulus K_P in K_A A0 (default {defaults.K_P:g})")
    cmd.add_argument("--ka", dest="K_A", type=float, default=defaults.K_A,
                     help=f"area modulus K_A (default {defaults.K_A:g})")
    cmd.add_argument("--a0", dest="A0", type=float, default=defaults.A0,
                     help=f"preferred area A0 (default {defaults.A0:g})")
    cmd.add_argument("--betas", type=float, nargs="+", default=[0.21, 0.23, 0.25, 0.27],
                     help="activities of the q rows (default 0.21 0.23 0.25 0.27)")
    cmd.add_argument("--json", action="store_true", help="print one JSON object")
    cmd.set_defaults(handler=cmd_theory)
    return {"theory": cmd}


def _fmt(value) -> str:
    return "-" if value is None else f"{value:.6f}"


def cmd_theory(args) -> int:
    t = theory.table(K_P=args.K_P, P0=args.P0, K_A=args.K_A, A0=args.A0, betas=args.betas)
    if args.json:
        print(json.dumps(t, indent=2))
        return 0
    p = t["params"]
    print(f"theory at K_P = {p['K_P']:g}, P0 = {p['P0']:g}, K_A = {p['K_A']:g}, A0 = {p['A0']:g}"
          " (units: sqrt(A0), A0, K_A A0)")
    rows = [("stress-free hexagon radius R_h", t["R_h"]), ("its area A_h", t["A_h"]),
            ("its perimeter P_h", t["P_h"]), ("P0* = sqrt(8 sqrt 3 A0)", t["P0_star"]),
            ("beta_1 (exact)", t["beta_1"]), ("beta_1 (incompressible, K_P P0*(P0*-P0))",
                                              t["beta_1_incompressible"]),
            ("G_aff at beta = 0 (exact)", t["G_aff_0"]),
            ("2/3 G_aff at beta = 0 (the honeycomb's modulus)", t["G_nonaffine_0"]),
            ("G_aff at beta = 0 (incompressible)", t["G_aff_0_incompressible"]),
            ("edge collapse of the free cell, beta", t["edge_collapse_beta"])]
    for name, value in rows:
        print(f"  {name:<50} {value:.6f}")
    print(f"\n  {'beta':>8} {'q (free cell)':>14} {'L_min (phi=0)':>14} {'theta_M':>8} "
          f"{'q_min':>10} {'q_min (incompr.)':>17}")
    for r in t["betas"]:
        theta = "-" if r["theta_M"] is None else f"{r['theta_M']:.2f}"
        print(f"  {r['beta']:>8.4f} {_fmt(r['q_equilibrium']):>14} {_fmt(r['short_edge']):>14} "
              f"{theta:>8} {r['q_min']:>10.6f} {r['q_min_incompressible']:>17.6f}")
    return 0
