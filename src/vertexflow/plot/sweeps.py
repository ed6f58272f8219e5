"""Pictures of sweep results: the phase diagrams of Fig. 2a-f and the curves of Fig. 1c-e.

Both draw the summary of a sweep (:func:`vertexflow.sweeps.summary`: each quantity
``name`` with its error ``name_err`` and the ``phase`` of each point) and return a
:class:`matplotlib.figure.Figure` on its own canvas.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError

#: Heat maps of Fig. 2a-e: (name, label).
PHASE_PANELS = (("q", "(a) q"), ("Z", "(b) Z"), ("G_xy", r"(c) $G_{xy}$"),
                ("k_T1", r"(d) $k_{T1}$"), ("psi6", r"(e) $\psi_6$"))
#: Curves of Fig. 1c-e: (name, label).
CURVE_PANELS = (("q", "q"), ("psi6", r"$\psi_6$"), ("Z", "Z"), ("k_T1", r"$k_{T1}$"),
                ("G_xy", r"$G_{xy}$"), ("yield_stress", r"$\sigma_{\rm yield}$"))
PHASE_COLORS = ("#4477aa", "#66ccee", "#ccbb44", "#ee6677")


def _only(ds, keep: tuple, what: str):
    """``ds`` with every grid dimension but ``keep`` (and seed) of length 1 dropped."""
    extra = [d for d in ds.dims if d not in keep and d != "seed"]
    long = [d for d in extra if ds.sizes[d] > 1]
    if long:
        raise ParameterError(f"{what} needs a sweep over {' and '.join(keep)} only; this one "
                             f"also varies {', '.join(long)}: sweep them in separate folders")
    missing = [d for d in keep if d not in ds.dims and d != "init"]
    if missing:
        raise ParameterError(f"{what} needs {' and '.join(missing)} as grid key(s); the sweep's "
                             f"grid keys are {', '.join(map(str, ds.dims))}")
    return ds.isel({d: 0 for d in extra})


def _figure(size):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=100)
    FigureCanvasAgg(fig)
    return fig


def plot_phase_diagram(ds, phases: tuple, beta_1):
    """Fig. 2a-f: q, Z, G_xy, k_T1 and psi6 over (P0, beta), each with the curve
    ``beta_1(P0)`` (a function of an array of P0), and the map of ``ds.phase``, whose
    values are among ``phases`` (their order gives the colours)."""
    ds = _only(ds, ("beta", "P0"), "a phase diagram")
    P0, beta = ds["P0"].values, ds["beta"].values
    fine = np.linspace(P0.min(), P0.max(), 200)
    curve = beta_1(fine)
    fig = _figure((12, 7))
    axes = fig.subplots(2, 3, sharex=True, sharey=True).ravel()
    for ax, (name, label) in zip(axes, PHASE_PANELS):
        ax.set_title(label, fontsize=10)
        if name not in ds:
            ax.text(0.5, 0.5, "not measured", ha="center", transform=ax.transAxes)
            continue
        da = ds[name].transpose("beta", "P0")
        low, high = np.nanpercentile(da.values, [2, 98])  # the fluid's noisy G_xy aside
        mesh = ax.pcolormesh(P0, beta, da.values, shading="nearest", cmap="viridis",
                             vmin=low, vmax=high)
        fig.colorbar(mesh, ax=ax)
    phase = ds["phase"].transpose("beta", "P0").values
    codes = np.full(phase.shape, np.nan)
    for k, name in enumerate(phases):
        codes[phase == name] = k
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    axes[5].pcolormesh(P0, beta, codes, shading="nearest", cmap=ListedColormap(PHASE_COLORS[:len(phases)]),
                       vmin=-0.5, vmax=len(phases) - 0.5)
    axes[5].set_title("(f) phases", fontsize=10)
    axes[5].legend(handles=[Patch(color=c, label=n) for c, n in zip(PHASE_COLORS, phases)],
                   fontsize=7, loc="upper right")
    for ax in axes:
        ax.plot(fine, curve, color="white", lw=1.5)
        ax.set_ylim(beta.min() - 0.5 * np.diff(beta[:2]).sum(),
                    beta.max() + 0.5 * np.diff(beta[:2]).sum())
    for ax in axes[3:]:
        ax.set_xlabel(r"$P_0$")
    for ax in axes[::3]:
        ax.set_ylabel(r"$\beta$")
    fig.suptitle(r"white: $\beta_1(P_0)$, theory (main text Eq. 7)", fontsize=9)
    fig.tight_layout()
    return fig


def plot_curves(ds):
    """Fig. 1c-e: q, psi6, Z, k_T1, G_xy (and the yield stress) against beta with the
    standard errors over seeds, one curve per initial tissue when init is a grid key."""
    ds = _only(ds, ("beta", "init"), "curves against beta")
    inits = list(ds["init"].values) if "init" in ds.dims else [None]
    panels = [(n, l) for n, l in CURVE_PANELS if n in ds]
    fig = _figure((4 * min(3, len(panels)), 3 * -(-len(panels) // 3)))
    axes = np.atleast_1d(fig.subplots(-(-len(panels) // 3), min(3, len(panels)))).ravel()
    for ax, (name, label) in zip(axes, panels):
        for init in inits:
            part = ds if init is None else ds.sel(init=init)
            err = part.get(f"{name}_err")
            ax.errorbar(part["beta"].values, part[name].values,
                        None if err is None else err.values,
                        marker="o", ms=3, capsize=2, label=init or None)
        ax.set_ylabel(label)
        ax.set_xlabel(r"$\beta$")
        if name in ("G_xy", "yield_stress"):
            ax.axhline(0, color="k", lw=0.5)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    if inits != [None]:
        axes[0].legend(fontsize=7)
    fig.tight_layout()
    return fig
