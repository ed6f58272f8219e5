"""Crystals: the periodic honeycomb of regular hexagons and the rhombile (calisson) tiling.

Cells have unit area (A0 = 1) before the stress-free preparation of
:mod:`vertexflow.dynamics.preparation`.  Builders perturb the vertices with Gaussian noise
of standard deviation ``noise`` (0.01 by default, supplement Sec. I.A), drawn from
``numpy.random.default_rng(seed)`` so that a seed reproduces a tissue exactly; a run
builds without noise and perturbs the prepared tissue with
:func:`vertexflow.tissues.perturb` instead.
"""

from __future__ import annotations

import numpy as np

from ..defaults import N_CELLS, NOISE, RHOMBILE_SHAPE
from ..errors import ParameterError
from ..mesh import Box, Tissue, cell_polygons
from ..validation import require_integer, require_number

#: Circumradius of a regular hexagon of unit area.
HEX_RADIUS = float(np.sqrt(2.0 / (3.0 * np.sqrt(3.0))))


#: Largest accepted box aspect ratio (either way) of a periodic honeycomb.
MAX_ASPECT = 4.0


def _best_honeycomb(n_cells: int):
    """(nx, ny) with nx * ny = n_cells, ny even, box aspect nearest 1; None if none within
    ``MAX_ASPECT``."""
    best = None
    for ny in range(2, n_cells + 1, 2):
        if n_cells % ny:
            continue
        nx = n_cells // ny
        if nx < 2:  # a single column would make each cell its own neighbour
            continue
        score = abs(np.log((nx * np.sqrt(3.0)) / (ny * 1.5)))
        if score <= np.log(MAX_ASPECT) and (best is None or score < best[0]):
            best = (score, nx, ny)
    return None if best is None else best[1:]


def hexagonal_shape(n_cells: int) -> tuple[int, int]:
    """The (nx, ny) honeycomb of ``n_cells`` cells whose periodic box is nearest to square.

    ``ny`` (the number of rows) must be even for the honeycomb to be periodic and
    ``nx >= 2``, so not every count can be tiled; the error then suggests nearby counts that can.
    """
    n_cells = require_integer("n_cells", n_cells, 1)
    best = _best_honeycomb(n_cells)
    if best is None:
        near = [n for n in range(max(2, n_cells - 20), n_cells + 21) if _best_honeycomb(n)]
        hint = ", ".join(map(str, near[:6]))
        raise ParameterError(
            f"n_cells = {n_cells} cannot be tiled by a periodic honeycomb in a near-square box "
            f"(it needs nx * ny with nx >= 2, ny even and an aspect ratio within {MAX_ASPECT:g}); try one "
            f"of {hint} (--cells), or use --init voronoi (from Python: hexagonal(shape=(nx, ny)) "
            "or voronoi)"
        )
    return best


def hexagonal(n_cells: int | None = None, shape: tuple[int, int] | None = None,
              noise: float = NOISE, seed=None) -> Tissue:
    """A periodic honeycomb of regular unit-area hexagons with Gaussian vertex noise.

    Parameters
    ----------
    n_cells : int
        Number of cells (default 1000); the (nx, ny) grid nearest to a square box is
        chosen (:func:`hexagonal_shape`).  Given together with ``shape`` it must equal
        ``nx * ny``.
    shape : (nx, ny), optional
        Cells per row and number of rows (``ny`` even).
    noise : float
        Standard deviation of the Gaussian vertex displacement (units sqrt(A0), default
        0: a perfect crystal).
    seed : int or None
        Seed of the noise.
    """
    if shape is None:
        nx, ny = hexagonal_shape(N_CELLS if n_cells is None else n_cells)
    else:
        nx, ny = require_integer("shape[0]", shape[0], 2), require_integer("shape[1]", shape[1], 2)
        if ny % 2:
            raise ParameterError(f"shape = {shape}; the number of rows ny must be even")
        if n_cells is not None and n_cells != nx * ny:
            raise ParameterError(
                f"n_cells = {n_cells!r} but shape = {tuple(shape)} makes {nx * ny} cells; "
                "give one of them (or n_cells = nx * ny)"
            )
    noise = require_number("noise", noise, minimum=0)
    R = HEX_RADIUS
    w = np.sqrt(3.0) * R
    box = Box.periodic_box(nx * w, ny * 1.5 * R)
    angles = np.deg2rad(90.0 + 60.0 * np.arange(6))
    corners = R * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    centres = np.array([[(i + 0.5 * (j % 2)) * w, j * 1.5 * R] for j in range(ny) for i in range(nx)])
    points = (centres[:, None, :] + corners[None, :, :]).reshape(-1, 2)
    vertex_of, positions = merge_periodic_points(points, box, tol=1e-6 * R)
    cells = vertex_of.reshape(-1, 6)
    positions = positions + np.random.default_rng(seed).normal(0.0, noise, positions.shape) if noise else positions
    return Tissue.from_polygons(wrapped_into(positions, box), cells, box)


def rhombile(shape: tuple[int, int] | None = None, noise: float = 0.0, seed=None,
             n_cells: int | None = None) -> Tissue:
    """A perfect periodic rhombile (calisson) tiling of unit-area 60-degree rhombi.

    Each hexagon of a ``shape = (nx, ny)`` honeycomb (``ny`` even) is cut into three
    rhombi by joining its centre to every other corner, so the tissue has
    ``3 nx ny`` cells, 3-fold vertices (the hexagon centres and the other corners) and
    genuine 6-fold vertices (the joined corners): the rhombile crystal of the
    supplement, "Stability of a perfect rhombile pattern".  Its mean cluster
    coordination is Z = 4 and each rhombus has q = 1/2 (edge shape tensor).  The T1
    rules never flip an edge at a many-fold vertex, so the 6-fold vertices persist.

    Give ``shape`` or ``n_cells`` (a multiple of 3 whose third a near-square honeycomb
    tiles, :func:`hexagonal_shape`); neither: (18, 18), 972 cells.
    """
    if shape is not None and n_cells is not None:
        raise ParameterError("give rhombile either shape or n_cells, not both")
    if n_cells is not None:
        n_cells = require_integer("n_cells", n_cells, 1)
        shape = None if n_cells % 3 else _best_honeycomb(n_cells // 3)
        if shape is None:
            near = [3 * k for k in range(max(1, n_cells // 3 - 20), n_cells // 3 + 21)
                    if _best_honeycomb(k)]
            near = sorted(near, key=lambda n: abs(n - n_cells))[:4]
            raise ParameterError(
                f"n_cells = {n_cells} cannot be tiled by rhombi: a rhombile crystal has 3 cells "
                "per hexagon of a near-square periodic honeycomb; try one of "
                f"{', '.join(map(str, sorted(near)))} (--cells)")
    honeycomb = hexagonal(shape=RHOMBILE_SHAPE if shape is None else shape, noise=0.0)
    scale = np.sqrt(3.0)  # hexagons of area 3 make rhombi of area 1
    box = honeycomb.box.scaled(scale)
    positions = [honeycomb.positions * scale]
    cells = []
    n_verts = honeycomb.n_verts
    polygons = cell_polygons(honeycomb)
    for c in range(honeycomb.n_cells):
        corners = polygons.vertex_id[polygons.offsets[c]:polygons.offsets[c + 1]]
        polygon = polygons.polygon(c) * scale
        centre = polygon.mean(axis=0)
        angle = np.degrees(np.arctan2(*(polygon - centre)[:, ::-1].T))
        first = int(np.argmin(np.abs(((angle - 90.0 + 180.0) % 360.0) - 180.0)))  # the top corner
        k = [corners[(first + j) % 6] for j in range(6)]
        positions.append(centre[None, :])
        m = n_verts + c
        cells += [[m, k[0], k[1], k[2]], [m, k[2], k[3], k[4]], [m, k[4], k[5], k[0]]]
    positions = np.vstack(positions)
    if noise := require_number("noise", noise, minimum=0):
        positions = positions + np.random.default_rng(seed).normal(0.0, noise, positions.shape)
    return Tissue.from_polygons(wrapped_into(positions, box), cells, box)


def merge_periodic_points(points: np.ndarray, box: Box, tol: float):
    """Identify points that are periodic images of one another (closer than ``tol``); in a
    free box (:meth:`Box.free`), points that coincide.

    Returns ``(index, positions)``: the merged vertex of every input point and one wrapped
    position per merged vertex.  Uses a (periodic) k-d tree and connected components (scipy
    is imported here, so that ``import vertexflow`` stays fast).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    wrapped = wrapped_into(points, box)
    tree = (cKDTree(np.mod(wrapped, [box.Lx, box.Ly]), boxsize=[box.Lx, box.Ly]) if box.periodic
            else cKDTree(wrapped))
    pairs = tree.query_pairs(tol, output_type="ndarray")
    n = len(points)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    _, first, index = np.unique(labels, return_index=True, return_inverse=True)
    return index.astype(np.int64), wrapped[first]


def wrapped_into(points: np.ndarray, box: Box) -> np.ndarray:
    """A copy of ``points`` wrapped into the box."""
    out = np.array(points, dtype=np.float64)
    box.wrap(out)
    return out
