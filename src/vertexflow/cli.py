"""The ``vertexflow`` command line: ``run``, ``info``, ``shear step|ramp``, ``plot``,
``movie``, ``export`` and ``ramp`` (activity ramp).

Run ``vertexflow run --help`` for every option.  Parameters come from the defaults of
:class:`vertexflow.config.RunConfig`, then a TOML file (``--config``), then the
command line.  Errors print one line naming the problem and the fix and exit with 2.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .config import INITS, RunConfig, load_toml
from .errors import VertexflowError
from .geometry import SHAPE_TENSORS
from .topology import DEFAULT_T1_RULE, T1_RULES
from .plotting import COLORS
from .runner import (resume_activity_ramp, resume_ramp, resume_run, run_activity_ramp, run_ramp,
                     run_step_shear, start_run)
from .trajectory import open_trajectory


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors list the valid options."""

    def error(self, message):
        options = sorted({o for a in self._actions for o in a.option_strings if o.startswith("--")})
        hint = f"\nvalid options: {' '.join(options)}" if "unrecognized" in message else ""
        if "required: command" in message:
            hint = "\ncommands: run (simulate), info (inspect a trajectory); see vertexflow --help"
        self.exit(2, f"{self.prog}: error: {message}{hint}\n")


#: (option, RunConfig key, type, help) of every run parameter on the command line.
RUN_OPTIONS = (
    ("--init", "init", str, f"initial tissue: {', '.join(INITS)} (default hexagonal)"),
    ("--cells", "cells", int, "number of cells (default 1000; 1 for --init single)"),
    ("--beta", "beta", float, "active stress amplitude beta, sigma_act = -beta Q (default 0.3)"),
    ("--p0", "p0", float, "preferred perimeter P0 in sqrt(A0) (default 1)"),
    ("--ka", "ka", float, "area modulus K_A (default 1)"),
    ("--kp", "kp", float, "perimeter modulus K_P in K_A A0 (default 0.02)"),
    ("--a0", "a0", float, "preferred area A0 (default 1)"),
    ("--gamma", "gamma", float, "vertex friction gamma (default 1)"),
    ("--shape-tensor", "shape_tensor", str,
     f"shape tensor of the active stress: {', '.join(SHAPE_TENSORS)} (default edge)"),
    ("--dt", "dt", float, "time step in gamma/(K_A A0) (default 0.01)"),
    ("--steps", "steps", int, "total number of steps (default 100000)"),
    ("--record-every", "record_every", int, "record observables every N steps (default 100)"),
    ("--frame-every", "frame_every", int, "store a frame every N steps (default 1000)"),
    ("--t1-threshold", "t1_threshold", float, "T1 edge-length threshold Delta_T1 (default 0.01)"),
    ("--t1-rule", "t1_rule", str,
     f"T1 rule: {', '.join(T1_RULES)} (default {DEFAULT_T1_RULE}; see docs/rhombile.md)"),
    ("--t1-new-length", "t1_new_length", float, "length of a flipped edge (default 1.5 Delta_T1)"),
    ("--t1-window", "t1_window", float, "window tau of the T1 rate k_T1 (default 100)"),
    ("--z-threshold", "z_threshold", float, "vertex cluster distance for Z (default 0.01)"),
    ("--noise", "noise", float, "initial Gaussian vertex noise (default 0.01)"),
    ("--seed", "seed", int, "random seed (default: drawn and stored in the file)"),
)


def build_parser() -> argparse.ArgumentParser:
    """The parser; ``parser.subcommands`` maps each command to its own parser."""
    parser = _Parser(prog="vertexflow",
                     description="Simulate and analyse active vertex models of epithelial tissue.")
    from . import __version__

    parser.add_argument("--version", action="version", version=f"vertexflow {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, required=True)

    run = sub.add_parser("run", help="simulate a tissue and write a trajectory (HDF5)",
                         description="Simulate the active vertex model and write an HDF5 trajectory.")
    run.add_argument("--out", default="run.h5", help="trajectory file to write (default run.h5)")
    run.add_argument("--config", help="TOML file of run parameters (command-line values win)")
    for option, key, kind, text in RUN_OPTIONS:
        run.add_argument(option, dest=key, type=kind, default=None, help=text)
    run.add_argument("--no-prepare", dest="prepare", action="store_false", default=None,
                     help="skip the stress-free preparation of periodic tissues")
    run.add_argument("--resume", action="store_true",
                     help="continue the run stored in --out up to --steps total steps")
    run.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    run.add_argument("--quiet", action="store_true", help="no progress bar")

    info = sub.add_parser("info", help="print a trajectory's parameters and last observables",
                          description="Print the parameters and the last recorded observables.")
    info.add_argument("path", help="trajectory file")
    info.add_argument("--json", action="store_true", help="print one JSON object")
    shear = sub.add_parser("shear", help="shear modulus and yield stress (Lees-Edwards box)",
                           description="Shear a relaxed tissue in a Lees-Edwards box.")
    kinds = shear.add_subparsers(dest="protocol", parser_class=_Parser, required=True)
    step = kinds.add_parser(
        "step", help="step strain: long-time shear modulus G_xy",
        description="Average sigma_xy over --window, impose --strain, relax for --relax, "
                    "average again: G_xy = (<sigma_xy>_after - <sigma_xy>_before)/strain.")
    step.add_argument("--strain", type=float, default=0.01, help="step strain (default 0.01)")
    step.add_argument("--window", type=float, default=100.0,
                      help="averaging window before and after, time units (default 100)")
    ramp = kinds.add_parser(
        "ramp", help="quasi-static shear ramp: stress-strain curve, yield stress",
        description="Raise the strain by --strain-step, relax for --relax, record sigma_xy; "
                    "up to --max-strain. Reports the yield stress (max sigma_xy) and G_xy.")
    ramp.add_argument("--strain-step", type=float, default=0.01, help="default 0.01")
    ramp.add_argument("--max-strain", type=float, default=3.0, help="default 3")
    ramp.add_argument("--resume", action="store_true", help="continue the ramp stored in --out")
    for p, default_out in ((step, None), (ramp, "ramp.h5")):
        p.add_argument("source", nargs="?", help="trajectory whose last frame is sheared "
                       "(default: a new tissue from the run options below)")
        p.add_argument("--relax", type=float, default=100.0,
                       help="relaxation time after the strain step(s), time units (default 100)")
        p.add_argument("--out", default=default_out, help="trajectory file of the protocol"
                       + ("" if default_out is None else f" (default {default_out})"))
        p.add_argument("--json", action="store_true", help="print the result as one JSON object")
        p.add_argument("--overwrite", action="store_true", help="replace an existing --out")
        p.add_argument("--quiet", action="store_true", help="no progress bar")
        p.add_argument("--config", help="TOML run parameters of a new tissue")
        for option, key, kind, text in RUN_OPTIONS:
            p.add_argument(option, dest=key, type=kind, default=None, help=text)
        p.add_argument("--no-prepare", dest="prepare", action="store_false", default=None)
    plot = sub.add_parser("plot", help="draw a frame (or the observables) to an image",
                          description="Draw a frame of a trajectory, or its observables.")
    plot.add_argument("path", help="trajectory file")
    plot.add_argument("-o", "--output", default="snapshot.png", help="image file (default snapshot.png)")
    plot.add_argument("--frame", type=int, default=-1, help="frame index (default -1: the last)")
    plot.add_argument("--color", default="q", choices=COLORS, help="cell colouring (default q)")
    plot.add_argument("--bars", action="store_true", help="cell orientation bars")
    plot.add_argument("--t1", action="store_true", help="mark the T1s of the last k_T1 window")
    plot.add_argument("--no-rosettes", dest="rosettes", action="store_false",
                      help="do not mark vertices with Z_i > 3")
    plot.add_argument("--observables", action="store_true",
                      help="plot the time series of q, psi6, Z, k_T1, energy, stress instead")
    plot.add_argument("--dpi", type=int, default=100)

    movie = sub.add_parser("movie", help="render the frames into an MP4 movie",
                           description="Render a trajectory's frames into an MP4 (H.264).")
    movie.add_argument("path", help="trajectory file")
    movie.add_argument("-o", "--output", default="movie.mp4", help="MP4 file (default movie.mp4)")
    movie.add_argument("--fps", type=float, default=20.0)
    movie.add_argument("--stride", type=int, default=1, help="every N-th frame (default 1)")
    movie.add_argument("--color", default="q", choices=COLORS)
    movie.add_argument("--bars", action="store_true")
    movie.add_argument("--size", type=int, default=640, help="width and height in pixels")
    movie.add_argument("--quiet", action="store_true")

    export = sub.add_parser("export", help="frames as polygon meshes for ParaView (meshio)",
                            description="Write the frames as VTK (.vtu + .pvd) or XDMF meshes.")
    export.add_argument("path", help="trajectory file")
    export.add_argument("-o", "--output", default="export", help="output path prefix")
    export.add_argument("--format", default="vtk", choices=("vtk", "xdmf"))
    export.add_argument("--stride", type=int, default=1)
    export.add_argument("--frames", type=int, nargs="+", help="frame indices (default: all)")
    export.add_argument("--quiet", action="store_true")

    aramp = sub.add_parser("ramp", help="activity ramp: beta raised step by step (Movie S1)",
                           description="Raise beta by --dbeta from --beta-start to --beta-end, "
                                       "relaxing --t-relax after each step, in one trajectory.")
    aramp.add_argument("--beta-start", type=float, default=0.17)
    aramp.add_argument("--beta-end", type=float, default=0.5)
    aramp.add_argument("--dbeta", type=float, default=0.003)
    aramp.add_argument("--t-relax", type=float, default=1000.0)
    aramp.add_argument("--out", default="activity_ramp.h5")
    aramp.add_argument("--config", help="TOML run parameters")
    for option, key, kind, text in RUN_OPTIONS:
        if key not in ("beta", "steps"):
            aramp.add_argument(option, dest=key, type=kind, default=None, help=text)
    aramp.add_argument("--no-prepare", dest="prepare", action="store_false", default=None)
    aramp.add_argument("--resume", action="store_true", help="continue the ramp stored in --out")
    aramp.add_argument("--overwrite", action="store_true")
    aramp.add_argument("--quiet", action="store_true")
    parser.subcommands = {"run": run, "info": info, "shear step": step, "shear ramp": ramp,
                          "plot": plot, "movie": movie, "export": export, "ramp": aramp}
    return parser


def _command_line_values(args) -> dict:
    keys = [key for _, key, _, _ in RUN_OPTIONS] + ["prepare"]
    return {k: getattr(args, k) for k in keys if getattr(args, k, None) is not None}


def cmd_run(args) -> int:
    given = _command_line_values(args)
    if args.resume:
        if args.config:
            given = {**load_toml(args.config), **given}
        steps = given.pop("steps", None)
        result = resume_run(args.out, steps=steps, progress=not args.quiet, overrides=given)
    else:
        values = load_toml(args.config) if args.config else {}
        values.update(given)
        config = RunConfig.from_dict(values)
        result = start_run(config, args.out, progress=not args.quiet, overwrite=args.overwrite)
    obs = result.observables
    print(f"done: step {obs['step']} (time {obs['time']:g}), q = {obs['q']:.4f}, "
          f"psi6 = {obs['psi6']:.4f}, Z = {obs['Z']:.3f}, k_T1 = {obs['k_T1']:.3g}")
    print(f"results written to {result.path}  (inspect: vertexflow info {result.path})")
    return 0


def _shear_config(args) -> RunConfig | None:
    given = _command_line_values(args)
    if args.source is not None:
        if given or args.config:
            raise VertexflowError(
                f"{', '.join('--' + k.replace('_', '-') for k in given) or '--config'} "
                f"describe a new tissue, but {args.source!r} is given: its physics is used"
            )
        return None
    values = load_toml(args.config) if args.config else {}
    values.update(given)
    return RunConfig.from_dict(values)


def cmd_shear(args) -> int:
    progress = not args.quiet
    log = (lambda *a: None) if args.json else print
    if args.protocol == "step":
        result = run_step_shear(args.source, _shear_config(args), args.strain, args.relax,
                                args.window, args.out, progress, args.overwrite, log)
        if args.json:
            print(json.dumps(result.to_dict()))
        else:
            print(f"G_xy = {result.G_xy:.6g} +- {result.G_xy_err:.2g}  (strain {result.strain:g}; "
                  f"sigma_xy {result.sigma_before:.4g} -> {result.sigma_after:.4g})")
        return 0
    if args.resume:
        result = resume_ramp(args.out, progress)
    else:
        result = run_ramp(args.source, _shear_config(args), args.strain_step, args.relax,
                          args.max_strain, args.out, progress, args.overwrite, log)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(f"yield stress {result.yield_stress:.6g} at strain {result.yield_strain:g}; "
              f"G_xy (initial slope) = {result.G_xy:.6g}")
        print(f"stress-strain curve written to {args.out}")
    return 0


def cmd_plot(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import plot_frame, plot_observables

    with open_trajectory(args.path) as traj:
        if args.observables:
            fig = plot_observables(traj)
        else:
            if not -traj.n_frames <= args.frame < traj.n_frames:
                raise VertexflowError(
                    f"--frame {args.frame} is out of range: {args.path!r} has {traj.n_frames} "
                    f"frames (use 0..{traj.n_frames - 1} or -1 for the last)"
                )
            fig, ax = plt.subplots(figsize=(6.4, 6))
            plot_frame(traj, args.frame, ax=ax, color=args.color, bars=args.bars, t1=args.t1,
                       rosettes=args.rosettes)
        fig.savefig(args.output, dpi=args.dpi)
    print(f"wrote {args.output}")
    return 0


def cmd_movie(args) -> int:
    from .movie import write_movie

    n = write_movie(args.path, args.output, fps=args.fps, stride=args.stride, color=args.color,
                    bars=args.bars, size=args.size, progress=not args.quiet)
    print(f"wrote {args.output} ({n} frames)")
    return 0


def cmd_export(args) -> int:
    from .export import export_trajectory

    files = export_trajectory(args.path, args.output, format=args.format, stride=args.stride,
                              frames=args.frames, progress=not args.quiet)
    print(f"wrote {len(files)} file(s): {files[0]}{' ...' if len(files) > 1 else ''}")
    return 0


def cmd_ramp(args) -> int:
    if args.resume:
        result = resume_activity_ramp(args.out, progress=not args.quiet)
    else:
        values = load_toml(args.config) if args.config else {}
        values.update(_command_line_values(args))
        values.pop("beta", None)
        result = run_activity_ramp(RunConfig.from_dict(values), args.out, args.beta_start,
                                   args.beta_end, args.dbeta, args.t_relax,
                                   progress=not args.quiet, overwrite=args.overwrite)
    obs = result.observables
    print(f"done: beta = {obs['beta']:g} at step {obs['step']}; results written to {result.path}")
    return 0


def info_dict(path) -> dict:
    """The content of ``vertexflow info --json``."""
    with open_trajectory(path) as traj:
        out = traj.last_observables()
        out.update({"params": traj.params, "model": traj.model.to_dict(), "seed": traj.seed,
                    "vertexflow_version": traj.version, "n_frames": traj.n_frames,
                    "n_records": int(traj.observables["step"].shape[0]),
                    "preparation": traj.preparation, "path": str(path)})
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
        print(json.dumps(data, indent=2))
        return 0
    print(f"{data['path']}  (vertexflow {data['vertexflow_version']}, seed {data['seed']}, "
          f"{data['n_records']} records, {data['n_frames']} frames)")
    print("\nparameters")
    for key, value in data["params"].items():
        print(f"  {key:<16}{_fmt(value)}")
    print("\nlast observables")
    for key in ("step", "time", "strain", "q", "psi6", "Z", "k_T1", "n_T1", "energy", "stress",
                "mean_area", "mean_perimeter", "rms_speed"):
        print(f"  {key:<16}{_fmt(data[key])}")
    if data["preparation"]:
        prep = data["preparation"]
        print(f"\nstress-free preparation: {prep['rounds']} round(s), max |sigma| = "
              f"{prep['max_abs_stress']:.2e}")
    return 0


def main(argv=None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # report unknown options against the subcommand, listing its valid ones
        name = args.command + (f" {args.protocol}" if args.command == "shear" else "")
        parser.subcommands[name].error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        commands = {"run": cmd_run, "info": cmd_info, "shear": cmd_shear, "plot": cmd_plot,
                    "movie": cmd_movie, "export": cmd_export, "ramp": cmd_ramp}
        return commands[args.command](args)
    except VertexflowError as exc:
        print(f"vertexflow: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `vertexflow info --json run.h5 | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("\nvertexflow: interrupted; the trajectory keeps every recorded step: continue it "
              "with --resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
