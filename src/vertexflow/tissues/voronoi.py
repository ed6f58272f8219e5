"""Random periodic Voronoi tissues (supplement Sec. I.A)."""

from __future__ import annotations

import numpy as np

from ..defaults import N_CELLS, NOISE
from ..errors import MeshError, ParameterError
from ..mesh import Box, Tissue
from ..validation import require_integer, require_number
from .lattices import merge_periodic_points, wrapped_into


def voronoi(n_cells: int = N_CELLS, noise: float = NOISE, seed=None, aspect: float = 1.0) -> Tissue:
    """Random periodic Voronoi tessellation of ``n_cells`` uniform seeds (supplement Sec. I.A).

    The box has area ``n_cells`` (mean cell area A0 = 1) and ``Lx/Ly = aspect``.  The
    tessellation is computed with :class:`scipy.spatial.Voronoi` on the 3x3 periodic images
    of the seeds; the regions of the central seeds become the cells.
    """
    from scipy.spatial import Voronoi  # here, so that `import vertexflow` stays fast

    n_cells = require_integer("n_cells", n_cells, 3)
    noise = require_number("noise", noise, minimum=0)
    gen = np.random.default_rng(seed)
    Ly = np.sqrt(n_cells / aspect)
    box = Box.periodic_box(aspect * Ly, Ly)
    seeds = gen.uniform(0.0, 1.0, (n_cells, 2)) * [box.Lx, box.Ly]
    shifts = np.array([[i, j] for i in (0, -1, 1) for j in (0, -1, 1)], dtype=float) * [box.Lx, box.Ly]
    tiled = (seeds[None, :, :] + shifts[:, None, :]).reshape(-1, 2)
    vor = Voronoi(tiled)
    polygons = []
    for k in range(n_cells):  # the first n_cells tiled points are the unshifted seeds
        region = vor.regions[vor.point_region[k]]
        if -1 in region or len(region) < 3:
            raise ParameterError("the Voronoi tessellation has an unbounded region; use more cells")
        pts = vor.vertices[region]
        order = np.argsort(np.arctan2(pts[:, 1] - seeds[k, 1], pts[:, 0] - seeds[k, 0]))
        polygons.append(pts[order])
    points = np.vstack(polygons)
    vertex_of, positions = merge_periodic_points(points, box, tol=1e-9 * np.sqrt(n_cells))
    offsets = np.cumsum([0] + [len(p) for p in polygons])
    cells = [vertex_of[offsets[k]:offsets[k + 1]] for k in range(n_cells)]
    if noise:
        positions = positions + gen.normal(0.0, noise, positions.shape)
    try:
        return Tissue.from_polygons(wrapped_into(positions, box), cells, box)
    except MeshError as exc:  # tiny boxes: cells touch their own images
        raise ParameterError(
            f"voronoi(n_cells={n_cells}, seed={seed}) gives no valid periodic tissue ({exc}); "
            "use more cells (about 20 or more) or another seed"
        ) from None
