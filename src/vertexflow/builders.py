"""Initial tissues: hexagonal crystal, random periodic Voronoi, a single free cell, arrays.

All builders make cells of mean area A0 = 1 (before the stress-free preparation of
:mod:`vertexflow.preparation`) and perturb the vertices with Gaussian noise of standard
deviation ``noise`` (0.01 by default, supplement Sec. I.A), drawn from
``numpy.random.default_rng(seed)`` so that a seed reproduces a tissue exactly.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import Voronoi, cKDTree

from .box import Box, wrap_positions
from .errors import MeshError, ParameterError
from .mesh import Tissue
from .validation import require_integer, require_number

#: Circumradius of a regular hexagon of unit area.
HEX_RADIUS = float(np.sqrt(2.0 / (3.0 * np.sqrt(3.0))))


def from_arrays(positions, cells, box_size=None, strain: float = 0.0) -> Tissue:
    """A tissue from vertex positions (n, 2), cells' counterclockwise vertex indices and
    an optional periodic box size ``(Lx, Ly)`` (``None`` for a free boundary)."""
    box = Box.free() if box_size is None else Box.periodic_box(*box_size, strain=strain)
    return Tissue.from_polygons(positions, cells, box)


def _rng(seed):
    return np.random.default_rng(seed)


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
            f"of {hint}, give shape=(nx, ny), or use the voronoi builder"
        )
    return best


def hexagonal(n_cells: int | None = 1000, shape: tuple[int, int] | None = None,
              noise: float = 0.01, seed=None) -> Tissue:
    """A periodic honeycomb of regular unit-area hexagons with Gaussian vertex noise.

    Parameters
    ----------
    n_cells : int
        Number of cells; the (nx, ny) grid nearest to a square box is chosen
        (:func:`hexagonal_shape`).  Ignored when ``shape`` is given.
    shape : (nx, ny), optional
        Cells per row and number of rows (``ny`` even).
    noise : float
        Standard deviation of the Gaussian vertex displacement (units sqrt(A0)).
    seed : int or None
        Seed of the noise.
    """
    if shape is None:
        nx, ny = hexagonal_shape(n_cells)
    else:
        nx, ny = require_integer("shape[0]", shape[0], 2), require_integer("shape[1]", shape[1], 2)
        if ny % 2:
            raise ParameterError(f"shape = {shape}; the number of rows ny must be even")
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
    positions = positions + _rng(seed).normal(0.0, noise, positions.shape) if noise else positions
    return Tissue.from_polygons(_wrapped(positions, box), cells, box)


def rhombile(shape: tuple[int, int] = (18, 18), noise: float = 0.0, seed=None) -> Tissue:
    """A perfect periodic rhombile (calisson) tiling of unit-area 60-degree rhombi.

    Each hexagon of a ``shape = (nx, ny)`` honeycomb (``ny`` even) is cut into three
    rhombi by joining its centre to every other corner, so the tissue has
    ``3 nx ny`` cells, 3-fold vertices (the hexagon centres and the other corners) and
    genuine 6-fold vertices (the joined corners): the rhombile crystal of the
    supplement, "Stability of a perfect rhombile pattern".  Its mean cluster
    coordination is Z = 4 and each rhombus has q = 1/2 (edge shape tensor).  The T1
    rules never flip an edge at a many-fold vertex, so the 6-fold vertices persist.
    """
    honeycomb = hexagonal(shape=shape, noise=0.0)
    scale = np.sqrt(3.0)  # hexagons of area 3 make rhombi of area 1
    box = honeycomb.box.scaled(scale)
    positions = [honeycomb.positions * scale]
    cells = []
    n_verts = honeycomb.n_verts
    for c in range(honeycomb.n_cells):
        corners = honeycomb.cell_vertices(c)
        polygon = honeycomb.cell_polygon(c) * scale
        centre = polygon.mean(axis=0)
        angle = np.degrees(np.arctan2(*(polygon - centre)[:, ::-1].T))
        first = int(np.argmin(np.abs(((angle - 90.0 + 180.0) % 360.0) - 180.0)))  # the top corner
        k = [corners[(first + j) % 6] for j in range(6)]
        positions.append(centre[None, :])
        m = n_verts + c
        cells += [[m, k[0], k[1], k[2]], [m, k[2], k[3], k[4]], [m, k[4], k[5], k[0]]]
    positions = np.vstack(positions)
    if noise := require_number("noise", noise, minimum=0):
        positions = positions + _rng(seed).normal(0.0, noise, positions.shape)
    return Tissue.from_polygons(_wrapped(positions, box), cells, box)


def voronoi(n_cells: int = 1000, noise: float = 0.01, seed=None, aspect: float = 1.0) -> Tissue:
    """Random periodic Voronoi tessellation of ``n_cells`` uniform seeds (supplement Sec. I.A).

    The box has area ``n_cells`` (mean cell area A0 = 1) and ``Lx/Ly = aspect``.  The
    tessellation is computed with :class:`scipy.spatial.Voronoi` on the 3x3 periodic images
    of the seeds; the regions of the central seeds become the cells.
    """
    n_cells = require_integer("n_cells", n_cells, 3)
    noise = require_number("noise", noise, minimum=0)
    rng = _rng(seed)
    Ly = np.sqrt(n_cells / aspect)
    box = Box.periodic_box(aspect * Ly, Ly)
    seeds = rng.uniform(0.0, 1.0, (n_cells, 2)) * [box.Lx, box.Ly]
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
        positions = positions + rng.normal(0.0, noise, positions.shape)
    try:
        return Tissue.from_polygons(_wrapped(positions, box), cells, box)
    except MeshError as exc:  # tiny boxes: cells touch their own images
        raise ParameterError(
            f"voronoi(n_cells={n_cells}, seed={seed}) gives no valid periodic tissue ({exc}); "
            "use more cells (about 20 or more) or another seed"
        ) from None


def single_cell(n_sides: int = 6, area: float = 1.0, noise: float = 0.01, seed=None) -> Tissue:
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
        positions = positions + _rng(seed).normal(0.0, noise, positions.shape)
    return Tissue.from_polygons(positions, [list(range(n_sides))], Box.free())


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
    wrap_positions(tissue.positions, tissue.box.params)


def merge_periodic_points(points: np.ndarray, box: Box, tol: float):
    """Identify points that are periodic images of one another (closer than ``tol``).

    Returns ``(index, positions)``: the merged vertex of every input point and one wrapped
    position per merged vertex.  Uses a periodic k-d tree and connected components.
    """
    wrapped = _wrapped(points, box)
    tree = cKDTree(np.mod(wrapped, [box.Lx, box.Ly]), boxsize=[box.Lx, box.Ly])
    pairs = tree.query_pairs(tol, output_type="ndarray")
    n = len(points)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    _, first, index = np.unique(labels, return_index=True, return_inverse=True)
    return index.astype(np.int64), wrapped[first]


def _wrapped(points: np.ndarray, box: Box) -> np.ndarray:
    out = np.array(points, dtype=np.float64)
    wrap_positions(out, box.params)
    return out
