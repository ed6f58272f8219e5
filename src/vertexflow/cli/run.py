"""``vertexflow run`` (simulate, or continue a run) and ``vertexflow info`` (inspect)."""

from __future__ import annotations

import json

import numpy as np

from ..analysis import OBSERVABLES
from ..io import open_trajectory
from ..runner import resume_run, start_run
from .. import defaults
from .common import add_run_options, config_values, print_json, run_config


def add_parsers(sub) -> dict:
    run = sub.add_parser("run", help="simulate a tissue and write a trajectory (HDF5)",
                         description="Simulate the active vertex model and write an HDF5 trajectory.")
    run.add_argument("--out", default="run.h5", help="trajectory file to write (default run.h5)")
    add_run_options(run)
    run.add_argument("--resume", action="store_true",
                     help="continue the run stored in --out up to --steps total steps")
    run.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument("--threads", type=int, default=defaults.THREADS,
                     help=f"threads of a tissue of at least {defaults.PARALLEL_MIN_CELLS} cells "
                          "(smaller ones use one); 0: all cores (default). Results are the "
                          "same bit for bit for any number")
    run.set_defaults(handler=cmd_run)

    info = sub.add_parser("info", help="print a trajectory's parameters and last observables",
                          description="Print the parameters and the last recorded observables.")
    info.add_argument("path", help="trajectory file")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    info.set_defaults(handler=cmd_info)
    return {"run": run, "info": info}


def cmd_run(args) -> int:
    from ..dynamics.simulation import check_threads

    check_threads(args.threads)  # before the preparation
    progress = not args.quiet
    if args.resume:
        given = config_values(args)
        steps = given.pop("steps", None)
        result = resume_run(args.out, steps=steps, progress=progress, overrides=given,
                            threads=args.threads)
    else:
        result = start_run(run_config(args), args.out, progress=progress,
                           overwrite=args.overwrite, log=print, threads=args.threads)
    obs = result.observables
    print(f"done: step {obs['step']} (time {obs['time']:g}), q = {obs['q']:.4f}, "
          f"psi6 = {obs['psi6']:.4f}, Z = {obs['Z']:.3f}, k_T1 = {obs['k_T1']:.3g}")
    print(f"results written to {result.path}  (inspect: vertexflow info {result.path})")
    return 0


def info_dict(path) -> dict:
    """The content of ``vertexflow info --json``."""
    with open_trajectory(path) as traj:
        traj.verify()  # every checksum, so that damaged bytes anywhere are reported
        out = dict(traj.last_observables())
        out.update({"params": traj.params, "model": traj.model.to_dict(), "seed": traj.seed,
                    "vertexflow_version": traj.version, "n_frames": traj.n_frames,
                    "n_records": int(traj.observables["step"].shape[0]),
                    "preparation": traj.preparation, "protocol": traj.protocol,
                    "path": str(path)})
    return out


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return json.dumps(np.round(np.asarray(value, dtype=float), 6).tolist())
    return str(value)


def cmd_info(args) -> int:
    data = info_dict(args.path)
    if args.json:
        print_json(data, indent=2)
        return 0
    print(f"{data['path']}  (vertexflow {data['vertexflow_version']}, seed {data['seed']}, "
          f"{data['n_records']} records, {data['n_frames']} frames)")
    print("\nparameters")
    for key, value in data["params"].items():
        if key == "t1_new_length" and value is None:
            value = f"{defaults.T1_NEW_LENGTH_FACTOR * data['params']['t1_threshold']:g} " \
                    f"({defaults.T1_NEW_LENGTH_FACTOR:g} t1_threshold)"
        print(f"  {key:<16}{_fmt(value)}")
    if data["protocol"]:
        print(f"\nprotocol {data['protocol'].get('kind')}")
        for key, value in data["protocol"].items():
            if key != "kind":
                print(f"  {key:<16}{_fmt(value)}")
    print("\nlast observables")
    for key in (name for name in OBSERVABLES if name in data):
        print(f"  {key:<16}{_fmt(data[key])}")
    if data["preparation"]:
        prep = data["preparation"]
        print(f"\nstress-free preparation: {prep['rounds']} round(s), max |sigma| = "
              f"{prep['max_abs_stress']:.2e}")
    return 0
