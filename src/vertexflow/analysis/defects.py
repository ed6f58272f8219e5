"""Defect-centred averages over many defects and frames: the isotropic stress fluctuation,
the flow of the cell centres and the T1 rate per unit area around +1/2 and -1/2 defects,
each defect in its own frame (supplement Sec. V; main text Fig. 3).

Every quantity is seen from the defect: the vector from the core x_a of defect a to a
point r is ``rbar = R(-psi_a) (r - x_a)`` (minimum image in a periodic box), psi_a the
defect's orientation (:mod:`.nematic`), so that the +1/2 defect's tail points along +x.
With the Gaussian w of the nematic field (sigma, cut-off r_c = 3 sigma):

.. math::

    \\hat\\sigma_{iso}(x) = \\frac{\\sum_{J,a} w(x - \\bar r_{J,a})
        [\\sigma^{(J)}_{iso} - \\langle\\sigma_{iso}\\rangle]}{\\sum_{J,a} w(x - \\bar r_{J,a})},
    \\qquad
    \\hat v(x) = \\frac{\\sum_{J,a} w(x - \\bar r_{J,a}) R(-\\psi_a) v_J}
        {\\sum_{J,a} w(x - \\bar r_{J,a})},

    \\chi(x) = \\frac{\\sum_{a} \\#\\{T : |x - \\bar r_{T,a}| < r_c\\}}{\\pi r_c^2 \\sum_a \\tau_a},

with sigma_iso = (sigma_xx + sigma_yy)/2 of the Batchelor cell stress (positive in
tension) and <sigma_iso> its area-weighted mean over the frame (the tissue's), v_J the
velocity of the vertex mean of cell J (:func:`cell_velocities`), and T the T1s of the
window ``(t_a - tau_a, t_a]`` before the defect's frame, ``tau_a = min(tau, t_a - t_0)``
(t_0 the trajectory's first frame; repeated T1s of the same four cells are not counted,
as for k_T1).  When every ``tau_a = tau`` this is the supplement's chi averaged over the
defects.  The mean cell shape tensor in the defect's frame, ``R(-psi) Q_J R(psi)``, is
averaged the same way, for the local mean orientation lines of the figures.
"""

from __future__ import annotations

import numpy as np

from ..defaults import (DEFECT_CUTOFF, DEFECT_MAP_POINTS, DEFECT_MAX_KERNEL_RADIUS,
                        DEFECT_T1_WINDOW, DEFECT_WINDOW)
from ..errors import ParameterError
from ..mesh import Box, compute_geometry
from ..physics import cell_stress
from ..validation import require_integer, require_number
from .nematic import (Defects, Grid, cell_length, defect_lengths, find_defects, kernel_average,
                      kernel_sums, nematic_field)
from .t1_rate import T1RateCounter

#: The charges of the defect-centred maps, in the order of the ``charge`` coordinate.
CHARGES = (0.5, -0.5)

#: How the orientation of a defect points (stored with every result).
ORIENTATION_CONVENTION = (
    "psi by the supplement's formula (Sec. V); a +1/2 defect's psi points from its core "
    "along its tail, where the director is radial, away from its rounded head; a -1/2 "
    "defect's psi points along one of its three radial arms (modulo 2 pi/3); the maps' "
    "+x axis is psi"
)


def _check_trajectory(trajectory) -> None:
    needed = ("n_frames", "frame", "frame_times", "frame_steps", "t1_log", "model", "model_at",
              "cell_ids", "protocol")
    # looked up on the class, so that no property (a read of the file) is evaluated
    if not all(hasattr(type(trajectory), name) or name in getattr(trajectory, "__dict__", {})
               for name in needed):
        raise ParameterError(
            f"trajectory is a {type(trajectory).__name__}; expected an open trajectory "
            "(vf.open_trajectory(path))"
        )


def cell_velocities(trajectory, frame: int) -> np.ndarray:
    """Velocities ``v_J = d r_J / dt`` (n_cells, 2) of the vertex means r_J of the cells of
    ``frame`` of an open trajectory (length unit per time unit).

    Central difference ``(r_J(f+1) - r_J(f-1)) / (t_{f+1} - t_{f-1})`` over the stored
    neighbouring frames (one-sided at the first and last frame), the displacement taken
    as the minimum image in the later frame's box.  Cells are matched by their track ids
    (``trajectory.cell_ids``: the cell index in a simulation, the tracked identity in a
    segmented movie).  NaN where the velocity is unknown: a trajectory of one frame, or
    a cell missing from a neighbouring frame.
    """
    _check_trajectory(trajectory)
    n = trajectory.n_frames
    f = _frame_indices(trajectory, [frame])[0]
    lo, hi = max(f - 1, 0), min(f + 1, n - 1)
    tissue = trajectory.frame(f)
    out = np.full((tissue.n_cells, 2), np.nan)
    times = trajectory.frame_times
    span = float(times[hi] - times[lo])
    if lo == hi or not span > 0:
        return out
    ids = trajectory.cell_ids(f)
    before = _matching(ids, trajectory.cell_ids(lo))
    after = _matching(ids, trajectory.cell_ids(hi))
    known = (before >= 0) & (after >= 0)
    start = compute_geometry(trajectory.frame(lo)).centre[before[known]]
    later = trajectory.frame(hi)
    out[known] = later.box.displacement(start, compute_geometry(later).centre[after[known]]) / span
    return out


def _matching(ids, other) -> np.ndarray:
    """For every id of ``ids``, its index in ``other`` (-1 where it is missing)."""
    if len(other) == 0:
        return np.full(len(ids), -1)
    order = np.argsort(other, kind="stable")
    pos = np.minimum(np.searchsorted(other[order], ids), len(other) - 1)
    return np.where(other[order][pos] == ids, order[pos], -1)


def defect_frame(defects: Defects, box: Box, points) -> np.ndarray:
    """``rbar[a, J] = R(-psi_a) (r_J - x_a)`` (n_defects, n_points, 2): the points seen
    from every defect, in its own frame (minimum image in ``box``)."""
    d = box.displacement(defects.position[:, None, :], np.asarray(points, dtype=np.float64)[None])
    return rotate(d, -defects.orientation[:, None])


def rotate(vectors, angle) -> np.ndarray:
    """The vectors (..., 2) rotated counterclockwise by ``angle`` (broadcast over ...)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y = vectors[..., 0], vectors[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)


class DefectMaps:
    """Defect-centred averages of +1/2 and -1/2 defects, accumulated frame by frame
    (:meth:`add`), read with :meth:`dataset` (see the module docstring).

    Parameters
    ----------
    window : float
        Side of the square window around the core (tissue length unit).
    sigma, cutoff : float
        Gaussian width and cut-off radius r_c (tissue length unit) of the averages; the
        T1 rate counts T1s within r_c.
    points : int
        Nodes per side of the maps (odd, so that the core is a node).
    """

    def __init__(self, window: float, sigma: float, cutoff: float,
                 points: int = DEFECT_MAP_POINTS):
        window = require_number("window", window, minimum=0, strict=True)
        self.sigma = require_number("sigma", sigma, minimum=0, strict=True)
        self.cutoff = require_number("cutoff", cutoff, minimum=0, strict=True)
        points = require_integer("map_points", points, 3, 1001)
        if points % 2 == 0:
            raise ParameterError(f"map_points = {points}; expected an odd number (the core is "
                                 f"the middle node), e.g. {points + 1}")
        h = window / (points - 1)
        self.grid = Grid((-0.5 * window, -0.5 * window), h, h, 0.0, points, points, Box.free())
        if self.cutoff > DEFECT_MAX_KERNEL_RADIUS * h:
            raise ParameterError(
                f"window = {window:g} is too small for the kernel cut-off {self.cutoff:g}: "
                f"its {points} x {points} map would put the cut-off "
                f"{self.cutoff / h:.0f} nodes wide; use window >= "
                f"{self.cutoff * (points - 1) / DEFECT_MAX_KERNEL_RADIUS:.3g}")
        self.window = window
        shape = (len(CHARGES), points, points)
        # per charge: cell values (sigma_iso fluctuation, Q'_xx, Q'_xy), flow, T1 counts
        self._cells = (np.zeros(shape + (3,)), np.zeros(shape))
        self._flow = (np.zeros(shape + (2,)), np.zeros(shape))
        self._t1 = (np.zeros(shape + (1,)), np.zeros(shape))
        self.n_defects = np.zeros(len(CHARGES), dtype=np.int64)
        self.n_flow = np.zeros(len(CHARGES), dtype=np.int64)
        self.t1_time = np.zeros(len(CHARGES))
        self.has_stress = False

    def _near(self, rbar: np.ndarray) -> np.ndarray:
        return np.all(np.abs(rbar) < 0.5 * self.window + self.cutoff, axis=-1)

    def _sum(self, target, index, points, values, tophat=False) -> None:
        sums, weights = target
        kernel_sums(points, values, self.grid, self.sigma, self.cutoff, tophat,
                    sums[index], weights[index])

    def add(self, defects: Defects, box: Box, centres, q, sigma_iso=None, velocities=None,
            t1_xy=None, t1_span: float = 0.0) -> None:
        """Add the +-1/2 defects of one frame.

        ``centres`` (C, 2) and ``q`` (C, 2) (Q_xx, Q_xy) of the cells; ``sigma_iso`` (C,)
        the isotropic stress fluctuation sigma_iso - <sigma_iso> (None: no stress);
        ``velocities`` (C, 2) (NaN rows, or None: unknown); ``t1_xy`` (T, 2) the T1s of the
        window of duration ``t1_span`` before the frame.
        """
        centres = np.asarray(centres, dtype=np.float64)
        q = np.asarray(q, dtype=np.float64)
        if sigma_iso is not None:
            self.has_stress = True
        for index, charge in enumerate(CHARGES):
            sel = defects.select(charge)
            if len(sel) == 0:
                continue
            psi = sel.orientation[:, None]
            self.n_defects[index] += len(sel)
            rbar = defect_frame(sel, box, centres)
            near = self._near(rbar)
            qz = (q[:, 0] + 1j * q[:, 1])[None, :] * np.exp(-2j * psi)
            stress = np.zeros(centres.shape[0]) if sigma_iso is None else sigma_iso
            values = np.stack([np.broadcast_to(stress, qz.shape), qz.real, qz.imag], axis=-1)
            self._sum(self._cells, index, rbar[near], values[near])
            if velocities is not None:
                known = near & np.isfinite(velocities).all(axis=1)[None, :]
                if np.isfinite(velocities).any():
                    self.n_flow[index] += len(sel)
                vbar = rotate(np.broadcast_to(velocities, rbar.shape), -psi)
                self._sum(self._flow, index, rbar[known], vbar[known])
            if t1_xy is not None and t1_span > 0:
                self.t1_time[index] += len(sel) * float(t1_span)
                tbar = defect_frame(sel, box, t1_xy)
                close = self._near(tbar)
                self._sum(self._t1, index, tbar[close], np.ones((int(close.sum()), 1)),
                          tophat=True)

    def dataset(self):
        """The maps as an :class:`xarray.Dataset` over ``(charge, y, x)``: ``sigma_iso``
        (if stresses were given), ``vx``, ``vy``, ``Qxx``, ``Qxy``, ``chi``, and per charge
        ``n_defects``, ``n_defects_flow``, ``t1_time``."""
        import xarray as xr

        cells = kernel_average(*self._cells)
        flow = kernel_average(*self._flow)
        with np.errstate(invalid="ignore", divide="ignore"):
            chi = self._t1[0][..., 0] / (np.pi * self.cutoff ** 2 * self.t1_time[:, None, None])
        axis = self.grid.origin[0] + self.grid.dx * np.arange(self.grid.nx)
        dims = ("charge", "y", "x")
        data = {
            "vx": (dims, flow[..., 0], {"long_name": "flow velocity along the defect's axis"}),
            "vy": (dims, flow[..., 1], {"long_name": "flow velocity across the defect's axis"}),
            "Qxx": (dims, cells[..., 1], {"long_name": "mean cell shape tensor Q_xx"}),
            "Qxy": (dims, cells[..., 2], {"long_name": "mean cell shape tensor Q_xy"}),
            "chi": (dims, chi, {"long_name": "T1 rate per unit area"}),
            "n_defects": ("charge", self.n_defects, {"long_name": "defects averaged"}),
            "n_defects_flow": ("charge", self.n_flow,
                               {"long_name": "defects averaged in frames with known velocities"}),
            "t1_time": ("charge", self.t1_time,
                        {"long_name": "sum over defects of their T1 window tau_a"}),
        }
        if self.has_stress:
            data["sigma_iso"] = (dims, cells[..., 0],
                                 {"long_name": "isotropic stress fluctuation "
                                               "sigma_iso - <sigma_iso> (positive in tension)"})
        return xr.Dataset(data, coords={"charge": list(CHARGES), "y": axis, "x": axis})


def _frame_indices(trajectory, frames) -> list:
    n = trajectory.n_frames
    if n == 0:
        raise ParameterError("the trajectory holds no frames")
    if frames is None:
        return list(range(n))
    out = []
    for f in np.atleast_1d(frames).tolist():
        if isinstance(f, bool) or not isinstance(f, int) or not -n <= f < n:
            raise ParameterError(f"frame {f!r} is out of range: the trajectory has {n} frames; "
                                 f"use 0..{n - 1} (or negative indices from the end)")
        if f % n not in out:
            out.append(f % n)
    return out


def analyze_defects(trajectory, frames=None, sigma: float | None = None,
                    spacing: float | None = None, cutoff: float = DEFECT_CUTOFF,
                    window: float | None = None, map_points: int = DEFECT_MAP_POINTS,
                    tau: float = DEFECT_T1_WINDOW, maps: bool = True, stress: bool | None = None,
                    progress: bool = False):
    """Defects of the chosen frames of a trajectory and their defect-centred averages.

    Parameters
    ----------
    trajectory : Trajectory
        An open trajectory (:func:`vertexflow.open_trajectory`).
    frames : sequence of int, optional
        Frame indices (negative from the end); default every frame.
    sigma, spacing : float, optional
        Kernel width and grid spacing of the nematic field (tissue length unit); default
        0.75 and 0.5 cell lengths of the first chosen frame (:func:`.nematic.cell_length`).
    cutoff : float
        Kernel cut-off in units of sigma (default 3).
    window : float, optional
        Side of the defect-centred maps; default 10 cell lengths.
    map_points : int
        Nodes per side of the maps (odd).
    tau : float
        Window of the T1 rate chi before each frame (default 200, supplement Sec. V).
    maps : bool
        Compute the defect-centred maps (False: only the defects).
    stress : bool, optional
        Include the stress map (needs the trajectory's model).  Default: yes, except for
        a segmented movie (``vertexflow analyze-labels``), which has no model.
    progress : bool
        Show a progress bar over the frames.

    Returns
    -------
    xarray.Dataset
        Over ``frame`` (the chosen frame indices): ``frame_step``, ``frame_time``; over
        ``defect``: ``defect_frame``, ``defect_step``, ``defect_time``, ``defect_charge``,
        ``defect_x``, ``defect_y``, ``defect_orientation`` (radians) of every defect
        found; with ``maps``, the maps of :meth:`DefectMaps.dataset`.  Attributes:
        ``sigma``, ``spacing``, ``window`` (tissue length unit), ``cutoff`` (in sigmas)
        and ``r_cutoff`` (its radius), ``cell_length``, ``tau``, ``shape_tensor``,
        ``orientation_convention``.
    """
    import xarray as xr

    from .._progress import progress_bar

    _check_trajectory(trajectory)
    chosen = _frame_indices(trajectory, frames)
    tau = require_number("tau", tau, minimum=0, strict=True)
    if stress is None:
        stress = trajectory.protocol.get("kind") != "labels"
    shape_tensor = trajectory.model.shape_tensor
    first = trajectory.frame(chosen[0])
    length = cell_length(compute_geometry(first, shape_tensor))
    sigma, spacing, cutoff = defect_lengths(length, sigma, spacing, cutoff)
    window = (DEFECT_WINDOW * length if window is None
              else require_number("window", window, minimum=0, strict=True))
    averages = DefectMaps(window, sigma, cutoff * sigma, map_points) if maps else None
    steps, times = trajectory.frame_steps, trajectory.frame_times
    t1_times, t1_xy = _counted_t1s(trajectory.t1_log) if maps else (None, None)
    rows = []
    with progress_bar(len(chosen), progress, desc="defects", unit="frame") as bar:
        for f in chosen:
            tissue = first if f == chosen[0] else trajectory.frame(f)
            geom = compute_geometry(tissue, shape_tensor)
            found = find_defects(nematic_field(tissue, sigma, spacing, cutoff, geom=geom))
            rows += [(f, steps[f], times[f], k, p[0], p[1], o)
                     for k, p, o in zip(found.charge, found.position, found.orientation)]
            if maps and len(found):
                fluctuation = None
                if stress:
                    s = cell_stress(tissue, trajectory.model_at(int(steps[f])))
                    iso = 0.5 * (s[:, 0, 0] + s[:, 1, 1])
                    fluctuation = iso - np.sum(geom.area * iso) / np.sum(geom.area)
                t_now = float(times[f])
                span = min(tau, t_now - float(times[0]))
                in_window = (t1_times > t_now - span) & (t1_times <= t_now)
                averages.add(found, tissue.box, geom.centre, geom.q_active, fluctuation,
                             cell_velocities(trajectory, f), t1_xy[in_window], span)
            bar.update()
    table = np.array(rows, dtype=float).reshape(-1, 7)
    ds = averages.dataset() if maps else xr.Dataset()
    ds = ds.assign_coords(frame=np.asarray(chosen, dtype=np.int64))
    ds["frame_step"] = ("frame", np.asarray(steps[chosen], dtype=np.int64))
    ds["frame_time"] = ("frame", np.asarray(times[chosen], dtype=float))
    for name, column, dtype in (("frame", 0, np.int64), ("step", 1, np.int64),
                                ("time", 2, float), ("charge", 3, float), ("x", 4, float),
                                ("y", 5, float), ("orientation", 6, float)):
        ds[f"defect_{name}"] = ("defect", table[:, column].astype(dtype))
    ds.attrs.update({"sigma": sigma, "spacing": spacing, "cutoff": cutoff,
                     "r_cutoff": cutoff * sigma, "window": window, "tau": tau,
                     "cell_length": length, "shape_tensor": shape_tensor,
                     "orientation_convention": ORIENTATION_CONVENTION})
    return ds


def _counted_t1s(log) -> tuple:
    """Times and positions of the T1s of a log that are not repeats of the same four cells
    (the rule of k_T1, :class:`.T1RateCounter`)."""
    if len(log) == 0:
        return np.zeros(0), np.zeros((0, 2))
    counter = T1RateCounter(int(log.cells.max()) + 1, t_start=float(log.time[0]))
    new = counter.add(log.time, log.cells)
    return log.time[new], log.xy[new]
