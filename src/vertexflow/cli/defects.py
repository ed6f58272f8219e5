"""``vertexflow defects``: the topological defects of a trajectory's frames (supplement
Sec. V), their defect-centred maps of stress, flow and T1 rate as netCDF, and pictures.

xarray, h5netcdf and matplotlib are imported only when this command runs.
"""

from __future__ import annotations

import os

from .. import defaults
from ..errors import ParameterError
from ..io import open_trajectory
from ..io.files import StagedFile, real_path
from ..validation import require_integer
from .common import print_json
from .media import MAX_DPI, image_path


def add_parsers(sub) -> dict:
    p = sub.add_parser(
        "defects", help="topological defects of the cell orientation field, defect-centred maps",
        description="Find the +1/2 and -1/2 defects of the coarse-grained cell-shape nematic "
                    "field in each chosen frame and print them; average stress, flow and T1 "
                    "rate around them (supplement Sec. V, main text Fig. 3).")
    p.add_argument("path", help="trajectory file")
    p.add_argument("--frames", type=int, nargs="+",
                   help="frame indices, negative from the end (default: all)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", help="write the defects and the defect-centred maps as netCDF "
                                 "(e.g. defects.nc)")
    p.add_argument("--plot", help="image of the last chosen frame: cells, coarse-grained "
                                  "field and defects (e.g. defects.png)")
    p.add_argument("--maps", help="image of the defect-centred maps (e.g. maps.png)")
    p.add_argument("--sigma", type=float,
                   help=f"kernel width (default {defaults.DEFECT_SIGMA:g} cell lengths)")
    p.add_argument("--cutoff", type=float, default=defaults.DEFECT_CUTOFF,
                   help=f"kernel cut-off in units of sigma (default {defaults.DEFECT_CUTOFF:g})")
    p.add_argument("--spacing", type=float,
                   help=f"grid spacing (default {defaults.DEFECT_SPACING:g} cell lengths)")
    p.add_argument("--window", type=float,
                   help=f"side of the maps (default {defaults.DEFECT_WINDOW:g} cell lengths)")
    p.add_argument("--tau", type=float, default=defaults.DEFECT_T1_WINDOW,
                   help=f"window of the T1 rate before each frame "
                        f"(default {defaults.DEFECT_T1_WINDOW:g})")
    p.add_argument("--dpi", type=int, default=100,
                   help=f"resolution of the images, 10 to {MAX_DPI} (default 100)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=cmd_defects)
    return {"defects": p}


def netcdf_path(out: str, inputs, option: str = "--out") -> str:
    """The netCDF file ``option`` (``--out``) writes: in a folder that exists, not a
    folder, not one of ``inputs``, and a regular file if it exists (then it is replaced)."""
    real = real_path(out)
    if real.is_dir():
        raise ParameterError(f"{option} {out!r} is a folder; give a file name, e.g. "
                             f"{os.path.join(out, 'defects.nc')!r}")
    if not real.parent.is_dir():
        raise ParameterError(f"the folder {str(real.parent)!r} of {option} does not exist; "
                             "create it first")
    if any(real == real_path(p) for p in inputs):
        raise ParameterError(f"{option} {out!r} is a file this command reads or writes; choose "
                             "another file, e.g. defects.nc")
    if real.exists() and not real.is_file():
        raise ParameterError(f"{option} {out!r} is not a regular file; choose another file")
    return str(real)


def write_netcdf(ds, real: str) -> None:
    """Write ``ds`` (engine h5netcdf) under a hidden name, then rename it onto ``real``:
    a failed write leaves no partial file."""
    staged = StagedFile(real_path(real))
    try:
        ds.to_netcdf(staged.tmp, engine="h5netcdf")
        staged.promote()
    finally:
        staged.discard()


def frame_records(ds) -> list:
    """The defects of ``ds`` frame by frame: ``[{"frame", "step", "time", "defects"}]``."""
    frames = ds["defect_frame"].values
    columns = [ds[f"defect_{name}"].values for name in ("charge", "x", "y", "orientation")]
    out = []
    for f, step, time in zip(ds["frame"].values, ds["frame_step"].values,
                             ds["frame_time"].values):
        rows = frames == f
        defects = [{"charge": float(k), "x": float(x), "y": float(y), "orientation": float(o)}
                   for k, x, y, o in zip(*(c[rows] for c in columns))]
        out.append({"frame": int(f), "step": int(step), "time": float(time),
                    "defects": defects})
    return out


def _charge(k: float) -> str:
    return {0.5: "+1/2", -0.5: "-1/2"}.get(k, f"{k:+g}")


def cmd_defects(args) -> int:
    import numpy as np

    from ..analysis.defects import analyze_defects

    require_integer("--dpi", args.dpi, 10, MAX_DPI, "larger images take gigabytes")
    out = netcdf_path(args.out, [args.path]) if args.out else None
    images = {flag: image_path(value, flag) for flag, value in
              (("--plot", args.plot), ("--maps", args.maps)) if value}
    maps = bool(out or args.maps)
    with open_trajectory(args.path) as traj:
        ds = analyze_defects(traj, frames=args.frames, sigma=args.sigma, spacing=args.spacing,
                             cutoff=args.cutoff, window=args.window, tau=args.tau, maps=maps,
                             progress=not args.quiet)
        if "--plot" in images:
            _plot_frame(traj, int(ds["frame"].values[-1]), ds, images["--plot"], args.dpi)
    if out:
        write_netcdf(ds, out)
    if "--maps" in images:
        from ..plot.defects import plot_defect_maps

        plot_defect_maps(ds).savefig(images["--maps"], dpi=args.dpi)
    records = frame_records(ds)
    written = [str(p) for p in ([out] if out else []) + list(images.values())]
    if args.json:
        data = {"path": str(args.path), "frames": records,
                "parameters": {k: ds.attrs[k] for k in ("sigma", "cutoff", "r_cutoff", "spacing",
                                                       "window", "tau", "cell_length")},
                "orientation_convention": ds.attrs["orientation_convention"],
                "written": written}
        if maps:
            data["n_defects_averaged"] = {_charge(float(k)): int(n) for k, n in
                                          zip(ds["charge"].values, ds["n_defects"].values)}
        print_json(data, indent=2)
        return 0
    for rec in records:
        charges = np.array([d["charge"] for d in rec["defects"]])
        print(f"frame {rec['frame']} (step {rec['step']}, t = {rec['time']:g}): "
              f"{len(charges)} defects, "
              f"{np.count_nonzero(charges == 0.5)} at +1/2, {np.count_nonzero(charges == -0.5)} "
              "at -1/2")
        for d in rec["defects"]:
            print(f"  {_charge(d['charge'])}  x = {d['x']:8.3f}  y = {d['y']:8.3f}  "
                  f"psi = {np.degrees(d['orientation']):7.1f} deg")
    if maps:
        counts = ", ".join(f"{_charge(float(k))}: {int(n)}" for k, n in
                           zip(ds["charge"].values, ds["n_defects"].values))
        print(f"defect-centred maps averaged over {counts} defects")
    for path in written:
        print(f"wrote {path}")
    return 0


def _plot_frame(traj, frame: int, ds, output, dpi: int) -> None:
    from ..analysis.nematic import find_defects, nematic_field
    from ..plot.defects import plot_defect_detection
    from ..plot.tissue import frame_title

    tissue = traj.frame(frame)
    shape = traj.model.shape_tensor
    field = nematic_field(tissue, ds.attrs["sigma"], ds.attrs["spacing"], ds.attrs["cutoff"],
                          shape)
    fig = plot_defect_detection(tissue, field, find_defects(field),
                                title=f"frame {frame}: {frame_title(traj, frame)}",
                                shape_tensor=shape)
    fig.savefig(output, dpi=dpi)
