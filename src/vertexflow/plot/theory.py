"""Activity ramps of small systems beside the theory (supplement Fig. S5a-c and e).

:func:`plot_shape_ramps` draws q, L_min, the edges per cell and theta_M against beta for
any number of :class:`~vertexflow.dynamics.ShapeRamp` results, with the curves of
:mod:`vertexflow.theory`: the free cell's equilibrium q (the same for the whole family of
equilibria) and its shortest edge (from the mirror-symmetric member phi = 0, whose edges
vanish first, to phi = pi), past the collapse the rhombus (the parallelogram of largest q
and smallest angle), the mean-field q_min, beta_1 and the edge collapse.
"""

from __future__ import annotations

import numpy as np

from .. import theory
from ..errors import ParameterError


def theory_curves(K_P: float, P0: float, K_A: float = 1.0, A0: float = 1.0, n: int = 400) -> dict:
    """The theory's curves (arrays): the equiangular family on a beta grid from 0.1 to the
    edge collapse, and the collapsed rhombus from there to 0.5."""
    kw = dict(K_P=K_P, P0=P0, K_A=K_A, A0=A0)
    collapse = theory.edge_collapse_beta(**kw)
    beta = np.linspace(0.1, collapse, n)
    eq0 = [theory.single_cell_equilibrium(b, **kw) for b in beta]
    eq_pi = [theory.single_cell_equilibrium(b, phi=np.pi, **kw) for b in beta]
    past = np.linspace(collapse, 0.5, n // 2)
    rhombi = [theory.collapsed_cell(b, **kw) for b in past]
    return {"beta": beta, "collapse": collapse, "beta_1": theory.beta_1(**kw),
            "beta_rhombus": past, "q_rhombus": np.array([r.q for r in rhombi]),
            "theta_rhombus": np.array([r.theta_M for r in rhombi]),
            "q": np.array([e.q for e in eq0]), "L_min_0": np.array([e.L_min for e in eq0]),
            "L_min_pi": np.array([e.L_min for e in eq_pi]),
            "q_min": np.array([theory.q_min(b, **kw) for b in beta]),
            "q_min_incompressible": np.array([theory.q_min(b, exact=False, **kw) for b in beta])}


def plot_shape_ramps(ramps: dict, K_P: float = 0.02, P0: float = 1.0, fig=None):
    """Draw ``ramps`` (label -> :class:`~vertexflow.dynamics.ShapeRamp`) and the theory
    for ``K_P, P0``; return the Figure (a new :class:`matplotlib.figure.Figure` if
    ``fig`` is None).  Four panels: q, L_min (log scale), edges per cell, theta_M."""
    if not ramps:
        raise ParameterError("no ramps to draw; pass {label: ShapeRamp, ...}")
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(10, 7))
    ax = fig.subplots(2, 2, sharex=True).ravel()
    c = theory_curves(K_P, P0)
    ax[0].plot(c["beta"], c["q"], "k-", lw=2, label="free cell equilibrium (theory)")
    ax[0].plot(c["beta"], c["q_min"], "k--", lw=1, label=r"$q_{\min}$ of $E_{\rm eff}$")
    ax[0].plot(c["beta"], c["q_min_incompressible"], "k:", lw=1,
               label=r"$q_{\min}$, incompressible $\beta_1$")
    ax[0].plot(c["beta_rhombus"], c["q_rhombus"], "k-", lw=1, label="past the collapse: rhombus (largest q)")
    ax[3].plot(np.r_[c["beta"], c["beta_rhombus"]], np.r_[np.full(len(c["beta"]), 120.0),
               c["theta_rhombus"]], "k-", lw=1.5,
               label="free cell (theory; past the collapse the rhombus, smallest angle)")
    ax[1].fill_between(c["beta"], c["L_min_0"], c["L_min_pi"], color="0.85",
                       label=r"free cell equilibria ($\phi = 0 \ldots \pi$)")
    ax[1].plot(c["beta"], c["L_min_0"], "k-", lw=1.5, label=r"$\phi = 0$ (theory)")
    for label, r in ramps.items():
        ax[0].plot(r.beta, r.q, ".-", ms=3, lw=0.8, label=label)
        ax[1].plot(r.beta, np.maximum(r.L_min, 1e-5), ".-", ms=3, lw=0.8, label=label)
        ax[2].plot(r.beta, r.edges_per_cell, ".-", ms=3, lw=0.8, label=label)
        ax[3].plot(r.beta, r.theta_M, ".-", ms=3, lw=0.8, label=label)
    ax[1].set_yscale("log")
    ax[3].axhline(60, color="k", lw=0.5)
    for a in ax:
        a.axvline(c["beta_1"], color="gray", ls=":", lw=0.8)
        a.axvline(c["collapse"], color="gray", ls="--", lw=0.8)
        a.set_xlabel(r"activity $\beta$ ($K_A A_0$)")
    ax[0].set_ylim(0, 1)
    ax[0].set_ylabel("q")
    ax[1].set_ylabel(r"$L_{\min}$ ($\sqrt{A_0}$)")
    ax[2].set_ylabel("edges per cell")
    ax[3].set_ylabel(r"$\theta_M$ (degrees)")
    ax[0].legend(fontsize=7, loc="lower right")
    ax[1].legend(fontsize=7, loc="upper right")
    ax[3].legend(fontsize=7, loc="upper right")
    fig.suptitle(rf"activity ramps, $K_P = {K_P:g}$, $P_0 = {P0:g}$; dotted: $\beta_1$, "
                 "dashed: edge collapse of the free cell", fontsize=9)
    fig.tight_layout()
    return fig


def plot_ramp_files(paths, fig=None):
    """Every activity-ramp trajectory of ``paths`` (``vertexflow activity-ramp``) measured
    at the end of its plateaus (:func:`~vertexflow.dynamics.shape_ramp_of`), labelled by its
    tissue, and drawn by :func:`plot_shape_ramps` beside the theory of their common K_P and
    P0 (``vertexflow plot --ramps``).  Returns the Figure."""
    from pathlib import Path

    from ..dynamics import shape_ramp_of
    from ..io import open_trajectory

    ramps, models = {}, set()
    for path in paths:
        with open_trajectory(path) as traj:
            traj.verify()
            ramp = shape_ramp_of(traj)
            if ramp.beta.size == 0:
                raise ParameterError(f"{path!r} holds no finished plateau yet; let the ramp run "
                                     "(or resume it) first")
            init, cells = traj.params["init"], traj.params["cells"]
            label = f"{init}, {cells} cell{'s' if cells > 1 else ''} ({Path(path).name})"
            ramps[label] = ramp
            models.add((traj.model.K_P, traj.model.P0))
    if len(models) > 1:
        raise ParameterError(f"the ramps have different (K_P, P0): {sorted(models)}; plot ramps "
                             "of one parameter set together, since the theory curves need one")
    K_P, P0 = models.pop()
    return plot_shape_ramps(ramps, K_P=K_P, P0=P0, fig=fig)
