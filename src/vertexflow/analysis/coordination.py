"""Vertex clusters and the mean vertex coordination Z (supplement Sec. "Coordination
number Z"; docs/model.md, "Observables").

Vertices closer than a threshold (0.01) form clusters; a cluster's coordination is the
number of edges leaving it; Z is the mean over clusters.  Dimensionless.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._kernels.analysis import cluster_coordination_kernel, vertex_cluster_kernel
from ..defaults import Z_THRESHOLD
from ..mesh import Geometry, Polygons, cell_polygons
from ..validation import require_number
from ._common import geometry_of


class Clusters(NamedTuple):
    """Clusters of close vertices: ``labels`` the cluster of every vertex and
    ``coordination`` the coordination of every cluster (``labels, coord = ...`` unpacks
    it)."""

    labels: np.ndarray
    coordination: np.ndarray


def vertex_clusters(tissue, threshold: float = Z_THRESHOLD, geom: Geometry | None = None,
                    polygons: Polygons | None = None) -> Clusters:
    """Clusters of close vertices and their coordination numbers.

    Vertices closer than ``threshold`` (units of sqrt(A0)) to one another are grouped into
    clusters, the connected components of the "closer than threshold" relation (supplement
    Sec. "Coordination number Z"; docs/model.md "Observables").  Only pairs of vertices of a
    common cell are tested, at their minimum-image distance: two vertices that share no
    cell are never closer than ``threshold`` in a tissue without overlapping cells.

    A cluster's coordination is the number of distinct edges with exactly one end in it,
    which is ``k + 2`` for ``k`` three-fold vertices joined by ``k - 1`` short edges (a
    rosette), and the vertex degree for a cluster of one vertex.  On a free boundary a
    boundary vertex of degree 2 has coordination 2.

    ``geom`` (optional) is the tissue's current :class:`Geometry`, and ``polygons`` its
    :func:`~vertexflow.mesh.cell_polygons`, to skip recomputing them.

    Returns
    -------
    Clusters, with
    labels : (n_verts,) int64
        Cluster of every vertex, 0..n_clusters-1 (numbered by lowest vertex index).
    coordination : (n_clusters,) int64
        Coordination of every cluster.  ``coordination[labels]`` is the
        coordination Z_i of every vertex (e.g. to mark vertices with Z_i > 3).
    """
    threshold = require_number("threshold", threshold, minimum=0, strict=True)
    geom = geometry_of(tissue, geom)
    labels = np.empty(tissue.n_verts, dtype=np.int64)
    polys = cell_polygons(tissue, geom) if polygons is None else polygons
    n_clusters = vertex_cluster_kernel(polys.points, polys.offsets, polys.order, tissue.he_src,
                                       threshold, labels)
    coord = np.empty(n_clusters, dtype=np.int64)
    cluster_coordination_kernel(labels, n_clusters, tissue.he_src, tissue.he_tgt, tissue.he_twin,
                                coord)
    return Clusters(labels, coord)


def vertex_coordination(tissue, threshold: float = Z_THRESHOLD) -> np.ndarray:
    """Coordination Z_i of every vertex (n_verts,) int64: that of its cluster
    (see :func:`vertex_clusters`).  Use it to mark vertices with Z_i > 3 (paper, Fig. 1b)."""
    labels, coord = vertex_clusters(tissue, threshold)
    return coord[labels]


def coordination(tissue, threshold: float = Z_THRESHOLD, geom: Geometry | None = None,
                 polygons: Polygons | None = None) -> float:
    """Mean vertex coordination number Z (dimensionless).

    .. math::

        Z = \\frac{1}{N_C} \\sum_{i=1}^{N_C} N(C_i)

    over the clusters C_i of vertices closer than ``threshold`` (default 0.01, units of
    sqrt(A0)), N(C_i) the number of edges leaving the cluster (supplement Sec.
    "Coordination number Z", whose formula lacks the 1/N_C; docs/model.md "Observables").
    A perfect honeycomb has Z = 3, a perfect rhombile tiling Z = 4.  See
    :func:`vertex_clusters` for the clustering (and ``geom``, ``polygons``).
    """
    _, coord = vertex_clusters(tissue, threshold, geom, polygons)
    return float(np.mean(coord))
