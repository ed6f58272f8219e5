"""``vertexflow sweep`` (run a grid of points on Dask), ``vertexflow phase-diagram``
(Fig. 2a-f) and ``vertexflow curves`` (Fig. 1c-e) from a sweep folder."""

from __future__ import annotations

from ..errors import ParameterError
from ..validation import require_integer
from .media import image_path


def add_parsers(sub) -> dict:
    sweep = sub.add_parser(
        "sweep", help="run every point of a grid of parameters (TOML) on Dask",
        description="Run every point of the grid in a sweep file, one Dask task per point; "
                    "results in DIR/results.nc. Rerun the same command to resume.")
    sweep.add_argument("file", help="sweep file: [run], [grid] and [measure] tables (TOML)")
    sweep.add_argument("--out", required=True, help="folder of the sweep's results")
    sweep.add_argument("--scheduler", default=None,
                       help="address of a running Dask scheduler, e.g. tcp://127.0.0.1:8786 "
                            "(default: a local cluster of one worker per core)")
    sweep.add_argument("--workers", type=int, default=None,
                       help="workers of the local cluster (default: one per core)")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(handler=cmd_sweep)

    phase = sub.add_parser("phase-diagram", help="Fig. 2a-f from a sweep over beta and P0",
                           description="Heat maps of q, Z, G_xy, k_T1, psi6 over (P0, beta) "
                                       "with the theoretical beta_1(P0), and the phase map.")
    phase.add_argument("folder", help="sweep folder (its results.nc)")
    phase.add_argument("-o", "--out", default="phase_diagram.png",
                       help="image to write (default phase_diagram.png)")
    phase.set_defaults(handler=cmd_phase_diagram)

    curves = sub.add_parser("curves", help="Fig. 1c-e curves against beta from a sweep",
                            description="q, psi6, Z, k_T1, G_xy (and the yield stress) "
                                        "against beta, one curve per init.")
    curves.add_argument("folder", help="sweep folder (its results.nc)")
    curves.add_argument("-o", "--out", default="curves.png",
                        help="image to write (default curves.png)")
    curves.set_defaults(handler=cmd_curves)
    return {"sweep": sweep, "phase-diagram": phase, "curves": curves}


def cmd_sweep(args) -> int:
    from ..sweeps import load_sweep, run_sweep

    if args.workers is not None:
        require_integer("workers", args.workers, 1)
        if args.scheduler is not None:
            raise ParameterError("--workers sizes the local cluster; a cluster given by "
                                 "--scheduler has its own workers: drop one of the two")
    sweep = load_sweep(args.file)
    print(f"{sweep.n_points} points ({' x '.join(f'{len(v)} {k}' for k, v in sweep.grid.items())})"
          f" into {args.out}")
    report = run_sweep(sweep, args.out, scheduler=args.scheduler, workers=args.workers,
                       progress=not args.quiet)
    print(f"done: {report.done} of {sweep.n_points} points, {report.failed} failed "
          f"({report.ran} run now, {report.seconds:.0f} s); results in {report.path}")
    if report.failed:
        print("failed points keep their error in the variable 'error'; rerun the same command "
              "to retry them")
    return 0


def _draw(plot, args) -> int:
    """Draw ``plot(summary, results)`` of the sweep in ``args.folder`` into ``args.out``."""
    from ..sweeps import open_results, summary

    out = image_path(args.out)  # before the work
    results = open_results(args.folder)
    plot(summary(results), results).savefig(out)
    print(f"wrote {out}")
    return 0


def cmd_phase_diagram(args) -> int:
    from ..plot.sweeps import plot_phase_diagram
    from ..sweeps import PHASES
    from ..sweeps.phases import beta_1_curve

    return _draw(lambda s, results: plot_phase_diagram(
        s, PHASES, lambda P0: beta_1_curve(results, P0)), args)


def cmd_curves(args) -> int:
    from ..plot.sweeps import plot_curves

    return _draw(lambda s, results: plot_curves(s), args)
