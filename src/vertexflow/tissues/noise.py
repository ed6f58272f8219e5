"""The vertex noise of a run's initial state (supplement Sec. I.A)."""

from __future__ import annotations

import numpy as np

from ..validation import require_number


def perturb(tissue, noise: float, seed=None) -> None:
    """Add Gaussian noise of standard deviation ``noise`` (sqrt(A0)) to every vertex, in place.

    This is the perturbation "applied to the vertices' positions at t = 0" of the
    supplement, Sec. I.A, which a run applies *after* the stress-free preparation (so
    that the preparation does not relax it away; docs/rhombile.md).  The noise is drawn
    from its own stream of ``seed`` (``SeedSequence(seed, spawn_key=(1,))``), independent
    of the builders' draws.
    """
    noise = require_number("noise", noise, minimum=0)
    if not noise:
        return
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,)))
    tissue.positions += rng.normal(0.0, noise, tissue.positions.shape)
    tissue.box.wrap(tissue.positions)
