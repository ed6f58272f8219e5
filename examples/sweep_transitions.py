"""The transitions beta_1, beta_2, beta_3 read off a sweep along beta (Fig. 1c-e).

For every line of the sweep along beta (one per init, P0, ...): the first beta of each
phase by the rules of :func:`vertexflow.sweeps.classify` (docs/sweeps.md, "Phases"),
and, where G_xy was measured, the beta where the mean G_xy first crosses zero (linear
interpolation), which for a hexagonal start is beta_1 (the honeycomb's modulus is
(beta_1 - beta)/4; README, "Theory beside simulation").

Usage::

    vertexflow sweep examples/sweeps/fig1.toml --out fig1
    python examples/sweep_transitions.py fig1
"""

from __future__ import annotations

import argparse

import numpy as np

from vertexflow.sweeps import classify, open_results, transitions
from vertexflow.sweeps.phases import value


def zero_crossing(beta: np.ndarray, G: np.ndarray) -> float:
    """The first beta where G changes sign from positive, by linear interpolation."""
    for k in range(len(beta) - 1):
        if G[k] > 0 >= G[k + 1]:
            return float(beta[k] + G[k] * (beta[k + 1] - beta[k]) / (G[k] - G[k + 1]))
    return float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="a sweep folder whose grid has beta")
    ds = open_results(parser.parse_args().folder)
    phase = classify(ds)
    others = [d for d in phase.dims if d != "beta"]
    lines = phase.stack(line=others) if others else phase.expand_dims(line=[()])
    for label in lines["line"].values:
        sel = dict(zip(others, label)) if others else {}
        found = transitions(phase.sel(sel) if sel else phase)
        text = ", ".join(f"{k} = {v:.2f}" for k, v in found.items())
        if "G_xy" in ds or "G_xy_mean" in ds:
            G = value(ds.sel(sel) if sel else ds, "G_xy")
            text += f"; G_xy = 0 at beta = {zero_crossing(G['beta'].values, G.values):.4f}"
        print(f"{sel or 'all'}: {text}")


if __name__ == "__main__":
    main()
