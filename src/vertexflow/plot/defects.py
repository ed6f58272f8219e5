"""Pictures of topological defects (matplotlib): the tissue and its coarse-grained nematic
field with the defects found (the supplement's defect-detection figure, Sec. V), and the
defect-centred maps of stress, flow and T1 rate (main text Fig. 3; the supplement's stress
and flow figure).

A +1/2 defect is drawn as a comet: a dot at its core and a tail along its orientation psi
(which points along the defect's tail, docs/model.md "Topological defects"); a -1/2 defect
as a trefoil: a triangle at its core and three arms at psi + 2 pi m / 3.  Every function
draws on given Axes or makes a new :class:`matplotlib.figure.Figure` (never pyplot).
"""

from __future__ import annotations

import numpy as np

from ..analysis.nematic import cell_length
from ..mesh import compute_geometry
from .tissue import TissueDrawing

#: Colours of the +1/2 and -1/2 markers.
DEFECT_COLORS = {0.5: "crimson", -0.5: "royalblue"}


def _segments(centres, angles, length) -> np.ndarray:
    """Segments (n, 2, 2) from each centre along its angle."""
    ends = centres + length * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    return np.stack([centres, ends], axis=1)


def draw_defects(ax, defects, size: float = 1.0, label: bool = True):
    """Draw ``defects`` (:class:`~vertexflow.analysis.nematic.Defects`) on ``ax``: comets
    for +1/2 (tail of length ``size`` along psi), trefoils for -1/2 (arms of length
    ``0.6 size``).  Returns the Axes."""
    from matplotlib.collections import LineCollection

    for charge, marker, arms, scale in ((0.5, "o", (0.0,), 1.0),
                                        (-0.5, "^", (0.0, 2 * np.pi / 3, 4 * np.pi / 3), 0.6)):
        sel = defects.select(charge)
        color = DEFECT_COLORS[charge]
        name = f"{'+' if charge > 0 else '-'}1/2 ({len(sel)})" if label else None
        if len(sel):
            segs = np.concatenate([_segments(sel.position, sel.orientation + a, scale * size)
                                   for a in arms])
            ax.add_collection(LineCollection(segs, colors=color, linewidths=2.0, zorder=5))
        ax.scatter(sel.position[:, 0], sel.position[:, 1], s=28, marker=marker, c=color,
                   edgecolors="k", linewidths=0.5, zorder=6, label=name)
    return ax


def draw_directors(ax, centres, q, length: float, color: str = "k", linewidth: float = 0.8):
    """Headless lines of ``length`` centred on ``centres`` (..., 2) along the director
    of ``q`` (..., 2) = (Q_xx, Q_xy); NaN entries are skipped."""
    from matplotlib.collections import LineCollection

    centres = np.asarray(centres).reshape(-1, 2)
    q = np.asarray(q).reshape(-1, 2)
    keep = np.isfinite(q).all(axis=1)
    theta = 0.5 * np.arctan2(q[keep, 1], q[keep, 0])
    d = 0.5 * length * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    mid = centres[keep]
    ax.add_collection(LineCollection(np.stack([mid - d, mid + d], axis=1), colors=color,
                                     linewidths=linewidth, zorder=3))
    return ax


def draw_nematic_field(ax, field, stride: int = 1, colorbar: bool = True):
    """The field's elongation ``q(r) = 2 |Q(r)|`` in colour and its director as black lines
    at every ``stride``-th node; returns the Axes."""
    nodes = field.grid.nodes()
    mesh = ax.pcolormesh(nodes[..., 0], nodes[..., 1], field.elongation, shading="nearest",
                         cmap="viridis")
    if colorbar:
        ax.figure.colorbar(mesh, ax=ax, shrink=0.8, label=r"coarse-grained elongation $q$")
    h = stride * min(field.grid.dx, field.grid.dy)
    draw_directors(ax, nodes[::stride, ::stride], field.q[::stride, ::stride], 0.8 * h)
    ax.set_aspect("equal")
    return ax


def plot_defect_detection(tissue, field, defects, title: str | None = None, fig=None,
                          shape_tensor: str = "edge"):
    """The supplement's defect-detection figure: (a) the cells with their orientation
    (black lines along the principal axis of Q_J, length proportional to q_J) and (b) the
    coarse-grained field, both with the defects; returns the Figure."""
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(11, 5.2))
    ax_cells, ax_field = fig.subplots(1, 2)
    geom = compute_geometry(tissue, shape_tensor)
    size = cell_length(geom)
    drawing = TissueDrawing(ax_cells, color="none", bars=True, rosettes=False)
    drawing.bar_lines.set_color("k")
    drawing.update(tissue)
    draw_defects(ax_cells, defects, size)
    ax_cells.set_title("(a) cells, orientation of $Q_J$, defects", fontsize=9)
    draw_nematic_field(ax_field, field)
    draw_defects(ax_field, defects, size, label=False)
    ax_field.set_xlim(ax_cells.get_xlim())
    ax_field.set_ylim(ax_cells.get_ylim())
    ax_field.set_xticks([])
    ax_field.set_yticks([])
    ax_field.set_title(r"(b) coarse-grained $Q(r)$; comet tail and trefoil arm along $\psi$",
                       fontsize=9)
    handles = [h for h in ax_cells.collections if h.get_label().startswith(("+1/2", "-1/2"))]
    ax_cells.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _panel(ax, ds, index, values, cmap, label, symmetric=False, arrows=False):
    x, y = ds["x"].values, ds["y"].values
    finite = values[np.isfinite(values)]
    vmax = float(np.max(np.abs(finite))) if finite.size else 1.0
    limits = dict(vmin=-vmax, vmax=vmax) if symmetric else {}
    mesh = ax.pcolormesh(x, y, values, shading="nearest", cmap=cmap, **limits)
    ax.figure.colorbar(mesh, ax=ax, shrink=0.8, label=label)
    stride = max(1, len(x) // 12)
    X, Y = np.meshgrid(x[::stride], y[::stride])
    pts = np.stack([X, Y], axis=-1)
    if arrows:
        u = ds["vx"].values[index, ::stride, ::stride]
        v = ds["vy"].values[index, ::stride, ::stride]
        if np.isfinite(u).any():  # no defects: nothing to draw
            ax.quiver(X, Y, u, v, color="k", zorder=3)
    else:
        q = np.stack([ds["Qxx"].values[index], ds["Qxy"].values[index]], axis=-1)
        draw_directors(ax, pts, q[::stride, ::stride], 0.8 * stride * (x[1] - x[0]))
    ax.set_aspect("equal")
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(y[0], y[-1])


def plot_defect_maps(ds, fig=None):
    """The defect-centred maps of :func:`vertexflow.analysis.defects.analyze_defects`:
    one row per charge, columns sigma_iso - <sigma_iso> (if stored), flow speed with the
    flow as arrows, and the T1 rate chi, with the local mean cell orientation as black
    lines; each row's title gives the number of defects averaged.  Returns the Figure."""
    columns = [("sigma_iso", "coolwarm", r"$\sigma_{iso} - \langle\sigma_{iso}\rangle$", True,
                False)] if "sigma_iso" in ds else []
    columns += [("speed", "viridis", r"flow speed $|v|$", False, True),
                ("chi", "inferno", r"T1 rate per area $\chi$", False, False)]
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4.2 * len(columns), 7.4))
    axes = fig.subplots(len(ds["charge"]), len(columns), squeeze=False)
    for index, charge in enumerate(ds["charge"].values):
        for ax, (name, cmap, label, symmetric, arrows) in zip(axes[index], columns):
            values = (np.hypot(ds["vx"].values[index], ds["vy"].values[index])
                      if name == "speed" else ds[name].values[index])
            _panel(ax, ds, index, values, cmap, label, symmetric, arrows)
            ax.plot([0, 1.2 if charge > 0 else 0.8], [0, 0], color="w", lw=1.5, zorder=4)
            ax.plot(0, 0, marker="o" if charge > 0 else "^", color="w", mec="k", zorder=5)
        n = int(ds["n_defects"].values[index])
        axes[index, 0].set_ylabel(f"{'+' if charge > 0 else '-'}1/2, n = {n}\ny")
    for ax in axes[-1]:
        ax.set_xlabel(r"x (along the defect orientation $\psi$)")
    fig.suptitle(f"defect-centred averages; +1/2 tail along +x; window {ds.attrs['window']:.3g},"
                 f" sigma {ds.attrs['sigma']:.3g}, tau {ds.attrs['tau']:g}", fontsize=10)
    fig.tight_layout()
    return fig
