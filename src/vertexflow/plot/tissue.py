"""Pictures of tissues (matplotlib), drawn the way the paper shows them.

:func:`draw_tissue` draws the cells as polygons on a given Axes: unbroken across the
periodic boundary (every cell is drawn whole around its centre, and the parts of cells
sticking out of the box are drawn again on the opposite side, clipped to the box),
coloured by elongation, orientation, area or pressure with a colorbar, optionally with
orientation bars (principal axis of Q, length proportional to q), vertices in many-fold
clusters (Z_i > 3) marked as in Fig. 1b, and T1 events.  It returns what it drew on,
freud-style, and never touches pyplot's global state.
"""

from __future__ import annotations

import numpy as np

from ..analysis import vertex_clusters
from ..defaults import T1_WINDOW, Z_THRESHOLD
from ..errors import ParameterError
from ..mesh import compute_geometry, cell_polygons, elongation
from ..validation import require_choice

#: The colourings of :func:`draw_tissue`.
COLORS = ("q", "orientation", "area", "pressure", "none")

_LABELS = {"q": "cell elongation $q$", "orientation": r"cell orientation $\theta$ (degrees)",
           "area": r"cell area $A$ ($A_0$)", "pressure": r"cell pressure $-\mathrm{tr}\,\sigma/2$ ($K_A A_0$)"}
_CMAPS = {"q": "viridis", "orientation": "twilight", "area": "cividis", "pressure": "coolwarm"}


def cell_values(tissue, color: str, model=None, geom=None) -> np.ndarray | None:
    """The per-cell quantity of a colouring (``None`` for "none").

    ``q``: elongation of the model's shape tensor (edge tensor without a model);
    ``orientation``: angle of the principal axis of Q in degrees, [0, 180);
    ``area``: cell area; ``pressure``: ``-tr(sigma_J)/2`` of the Batchelor cell stress
    (needs ``model``).  ``geom``: the tissue's geometry with that shape tensor, if known.
    """
    require_choice("color", color, COLORS)
    if color == "none":
        return None
    if geom is None:
        geom = compute_geometry(tissue, model.shape_tensor if model is not None else "edge")
    if color == "q":
        return elongation(geom.q_active)
    if color == "orientation":
        return np.degrees(0.5 * np.arctan2(geom.q_active[:, 1], geom.q_active[:, 0])) % 180.0
    if color == "area":
        return geom.area
    if model is None:
        raise ParameterError("color = 'pressure' needs the model (pass model=...)")
    sigma = model.cell_stress(tissue)
    return -0.5 * (sigma[:, 0, 0] + sigma[:, 1, 1])


def tissue_polygons(tissue, geom=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(cells, images, image_cell)`` as arrays of polygons (n, k_max, 2).

    ``cells`` holds one whole polygon per cell, placed around its vertex mean in the box;
    ``images`` the periodic copies of crossing cells that overlap the box, and
    ``image_cell`` the cell of each copy.  Polygons with fewer than ``k_max`` sides repeat
    their last vertex (which draws the same and lets matplotlib take its fast path).
    """
    polys = cell_polygons(tissue, geom)
    sides = polys.sides
    k_max = int(sides.max())
    rank = np.arange(k_max)[None, :]
    index = polys.offsets[:-1, None] + np.minimum(rank, sides[:, None] - 1)
    cells = polys.points[index]
    if not tissue.box.periodic:
        return cells, np.zeros((0, k_max, 2)), np.zeros(0, dtype=np.int64)
    box = tissue.box
    lo, hi = cells.min(axis=1), cells.max(axis=1)
    crossing = np.flatnonzero((lo[:, 0] < 0) | (lo[:, 1] < 0) | (hi[:, 0] > box.Lx)
                              | (hi[:, 1] > box.Ly))
    images, owner = [], []
    for j in (-1, 0, 1):
        for i in (-2, -1, 0, 1, 2):
            if i == 0 and j == 0:
                continue
            shift = np.array([i * box.Lx + j * box.strain * box.Ly, j * box.Ly])
            a, b = lo[crossing] + shift, hi[crossing] + shift
            hit = crossing[(a[:, 0] < box.Lx) & (b[:, 0] > 0) & (a[:, 1] < box.Ly) & (b[:, 1] > 0)]
            images.append(cells[hit] + shift)
            owner.append(hit)
    return cells, np.concatenate(images), np.concatenate(owner)


class TissueDrawing:
    """The artists of a drawn tissue, updatable frame after frame (for movies).

    Parameters as in :func:`draw_tissue`.  :meth:`update` draws a tissue state into the
    same artists; the first collection of the Axes holds exactly one polygon per cell
    (whole, around its centre), the second the periodic copies of crossing cells; both
    are clipped to the box, whose outline is drawn.
    """

    def __init__(self, ax, color: str = "q", model=None, bars: bool = False,
                 rosettes: bool = True, colorbar: bool = True, vmin=None, vmax=None,
                 z_threshold: float = Z_THRESHOLD):
        from matplotlib.collections import LineCollection, PolyCollection

        require_choice("color", color, COLORS)
        self.ax, self.color, self.model, self.bars = ax, color, model, bars
        self.rosettes, self.colorbar, self.z_threshold = rosettes, colorbar, z_threshold
        self.vmin, self.vmax = vmin, vmax
        if color == "orientation" and vmin is None and vmax is None:
            self.vmin, self.vmax = 0.0, 180.0
        style = dict(edgecolors="k", linewidths=0.4)
        self.main = PolyCollection([], **style)
        self.extra = PolyCollection([], **style)
        for coll in (self.main, self.extra):
            if color == "none":
                coll.set_facecolor("#dfe7ef")
            else:
                coll.set_cmap(_CMAPS[color])
            ax.add_collection(coll)
        self.bar_lines = LineCollection([], colors="w", linewidths=1.2)
        ax.add_collection(self.bar_lines)
        self.vertices = ax.scatter([], [], s=6, c="red", zorder=3, label="$Z_i > 3$")
        self.t1 = ax.scatter([], [], s=14, marker="x", c="magenta", lw=0.8, zorder=4, label="T1")
        self.outline = None
        self.bar = None
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])

    def moving_artists(self) -> list:
        """The artists that change from one tissue state to the next (for blitting)."""
        return [self.main, self.extra, self.bar_lines, self.vertices, self.t1, self.ax.title]

    def update(self, tissue, t1_xy=None, title: str | None = None):
        from matplotlib.patches import Polygon
        from matplotlib.transforms import Bbox, TransformedBbox

        ax = self.ax
        shape = self.model.shape_tensor if self.model is not None else "edge"
        geom = compute_geometry(tissue, shape)
        values = cell_values(tissue, self.color, self.model, geom)
        cells, images, owner = tissue_polygons(tissue, geom)
        self.main.set_verts(cells)
        self.extra.set_verts(images)
        if values is not None:
            lo = float(np.min(values)) if self.vmin is None else self.vmin
            hi = float(np.max(values)) if self.vmax is None else self.vmax
            for coll, v in ((self.main, values), (self.extra, values[owner])):
                coll.set_array(v)
                coll.set_clim(lo, hi if hi > lo else lo + 1e-12)
            if self.colorbar and self.bar is None:
                self.bar = ax.figure.colorbar(self.main, ax=ax, shrink=0.8, label=_LABELS[self.color])
        box = tissue.box
        if box.periodic:
            corners = np.array([[0, 0], [box.Lx, 0], [box.Lx + box.strain * box.Ly, box.Ly],
                                [box.strain * box.Ly, box.Ly]])
            if self.outline is None:
                self.outline = Polygon(corners, closed=True, transform=ax.transData,
                                       fill=False, lw=0.8)
                ax.add_patch(self.outline)
            else:
                self.outline.set_xy(corners)
            for coll in (self.main, self.extra):
                if box.strain == 0.0:  # a rectangle clips much faster than a path
                    coll.set_clip_path(None)
                    coll.set_clip_box(TransformedBbox(Bbox(corners[[0, 2]]), ax.transData))
                else:
                    coll.set_clip_path(self.outline)
            xs, ys = corners[:, 0], corners[:, 1]
        else:
            xs, ys = cells[:, :, 0].ravel(), cells[:, :, 1].ravel()
        pad = 0.02 * max(np.ptp(xs), np.ptp(ys))
        ax.set_xlim(xs.min() - pad, xs.max() + pad)
        ax.set_ylim(ys.min() - pad, ys.max() + pad)
        if self.bars:
            q = elongation(geom.q_active)
            theta = 0.5 * np.arctan2(geom.q_active[:, 1], geom.q_active[:, 0])
            half = 0.5 * q * np.sqrt(np.mean(geom.area))
            d = np.stack([half * np.cos(theta), half * np.sin(theta)], axis=1)
            centres = geom.centre  # the polygons are placed around these
            self.bar_lines.set_segments(np.stack([centres - d, centres + d], axis=1))
        if self.rosettes:
            labels, coord = vertex_clusters(tissue, self.z_threshold, geom)
            self.vertices.set_offsets(tissue.positions[coord[labels] > 3].reshape(-1, 2))
        self.t1.set_offsets(np.zeros((0, 2)) if t1_xy is None else np.asarray(t1_xy).reshape(-1, 2))
        if title:
            ax.set_title(title, fontsize=9)
        return ax


def draw_tissue(tissue, ax=None, color: str = "q", model=None, bars: bool = False,
                rosettes: bool = True, t1_xy=None, colorbar: bool = True, vmin=None, vmax=None,
                z_threshold: float = Z_THRESHOLD, title: str | None = None):
    """Draw ``tissue`` on ``ax`` and return the Axes.

    Without ``ax`` a new :class:`matplotlib.figure.Figure` is made (not registered with
    pyplot, so no global state changes; ``ax.figure.savefig(...)`` writes it).

    Parameters
    ----------
    color : one of :data:`COLORS`
        Cell colouring (see :func:`cell_values`); a colorbar is added unless
        ``colorbar=False`` or ``color="none"``.  ``vmin``/``vmax`` fix its range.
    model : VertexModel, optional
        For the shape tensor of ``q``/``orientation`` and for ``pressure``.
    bars : bool
        Draw cell orientation bars: the principal axis of Q through the cell centre, of
        length ``q sqrt(<A>)`` (q = 1 spans about one cell).
    rosettes : bool
        Mark vertices whose cluster coordination Z_i > 3 (Fig. 1b of the paper).
    t1_xy : (n, 2) array, optional
        Positions of T1 events to mark (e.g. those of the last window).

    See :class:`TissueDrawing` for what the Axes then holds.
    """
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(6, 6)).subplots()
    drawing = TissueDrawing(ax, color, model, bars, rosettes, colorbar, vmin, vmax, z_threshold)
    return drawing.update(tissue, t1_xy, title)


def _t1_window(traj, frame: int, window: float | None):
    time = float(traj.frame_times[frame])
    window = window if window is not None else float(traj.params.get("t1_window", T1_WINDOW))
    log = traj.t1_log
    keep = (log.time > time - window) & (log.time <= time)
    return log.xy[keep]


def frame_title(traj, frame: int) -> str:
    step = int(traj.frame_steps[frame])
    return f"step {step}, t = {float(traj.frame_times[frame]):g}, {run_description(traj, step)}"


def time_label(traj) -> str:
    """The time axis label: simulation units, or those of a segmented movie's frame interval."""
    if traj.protocol.get("kind") == "labels":
        return "time (unit of the frame interval)"
    return r"time ($\gamma / K_A A_0$)"


def run_description(traj, step: int = 0) -> str:
    """``beta = ..., P0 = ...`` of a simulation; the pixel size of a segmented movie."""
    if traj.protocol.get("kind") == "labels":
        return f"segmented movie, pixel size {traj.params['pixel_size']:g}"
    return f"beta = {traj.beta_at(step):g}, P0 = {traj.model.P0:g}"


def plot_frame(traj, frame: int = -1, ax=None, color: str = "q", bars: bool = False,
               t1: bool = False, t1_window: float | None = None, **kwargs):
    """Draw frame ``frame`` of an open :class:`~vertexflow.io.Trajectory`.

    ``t1=True`` marks the T1 events of the window ``(t - t1_window, t]`` before the frame
    (default the run's k_T1 window).  The title gives the step, time, beta and P0.
    """
    t1_xy = _t1_window(traj, frame, t1_window) if t1 else None
    title = kwargs.pop("title", None) or frame_title(traj, frame)
    return draw_tissue(traj.frame(frame), ax=ax, color=color, model=traj.model, bars=bars,
                       t1_xy=t1_xy, title=title, **kwargs)
