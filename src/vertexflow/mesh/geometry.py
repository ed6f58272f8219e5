"""Cell geometry of a tissue: areas, perimeters, centres, the three shape tensors, and the
one polygon unwrapper.

:func:`compute_geometry` runs the geometry kernels (:mod:`vertexflow._kernels.geometry`)
into a :class:`Geometry`.  Shape tensors (main text Eq. 3 and supplement Sec. IV;
docs/model.md, "Shape tensors"; ``q = sqrt(2 tr Q^2)``):

* ``edge`` (default): ``Q = (sum_k l_k t_k (x) t_k)/P - I/2``;
* ``vertex_inertia``: ``M = sum_i rho_i (x) rho_i`` about the vertex mean,
  ``Q = 1/2 [M/tr M - I/2]``;
* ``area_inertia``: ``M = int (|r|^2 I - r (x) r) d^2r`` about the area centroid,
  ``Q = 5/8 [I/2 - M/tr M]``.

:func:`cell_polygons` is the only place that unwraps cells across the periodic boundary
(for the analyses, the plots and the exports).  Lengths are in sqrt(A0), areas in A0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.geometry import _polygons_kernel, edge_geometry_kernel, geometry_kernel
from ..errors import MeshError
from ..validation import lookup

#: Names of the shape tensors and the integer codes the kernels use.
SHAPE_TENSORS = {"edge": 0, "vertex_inertia": 1, "area_inertia": 2}


def shape_tensor_code(name: str) -> int:
    """The kernel code of the shape tensor ``name``; a clear error for an unknown name."""
    return lookup("shape tensor", name, SHAPE_TENSORS)


@dataclass
class Geometry:
    """Per-cell and per-half-edge geometry of a tissue (the output of :func:`compute_geometry`).

    ``q_edge`` and ``q_active`` hold (Q_xx, Q_xy); use :func:`as_tensors` for (C, 2, 2).
    """

    edge_vec: np.ndarray
    edge_len: np.ndarray
    edge_inv: np.ndarray
    area: np.ndarray
    perimeter: np.ndarray
    q_edge: np.ndarray
    q_active: np.ndarray
    centre: np.ndarray

    @classmethod
    def empty(cls, n_half_edges: int, n_cells: int) -> "Geometry":
        return cls(np.zeros((n_half_edges, 2)), np.zeros(n_half_edges), np.zeros(n_half_edges),
                   np.zeros(n_cells),
                   np.zeros(n_cells), np.zeros((n_cells, 2)), np.zeros((n_cells, 2)),
                   np.zeros((n_cells, 2)))


def check_geometry(tissue, geom: Geometry) -> None:
    """:meth:`Tissue.check_arrays`, and ``geom`` sized for ``tissue``."""
    tissue.check_arrays()
    if geom.area.shape != (tissue.n_cells,) or geom.edge_vec.shape != (tissue.n_half_edges, 2):
        raise MeshError(f"the geometry holds {geom.area.shape[0]} cells and "
                        f"{geom.edge_vec.shape[0]} half-edges but the tissue {tissue.n_cells} "
                        f"and {tissue.n_half_edges}; compute it for this tissue")


def fill_geometry(tissue, geom: Geometry, shape_code: int, check: bool = True) -> int:
    """Run the geometry kernel of ``shape_code`` (:data:`edge_geometry_kernel` for the
    edge tensor, which compiles no inertia tensor, else :data:`geometry_kernel`) on
    ``tissue`` into ``geom``; return the bad cell or -1.  The tissue's arrays and
    ``geom``'s shapes are checked first (so that no kernel reads out of bounds), unless
    ``check`` is False: for a caller that checked them after anything but its own kernels
    last touched them (the run loop, at every record)."""
    if check:
        check_geometry(tissue, geom)
    kernel = edge_geometry_kernel if shape_code == 0 else geometry_kernel
    return kernel(
        tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_next, tissue.he_twin,
        tissue.cell_he, tissue.edges, tissue.box.vector, shape_code, True, geom.edge_vec,
        geom.edge_len, geom.edge_inv, geom.area, geom.perimeter, geom.q_edge, geom.q_active,
        geom.centre, 0.0,
    )[0]


def compute_geometry(tissue, shape_tensor: str = "edge") -> Geometry:
    """All geometry of ``tissue`` for the shape tensor ``shape_tensor``.

    Inverted cells are not an error here: their areas come out negative.
    """
    geom = Geometry.empty(tissue.n_half_edges, tissue.n_cells)
    fill_geometry(tissue, geom, shape_tensor_code(shape_tensor))
    return geom


@dataclass(frozen=True)
class Polygons:
    """Every cell as an unwrapped polygon whose vertex mean is the cell centre (in the box).

    Cell ``c`` is ``points[offsets[c]:offsets[c + 1]]`` (counterclockwise, units sqrt(A0));
    ``order[k]`` is the half-edge leaving point ``k`` and ``vertex_id[k]`` the tissue
    vertex point ``k`` copies.  Cells crossing the periodic boundary come out whole,
    extending past the box edge, so differences of points of one cell are exact
    displacements.
    """

    points: np.ndarray
    offsets: np.ndarray
    order: np.ndarray
    vertex_id: np.ndarray

    @property
    def sides(self) -> np.ndarray:
        """Number of sides of every cell."""
        return np.diff(self.offsets)

    def polygon(self, cell: int) -> np.ndarray:
        """The (k, 2) unwrapped polygon of ``cell``."""
        return self.points[self.offsets[cell]:self.offsets[cell + 1]]


def cell_polygons(tissue, geom: Geometry | None = None) -> Polygons:
    """The unwrapped polygon of every cell (see :class:`Polygons`).

    Each polygon is walked from the cell's first half-edge by summing the minimum-image
    edge vectors of ``geom`` (the tissue's current geometry, computed if not given) and
    then placed around the cell's wrapped vertex mean.
    """
    geom = compute_geometry(tissue) if geom is None else geom
    n_points = int(np.count_nonzero(tissue.he_cell >= 0))
    points = np.empty((n_points, 2))
    offsets = np.empty(tissue.n_cells + 1, dtype=np.int64)
    order = np.empty(n_points, dtype=np.int64)
    _polygons_kernel(tissue.positions, tissue.he_src, tissue.he_next, tissue.cell_he,
                     geom.edge_vec, geom.centre, points, offsets, order)
    return Polygons(points, offsets, order, tissue.he_src[order])



def as_tensors(q: np.ndarray) -> np.ndarray:
    """(C, 2) arrays of (Q_xx, Q_xy) as symmetric traceless (C, 2, 2) tensors."""
    out = np.empty((q.shape[0], 2, 2))
    out[:, 0, 0] = q[:, 0]
    out[:, 1, 1] = -q[:, 0]
    out[:, 0, 1] = out[:, 1, 0] = q[:, 1]
    return out


def cell_areas(tissue) -> np.ndarray:
    """Signed cell areas A_J (units of A0); positive for counterclockwise cells."""
    return compute_geometry(tissue).area


def cell_perimeters(tissue) -> np.ndarray:
    """Cell perimeters P_J = sum of edge lengths (units of sqrt(A0))."""
    return compute_geometry(tissue).perimeter


def cell_centres(tissue) -> np.ndarray:
    """Vertex-averaged cell centres (C, 2), wrapped into the box."""
    return compute_geometry(tissue).centre


def shape_tensors(tissue, shape_tensor: str = "edge") -> np.ndarray:
    """Cell shape tensors Q_J as (C, 2, 2) arrays (main text Eq. 3, supplement Sec. IV)."""
    return as_tensors(compute_geometry(tissue, shape_tensor).q_active)


def elongation(q: np.ndarray) -> np.ndarray:
    """Cell elongation ``q_J = sqrt(2 tr Q_J^2) = 2 sqrt(Q_xx^2 + Q_xy^2)`` from (C, 2) or (C, 2, 2)."""
    q = np.asarray(q)
    if q.ndim == 3:
        q = np.stack([q[:, 0, 0], q[:, 0, 1]], axis=1)
    return 2.0 * np.hypot(q[:, 0], q[:, 1])
