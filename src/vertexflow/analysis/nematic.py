"""The coarse-grained nematic field of the cell shapes and its topological defects
(supplement Sec. V, "Detection of topological defects"; docs/model.md, "Topological
defects").

.. math::

    Q(r) = \\frac{\\sum_{|r - r_J| < r_c} w(r - r_J) \\, Q_J}{\\sum_{|r - r_J| < r_c} w(r - r_J)},
    \\qquad w(r) \\propto \\exp\\left(-\\frac{|r|^2}{2 \\sigma^2}\\right),

with r_J the vertex mean of cell J, Q_J its shape tensor, sigma = 0.75 cell length and
r_c = 3 sigma, on the nodes of a regular :class:`Grid`: periodic (tiling the box, sheared
with a Lees-Edwards box) for a periodic tissue, free (covering the cell centres) for a
tissue without a box, such as one segmented from an image.  The *cell length* is
``sqrt(<A_J>)``, the square root of the mean cell area (1 = sqrt(A0) for a relaxed
simulated tissue).  :func:`find_defects` takes the winding number of the director
``theta = atan2(Q_xy, Q_xx) / 2`` around every grid plaquette and the orientation psi of
every +-1/2 defect by the supplement's formula (Vromans & Giomi 2016): a +1/2 defect's
psi points from its core along its tail, the side where the director is radial (for
``theta = phi/2`` it is psi = 0); for a -1/2 defect psi is one of its three arms where the
director is radial (defined modulo 2 pi/3).  Lengths in the tissue's unit (sqrt(A0) for
a simulation), angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.defects import grid_sums_kernel, plaquette_defects_kernel
from ..defaults import (DEFECT_CUTOFF, DEFECT_MAX_GRID_NODES, DEFECT_MAX_KERNEL_RADIUS,
                        DEFECT_SIGMA, DEFECT_SPACING)
from ..errors import ParameterError
from ..mesh import Box, Geometry, compute_geometry
from ..validation import require_number
from ._common import check_tissue


@dataclass(frozen=True)
class Grid:
    """A regular grid of ``nx * ny`` nodes ``origin + (i dx + j shear dy, j dy)``.

    ``periodic``: the grid tiles ``box`` (node indices wrap; ``shear`` is the box's
    Lees-Edwards strain); otherwise it is free (``box`` is :meth:`Box.free`) and nodes
    outside ``0..nx-1, 0..ny-1`` do not exist.  Make one with :meth:`for_box` or
    :meth:`covering`.
    """

    origin: tuple
    dx: float
    dy: float
    shear: float
    nx: int
    ny: int
    box: Box

    @property
    def periodic(self) -> bool:
        return self.box.periodic

    @property
    def lattice(self) -> np.ndarray:
        """``(dx, dy, shear)`` as the kernels take it."""
        return np.array([self.dx, self.dy, self.shear])

    @property
    def shape(self) -> tuple:
        """``(ny, nx)``: fields on the grid are ``(ny, nx, ...)`` arrays, row j first."""
        return (self.ny, self.nx)

    def nodes(self) -> np.ndarray:
        """Node positions (ny, nx, 2) (not wrapped: a sheared grid's rows lean)."""
        i, j = np.meshgrid(np.arange(self.nx), np.arange(self.ny))
        return np.stack([self.origin[0] + i * self.dx + j * self.shear * self.dy,
                         self.origin[1] + j * self.dy], axis=-1)

    @classmethod
    def for_box(cls, box: Box, spacing: float) -> "Grid":
        """The periodic grid of ``box`` whose spacing is closest to ``spacing``: ``nx =
        round(Lx / spacing)`` nodes along x (at least 4), likewise along y, from the
        origin; a sheared box gives a grid sheared with it."""
        spacing = require_number("spacing", spacing, minimum=0, strict=True)
        if not box.periodic:
            raise ParameterError("Grid.for_box needs a periodic box; use Grid.covering(points, "
                                 "spacing) for a tissue without a box")
        nx, ny = (int(round(side / spacing)) for side in (box.Lx, box.Ly))
        _check_size(nx, ny, spacing)
        if min(nx, ny) < 4:
            raise ParameterError(
                f"spacing = {spacing:g} gives a {nx} x {ny} grid on the {box.Lx:g} x {box.Ly:g} "
                f"box; at least 4 x 4 nodes are needed: use spacing <= {min(box.Lx, box.Ly) / 4:g}"
            )
        return cls((0.0, 0.0), box.Lx / nx, box.Ly / ny, box.strain, nx, ny, box)

    @classmethod
    def covering(cls, points, spacing: float) -> "Grid":
        """A free square grid of spacing ``spacing`` covering the bounding box of the finite
        ``points`` (n, 2), centred on it (so that rotating the points by 90 degrees maps the
        grid onto itself)."""
        spacing = require_number("spacing", spacing, minimum=0, strict=True)
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        points = points[np.isfinite(points).all(axis=1)]
        if points.shape[0] == 0:
            raise ParameterError("no finite points to cover with a grid")
        lo, hi = points.min(axis=0), points.max(axis=0)
        nx, ny = (int(np.ceil(s)) + 1 for s in (hi - lo) / spacing)
        _check_size(nx, ny, spacing)
        centre = 0.5 * (lo + hi)
        origin = (float(centre[0] - 0.5 * (nx - 1) * spacing),
                  float(centre[1] - 0.5 * (ny - 1) * spacing))
        return cls(origin, spacing, spacing, 0.0, nx, ny, Box.free())


def _check_size(nx, ny, spacing) -> None:
    if nx * ny > DEFECT_MAX_GRID_NODES:
        raise ParameterError(
            f"spacing = {spacing:g} gives a grid of {nx:.0f} x {ny:.0f} nodes; at most "
            f"{DEFECT_MAX_GRID_NODES:g} are allowed: use a larger spacing"
        )


def kernel_sums(points, values, grid: Grid, sigma: float, cutoff: float, tophat: bool = False,
                sums=None, weights=None):
    """``(sums, weights)``: ``sum_J w(r_n - r_J) values_J`` (ny, nx, m) and
    ``sum_J w(r_n - r_J)`` (ny, nx) at every node r_n of ``grid``, with the Gaussian
    ``w(r) = exp(-|r|^2 / (2 sigma^2))`` (or ``w = 1`` if ``tophat``) for ``|r| < cutoff``.
    Given ``sums`` and ``weights`` are added to (to accumulate over many calls).  Points
    with a non-finite coordinate are skipped."""
    sigma = require_number("sigma", sigma, minimum=0, strict=True)
    cutoff = require_number("cutoff", cutoff, minimum=0, strict=True)
    if cutoff > DEFECT_MAX_KERNEL_RADIUS * min(grid.dx, grid.dy):
        raise ParameterError(
            f"the cut-off {cutoff:g} spans {cutoff / min(grid.dx, grid.dy):.0f} grid spacings; "
            f"at most {DEFECT_MAX_KERNEL_RADIUS} are allowed: use a smaller sigma or a larger "
            "spacing"
        )
    points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
    values = np.ascontiguousarray(values, dtype=np.float64)
    values = values.reshape(points.shape[0], values.shape[-1] if values.ndim > 1 else 1)
    if sums is None:
        sums = np.zeros((grid.ny, grid.nx, values.shape[1]))
        weights = np.zeros((grid.ny, grid.nx))
    grid_sums_kernel(points, values, np.asarray(grid.origin, dtype=np.float64), grid.lattice,
                     grid.nx, grid.ny, grid.periodic, sigma, cutoff, tophat, sums, weights)
    return sums, weights


def kernel_average(sums: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """``sums / weights`` per node, NaN where no point lies within the cut-off."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(weights[..., None] > 0, sums / weights[..., None], np.nan)


def cell_length(geom: Geometry) -> float:
    """The cell length ``sqrt(<|A_J|>)`` (units of the tissue's lengths)."""
    return float(np.sqrt(np.mean(np.abs(geom.area))))


@dataclass(frozen=True)
class NematicField:
    """A nematic field ``Q(r)`` on a :class:`Grid`: ``q`` (ny, nx, 2) holds
    ``(Q_xx, Q_xy)`` at the nodes (NaN where no cell lies within the cut-off)."""

    grid: Grid
    q: np.ndarray

    @property
    def angle(self) -> np.ndarray:
        """Director angle ``theta = atan2(Q_xy, Q_xx) / 2`` (ny, nx), in (-pi/2, pi/2]."""
        return 0.5 * np.arctan2(self.q[..., 1], self.q[..., 0])

    @property
    def elongation(self) -> np.ndarray:
        """``q(r) = sqrt(2 tr Q^2) = 2 |(Q_xx, Q_xy)|`` (ny, nx), as for a cell."""
        return 2.0 * np.hypot(self.q[..., 0], self.q[..., 1])


def defect_lengths(length: float, sigma=None, spacing=None, cutoff=DEFECT_CUTOFF) -> tuple:
    """``(sigma, spacing, cutoff)`` in the tissue's length unit: the given values, or the
    defaults (:data:`~vertexflow.defaults.DEFECT_SIGMA` cell lengths, ...) for a tissue of
    cell length ``length``; ``cutoff`` is in units of sigma."""
    sigma = DEFECT_SIGMA * length if sigma is None else require_number("sigma", sigma, 0, True)
    spacing = (DEFECT_SPACING * length if spacing is None
               else require_number("spacing", spacing, 0, True))
    cutoff = require_number("cutoff", cutoff, minimum=0, strict=True)
    return sigma, spacing, cutoff


def nematic_field(tissue, sigma: float | None = None, spacing: float | None = None,
                  cutoff: float = DEFECT_CUTOFF, shape_tensor: str = "edge",
                  geom: Geometry | None = None) -> NematicField:
    """The coarse-grained nematic field of the cell shape tensors of ``tissue``.

    .. math::

        Q(r) = \\sum_J w(r - r_J) Q_J / \\sum_J w(r - r_J),
        \\quad w(r) = e^{-|r|^2 / 2\\sigma^2} \\ (|r| < \\mathrm{cutoff} \\cdot \\sigma)

    (supplement Sec. V; the Gaussian's prefactor cancels).

    Parameters
    ----------
    sigma, spacing : float, optional
        Kernel width and grid spacing in the tissue's length unit; default 0.75 and 0.5
        cell lengths (:func:`cell_length`).
    cutoff : float
        Cut-off radius in units of sigma (default 3).
    shape_tensor : str
        The cell shape tensor Q_J (docs/model.md, "Shape tensors").
    geom : Geometry, optional
        The tissue's geometry for ``shape_tensor``, if already computed.

    A periodic tissue gets the periodic grid of its box (:meth:`Grid.for_box`), a free one
    a grid covering its cell centres (:meth:`Grid.covering`), where nodes farther than the
    cut-off from every cell centre are NaN.
    """
    check_tissue(tissue)
    if geom is None:
        geom = compute_geometry(tissue, shape_tensor)
    sigma, spacing, cutoff = defect_lengths(cell_length(geom), sigma, spacing, cutoff)
    grid = (Grid.for_box(tissue.box, spacing) if tissue.box.periodic
            else Grid.covering(geom.centre, spacing))
    sums, weights = kernel_sums(geom.centre, geom.q_active, grid, sigma, cutoff * sigma)
    return NematicField(grid, kernel_average(sums, weights))


@dataclass(frozen=True)
class Defects:
    """The topological defects of a nematic field: ``charge`` (n,) (+-1/2, rarely +1),
    ``position`` (n, 2) (plaquette centres, wrapped into a periodic box), ``orientation``
    (n,) psi in radians (NaN unless the charge is +-1/2; see the module docstring for
    its direction), ``plaquette`` (n,) the flat index ``j * nx + i`` of the plaquette's
    lower-left node."""

    charge: np.ndarray
    position: np.ndarray
    orientation: np.ndarray
    plaquette: np.ndarray

    def __len__(self) -> int:
        return int(self.charge.shape[0])

    def select(self, charge: float) -> "Defects":
        """The defects of one charge."""
        keep = self.charge == charge
        return Defects(self.charge[keep], self.position[keep], self.orientation[keep],
                       self.plaquette[keep])

    @property
    def total_charge(self) -> float:
        return float(np.sum(self.charge))


def find_defects(field: NematicField) -> Defects:
    """The defects of ``field``: every grid plaquette around which the director angle
    winds by ``2 pi k != 0`` (each step between neighbouring nodes wrapped into
    (-pi/2, pi/2]; docs/model.md), with the supplement's orientation for ``k = +-1/2``
    (:func:`vertexflow._kernels.defects.plaquette_defects_kernel`).  On a periodic grid
    the charges add up to zero."""
    if not isinstance(field, NematicField):
        raise ParameterError(f"field is a {type(field).__name__}; expected a NematicField "
                             "(vertexflow.analysis.nematic_field(tissue))")
    grid = field.grid
    q = np.ascontiguousarray(field.q, dtype=np.float64)
    if q.shape != (grid.ny, grid.nx, 2):
        raise ParameterError(f"field.q.shape = {q.shape}; expected {(grid.ny, grid.nx, 2)} "
                             "(ny, nx, (Q_xx, Q_xy)) for its grid")
    n_max = grid.nx * grid.ny
    twice = np.zeros(n_max, dtype=np.int64)
    corner = np.zeros(n_max, dtype=np.int64)
    psi = np.zeros(n_max)
    n = plaquette_defects_kernel(q, grid.periodic, grid.lattice, twice, corner, psi)
    corner = corner[:n]
    i, j = corner % grid.nx + 0.5, corner // grid.nx + 0.5
    position = np.stack([grid.origin[0] + i * grid.dx + j * grid.shear * grid.dy,
                         grid.origin[1] + j * grid.dy], axis=1)
    if grid.periodic:
        grid.box.wrap(position)
    return Defects(0.5 * twice[:n], position, psi[:n].copy(), corner)
