"""T1 transitions (neighbour exchanges), supplement Sec. I.A and docs/model.md, "T1 transitions".

An edge shorter than the threshold Delta_T1 is flipped: it is rotated by 90 degrees about
its midpoint and given the length ``new_length``; the two cells that shared it (C1, C2)
stop being neighbours and the two cells at its ends (C3, C4) become neighbours::

          x       z                     x   z
           \\ C1 /                        \\ /
     C3     a--b     C4        ->    C3   a    C4
           / C2 \\                         |
          y       w                       b
                                         / \\
                                        y   w

Half-edge ``h`` (a -> b, in C1) moves to C4 and its twin ``t`` (b -> a, in C2) to C3;
vertex ``a`` keeps its edge to x and takes z, vertex ``b`` keeps w and takes y.

A flip is made only when both end vertices are 3-fold, all four cells exist (no free
boundary at the edge) and are distinct, and C1 and C2 keep at least 3 sides.  Edges at
many-fold vertices are never flipped, so many-fold vertices of an input mesh (e.g. the
6-fold vertices of the rhombile tiling, supplement Sec. III.C) persist.

The paper gives the threshold (Delta_T1 = 0.01) but neither the new edge length nor any
acceptance rule (supplement Sec. I.A cites Fletcher 2014, Bi 2015 and Lin 2018, whose
codes differ).  :data:`T1_RULES` names the rules implemented here (docs/rhombile.md
compares them on the paper's Fig. 1); the kernels are in :mod:`vertexflow._kernels.t1`:

``fixed``
    every eligible short edge is flipped and given the length ``new_length``
    (1.5 Delta_T1 by default), as in Chaste (Fletcher et al. 2014: new length = the
    rearrangement ratio times the threshold).
``double``
    every eligible short edge is flipped and given twice its old length, as cellGPU's
    vertex models do (the edge is rotated about its midpoint and scaled by 2).
``lengthening``
    the flip of ``fixed`` is tried and kept only if the new edge then lengthens,
    ``d l/dt = (F_b - F_a) . (r_b - r_a) / (gamma l) > 0`` under the forces of the
    flipped configuration (activity included) and no cell is inverted; otherwise the
    mesh is restored exactly and the short edge stays.  A flip is therefore never
    followed by its own reversal, and edges that shrink in both orientations persist
    as many-fold vertex clusters (rosettes).
``energy``
    the flip of ``fixed`` is kept only if it lowers the vertex-model energy of the four
    cells (the passive energy; the active stress has no energy).

The new edge is placed perpendicular to the old one through its midpoint, with vertex a
on the side of C1 (judged from the neighbouring vertices, so that an edge that has
shrunk through zero length under a rejecting rule is still flipped the right way round).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.t1 import (DOUBLE, ENERGY, FIXED, LENGTHENING, LOG_CELLS, NO_DECISIONS, NO_SHORT,
                           can_flip, flip_edge, t1_cells, t1_sweep)
from ..defaults import DEFAULT_T1_RULE, T1_NEW_LENGTH_FACTOR, T1_THRESHOLD
from ..errors import ParameterError
from ..mesh.tissue import INDEX
from ..validation import lookup

#: The T1 rules (see the module docstring) and the integer codes the kernels use.
T1_RULES = {"fixed": FIXED, "double": DOUBLE, "lengthening": LENGTHENING, "energy": ENERGY}


def t1_rule_code(name: str) -> int:
    """The kernel code of the T1 rule ``name``; a clear error for an unknown name."""
    return lookup("T1 rule", name, T1_RULES)


@dataclass(frozen=True)
class T1Records:
    """A batch of T1 flips: global ``step``, ``time``, the four ``cells`` (C1, C2 lose the
    edge, C3, C4 gain it) and the edge midpoint ``xy`` after the flip."""

    step: np.ndarray
    time: np.ndarray
    cells: np.ndarray
    xy: np.ndarray

    #: The fields, in the order a trajectory stores them.
    FIELDS = ("step", "time", "cells", "xy")

    def __len__(self) -> int:
        return int(self.step.shape[0])

    @classmethod
    def empty(cls) -> "T1Records":
        return cls(np.zeros(0, np.int64), np.zeros(0), np.zeros((0, 4), np.int64), np.zeros((0, 2)))

    @classmethod
    def join(cls, batches) -> "T1Records":
        """One batch from several, in order."""
        batches = [b for b in batches if len(b)]
        if not batches:
            return cls.empty()
        if len(batches) == 1:
            return batches[0]
        return cls(*(np.concatenate([getattr(b, f) for b in batches])
                     for f in cls.FIELDS))


def _arrays(tissue):
    return (tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_cell, tissue.he_next,
            tissue.he_prev, tissue.he_twin, tissue.cell_he)


def t1_flip(tissue, half_edge: int, new_length: float) -> tuple[int, int, int, int]:
    """Flip the edge of ``half_edge`` in place; return the cells (C1, C2, C3, C4).

    Raises :class:`ParameterError` (a ``ValueError``) if the edge is not eligible (see
    the module docstring); :func:`flippable_edges` lists the eligible ones.
    """
    h = int(half_edge)
    if not 0 <= h < tissue.n_half_edges:
        raise ParameterError(f"half_edge = {h}; valid half-edges are 0..{tissue.n_half_edges - 1}")
    if not new_length > 0:
        raise ParameterError(f"new_length = {new_length!r}; expected a positive length")
    if not can_flip(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, h):
        raise ParameterError(
            f"half-edge {h} cannot be flipped: its vertices must be 3-fold, its four cells "
            "distinct and inside the tissue, and both cells that lose it must keep 3 sides "
            "(flippable_edges(tissue) lists the edges that can be flipped)"
        )
    cells = t1_cells(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, h)
    flip_edge(*_arrays(tissue), tissue.box.vector, *_edges_at(tissue, h), h, float(new_length))
    return tuple(int(c) for c in cells)


def _edges_at(tissue, h: int):
    """``(edge_vec, edge_len, edge_inv)`` as the geometry pass fills them, for the five
    half-edges :func:`flip_edge` reads (h and those before and after it and its twin);
    the other entries are left unset, so that one flip costs O(1), not a geometry pass."""
    t = tissue.he_twin[h]
    around = np.array([h, tissue.he_prev[h], tissue.he_next[h], tissue.he_prev[t],
                       tissue.he_next[t]])
    n = tissue.n_half_edges
    edge_vec, edge_len, edge_inv = np.empty((n, 2)), np.empty(n), np.empty(n)
    vectors = tissue.box.displacement(tissue.positions[tissue.he_src[around]],
                                      tissue.positions[tissue.he_tgt[around]])
    edge_vec[around] = vectors
    edge_len[around] = np.sqrt(vectors[:, 0] * vectors[:, 0] + vectors[:, 1] * vectors[:, 1])
    edge_inv[around] = 1.0 / edge_len[around]
    return edge_vec, edge_len, edge_inv


def apply_t1_rule(tissue, model, rule: str = DEFAULT_T1_RULE, threshold: float = T1_THRESHOLD,
                  new_length: float | None = None, edges=None) -> np.ndarray:
    """One T1 sweep of ``rule`` over ``tissue`` in place, as a time step makes it.

    Every eligible edge shorter than ``threshold`` among ``edges`` (half-edges, default
    ``tissue.edges``), in their order, is treated by ``rule`` (see the module docstring)
    under ``model`` (a :class:`~vertexflow.VertexModel`: forces and energy of the rules
    that test a flip).  ``new_length`` defaults to ``1.5 * threshold``.  Returns the
    cells (C1, C2, C3, C4) of the flips made, shape (n_flips, 4).
    """
    code = t1_rule_code(rule)
    if not threshold >= 0:
        raise ParameterError(f"threshold = {threshold!r}; expected a length >= 0")
    new_length = T1_NEW_LENGTH_FACTOR * threshold if new_length is None else float(new_length)
    if not new_length > 0:
        raise ParameterError(f"new_length = {new_length!r}; expected a positive length")
    edges = tissue.edges if edges is None else np.asarray(edges, dtype=INDEX)
    if edges.ndim != 1 or (edges.size and not (0 <= edges.min() and edges.max() < tissue.n_half_edges)):
        raise ParameterError(f"edges must be half-edge indices in 0..{tissue.n_half_edges - 1}")
    geom = model.geometry(tissue)
    capacity = max(1, edges.size)
    log_edge = np.zeros(capacity, dtype=np.int64)
    log_cells = np.zeros((capacity, LOG_CELLS), dtype=np.int64)
    log_xy = np.zeros((capacity, 2))
    n, _ = t1_sweep(*_arrays(tissue), edges, np.zeros(tissue.n_half_edges, dtype=np.int8),
                    tissue.box.vector, code, float(threshold), new_length,
                    model.vector, model.shape_code, geom.edge_vec, geom.edge_len, geom.edge_inv,
                    geom.area, geom.perimeter, geom.q_edge, geom.q_active,
                    log_edge, log_cells, log_xy, np.zeros(capacity, dtype=np.int64), 0, 0,
                    NO_DECISIONS, NO_SHORT)
    return log_cells[:n].copy()


def flippable_edges(tissue) -> np.ndarray:
    """Half-edges ``h < twin[h]`` whose edge may be flipped."""
    out = [h for h in range(tissue.n_half_edges)
           if h < tissue.he_twin[h]
           and can_flip(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, h)]
    return np.asarray(out, dtype=np.int64)
