"""``vertexflow plot``, ``movie`` and ``export``: pictures, MP4 movies and ParaView meshes.

matplotlib and meshio are imported only when one of these commands runs.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ParameterError
from ..io import open_trajectory
from ..validation import require_integer
from ..plot.tissue import COLORS  # matplotlib itself is imported by the commands only


def add_parsers(sub) -> dict:
    plot = sub.add_parser("plot", help="draw a frame (or the observables, or ramps) to an image",
                          description="Draw a frame of a trajectory, or its observables, or "
                                      "(--ramps) activity ramps beside the theory.")
    plot.add_argument("path", nargs="+",
                      help="trajectory file (with --ramps: one or more activity ramps)")
    plot.add_argument("-o", "--output", default="snapshot.png", help="image file (default snapshot.png)")
    plot.add_argument("--frame", type=int, default=-1, help="frame index (default -1: the last)")
    plot.add_argument("--color", default="q", choices=COLORS, help="cell colouring (default q)")
    plot.add_argument("--bars", action="store_true", help="cell orientation bars")
    plot.add_argument("--t1", action="store_true", help="mark the T1s of the last k_T1 window")
    plot.add_argument("--no-rosettes", dest="rosettes", action="store_false",
                      help="do not mark vertices with Z_i > 3")
    plot.add_argument("--observables", action="store_true",
                      help="plot the time series of the recorded observables instead")
    plot.add_argument("--ramps", action="store_true",
                      help="activity ramps (vertexflow activity-ramp): q, L_min, edges per cell "
                           "and theta_M at the end of every plateau against beta, with the "
                           "single-cell theory (supplement Fig. S5)")
    plot.add_argument("--dpi", type=int, default=100,
                      help=f"resolution in dots per inch, 10 to {MAX_DPI} (default 100)")
    plot.set_defaults(handler=cmd_plot)

    movie = sub.add_parser("movie", help="render the frames into an MP4 movie",
                           description="Render a trajectory's frames into an MP4 (H.264).")
    movie.add_argument("path", help="trajectory file")
    movie.add_argument("-o", "--output", default="movie.mp4", help="MP4 file (default movie.mp4)")
    movie.add_argument("--fps", type=float, default=20.0, help="frames per second (default 20)")
    movie.add_argument("--stride", type=int, default=1, help="every N-th frame (default 1)")
    movie.add_argument("--color", default="q", choices=COLORS, help="cell colouring (default q)")
    movie.add_argument("--bars", action="store_true", help="cell orientation bars")
    movie.add_argument("--size", type=int, default=640,
                       help="width and height in pixels, 64 to 4096 (default 640)")
    movie.add_argument("--quiet", action="store_true", help="no progress bar")
    movie.set_defaults(handler=cmd_movie)

    export = sub.add_parser("export", help="frames as polygon meshes for ParaView (meshio)",
                            description="Write the frames as VTK (.vtu + .pvd) or XDMF meshes.")
    export.add_argument("path", help="trajectory file")
    export.add_argument("-o", "--output", default="export",
                        help="output path prefix (default export)")
    export.add_argument("--format", default="vtk", choices=("vtk", "xdmf"),
                        help="vtk: a .vtu per frame and a .pvd; xdmf: one .xdmf (default vtk)")
    export.add_argument("--stride", type=int, default=1,
                        help="every N-th of the selected frames (default 1)")
    export.add_argument("--frames", type=int, nargs="+", help="frame indices (default: all)")
    export.add_argument("--quiet", action="store_true", help="no progress bar")
    export.set_defaults(handler=cmd_export)
    return {"plot": plot, "movie": movie, "export": export}


#: Largest accepted --dpi (a 6.4 x 6 inch figure at 1000 dpi is 38 megapixels).
MAX_DPI = 1000


def image_path(output: str, option: str = "-o") -> Path:
    """The image file ``plot -o`` (or another command's ``option``) writes: a format
    matplotlib supports, named by the extension (PNG if there is none), in a folder that
    exists."""
    from matplotlib.backend_bases import FigureCanvasBase

    path = Path(output)
    if not path.suffix:
        path = path.with_name(path.name + ".png")
    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix[1:].lower() not in formats:
        raise ParameterError(f"{option} {output!r}: {path.suffix!r} is not an image format; use one "
                             f"of {', '.join('.' + f for f in sorted(formats))}")
    if not path.parent.is_dir():
        raise ParameterError(f"{option} {output!r}: the folder {str(path.parent)!r} does not exist; "
                             "create it first")
    return path


def cmd_plot(args) -> int:
    from matplotlib.figure import Figure

    from ..plot import plot_frame, plot_observables

    require_integer("--dpi", args.dpi, 10, MAX_DPI, "larger images take gigabytes")
    output = image_path(args.output)
    if args.ramps:
        from ..plot import plot_ramp_files

        plot_ramp_files(args.path).savefig(output, dpi=args.dpi)
        print(f"wrote {output}")
        return 0
    if len(args.path) > 1:
        raise ParameterError(f"{len(args.path)} files given; plot draws one trajectory (or, "
                             "with --ramps, several activity ramps)")
    with open_trajectory(args.path[0]) as traj:
        traj.verify()  # every checksum, so that damaged bytes anywhere are reported
        if args.observables:
            fig = plot_observables(traj)
        else:
            if not -traj.n_frames <= args.frame < traj.n_frames:
                raise ParameterError(
                    f"--frame {args.frame} is out of range: {args.path[0]!r} has {traj.n_frames} "
                    f"frames (use 0..{traj.n_frames - 1} or -1 for the last)"
                )
            fig = Figure(figsize=(6.4, 6))
            plot_frame(traj, args.frame, ax=fig.subplots(), color=args.color, bars=args.bars,
                       t1=args.t1, rosettes=args.rosettes)
        fig.savefig(output, dpi=args.dpi)
    print(f"wrote {output}")
    return 0


def cmd_movie(args) -> int:
    from ..plot import write_movie

    n = write_movie(args.path, args.output, fps=args.fps, stride=args.stride, color=args.color,
                    bars=args.bars, size=args.size, progress=not args.quiet)
    print(f"wrote {args.output} ({n} frames)")
    return 0


def cmd_export(args) -> int:
    from ..io.export import export_trajectory

    files = export_trajectory(args.path, args.output, format=args.format, stride=args.stride,
                              frames=args.frames, progress=not args.quiet)
    print(f"wrote {len(files)} file(s): {files[0]}{' ...' if len(files) > 1 else ''}")
    return 0
