"""``vertexflow analyze-labels``: the observables of a segmented movie, as a trajectory.

The frames (label images: Cellpose masks, or membrane skeletons with ``--skeleton``)
become tissues with tracked cells (:func:`vertexflow.tissues.tracking.segment_movie`);
every frame is measured with the observables table (q, psi6, Z, k_T1, n_T1, mean area
and perimeter: :data:`vertexflow.analysis.OBSERVABLES`) and stored as one frame and one
record of a trajectory file (step = frame index, time = step * frame interval) with the
cells' track ids and the T1 transitions found between frames, so that ``info``,
``plot``, ``movie`` and ``export`` read it.  The observables that need a model (beta, the
energy, the stress, the vertex speed) have no meaning for images and are not stored.
docs/labels.md.
"""

from __future__ import annotations

import numpy as np

from .. import defaults
from ..analysis import OBSERVABLES, State, T1RateCounter, vertex_clusters
from ..io import TrajectoryWriter
from ..mesh import compute_geometry
from ..physics import T1Records, VertexModel
from ..tissues.labels import BORDERS
from ..tissues.tracking import TRACKING, read_movie, segment_movie
from ..validation import require_number

#: The observables of the table that images do not have (no model): not stored.
WITHOUT_MODEL = ("beta", "energy", "stress", "rms_speed")
#: The shape tensor of q of a segmented tissue (stored as the file's model's).
SHAPE_TENSOR = "edge"


def add_parsers(sub) -> dict:
    p = sub.add_parser(
        "analyze-labels", help="analyse a segmented movie (label images) into a trajectory",
        description="Turn label images (Cellpose masks, or membrane skeletons with "
                    "--skeleton) into tissues with tracked cells, measure q, psi6, Z and the "
                    "T1 rate of every frame, and write them as a trajectory that info, plot, "
                    "movie and export read.")
    p.add_argument("frames", nargs="+",
                   help="label images: a 3D TIFF stack, a folder of images, or image files "
                        "in frame order")
    p.add_argument("--pixel-size", dest="pixel_size", type=float, required=True,
                   help="side of a pixel in your length unit (e.g. micrometres)")
    p.add_argument("--out", default="analysis.h5", help="trajectory to write (default analysis.h5)")
    p.add_argument("--frame-interval", dest="frame_interval", type=float, default=1.0,
                   help="time between frames in your time unit (default 1)")
    p.add_argument("--border", default="drop", choices=BORDERS,
                   help="cells touching the image edge: drop them (default) or keep them")
    p.add_argument("--skeleton", action="store_true",
                   help="the images are membrane skeletons (Tissue Analyzer / EPySeg "
                        "handCorrection.tif: bright membranes, dark cells)")
    p.add_argument("--track", default="auto", choices=TRACKING,
                   help="follow cells by label (already tracked), by overlap, or auto "
                        "(by label if the labels are tracked; default)")
    p.add_argument("--max-gap", dest="max_gap", type=int, default=defaults.LABELS_MAX_GAP,
                   help=f"zero-valued lines up to this many pixels wide are membranes, given "
                        f"to the cells beside them (default {defaults.LABELS_MAX_GAP}; wider "
                        "gaps between masks: raise it)")
    p.add_argument("--min-overlap", dest="min_overlap", type=float,
                   default=defaults.TRACK_MIN_OVERLAP,
                   help=f"overlap tracking: the fraction of the smaller cell's pixels two "
                        f"cells of consecutive frames must share (default "
                        f"{defaults.TRACK_MIN_OVERLAP:g})")
    p.add_argument("--t1-min-pixels", dest="t1_min_pixels", type=float,
                   default=defaults.LABELS_T1_MIN_PIXELS,
                   help=f"a contact counts for T1s once its edge is this many pixels long "
                        f"(default {defaults.LABELS_T1_MIN_PIXELS:g})")
    p.add_argument("--t1-window", dest="t1_window", type=float, default=None,
                   help=f"window tau of the T1 rate k_T1, in your time unit (default "
                        f"{defaults.LABELS_T1_WINDOW_FRAMES} frame intervals)")
    p.add_argument("--defects", default=None,
                   help="netCDF file of the topological defects and their defect-centred "
                        "flow and T1 maps (vertexflow.analysis.analyze_defects; default: "
                        "beside --out, its name ending in _defects.nc, e.g. analysis_defects.nc)")
    p.add_argument("--no-defects", dest="no_defects", action="store_true",
                   help="do not look for defects")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(handler=cmd_analyze_labels)
    return {"analyze-labels": p}


def cmd_analyze_labels(args) -> int:
    from pathlib import Path

    from .defects import netcdf_path, write_netcdf

    defects = None
    if not args.no_defects:  # checked before the work
        out = Path(args.out)
        defects = netcdf_path(args.defects or str(out.with_name(out.stem + "_defects.nc")),
                              [args.out, *args.frames], "--defects")
    movie = analyze_labels(args.frames, args.out, pixel_size=args.pixel_size,
                           frame_interval=args.frame_interval, border=args.border,
                           skeleton=args.skeleton, track=args.track, t1_window=args.t1_window,
                           max_gap=args.max_gap, min_overlap=args.min_overlap,
                           t1_min_pixels=args.t1_min_pixels,
                           overwrite=args.overwrite, progress=not args.quiet)
    print(f"wrote {args.out}: {movie.n_frames} frames, "
          f"{sum(t.n_cells for t in movie.tissues) / movie.n_frames:.0f} cells a frame, "
          f"{len(movie.t1.step)} T1 transitions  (inspect: vertexflow info {args.out})")
    if defects:
        from ..analysis.defects import analyze_defects
        from ..io import open_trajectory

        with open_trajectory(args.out) as traj:
            ds = analyze_defects(traj, progress=not args.quiet)
        write_netcdf(ds, defects)
        counts = ", ".join(f"{int(n)} at {k:+g}" for k, n in
                           zip(ds["charge"].values, ds["n_defects"].values))
        print(f"wrote {defects}: defects ({counts}) with their defect-centred flow and T1 maps "
              f"(plot: vertexflow defects {args.out} --maps maps.png)")
    return 0


def analyze_labels(frames, out, pixel_size: float, frame_interval: float = 1.0,
                   border: str = "drop", skeleton: bool = False, track: str = "auto",
                   t1_window: float | None = None, max_gap: int = defaults.LABELS_MAX_GAP,
                   min_overlap: float = defaults.TRACK_MIN_OVERLAP,
                   t1_min_pixels: float = defaults.LABELS_T1_MIN_PIXELS, overwrite: bool = False,
                   progress: bool = False):
    """Analyse the segmented movie ``frames`` (anything
    :func:`~vertexflow.tissues.tracking.read_movie` reads) into the trajectory ``out``;
    return its :class:`~vertexflow.tissues.tracking.Movie`.

    ``border``, ``max_gap`` as in :func:`~vertexflow.tissues.labels.from_labels`, ``track``
    and ``min_overlap`` as in :func:`~vertexflow.tissues.tracking.segment_movie`, whose
    ``min_t1_length`` is ``t1_min_pixels``;
    ``t1_window`` (default :data:`~vertexflow.defaults.LABELS_T1_WINDOW_FRAMES` frame
    intervals) is the window tau of k_T1; Z counts vertices closer than
    :data:`~vertexflow.defaults.LABELS_Z_THRESHOLD_PIXELS` pixels as one cluster and
    averages over the clusters off the free boundary.
    """
    pixel_size = require_number("pixel_size", pixel_size, minimum=0, strict=True)
    frame_interval = require_number("frame_interval", frame_interval, minimum=0, strict=True)
    if t1_window is None:
        t1_window = defaults.LABELS_T1_WINDOW_FRAMES * frame_interval
    t1_window = require_number("t1_window", t1_window, minimum=0, strict=True)
    inputs = [] if isinstance(frames, np.ndarray) else [
        f for f in ([frames] if isinstance(frames, str) else frames) if isinstance(f, str)]
    images = read_movie(frames, skeleton)
    movie = segment_movie(images, pixel_size, frame_interval, border, track, min_overlap,
                          max_gap, t1_min_pixels, progress=progress)
    z_threshold = defaults.LABELS_Z_THRESHOLD_PIXELS * pixel_size
    params = {"source": " ".join(inputs) or "arrays", "n_frames": movie.n_frames,
              "pixel_size": pixel_size, "frame_interval": frame_interval, "border": border,
              "skeleton": bool(skeleton), "track": movie.tracking, "max_gap": max_gap,
              "min_overlap": min_overlap, "t1_min_pixels": t1_min_pixels,
              "t1_window": t1_window,
              "z_threshold": z_threshold, "shape_tensor": SHAPE_TENSOR,
              "steps": movie.n_frames - 1, "record_every": 1, "frame_every": 1}
    stored = [name for name in OBSERVABLES if name not in WITHOUT_MODEL]
    model = VertexModel(shape_tensor=SHAPE_TENSOR)
    n_tracks = int(max(ids.max() for ids in movie.ids)) + 1
    counter = T1RateCounter(n_tracks, t1_window)
    with TrajectoryWriter.create(out, movie.tissues[0], model, params, seed=0, frame_every=1,
                                 overwrite=overwrite, protocol={"kind": "labels"},
                                 inputs=inputs, observables=stored) as writer:
        for f, tissue in enumerate(movie.tissues):
            flips = T1Records(*(field[movie.t1.step == f] for field in movie.t1))
            counter.add(flips.time, flips.cells)
            state = State(tissue, model, compute_geometry(tissue, SHAPE_TENSOR), f,
                          float(movie.times[f]), float("nan"), z_threshold,
                          _FrameRate(counter, tissue.n_cells))
            values = {name: (interior_coordination(state) if name == "Z"
                             else OBSERVABLES[name].value(state)) for name in stored}
            writer.record(values, flips, tissue, cell_ids=movie.ids[f])
    return movie


class _FrameRate:
    """The T1 rate of one frame as the observables table reads it (``State.t1``): the
    counter's non-repeated T1s over its window, per cell of this frame."""

    def __init__(self, counter: T1RateCounter, n_cells: int):
        self.counter, self.n_cells = counter, n_cells

    def rate(self, time: float) -> float:
        return self.counter.rate(time) * self.counter.n_cells / self.n_cells

    @property
    def n_total(self) -> int:
        return self.counter.n_total


def interior_coordination(state: State) -> float:
    """Z of a tissue with a free boundary: the mean coordination of the vertex clusters
    (:func:`~vertexflow.analysis.vertex_clusters`) that hold no vertex of the free
    boundary (whose 2-fold vertices are not junctions); NaN if there is none."""
    tissue = state.tissue
    labels, coord = vertex_clusters(tissue, state.z_threshold, state.geometry)
    boundary = np.zeros(coord.size, dtype=bool)
    boundary[labels[tissue.he_src[tissue.he_cell < 0]]] = True
    if boundary.all():
        return float("nan")
    return float(np.mean(coord[~boundary]))

