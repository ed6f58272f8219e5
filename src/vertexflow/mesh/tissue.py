"""The tissue: vertex positions and a half-edge mesh over them.

Vocabulary (as in tyssue): every edge between two vertices is a pair of *half-edges*
pointing in opposite directions (``twin``).  A half-edge runs from ``src`` to ``tgt`` and
belongs to the cell on its left (``cell``); ``next``/``prev`` walk the cell's boundary
counterclockwise.  On a free boundary the half-edges with no cell on their left have
``cell == -1`` and ``next`` walks the outer boundary.  Polygons may have any number of sides
(>= 3) and vertices any degree.

All arrays are flat numpy arrays (:data:`INDEX` = int32 indices, float64 positions) so
that the numba kernels of :mod:`vertexflow._kernels` work on them directly.
:meth:`Tissue.halfedge_table` and :meth:`Tissue.from_halfedge_table` are the stored form
of a tissue (one trajectory frame); :meth:`Tissue.validate` names the first broken
invariant.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np

from .._kernels.links import LINK_FAILURES, first_link_failures
from .._kernels.order import renumber_kernel
from ..errors import MeshError
from .box import Box
from .geometry import cell_polygons, compute_geometry

NO_CELL = -1
#: dtype of every index array of a tissue.  32 bits, not 64: the time step streams these
#: arrays from memory at 10^4-10^5 cells, where halving them makes a step 12-22 % faster
#: (docs/speed.md); they address up to 2^31 - 1 half-edges.
INDEX = np.int32


@dataclass
class Tissue:
    """A 2D cellular tissue: vertex positions, half-edge topology and a :class:`Box`.

    Attributes
    ----------
    positions : (n_verts, 2) float64
        Vertex positions in units of sqrt(A0).
    he_src, he_tgt, he_cell, he_next, he_prev, he_twin : (n_half_edges,) int32
        Half-edge arrays (see the module docstring).
    cell_he : (n_cells,) int32
        The smallest half-edge of every cell, the start of its boundary walk (kept
        canonical by T1 flips, so that a tissue rebuilt from stored arrays is walked in
        exactly the same order).
    box : Box
        Periodic (possibly sheared) box or a free boundary.

    The index arrays are converted to :data:`INDEX` (int32) and the positions to float64
    if given otherwise (a copy only then).
    """

    positions: np.ndarray
    he_src: np.ndarray
    he_tgt: np.ndarray
    he_cell: np.ndarray
    he_next: np.ndarray
    he_prev: np.ndarray
    he_twin: np.ndarray
    cell_he: np.ndarray
    box: Box = field(default_factory=Box.free)

    def __post_init__(self):
        if isinstance(self.positions, np.ndarray):
            self.positions = np.ascontiguousarray(self.positions, dtype=np.float64)
        for name in _ARRAYS[1:]:
            arr = getattr(self, name)
            if isinstance(arr, np.ndarray) and np.issubdtype(arr.dtype, np.integer):
                setattr(self, name, np.ascontiguousarray(arr, dtype=INDEX))

    def __setstate__(self, state):  # a tissue pickled by an older version had int64 indices
        self.__dict__.update(state)
        self.__dict__.pop("_edges", None)
        self.__post_init__()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_polygons(cls, positions, cells, box: Box | None = None) -> "Tissue":
        """Build a tissue from vertex positions and each cell's vertex indices.

        Parameters
        ----------
        positions : array (n_verts, 2)
            Vertex positions (units of sqrt(A0)); in a periodic box any image may be given.
        cells : sequence of sequences of int
            For every cell its vertex indices in counterclockwise order.
        box : Box or None
            ``Box.periodic_box(Lx, Ly)`` for a periodic tissue, ``None`` or ``Box.free()``
            for a free boundary (edges of one cell only get a boundary twin).

        The result is checked with :meth:`validate`; a :class:`MeshError` says which
        invariant fails.
        """
        box = Box.free() if box is None else box
        positions = np.ascontiguousarray(positions, dtype=np.float64)
        if positions.ndim != 2 or positions.shape[1] != 2:
            raise MeshError(f"positions.shape = {positions.shape}; expected (n_verts, 2)")
        n_verts = positions.shape[0]
        table = _valid_table(cells, n_verts)
        if table is not None:  # an integer array of equal-sized, valid cells
            sizes = np.full(table.shape[0], table.shape[1], dtype=np.int64)
            flat = table.ravel()
        else:
            cells = [_indices(c, k) for k, c in enumerate(cells)]
            if not cells:
                raise MeshError("no cells given; expected at least one cell (a list of vertex "
                                "indices)")
            for c, verts in enumerate(cells):
                if len(verts) < 3:
                    raise MeshError(f"cell {c} has {len(verts)} vertices; a cell needs at least 3")
                if len(set(verts)) != len(verts):
                    raise MeshError(f"cell {c} lists a vertex twice: {verts}")
                for v in verts:
                    if not 0 <= v < n_verts:
                        raise MeshError(
                            f"cell {c} refers to vertex {v}; valid indices are 0..{n_verts - 1}"
                        )
            sizes = np.fromiter((len(verts) for verts in cells), dtype=np.int64, count=len(cells))
            flat = np.fromiter((v for verts in cells for v in verts), dtype=np.int64,
                               count=int(sizes.sum()))
        # half-edges of cell 0, then cell 1, ...; the arrays are built without a Python
        # object per half-edge (a 10^5-cell tissue would leave ~1 kB a cell of heap behind)
        n_inner = int(sizes.sum())
        cell_he = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        src = flat
        cell_of = np.repeat(np.arange(sizes.shape[0], dtype=np.int64), sizes)
        local = np.arange(n_inner, dtype=np.int64) - np.repeat(cell_he, sizes)
        size_of = np.repeat(sizes, sizes)
        nxt = cell_he[cell_of] + (local + 1) % size_of
        prv = cell_he[cell_of] + (local - 1) % size_of
        tgt = src[nxt]
        key = src * n_verts + tgt  # the directed edge src -> tgt
        order = np.argsort(key, kind="stable")
        repeated = np.flatnonzero(key[order[1:]] == key[order[:-1]])
        if repeated.size:  # report the first repeat in half-edge order, as a walk would
            second = order[repeated + 1]
            h = int(second.min())
            first = int(order[np.searchsorted(key[order], key[h])])
            raise MeshError(
                f"the edge {src[h]}->{tgt[h]} appears in two cells "
                f"({cell_of[first]} and {cell_of[h]}): two cells list the same edge in the "
                "same direction, so one of them is not counterclockwise"
            )
        reverse = tgt * n_verts + src
        found = np.searchsorted(key[order], reverse)
        found = np.minimum(found, n_inner - 1)
        has_twin = key[order][found] == reverse
        twin = np.where(has_twin, order[found], -1)
        lonely = np.flatnonzero(~has_twin)
        if lonely.size and box.periodic:
            h = int(lonely[0])
            raise MeshError(
                f"edge {src[h]}->{tgt[h]} of cell {cell_of[h]} has no neighbouring cell; "
                "in a periodic box every edge must be shared by two cells"
            )
        # a free sheet: one boundary half-edge for every edge of one cell only, in order
        n_h = n_inner + lonely.size
        boundary = np.arange(n_inner, n_h, dtype=np.int64)
        src = np.concatenate([src, tgt[lonely]])
        tgt = np.concatenate([tgt, src[lonely]])
        cell_of = np.concatenate([cell_of, np.full(lonely.size, NO_CELL, dtype=np.int64)])
        twin = np.concatenate([twin, lonely])
        twin[lonely] = boundary
        boundary_from: dict[int, int] = {}
        for b in boundary.tolist():
            if int(src[b]) in boundary_from:
                raise MeshError(
                    f"vertex {src[b]} is visited twice by the free boundary; "
                    "such pinch points are not supported"
                )
            boundary_from[int(src[b])] = b
        nxt = np.concatenate([nxt, np.full(lonely.size, -1, dtype=np.int64)])
        prv = np.concatenate([prv, np.full(lonely.size, -1, dtype=np.int64)])
        for b in boundary.tolist():
            n = boundary_from[int(tgt[b])]
            nxt[b] = n
            prv[n] = b
        as_i = lambda a: np.asarray(a, dtype=INDEX)  # noqa: E731
        tissue = cls(positions, as_i(src), as_i(tgt), as_i(cell_of), as_i(nxt), as_i(prv),
                     as_i(twin), cell_he, box)
        tissue.validate()
        return tissue

    @classmethod
    def from_halfedge_table(cls, positions, halfedges, box: Box) -> "Tissue":
        """Inverse of :meth:`halfedge_table`: ``prev`` and ``cell_he`` are derived (the
        smallest half-edge of every cell, as T1 flips keep it).  Not validated, so that a
        stored frame is restored exactly as it was."""
        he = np.asarray(halfedges, dtype=INDEX)
        src, tgt, cell, nxt, twin = (np.ascontiguousarray(he[:, k]) for k in range(5))
        prev = np.empty_like(nxt)
        prev[nxt] = np.arange(nxt.shape[0])
        n_cells = int(cell.max()) + 1
        inner = np.flatnonzero(cell >= 0)
        cell_he = np.empty(n_cells, dtype=INDEX)
        cell_he[cell[inner][::-1]] = inner[::-1]  # the first half-edge of every cell
        return cls(np.array(positions, dtype=np.float64), src, tgt, cell, nxt, prev, twin,
                   cell_he, box)

    def halfedge_table(self) -> np.ndarray:
        """The topology as an (n_half_edges, 5) int32 table ``src, tgt, cell, next, twin``
        (the stored form; ``prev`` and ``cell_he`` follow from it)."""
        return np.stack([self.he_src, self.he_tgt, self.he_cell, self.he_next,
                         self.he_twin], axis=1).astype(np.int32)

    def renumber(self) -> bool:
        """Renumber half-edges and vertices in place into an order that follows the cells,
        each edge's half-edges a pair ``2k``, ``2k + 1`` (cells keep their numbers;
        :mod:`vertexflow._kernels.order`), as T1 flips scatter them; return whether
        anything moved.  Renumbering twice changes nothing."""
        self.check_arrays()
        moved = renumber_kernel(self.positions, self.he_src, self.he_tgt, self.he_cell,
                                self.he_next, self.he_prev, self.he_twin, self.cell_he)
        if moved:
            self.__dict__.pop("_edges", None)
        return bool(moved)

    def copy(self) -> "Tissue":
        """A deep copy (arrays copied, the immutable box shared)."""
        return Tissue(*(getattr(self, n).copy() for n in _ARRAYS), box=self.box)

    # ------------------------------------------------------------------ sizes
    @property
    def n_verts(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.cell_he.shape[0])

    @property
    def n_half_edges(self) -> int:
        return int(self.he_src.shape[0])

    @property
    def n_edges(self) -> int:
        return self.n_half_edges // 2

    @property
    def edges(self) -> np.ndarray:
        """One half-edge of every edge (``h < twin[h]``).  T1 flips keep twin pairs, so
        this list never changes during a run."""
        cached = self.__dict__.get("_edges")
        if cached is None or cached.shape[0] != self.n_edges:
            cached = np.flatnonzero(self.he_twin > np.arange(self.n_half_edges)).astype(INDEX)
            self.__dict__["_edges"] = cached
        return cached

    def cell_vertices(self, cell: int) -> np.ndarray:
        """The vertex indices of ``cell`` in counterclockwise order."""
        out = []
        h0 = h = int(self.cell_he[cell])
        while True:
            out.append(int(self.he_src[h]))
            h = int(self.he_next[h])
            if h == h0 or len(out) > self.n_half_edges:
                break
        return np.asarray(out, dtype=np.int64)

    def vertex_degrees(self) -> np.ndarray:
        """Number of edges at every vertex."""
        return np.bincount(self.he_src, minlength=self.n_verts)

    # ------------------------------------------------------------------ checks
    def check_arrays(self) -> None:
        """The cheap checks that must pass before any kernel reads the arrays (O(n), done
        by every public function that computes on a tissue): shapes, dtypes (float64
        positions, int32 indices, C order), finite positions, index ranges, and the
        twin and next links (``twin[twin[h]] == h``, ``src[next[h]] == tgt[h]``).  A
        :class:`MeshError` names the first that fails; :meth:`validate` checks the rest."""
        n_h, n_v, n_c = self.n_half_edges, self.n_verts, self.n_cells
        for name in _ARRAYS:
            arr = getattr(self, name)
            kind, dtype = ("f", np.float64) if name == "positions" else ("i", INDEX)
            if not isinstance(arr, np.ndarray) or arr.dtype != dtype or not arr.flags.c_contiguous:
                raise MeshError(f"{name} is {type(arr).__name__} of dtype "
                                f"{getattr(arr, 'dtype', None)}; expected a C-contiguous "
                                f"{np.dtype(dtype).name} numpy array")
        for name in _ARRAYS[1:]:
            arr = getattr(self, name)
            expected = n_c if name == "cell_he" else n_h
            if arr.ndim != 1 or arr.shape[0] != expected:
                raise MeshError(f"{name}.shape = {arr.shape}; expected ({expected},)")
        if self.positions.ndim != 2 or self.positions.shape[1] != 2:
            raise MeshError(f"positions.shape = {self.positions.shape}; expected (n_verts, 2)")
        if n_h % 2:
            raise MeshError(f"{n_h} half-edges; expected an even number (twins)")
        if not np.all(np.isfinite(self.positions)):
            bad = int(np.flatnonzero(~np.isfinite(self.positions).all(axis=1))[0])
            raise MeshError(f"vertex {bad} has a non-finite position {self.positions[bad]}")
        first = np.empty(len(LINK_FAILURES), dtype=np.int64)
        edges = self.edges
        first_link_failures(self.he_src, self.he_tgt, self.he_cell, self.he_next, self.he_prev,
                            self.he_twin, self.cell_he, edges, n_v, n_c, first)
        for message, index in zip(LINK_FAILURES, first):
            if index >= 0:
                raise MeshError(message.format(index=index, last_vertex=n_v - 1,
                                               last_half_edge=n_h - 1, last_cell=n_c - 1))
        if edges.shape != (n_h // 2,):
            raise MeshError(LINK_FAILURES[-1])

    def validate(self) -> None:
        """Check every mesh invariant; raise :class:`MeshError` naming the first that fails.

        Checked: everything :meth:`check_arrays` checks; twins (``twin[twin[h]] == h``, reversed
        ends); ``next``/``prev`` consistency and ``tgt[h] == src[next[h]]``; every cell's
        boundary is one closed cycle of at least 3 half-edges; no edge without a cell on
        either side; counterclockwise orientation (positive signed area of every cell);
        edges shorter than half the box (so minimum images are unambiguous); the Euler
        characteristic V - E + F (0 on the torus, 1 for a free sheet); in a periodic box,
        cell areas summing to the box area; finite positions.
        """
        self.check_arrays()
        n_h, n_v, n_c = self.n_half_edges, self.n_verts, self.n_cells
        h = np.arange(n_h)
        _first_failure("a half-edge is its own twin", self.he_twin == h)
        _first_failure("twin does not run backwards (src[twin] != tgt)",
                       self.he_src[self.he_twin] != self.he_tgt)
        _first_failure("an edge has no cell on either side",
                       (self.he_cell == NO_CELL) & (self.he_cell[self.he_twin] == NO_CELL))
        _first_failure("a half-edge joins a vertex to itself", self.he_src == self.he_tgt)
        if np.any(self.he_cell[self.cell_he] != np.arange(n_c)):
            bad = int(np.flatnonzero(self.he_cell[self.cell_he] != np.arange(n_c))[0])
            raise MeshError(f"cell_he[{bad}] is a half-edge of another cell")
        sides = np.bincount(self.he_cell[self.he_cell >= 0], minlength=n_c)
        # next stays in its cell (check_arrays), so a cell is one cycle if all its
        # half-edges are in the cycle of its cell_he
        cycle = _cycle_labels(self.he_next)
        inner = np.flatnonzero(self.he_cell >= 0)
        split = cycle[inner] != cycle[self.cell_he[self.he_cell[inner]]]
        if np.any(split):
            c = int(self.he_cell[inner[np.flatnonzero(split)[0]]])
            raise MeshError(
                f"cell {c}: its next-cycle visits {len(self.cell_vertices(c))} half-edges but "
                f"{sides[c]} half-edges belong to it (the boundary is not one closed cycle)"
            )
        if np.any(sides < 3):
            bad = int(np.flatnonzero(sides < 3)[0])
            raise MeshError(f"cell {bad} has {sides[bad]} sides; a cell needs at least 3")
        geom = compute_geometry(self)  # edge lengths are those of the minimum images
        if self.box.periodic:
            half = 0.5 * min(self.box.Lx, self.box.Ly)
            if np.any(geom.edge_len >= half):
                bad = int(np.argmax(geom.edge_len))
                raise MeshError(
                    f"half-edge {bad} has length {geom.edge_len[bad]:.4g} >= half the box "
                    f"({half:.4g}); minimum images are ambiguous: use a larger box (more cells)"
                )
        areas = geom.area
        if np.any(~(areas > 0)):
            bad = int(np.flatnonzero(~(areas > 0))[0])
            raise MeshError(
                f"cell {bad} has signed area {areas[bad]:.4g} <= 0: its vertices must run "
                "counterclockwise (and the cell must not be inverted)"
            )
        n_e = n_h // 2
        euler = n_v - n_e + n_c
        expected_euler = 0 if self.box.periodic else 1
        if euler != expected_euler:
            where = "a torus (periodic box)" if self.box.periodic else "a free sheet (one disc)"
            raise MeshError(
                f"Euler characteristic V - E + F = {n_v} - {n_e} + {n_c} = {euler}; "
                f"expected {expected_euler} for {where}"
            )
        if self.box.periodic:
            total = float(areas.sum())
            if abs(total - self.box.area) > 1e-8 * self.box.area:
                raise MeshError(
                    f"cell areas sum to {total:.10g} but the box area is {self.box.area:.10g}: "
                    "cells overlap or leave gaps"
                )


_ARRAYS = ("positions", "he_src", "he_tgt", "he_cell", "he_next", "he_prev", "he_twin", "cell_he")


def _valid_table(cells, n_verts: int):
    """``cells`` as an (n_cells, k) int64 array if it is an integer array of cells that
    pass the per-cell checks of :meth:`Tissue.from_polygons` (else None: the general path
    then names the first problem)."""
    if not (isinstance(cells, np.ndarray) and cells.ndim == 2 and cells.size
            and np.issubdtype(cells.dtype, np.integer) and cells.shape[1] >= 3):
        return None
    table = cells.astype(np.int64)
    ordered = np.sort(table, axis=1)
    if (ordered[:, 0] < 0).any() or (ordered[:, -1] >= n_verts).any() or \
            (ordered[:, 1:] == ordered[:, :-1]).any():
        return None
    return table


def _indices(cell, k: int) -> list[int]:
    """The vertex indices of cell ``k``, refusing anything but integers (no truncation)."""
    out = []
    for v in cell:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
            raise MeshError(f"cell {k} has the vertex index {v!r}; expected integers")
        out.append(int(v))
    return out


def check_simple(tissue) -> None:
    """Refuse a self-intersecting cell of ``tissue`` (:class:`MeshError`): two edges of one
    polygon that are not neighbours
    cross properly (touching, as collapsed edges do, is allowed; vectorized over the cells
    of each number of sides).  For tissues from outside (:func:`vertexflow.from_arrays`);
    the vertex noise of the builders may fold a cell with a very short edge."""
    polygons = cell_polygons(tissue)
    sides = polygons.sides
    for k in np.unique(sides):
        if k < 4:
            continue
        cells = np.flatnonzero(sides == k)
        pts = polygons.points[polygons.offsets[cells][:, None] + np.arange(k)]  # (n, k, 2)
        a, b = pts, np.roll(pts, -1, axis=1)  # edge j runs from a[:, j] to b[:, j]
        i, j = np.triu_indices(k, 2)
        keep = ~((i == 0) & (j == k - 1))  # the first and last edges are neighbours
        i, j = i[keep], j[keep]

        def side(p, q, r):  # sign of the turn p -> q -> r
            return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                           - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

        p1, p2, q1, q2 = a[:, i], b[:, i], a[:, j], b[:, j]
        cross = ((side(p1, p2, q1) * side(p1, p2, q2) < 0)
                 & (side(q1, q2, p1) * side(q1, q2, p2) < 0))
        if np.any(cross):
            bad = int(cells[np.flatnonzero(cross.any(axis=1))[0]])
            raise MeshError(f"cell {bad} intersects itself (two of its edges cross); give its "
                            "vertices in order around the cell")


def _cycle_labels(next_: np.ndarray) -> np.ndarray:
    """The smallest index of the cycle of the permutation ``next_`` through every index, by
    pointer doubling: after round k, ``label[h]`` is the smallest of the 2^k indices from h
    on, and a round that changes nothing has seen every cycle whole (O(n log L) for cycles
    of at most L; no Python loop over cells)."""
    label = np.arange(next_.shape[0])
    jump = next_
    while True:
        new = np.minimum(label, label[jump])
        if np.array_equal(new, label):
            return label
        label = new
        jump = jump[jump]


def _first_failure(what: str, mask: np.ndarray) -> None:
    if np.any(mask):
        raise MeshError(f"half-edge {int(np.flatnonzero(mask)[0])}: {what}")
