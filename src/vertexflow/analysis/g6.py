"""Bond-orientational correlation function g6(r) (supplement, Sec. "Bond-orientational
correlation function"; docs/model.md, "Observables")."""

from __future__ import annotations

import numbers
from typing import NamedTuple

import numpy as np

from .._kernels.analysis import g6_kernel
from ..errors import ParameterError
from ..mesh import compute_geometry
from ..validation import require_number
from ._common import check_tissue
from .hexatic import cell_hexatic


class G6(NamedTuple):
    """g6(r) on bins: ``r`` the bin centres (sqrt(A0)), ``g`` the values (``r, g = ...``
    unpacks it)."""

    r: np.ndarray
    g: np.ndarray


def g6(tissue, bins=50, r_max=None) -> G6:
    """Bond-orientational correlation function g6(r) (dimensionless).

    .. math::

        g_6(r) = \\frac{\\mathrm{Re} \\langle \\Psi_i \\bar\\Psi_j \\rangle_{i \\ne j,\\,
                  |\\mathbf r_{ij}| \\in \\mathrm{bin}(r)}}{\\langle |\\Psi_i|^2 \\rangle_i}

    (supplement, Eq. for g6 in Sec. "Bond-orientational correlation function"; docs/model.md
    "Observables").  ``r_ij`` is the minimum-image distance between the vertex-averaged
    cell centres (units of sqrt(A0)); the numerator averages over all pairs i != j whose
    distance falls in the bin, the denominator over all cells.

    Parameters
    ----------
    tissue : Tissue
    bins : int or 1-D array
        Number of equal bins on ``[0, r_max)``, or increasing bin edges (``r_max`` must
        then be None; pairs outside ``[edges[0], edges[-1])`` are ignored).
    r_max : float, optional
        Upper end of the bins.  Default: half the smaller box side in a periodic box (beyond
        it minimum-image distances no longer cover full circles), and the diagonal of the
        centres' bounding box for a free boundary.

    Returns
    -------
    G6, with
    r : (n_bins,) array
        Bin centres (sqrt(A0)).
    g : (n_bins,) array
        g6 in every bin; NaN for a bin without pairs (and everywhere if all Psi_j = 0).

    The pair loop is O(n_cells^2) (about 2 s for 1e4 cells on one core).
    """
    check_tissue(tissue)
    box = tissue.box
    geom = compute_geometry(tissue)
    if isinstance(bins, numbers.Integral) and not isinstance(bins, bool):
        if bins < 1:
            raise ParameterError(f"bins = {bins!r}; expected a number of bins >= 1 or bin edges")
        if r_max is None:
            if box.periodic:
                r_max = 0.5 * min(box.Lx, box.Ly)
            else:
                extent = geom.centre.max(axis=0) - geom.centre.min(axis=0)
                r_max = float(np.hypot(*extent)) * (1.0 + 1e-9) + 1e-300
        r_max = require_number("r_max", r_max, minimum=0, strict=True)
        edges = np.linspace(0.0, r_max, int(bins) + 1)
        uniform = True
    else:
        if r_max is not None:
            raise ParameterError(
                "r_max was given together with explicit bin edges; give either bins=<int> with "
                "r_max, or the edges alone"
            )
        edges = np.asarray(bins, dtype=np.float64)
        if edges.ndim != 1 or edges.shape[0] < 2:
            raise ParameterError(
                f"bins has shape {edges.shape}; expected an int or 1-D bin edges (at least 2)"
            )
        if not np.all(np.isfinite(edges)) or edges[0] < 0 or np.any(np.diff(edges) <= 0):
            raise ParameterError(
                f"bin edges {edges}; expected finite, non-negative, strictly increasing values"
            )
        uniform = False
    psi = cell_hexatic(tissue)
    sums = np.zeros(edges.shape[0] - 1)
    counts = np.zeros(edges.shape[0] - 1, dtype=np.int64)
    g6_kernel(np.ascontiguousarray(geom.centre), psi, box.vector, edges, uniform, sums,
              counts)
    norm = float(np.mean(np.abs(psi) ** 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        values = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan) / norm
    return G6(0.5 * (edges[1:] + edges[:-1]), values)
