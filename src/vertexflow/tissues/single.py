"""Small free systems: one free cell (supplement Sec. II.C)."""

from __future__ import annotations

import numpy as np

from ..defaults import NOISE
from ..mesh import Box, Tissue
from ..validation import require_integer, require_number


def single_cell(n_sides: int = 6, area: float = 1.0, noise: float = NOISE, seed=None) -> Tissue:
    """One free regular polygon of ``n_sides`` sides and area ``area`` (no box).

    The single-cell system of the supplement, Sec. II.C.
    """
    n_sides = require_integer("n_sides", n_sides, 3)
    area = require_number("area", area, minimum=0, strict=True)
    noise = require_number("noise", noise, minimum=0)
    radius = np.sqrt(2.0 * area / (n_sides * np.sin(2.0 * np.pi / n_sides)))
    angles = np.pi / 2 + 2.0 * np.pi * np.arange(n_sides) / n_sides
    positions = radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    if noise:
        positions = positions + np.random.default_rng(seed).normal(0.0, noise, positions.shape)
    return Tissue.from_polygons(positions, [list(range(n_sides))], Box.free())
