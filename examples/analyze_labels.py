"""A synthetic segmented movie from a simulation, analysed as microscopy (docs/labels.md).

1. simulate a fluid tissue (``vertexflow run``: Voronoi start, beta = 0.45, 100 cells);
2. rasterise every stored frame at ``--pixels`` pixels per cell length
   (:func:`vertexflow.tissues.labels.to_labels`) into a 3D TIFF of label images, as a
   segmentation (Cellpose) would give them, with the labels shuffled in every frame
   unless ``--tracked`` (so that the cells must be tracked by overlap);
3. analyse the stack as a user would (``vertexflow analyze-labels``), and compare the
   image observables with the simulation's own at the same steps: q, psi6, Z, and the
   T1 transitions seen between frames against the flips the simulation made.

Run:  python examples/analyze_labels.py --out labels_demo [--tracked]   (about 10 s)
Then: vertexflow info labels_demo/analysis.h5; vertexflow movie labels_demo/analysis.h5
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import vertexflow as vf
from vertexflow.cli.labels import analyze_labels
from vertexflow.config import RunConfig
from vertexflow.runner import start_run
from vertexflow.tissues.labels import to_labels


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="labels_demo", help="output folder")
    parser.add_argument("--cells", type=int, default=100)
    parser.add_argument("--beta", type=float, default=0.45)
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--frame-every", type=int, default=100)
    parser.add_argument("--pixels", type=float, default=20.0, help="pixels per cell length")
    parser.add_argument("--tracked", action="store_true",
                        help="keep the labels tracked (the cell index) instead of shuffling")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--figure", help="also draw a frame's pixels under its traced "
                                         "tissue into this image (docs/labels.png)")
    args = parser.parse_args(argv)
    import tifffile

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    config = RunConfig(init="voronoi", cells=args.cells, beta=args.beta, steps=args.steps,
                       seed=args.seed, record_every=args.frame_every,
                       frame_every=args.frame_every)
    start_run(config, out / "run.h5", overwrite=True)

    gen = np.random.default_rng(args.seed)
    with vf.open_trajectory(out / "run.h5") as run:
        frames = []
        for i in range(run.n_frames):
            image = to_labels(run.frame(i), args.pixels)
            if not args.tracked:
                image = np.concatenate([[0], gen.permutation(args.cells) + 1])[image]
            frames.append(image.astype(np.uint16))
        sim = run.observables
        flips = run.t1_log
        dt_frame = float(run.frame_times[1] - run.frame_times[0])
    tifffile.imwrite(out / "movie.tif", np.stack(frames), photometric="minisblack")
    movie = analyze_labels([str(out / "movie.tif")], out / "analysis.h5",
                           pixel_size=1 / args.pixels, frame_interval=dt_frame, overwrite=True)
    with vf.open_trajectory(out / "analysis.h5") as traj:
        img = traj.observables

    print(f"{movie.n_frames} frames of {args.cells} cells at {args.pixels:g} pixels per cell "
          f"length ({'tracked' if args.tracked else 'shuffled'} labels), "
          f"{np.mean([t.n_cells for t in movie.tissues]):.0f} cells a frame away from the "
          "image edge")
    print(f"{'':10}{'simulation':>12}{'image':>10}{'mean |diff|':>13}")
    for name in ("q", "psi6", "Z"):
        a, b = sim[name], img[name]
        print(f"{name:10}{a.mean():12.4f}{b.mean():10.4f}{np.abs(a - b).mean():13.4f}")
    flipped = {frozenset(c) for c in flips.cells.tolist()}
    seen = {frozenset(c) for c in movie.t1.cells.tolist()}
    print(f"T1s: the simulation flipped {len(flips.step)} edges ({len(flipped)} distinct cell "
          f"quartets); the images show {len(movie.t1.step)} neighbour exchanges "
          f"({len(seen)} distinct quartets)", end="")
    if args.figure:
        draw(frames, movie, 1 / args.pixels, args.figure)
    if args.tracked:  # the track ids are the labels, cell index + 1
        seen = {frozenset(i - 1 for i in q) for q in seen}
        print(f", {len(seen & flipped)} of them among the simulation's flips")
    else:
        print(" (run with --tracked to compare them with the simulation's flips)")

def draw(frames, movie, pixel_size: float, path) -> None:
    """The last frame with a T1: its label image (shuffled colours), the traced tissue's
    edges over it, and the T1s seen in it (crosses)."""
    from matplotlib.figure import Figure

    f = int(movie.t1.step[-1]) if len(movie.t1.step) else movie.n_frames - 1
    image, tissue = frames[f], movie.tissues[f]
    fig = Figure(figsize=(4.2, 4.2))
    ax = fig.add_axes([0.01, 0.01, 0.98, 0.93])
    colours = np.random.default_rng(0).random(int(image.max()) + 1)
    colours[0] = np.nan
    h, w = image.shape
    ax.imshow(colours[image], origin="lower", cmap="Pastel1", interpolation="nearest",
              extent=(0, w * pixel_size, 0, h * pixel_size))
    edges = tissue.edges
    segments = np.stack([tissue.positions[tissue.he_src[edges]],
                         tissue.positions[tissue.he_tgt[edges]]], axis=1)
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection(segments, colors="k", linewidths=0.8))
    ax.plot(*tissue.positions[tissue.vertex_degrees() >= 3].T, ".", color="k", ms=2)
    here = movie.t1.step == f
    ax.plot(*movie.t1.xy[here].T, "x", color="red", ms=9, mew=2)
    ax.set_title(f"frame {f}: pixels, traced tissue, T1s (x)", fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    fig.savefig(path, dpi=80)


if __name__ == "__main__":
    main()
