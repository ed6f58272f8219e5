"""Time series of a trajectory's recorded observables (to judge the steady state, as in
the supplement's Fig. S1): one panel per entry of the observables table that has a plot
label (:data:`vertexflow.analysis.OBSERVABLES`)."""

from __future__ import annotations

from ..analysis import OBSERVABLES
from ..errors import ParameterError
from .tissue import run_description, time_label

#: Components drawn for a (2, 2) tensor series.
_TENSOR_COMPONENTS = (((0, 0), "xx"), ((0, 1), "xy"), ((1, 1), "yy"))


def panels() -> list:
    """The observables that get a panel: the table's entries with a ``label``."""
    return [o for o in OBSERVABLES.values() if o.label is not None]


def plot_observables(traj, fig=None):
    """Draw the time series of every panel observable of an open trajectory; return the
    Figure (a new :class:`matplotlib.figure.Figure` if ``fig`` is None)."""
    obs = traj.observables
    if obs["time"].size == 0:
        raise ParameterError(f"{traj.path!r} holds no recorded observables yet")
    shown = [o for o in panels() if o.name in obs]
    if fig is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(9, 2 * -(-len(shown) // 2)))
    axes = fig.subplots(-(-len(shown) // 2), 2, sharex=True, squeeze=False).ravel()
    t = obs["time"]
    for ax, entry in zip(axes, shown):
        values = obs[entry.name]
        if entry.shape == (2, 2):
            for (i, j), lab in _TENSOR_COMPONENTS:
                ax.plot(t, values[:, i, j], lw=0.8, label=lab)
            ax.legend(fontsize=7)
        else:
            ax.plot(t, values.reshape(len(t), -1), lw=0.8)
        ax.set_ylabel(entry.label)
    for ax in axes[len(shown):]:
        ax.set_visible(False)
    for ax in axes[max(0, len(shown) - 2):len(shown)]:
        ax.set_xlabel(time_label(traj))
    fig.suptitle(f"{traj.path}: {run_description(traj)}", fontsize=9)
    fig.tight_layout()
    return fig
