"""Hexatic order of cells and of the tissue (main text, text after Fig. 1; docs/model.md,
"Observables").

.. math::

    \\Psi_j = \\frac{1}{N_j} \\sum_{k \\in \\mathrm{nb}(j)} e^{6 i \\theta_{jk}},
    \\qquad \\psi_6 = \\Big| \\frac{1}{N} \\sum_j \\Psi_j \\Big|,

with :math:`\\theta_{jk}` the angle of the vector between the vertex-averaged centres of
cells j and k.  Dimensionless.
"""

from __future__ import annotations

import numpy as np

from .._kernels.analysis import hexatic_kernel
from ..mesh import Geometry, Polygons, cell_polygons
from ..validation import require_number
from ._common import geometry_of


def cell_hexatic(tissue, geom: Geometry | None = None, min_bond_length: float = 0.0,
                 polygons: Polygons | None = None) -> np.ndarray:
    """Local hexatic order of every cell, complex array (n_cells,).

    .. math::

        \\Psi_j = \\frac{1}{N_j} \\sum_{k} e^{6 i \\theta_{jk}},
        \\qquad \\theta_{jk} = \\arg(\\mathbf r_k - \\mathbf r_j)

    (main text, definition of psi6; supplement Sec. "Bond-orientational correlation
    function"; docs/model.md "Observables").  ``r_j`` is the vertex mean of cell j.

    Conventions:

    * the bonds of cell j are its edges whose other side is a cell; free-boundary edges
      (no cell on the other side) are skipped.  Each shared edge counts once as a bond, so
      ``N_j`` is the number of such edges.  In any ordinary tissue this is identical to the
      number of distinct neighbour cells; the two differ only when two cells share more
      than one edge (possible in tiny periodic boxes, where the edges then correspond to
      different periodic images of the neighbour);
    * the centre difference is computed exactly through the shared edge h,
      ``r_k - r_j = (mid(h) - r_j) - (mid(twin h) - r_k)``, each cell polygon being
      unwrapped from its first vertex with the box's minimum image of each edge vector.
      It equals the minimum-image centre difference of docs/model.md whenever that is
      unambiguous (centres closer than half the box), and stays right in sheared boxes;
    * a cell with no bond (a lone free cell) has ``Psi_j = 0``;
    * ``min_bond_length`` > 0 drops the bonds across edges shorter than it (units
      sqrt(A0)), so that cells meeting only at a many-fold cluster of close vertices (a
      collapsed edge) are not neighbours, as they are not across a true many-fold vertex.
      The default, 0, keeps every shared edge (docs/rhombile.md compares both on the
      rhombile regime).

    ``geom`` (optional) is the tissue's current :class:`Geometry`, and ``polygons`` its
    :func:`~vertexflow.mesh.cell_polygons`, to skip recomputing them.
    Dimensionless; ``|Psi_j| <= 1``.  Example: ``vf.analysis.cell_hexatic(vf.hexagonal(100,
    noise=0))`` is 1 for every cell.
    """
    geom = geometry_of(tissue, geom)
    psi = np.empty(tissue.n_cells, dtype=np.complex128)
    n_bonds = np.empty(tissue.n_cells, dtype=np.int64)
    polys = cell_polygons(tissue, geom) if polygons is None else polygons
    min_bond_length = require_number("min_bond_length", min_bond_length, minimum=0)
    hexatic_kernel(polys.points, polys.offsets, polys.order, geom.centre, tissue.he_cell,
                   tissue.he_twin, min_bond_length, psi, n_bonds)
    return psi


def psi6(tissue, geom: Geometry | None = None, min_bond_length: float = 0.0,
         polygons: Polygons | None = None) -> float:
    """Tissue hexatic order parameter (dimensionless, in [0, 1]).

    .. math::

        \\psi_6 = \\Big| \\frac{1}{N} \\sum_{j=1}^{N} \\Psi_j \\Big|

    with :math:`\\Psi_j` from :func:`cell_hexatic` (main text, text after Fig. 1;
    supplement Sec. "Bond-orientational correlation function"; docs/model.md "Observables").
    A perfect honeycomb, in any orientation, gives 1, and so does a perfect rhombile
    crystal.  ``min_bond_length``, ``geom`` and ``polygons``: see :func:`cell_hexatic`.
    """
    return float(abs(np.mean(cell_hexatic(tissue, geom, min_bond_length, polygons))))
