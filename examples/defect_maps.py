"""Main text Fig. 3 and the supplement's stress and flow maps around +-1/2 defects, at
reduced size (supplement Sec. V).

A hexagonal tissue of ``--cells`` cells (P0 = 1, K_P = 0.02, beta = ``--beta``) is
prepared stress-free and run for ``--warmup`` time units to steady state, then for
``--time`` more with a frame every ``--frame-every`` steps; the defects of every frame
after the warm-up are averaged in their own frames by
:func:`vertexflow.analysis.defects.analyze_defects` (stress fluctuation, cell flow, T1
rate over the window tau = 200 before each frame).  The script then prints the numbers
docs/defects.md records:

* how many defects were averaged, and the defects per cell;
* the flow at the core of a +1/2 defect along its axis (+x is its tail: v_x < 0 means the
  cells at the core move towards the head), and the mean displacement of +1/2 defects
  between frames along their axis (each defect matched to the nearest +1/2 of the next
  frame within ``--match`` length units);
* sigma_iso - <sigma_iso> on the head side (x < 0) and the tail side (x > 0) within 3
  length units of a +1/2 core, and at the core of a -1/2 defect;
* chi at the core against chi far from it (|x| > 4), for both charges, and, finer than
  chi's disc of radius r_c, the density of T1s at distance r from the cores (window tau
  before each frame, every 10th frame) relative to its value far away;
* pair annihilations and creations: a +1/2 and a -1/2 closer than ``--match`` that both
  have no defect of their charge within ``--match`` in the next (previous) frame.

Usage::

    python examples/defect_maps.py                 # N = 400, about 20 min of one core
    python examples/defect_maps.py --cells 100 --time 200 --warmup 100   # a quick look

Writes into ``--out`` (default ``defect_maps_out``): ``run.h5`` (the trajectory),
``defects.nc`` (the dataset), ``defect_maps.png`` and ``defect_detection.png`` (the last
frame), ``numbers.json``.  ``--reuse`` takes the existing ``run.h5`` (and ``defects.nc``,
if there) instead of simulating (and analysing) again.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np


def simulate(out: Path, args) -> Path:
    from vertexflow.config import RunConfig
    from vertexflow.runner import start_run

    path = out / "run.h5"
    steps = int(round((args.warmup + args.time) / 0.01))
    config = RunConfig(cells=args.cells, beta=args.beta, P0=1.0, steps=steps, seed=args.seed,
                       record_every=100, frame_every=args.frame_every)
    start_run(config, path, progress=True, overwrite=True)
    return path


def core_numbers(ds) -> dict:
    """The readings of the maps: core flow, stress on the head and tail side, T1 hotspots."""
    x, y = np.meshgrid(ds["x"].values, ds["y"].values)
    r = np.hypot(x, y)
    c = len(ds["x"]) // 2
    out = {}
    for index, charge in enumerate(ds["charge"].values):
        name = "+1/2" if charge > 0 else "-1/2"
        chi = ds["chi"].values[index]
        out[name] = {
            "n_defects": int(ds["n_defects"].values[index]),
            "v_core": [float(ds["vx"].values[index, c, c]), float(ds["vy"].values[index, c, c])],
            "speed_max": float(np.nanmax(np.hypot(ds["vx"].values[index],
                                                  ds["vy"].values[index]))),
            "chi_core": float(chi[c, c]),
            "chi_far": float(np.nanmean(chi[r > 4])),
        }
        if "sigma_iso" in ds:
            s = ds["sigma_iso"].values[index]
            out[name].update({
                "sigma_core": float(s[c, c]),
                "sigma_head_side": float(np.nanmean(s[(r < 3) & (x < -0.5)])),
                "sigma_tail_side": float(np.nanmean(s[(r < 3) & (x > 0.5)])),
                "sigma_min_at": [float(x.ravel()[np.nanargmin(s)]), float(y.ravel()[np.nanargmin(s)])],
                "sigma_range": [float(np.nanmin(s)), float(np.nanmax(s))],
            })
    return out


def t1_profile(ds, traj, every: int = 10, edges=np.arange(0.0, 5.01, 0.25)) -> dict:
    """T1 density at distance r from the +-1/2 cores, over the window tau before each
    frame (every ``every``-th frame), relative to its mean over 4 < r < 5."""
    from vertexflow.analysis.defects import _counted_t1s

    times, xy = _counted_t1s(traj.t1_log)
    box = traj.frame(-1).box
    f_of, k_of = ds["defect_frame"].values, ds["defect_charge"].values
    pos = np.stack([ds["defect_x"].values, ds["defect_y"].values], axis=1)
    frame_time = dict(zip(ds["frame"].values, ds["frame_time"].values))
    tau = ds.attrs["tau"]
    out = {"r_mid": list(0.5 * (edges[1:] + edges[:-1]))}
    for charge, name in ((0.5, "+1/2"), (-0.5, "-1/2")):
        hist = np.zeros(len(edges) - 1)
        for f in ds["frame"].values[::every]:
            t = frame_time[f]
            near = box.displacement(pos[(f_of == f) & (k_of == charge)][:, None],
                                    xy[(times > t - tau) & (times <= t)][None])
            hist += np.histogram(np.hypot(near[..., 0], near[..., 1]), edges)[0]
        density = hist / (np.pi * (edges[1:] ** 2 - edges[:-1] ** 2))
        far = density[(edges[:-1] >= 4.0)].mean()
        out[name] = [float(v) for v in np.round(density / far, 3)]
    return out


def axis_profile(ds, name: str) -> dict:
    """``name`` along the defect axis (y = 0) at x = -4 ... 4."""
    c = len(ds["y"]) // 2
    xs = ds["x"].values
    pick = [int(np.argmin(np.abs(xs - x))) for x in np.arange(-4.0, 4.01, 1.0)]
    return {"x": [round(float(xs[i]), 2) for i in pick],
            **{("+1/2" if k > 0 else "-1/2"): [float(ds[name].values[j, c, i]) for i in pick]
               for j, k in enumerate(ds["charge"].values)}}


def tracking(ds, box_sides, match: float) -> dict:
    """+1/2 displacements along their axis between consecutive frames, and pair
    annihilations and creations (see the module docstring)."""
    frames = ds["frame"].values
    times = dict(zip(frames, ds["frame_time"].values))
    f_of = ds["defect_frame"].values
    k_of = ds["defect_charge"].values
    pos = np.stack([ds["defect_x"].values, ds["defect_y"].values], axis=1)
    psi = ds["defect_orientation"].values
    L = np.asarray(box_sides)

    def dist(a, b):
        d = b[None, :, :] - a[:, None, :]
        d -= L * np.round(d / L)
        return d

    along, n_annihilated, n_created = [], 0, 0
    for f, g in zip(frames[:-1], frames[1:]):
        now, nxt = f_of == f, f_of == g
        dt = times[g] - times[f]
        for charge in (0.5, -0.5):
            a, b = now & (k_of == charge), nxt & (k_of == charge)
            if not (a.any() and b.any()):
                continue
            d = dist(pos[a], pos[b])
            r = np.hypot(d[..., 0], d[..., 1])
            if charge == 0.5:
                j = np.argmin(r, axis=1)
                ok = r[np.arange(len(j)), j] < match
                step = d[np.arange(len(j)), j][ok]
                axis = np.stack([np.cos(psi[a][ok]), np.sin(psi[a][ok])], axis=1)
                along += list(np.sum(step * axis, axis=1) / dt)
        for first, second, counter in ((now, nxt, "annihilated"), (nxt, now, "created")):
            plus, minus = first & (k_of == 0.5), first & (k_of == -0.5)
            if not (plus.any() and minus.any()):
                continue
            gone = {}
            for charge, sel in ((0.5, plus), (-0.5, minus)):
                other = second & (k_of == charge)
                if other.any():
                    d = dist(pos[sel], pos[other])
                    gone[charge] = np.hypot(d[..., 0], d[..., 1]).min(axis=1) >= match
                else:
                    gone[charge] = np.ones(int(sel.sum()), dtype=bool)
            d = dist(pos[plus], pos[minus])
            close = np.hypot(d[..., 0], d[..., 1]) < match
            pairs = np.argwhere(close & gone[0.5][:, None] & gone[-0.5][None, :])
            count = len({i for i, _ in pairs})
            if counter == "annihilated":
                n_annihilated += count
            else:
                n_created += count
    along = np.array(along)
    return {"plus_velocity_along_axis": float(along.mean()) if along.size else float("nan"),
            "plus_velocity_along_axis_err": float(along.std(ddof=1) / np.sqrt(along.size))
            if along.size > 1 else float("nan"),
            "plus_tracked_steps": int(along.size),
            "pair_annihilations": n_annihilated, "pair_creations": n_created,
            "frames": int(len(frames))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=400)
    parser.add_argument("--beta", type=float, default=0.4)
    parser.add_argument("--warmup", type=float, default=1000.0,
                        help="time to steady state (default 1000 = 1e5 steps)")
    parser.add_argument("--time", type=float, default=10000.0,
                        help="time analysed after the warm-up (default 10000)")
    parser.add_argument("--frame-every", type=int, default=200,
                        help="steps between frames (default 200 = 2 time units)")
    parser.add_argument("--match", type=float, default=1.0,
                        help="tracking radius of defects between frames (default 1)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default="defect_maps_out")
    parser.add_argument("--reuse", action="store_true",
                        help="take run.h5 (and defects.nc) from --out instead of computing them")
    parser.add_argument("--dpi", type=int, default=50, help="resolution of the figures")
    args = parser.parse_args()

    import xarray as xr

    import vertexflow as vf
    from vertexflow.analysis.defects import analyze_defects
    from vertexflow.analysis.nematic import find_defects, nematic_field
    from vertexflow.plot.defects import plot_defect_detection, plot_defect_maps

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.time()
    path = out / "run.h5" if args.reuse else simulate(out, args)
    print(f"simulated in {time.time() - start:.0f} s")
    start = time.time()
    with vf.open_trajectory(path) as traj:
        frames = np.flatnonzero(traj.frame_times >= args.warmup).tolist()
        if args.reuse and (out / "defects.nc").exists():
            ds = xr.open_dataset(out / "defects.nc", engine="h5netcdf").load()
        else:
            ds = analyze_defects(traj, frames=frames, progress=True)
            ds.to_netcdf(out / "defects.nc", engine="h5netcdf")
        print(f"analysed {len(frames)} frames in {time.time() - start:.0f} s")
        last = traj.frame(frames[-1])
        field = nematic_field(last, ds.attrs["sigma"], ds.attrs["spacing"], ds.attrs["cutoff"])
        fig = plot_defect_detection(last, field, find_defects(field),
                                    title=f"N = {last.n_cells}, beta = {traj.model.beta:g}, "
                                          f"P0 = {traj.model.P0:g}, t = "
                                          f"{traj.frame_times[frames[-1]]:g}")
        fig.savefig(out / "defect_detection.png", dpi=args.dpi)
        profile = t1_profile(ds, traj)
    plot_defect_maps(ds).savefig(out / "defect_maps.png", dpi=args.dpi)
    numbers = {"cells": last.n_cells, "beta": float(ds.attrs.get("beta", args.beta)),
               "frames": len(frames), "defects": int(ds.sizes["defect"]),
               "defects_per_cell_per_frame": ds.sizes["defect"] / (len(frames) * last.n_cells),
               "attrs": {k: (v.tolist() if hasattr(v, "tolist") else v)
                         for k, v in ds.attrs.items() if k != "orientation_convention"},
               "maps": core_numbers(ds),
               "sigma_iso_along_axis": axis_profile(ds, "sigma_iso"),
               "vx_along_axis": axis_profile(ds, "vx"),
               "t1_density_vs_r": profile,
               "tracking": tracking(ds, (last.box.Lx, last.box.Ly), args.match)}
    (out / "numbers.json").write_text(json.dumps(numbers, indent=2))
    print(json.dumps(numbers, indent=2))


if __name__ == "__main__":
    main()
