"""Observables of the tissue: hexatic order, vertex coordination, g6(r), T1 rate, elongation.

Definitions follow the paper (main text, and supplement Sec. I.D "Quantification") with the
conventions fixed in MODEL.md, section "Observables":

* hexatic order of cell j (:func:`cell_hexatic`) and of the tissue (:func:`psi6`)

  .. math::

      \\Psi_j = \\frac{1}{N_j} \\sum_{k \\in \\mathrm{nb}(j)} e^{6 i \\theta_{jk}},
      \\qquad \\psi_6 = \\Big| \\frac{1}{N} \\sum_j \\Psi_j \\Big|,

  with :math:`\\theta_{jk}` the angle of the vector between the vertex-averaged centres
  of cells j and k;
* bond-orientational correlation (:func:`g6`, supplement Eq. for g6)

  .. math::

      g_6(r) = \\frac{\\mathrm{Re} \\langle \\Psi_i \\bar\\Psi_j
                      \\rangle_{|r_{ij}| \\in \\mathrm{bin}}}
                    {\\langle |\\Psi_i|^2 \\rangle};

* mean vertex coordination Z (:func:`coordination`, supplement Sec. "Coordination number
  Z"): vertices closer than 0.01 form clusters; a cluster's coordination is the number of
  edges leaving it; Z is the mean over clusters;
* T1 rate :math:`k_{T1} = N_{T1} / (N_{cells} \\tau)` over a trailing window, repeated
  T1s excluded (:class:`T1RateCounter`, supplement Eq. for k_T1);
* mean elongation :math:`q = \\langle \\sqrt{2 \\mathrm{tr} Q_J^2} \\rangle_J`
  (:func:`mean_elongation`, main text Eq. 3).

Lengths are in sqrt(A0), times in gamma/(K_A A0).  The numba kernels (module level,
``cache=True``) work on the flat half-edge arrays of :class:`~vertexflow.mesh.Tissue`; the
public functions validate their input and call them.
"""

from __future__ import annotations

import numbers

import numpy as np
from numba import njit

from .box import min_image
from .errors import ParameterError
from .validation import require_number
from .geometry import Geometry, cell_polygons, compute_geometry, elongation
from .mesh import Tissue

#: Distance below which two vertices belong to one cluster (supplement, Sec. on Z).
Z_THRESHOLD = 0.01
#: Observation window of the T1 rate (supplement: tau = 100 for Fig. 1).
T1_WINDOW = 100.0


# ====================================================================== kernels
@njit(cache=True, error_model="numpy")
def hexatic_kernel(points, offsets, order, centre, he_cell, he_twin, min_bond_length, psi, n_bonds):
    """Fill ``psi`` (C,) complex128 with Psi_j and ``n_bonds`` (C,) int64 with N_j.

    ``points, offsets, order`` are the unwrapped cell polygons of
    :func:`~vertexflow.geometry.cell_polygons` and ``centre`` the vertex means.  Every
    half-edge h of cell j whose twin belongs to a cell k (boundary half-edges with
    ``he_cell == -1`` are skipped) is one bond j -> k, with the exact centre difference

        r_k - r_j = (mid(h) - r_j) - (mid(twin h) - r_k),

    mid(h) - r_j the offset of the edge midpoint from the cell's vertex mean within the
    unwrapped polygon (no minimum image of the centre difference itself is taken).
    Edges shorter than ``min_bond_length`` are not bonds (0 keeps every edge).
    ``Psi_j = (1/N_j) sum exp(6 i theta_jk)``; a cell without any bond gets ``Psi_j = 0``.
    """
    n_cells = offsets.shape[0] - 1
    n_half = he_twin.shape[0]
    mid = np.zeros((n_half, 2))
    length2 = np.zeros(n_half)
    for c in range(n_cells):
        for k in range(offsets[c], offsets[c + 1]):
            k2 = k + 1 if k + 1 < offsets[c + 1] else offsets[c]
            h = order[k]
            mid[h, 0] = 0.5 * (points[k, 0] + points[k2, 0]) - centre[c, 0]
            mid[h, 1] = 0.5 * (points[k, 1] + points[k2, 1]) - centre[c, 1]
            length2[h] = (points[k2, 0] - points[k, 0]) ** 2 + (points[k2, 1] - points[k, 1]) ** 2
    re = np.zeros(n_cells)
    im = np.zeros(n_cells)
    n_bonds[:] = 0
    for h in range(n_half):
        t = he_twin[h]
        cj = he_cell[h]
        ck = he_cell[t]
        if h > t or cj < 0 or ck < 0 or length2[h] < min_bond_length * min_bond_length:
            continue
        # the bond j -> k and its reverse k -> j have the same exp(6 i theta)
        dx = mid[h, 0] - mid[t, 0]
        dy = mid[h, 1] - mid[t, 1]
        # exp(6 i theta) = (z / |z|)^6 with z = dx + i dy: no trigonometry
        inv = 1.0 / np.sqrt(dx * dx + dy * dy)
        u = complex(dx * inv, dy * inv)
        u3 = u * u * u
        u6 = u3 * u3
        re[cj] += u6.real
        im[cj] += u6.imag
        re[ck] += u6.real
        im[ck] += u6.imag
        n_bonds[cj] += 1
        n_bonds[ck] += 1
    for c in range(n_cells):
        if n_bonds[c] > 0:
            psi[c] = complex(re[c] / n_bonds[c], im[c] / n_bonds[c])
        else:
            psi[c] = 0.0 + 0.0j


@njit(cache=True, inline="always")
def _find(parent, i):
    """Root of ``i`` in the union-find forest ``parent`` (with path halving)."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit(cache=True, error_model="numpy")
def vertex_cluster_kernel(points, offsets, order, he_src, threshold, labels):
    """Cluster vertices closer than ``threshold``; fill ``labels`` (V,); return the count.

    Candidate pairs are all pairs of vertices of a common cell, at their distance within
    the unwrapped cell polygon (``points, offsets, order`` of
    :func:`~vertexflow.geometry.cell_polygons`; the minimum image for any cell smaller
    than half the box); a pair closer than ``threshold`` (strictly) is joined by
    union-find, and the clusters are the connected components.  Labels run
    0..n_clusters-1 in order of each cluster's lowest vertex index.
    """
    n_verts = labels.shape[0]
    parent = np.arange(n_verts)
    thr2 = threshold * threshold
    for c in range(offsets.shape[0] - 1):
        for a in range(offsets[c], offsets[c + 1]):
            for b in range(a + 1, offsets[c + 1]):
                dx = points[b, 0] - points[a, 0]
                dy = points[b, 1] - points[a, 1]
                if dx * dx + dy * dy < thr2:
                    ra = _find(parent, he_src[order[a]])
                    rb = _find(parent, he_src[order[b]])
                    if ra < rb:
                        parent[rb] = ra
                    elif rb < ra:
                        parent[ra] = rb
    n_clusters = 0
    for v in range(n_verts):
        r = _find(parent, v)
        if r == v:
            labels[v] = n_clusters
            n_clusters += 1
        else:
            labels[v] = labels[r]  # r < v (roots are the lowest index), already labelled
    return n_clusters


@njit(cache=True, error_model="numpy")
def cluster_coordination_kernel(labels, n_clusters, he_src, he_tgt, he_twin, out):
    """Fill ``out`` (n_clusters,) with the number of edges having exactly one end in each
    cluster.  Each edge (pair of twin half-edges, boundary edges included) counts once."""
    for i in range(n_clusters):
        out[i] = 0
    for h in range(he_src.shape[0]):
        if h < he_twin[h]:
            a = labels[he_src[h]]
            b = labels[he_tgt[h]]
            if a != b:
                out[a] += 1
                out[b] += 1


@njit(cache=True, error_model="numpy")
def g6_kernel(centre, psi, box, edges, uniform, sums, counts):
    """Accumulate ``Re(Psi_i conj Psi_j)`` into ``sums`` and the pair count into ``counts``
    (both (n_bins,)) over unordered pairs i < j, binned by the minimum-image centre distance
    ``|r_ij|`` into the bins ``[edges[b], edges[b+1])``.  O(C^2).  ``uniform`` says that the
    edges are equally spaced (the bin is then found by division, not by bisection)."""
    n = centre.shape[0]
    n_bins = edges.shape[0] - 1
    lo = edges[0]
    hi = edges[n_bins]
    inv_dr = n_bins / (hi - lo)
    for i in range(n):
        xi = centre[i, 0]
        yi = centre[i, 1]
        pr = psi[i].real
        pi = psi[i].imag
        for j in range(i + 1, n):
            dx, dy = min_image(centre[j, 0] - xi, centre[j, 1] - yi, box)
            r = np.sqrt(dx * dx + dy * dy)
            if r < lo or r >= hi:
                continue
            if uniform:
                b = int((r - lo) * inv_dr)
                if b >= n_bins:
                    b = n_bins - 1
                # guard against rounding at bin edges
                if r < edges[b]:
                    b -= 1
                elif r >= edges[b + 1]:
                    b += 1
            else:
                b = np.searchsorted(edges, r, side="right") - 1
            sums[b] += pr * psi[j].real + pi * psi[j].imag
            counts[b] += 1


# ====================================================================== validation
def _check_tissue(tissue) -> None:
    if not isinstance(tissue, Tissue):
        raise ParameterError(
            f"tissue is a {type(tissue).__name__}; expected a vertexflow Tissue "
            "(e.g. vf.hexagonal(...), vf.voronoi(...) or vf.from_arrays(...))"
        )


def _geometry(tissue, geom: Geometry | None) -> Geometry:
    """``geom`` if given (it must belong to ``tissue``'s current state), else computed."""
    _check_tissue(tissue)
    return compute_geometry(tissue) if geom is None else geom


# ====================================================================== hexatic order
def cell_hexatic(tissue, geom: Geometry | None = None, min_bond_length: float = 0.0) -> np.ndarray:
    """Local hexatic order of every cell, complex array (n_cells,).

    .. math::

        \\Psi_j = \\frac{1}{N_j} \\sum_{k} e^{6 i \\theta_{jk}},
        \\qquad \\theta_{jk} = \\arg(\\mathbf r_k - \\mathbf r_j)

    (main text, definition of psi6; supplement Sec. "Bond-orientational correlation
    function"; MODEL.md "Observables").  ``r_j`` is the vertex mean of cell j.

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
      It equals the minimum-image centre difference of MODEL.md whenever that is
      unambiguous (centres closer than half the box), and stays right in sheared boxes;
    * a cell with no bond (a lone free cell) has ``Psi_j = 0``;
    * ``min_bond_length`` > 0 drops the bonds across edges shorter than it, so that cells
      meeting only at a many-fold cluster of close vertices (a collapsed edge) are not
      neighbours, as they are not across a true many-fold vertex.  The default, 0, keeps
      every shared edge (docs/rhombile.md compares both on the rhombile regime).

    ``geom`` (optional) is the tissue's current :class:`Geometry`, to skip recomputing it.
    Dimensionless; ``|Psi_j| <= 1``.  Example: ``vf.observables.cell_hexatic(vf.hexagonal(100,
    noise=0))`` is 1 for every cell.
    """
    geom = _geometry(tissue, geom)
    psi = np.empty(tissue.n_cells, dtype=np.complex128)
    n_bonds = np.empty(tissue.n_cells, dtype=np.int64)
    points, offsets, order = cell_polygons(tissue, geom)
    min_bond_length = require_number("min_bond_length", min_bond_length, minimum=0)
    hexatic_kernel(points, offsets, order, geom.centre, tissue.he_cell, tissue.he_twin,
                   min_bond_length, psi,
                   n_bonds)
    return psi


def psi6(tissue, geom: Geometry | None = None, min_bond_length: float = 0.0) -> float:
    """Tissue hexatic order parameter (dimensionless, in [0, 1]).

    .. math::

        \\psi_6 = \\Big| \\frac{1}{N} \\sum_{j=1}^{N} \\Psi_j \\Big|

    with :math:`\\Psi_j` from :func:`cell_hexatic` (main text, text after Fig. 1;
    supplement Sec. "Bond-orientational correlation function"; MODEL.md "Observables").
    A perfect honeycomb, in any orientation, gives 1, and so does a perfect rhombile
    crystal.  ``min_bond_length``: see :func:`cell_hexatic`.
    """
    return float(abs(np.mean(cell_hexatic(tissue, geom, min_bond_length))))


def g6(tissue, bins=50, r_max=None) -> tuple[np.ndarray, np.ndarray]:
    """Bond-orientational correlation function g6(r) (dimensionless).

    .. math::

        g_6(r) = \\frac{\\mathrm{Re} \\langle \\Psi_i \\bar\\Psi_j \\rangle_{i \\ne j,\\,
                  |\\mathbf r_{ij}| \\in \\mathrm{bin}(r)}}{\\langle |\\Psi_i|^2 \\rangle_i}

    (supplement, Eq. for g6 in Sec. "Bond-orientational correlation function"; MODEL.md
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
    r : (n_bins,) array
        Bin centres (sqrt(A0)).
    g : (n_bins,) array
        g6 in every bin; NaN for a bin without pairs (and everywhere if all Psi_j = 0).

    The pair loop is O(n_cells^2) (about 2 s for 1e4 cells on one core).
    """
    _check_tissue(tissue)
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
    g6_kernel(np.ascontiguousarray(geom.centre), psi, box.params, edges, uniform, sums,
              counts)
    norm = float(np.mean(np.abs(psi) ** 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        values = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan) / norm
    return 0.5 * (edges[1:] + edges[:-1]), values


# ====================================================================== coordination
def vertex_clusters(tissue, threshold: float = Z_THRESHOLD,
                    geom: Geometry | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Clusters of close vertices and their coordination numbers.

    Vertices closer than ``threshold`` (units of sqrt(A0)) to one another are grouped into
    clusters, the connected components of the "closer than threshold" relation (supplement
    Sec. "Coordination number Z"; MODEL.md "Observables").  Only pairs of vertices of a
    common cell are tested, at their minimum-image distance: two vertices that share no
    cell are never closer than ``threshold`` in a tissue without overlapping cells.

    A cluster's coordination is the number of distinct edges with exactly one end in it,
    which is ``k + 2`` for ``k`` three-fold vertices joined by ``k - 1`` short edges (a
    rosette), and the vertex degree for a cluster of one vertex.  On a free boundary a
    boundary vertex of degree 2 has coordination 2.

    ``geom`` (optional) is the tissue's current :class:`Geometry`, to skip recomputing it.

    Returns
    -------
    labels : (n_verts,) int64
        Cluster of every vertex, 0..n_clusters-1 (numbered by lowest vertex index).
    cluster_coordination : (n_clusters,) int64
        Coordination of every cluster.  ``cluster_coordination[labels]`` is the
        coordination Z_i of every vertex (e.g. to mark vertices with Z_i > 3).
    """
    threshold = require_number("threshold", threshold, minimum=0, strict=True)
    geom = _geometry(tissue, geom)
    labels = np.empty(tissue.n_verts, dtype=np.int64)
    points, offsets, order = cell_polygons(tissue, geom)
    n_clusters = vertex_cluster_kernel(points, offsets, order, tissue.he_src, threshold, labels)
    coord = np.empty(n_clusters, dtype=np.int64)
    cluster_coordination_kernel(labels, n_clusters, tissue.he_src, tissue.he_tgt, tissue.he_twin,
                                coord)
    return labels, coord


def vertex_coordination(tissue, threshold: float = Z_THRESHOLD) -> np.ndarray:
    """Coordination Z_i of every vertex (n_verts,) int64: that of its cluster
    (see :func:`vertex_clusters`).  Use it to mark vertices with Z_i > 3 (paper, Fig. 1b)."""
    labels, coord = vertex_clusters(tissue, threshold)
    return coord[labels]


def coordination(tissue, threshold: float = Z_THRESHOLD, geom: Geometry | None = None) -> float:
    """Mean vertex coordination number Z (dimensionless).

    .. math::

        Z = \\frac{1}{N_C} \\sum_{i=1}^{N_C} N(C_i)

    over the clusters C_i of vertices closer than ``threshold`` (default 0.01, units of
    sqrt(A0)), N(C_i) the number of edges leaving the cluster (supplement Sec.
    "Coordination number Z", whose formula lacks the 1/N_C; MODEL.md "Observables").
    A perfect honeycomb has Z = 3, a perfect rhombile tiling Z = 4.  See
    :func:`vertex_clusters` for the clustering.
    """
    _, coord = vertex_clusters(tissue, threshold, geom)
    return float(np.mean(coord))


# ====================================================================== elongation
def mean_elongation(geom: Geometry, tensor: str = "edge") -> float:
    """Mean cell elongation q (dimensionless, in [0, 1) for the edge tensor).

    .. math::

        q = \\frac{1}{N} \\sum_J q_J, \\qquad q_J = \\sqrt{2 \\, \\mathrm{tr} Q_J^2}

    (main text Eq. 3 and the definition of q after it; MODEL.md "Observables").

    Parameters
    ----------
    geom : Geometry
        From :func:`~vertexflow.geometry.compute_geometry` or ``model.geometry(tissue)``.
    tensor : {"edge", "active"}
        ``"edge"`` (default) uses the edge shape tensor of the main text; ``"active"`` the
        tensor that drives the active stress (``geom.q_active``, e.g. the vertex-inertia
        tensor of supplement Sec. IV).
    """
    if not isinstance(geom, Geometry):
        raise ParameterError(
            f"geom is a {type(geom).__name__}; expected a Geometry "
            "(vf.compute_geometry(tissue) or model.geometry(tissue))"
        )
    if tensor == "edge":
        q = geom.q_edge
    elif tensor == "active":
        q = geom.q_active
    else:
        raise ParameterError(f"tensor = {tensor!r}; expected 'edge' or 'active'")
    return float(np.mean(elongation(q)))


# ====================================================================== T1 rate
class T1RateCounter:
    """T1 rate over a trailing window, repeated T1s excluded.

    .. math::

        k_{T1}(t) = \\frac{N_{T1}(t - \\tau, t]}{N_{cells} \\, \\min(\\tau, t - t_0)}

    (supplement Eq. for k_T1 and "Method for counting T1 transitions"; MODEL.md
    "Observables").  Units: 1 / (gamma/(K_A A0)) per cell.

    A T1 is *repeated*, and never counted in :meth:`rate`, when its set of four cells
    equals that of an earlier T1 of the run, however long ago.

    Early-time rule: before a full window has elapsed since ``t_start`` (t_0) the rate is
    normalized by the elapsed time ``t - t_0`` instead of ``tau``; at ``t = t_0`` (no
    elapsed time) the rate is 0.0.

    Parameters
    ----------
    n_cells : int
        Number of cells N_cells.
    window : float
        Observation window tau (time units, default 100 as in the paper's Fig. 1).
    t_start : float
        Start time t_0 of the run (no T1 may be earlier).

    Example
    -------
    >>> c = T1RateCounter(n_cells=100, window=100.0)
    >>> c.add([1.0, 2.0], [[0, 1, 2, 3], [3, 2, 1, 0]])   # the second one is a repeat
    array([ True, False])
    >>> c.rate(50.0) == 1 / (100 * 50.0)
    True
    """

    def __init__(self, n_cells: int, window: float = T1_WINDOW, t_start: float = 0.0):
        if isinstance(n_cells, bool) or not isinstance(n_cells, numbers.Integral) or n_cells < 1:
            raise ParameterError(f"n_cells = {n_cells!r}; expected an integer >= 1")
        self.n_cells = int(n_cells)
        self.window = require_number("window", window, minimum=0, strict=True)
        if isinstance(t_start, bool) or not isinstance(t_start, numbers.Real) \
                or not np.isfinite(t_start):
            raise ParameterError(f"t_start = {t_start!r}; expected a finite time")
        self.t_start = float(t_start)
        self._seen: set = set()
        self._times = np.empty(64)
        self._n_unique = 0
        self._n_total = 0
        self._t_last = self.t_start

    @classmethod
    def from_log(cls, times, cells, n_cells: int, window: float = T1_WINDOW,
                 t_start: float = 0.0) -> "T1RateCounter":
        """Rebuild a counter from a stored T1 log (``times`` (n,), ``cells`` (n, 4), in time
        order, repeats included), e.g. to resume a run.  Equal to having called :meth:`add`
        with the same flips in any batches."""
        counter = cls(n_cells, window, t_start)
        counter.add(times, cells)
        return counter

    # ------------------------------------------------------------------ input
    def add(self, times, cells) -> np.ndarray:
        """Record a batch of T1s (in time order, not earlier than the previous batch).

        Parameters
        ----------
        times : (n,) float array
            Times of the flips.
        cells : (n, 4) int array
            The four cells of every flip (the two that stop and the two that start being
            neighbours, in any order).

        Returns
        -------
        (n,) bool array: True for a flip whose cell set is new (counted), False for a repeat.
        """
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        cells = np.asarray(cells)
        if cells.size == 0 and times.size == 0:
            return np.zeros(0, dtype=bool)
        if cells.ndim != 2 or cells.shape[1] != 4:
            raise ParameterError(f"cells.shape = {cells.shape}; expected (n, 4) (four cells a T1)")
        if cells.shape[0] != times.shape[0]:
            raise ParameterError(
                f"times has {times.shape[0]} entries but cells has {cells.shape[0]} rows; "
                "expected one time per T1"
            )
        if not np.issubdtype(cells.dtype, np.integer):
            raise ParameterError(f"cells.dtype = {cells.dtype}; expected integer cell indices")
        if cells.min() < 0 or cells.max() >= self.n_cells:
            raise ParameterError(
                f"cells holds indices {cells.min()}..{cells.max()}; valid cells are "
                f"0..{self.n_cells - 1}"
            )
        if not np.all(np.isfinite(times)):
            raise ParameterError("times holds non-finite values; expected finite T1 times")
        if np.any(np.diff(times) < 0):
            raise ParameterError("times are not in increasing order; add T1s in time order")
        if times[0] < self._t_last:
            where = "t_start" if self._n_total == 0 else "the last T1 added"
            raise ParameterError(
                f"T1 at time {times[0]!r} is earlier than {where} ({self._t_last!r}); "
                "add T1s in time order, none before t_start"
            )
        new = np.zeros(times.shape[0], dtype=bool)
        seen = self._seen
        for i, key in enumerate(self._keys(cells)):
            if key not in seen:
                seen.add(key)
                new[i] = True
        self._append(times[new])
        self._n_total += times.shape[0]
        self._t_last = float(times[-1])
        return new

    def _keys(self, cells: np.ndarray) -> list:
        """One hashable key per set of four cells: the sorted cells packed into one
        integer (base n_cells) while that fits in int64, else the sorted tuple."""
        ordered = np.sort(cells.astype(np.int64), axis=1)
        n = self.n_cells
        if n ** 4 < 2 ** 63:
            return (((ordered[:, 0] * n + ordered[:, 1]) * n + ordered[:, 2]) * n
                    + ordered[:, 3]).tolist()
        return list(map(tuple, ordered.tolist()))

    def _append(self, values: np.ndarray) -> None:
        need = self._n_unique + values.shape[0]
        if need > self._times.shape[0]:
            grown = np.empty(max(need, 2 * self._times.shape[0]))
            grown[:self._n_unique] = self._times[:self._n_unique]
            self._times = grown
        self._times[self._n_unique:need] = values
        self._n_unique = need

    # ------------------------------------------------------------------ output
    @property
    def n_total(self) -> int:
        """Number of all T1s added, repeats included."""
        return self._n_total

    @property
    def n_unique(self) -> int:
        """Number of non-repeated T1s added."""
        return self._n_unique

    @property
    def unique_times(self) -> np.ndarray:
        """Times of the non-repeated T1s (a copy)."""
        return self._times[:self._n_unique].copy()

    def count(self, t_now: float) -> int:
        """N_T1: non-repeated T1s with time in ``(t_now - window, t_now]``."""
        t_now = self._check_time(t_now)
        times = self._times[:self._n_unique]
        lo = np.searchsorted(times, t_now - self.window, side="right")
        hi = np.searchsorted(times, t_now, side="right")
        return int(hi - lo)

    def rate(self, t_now: float) -> float:
        """k_T1 at ``t_now``: ``count(t_now) / (n_cells * min(window, t_now - t_start))``,
        0.0 when ``t_now == t_start`` (units: per cell per unit time)."""
        t_now = self._check_time(t_now)
        span = min(self.window, t_now - self.t_start)
        if span <= 0.0:
            return 0.0
        return self.count(t_now) / (self.n_cells * span)

    def _check_time(self, t_now) -> float:
        if isinstance(t_now, bool) or not isinstance(t_now, numbers.Real) or not np.isfinite(t_now):
            raise ParameterError(f"t_now = {t_now!r}; expected a finite time")
        if t_now < self.t_start:
            raise ParameterError(f"t_now = {t_now!r} is before t_start = {self.t_start!r}")
        return float(t_now)

    def __repr__(self) -> str:
        return (f"T1RateCounter(n_cells={self.n_cells}, window={self.window}, "
                f"t_start={self.t_start}, n_total={self.n_total}, n_unique={self.n_unique})")
