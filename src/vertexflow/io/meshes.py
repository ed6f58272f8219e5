"""One trajectory frame as per-cell polygons with per-cell data, and their triangulation:
what :mod:`vertexflow.io.export` writes (the layout is described there)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh import as_tensors, cell_polygons, elongation

#: Names of the per-cell data arrays, in the order they are written.
CELL_FIELDS = ("cell_id", "sides", "area", "perimeter", "q", "Q", "stress")


# --------------------------------------------------------------------------- one frame
@dataclass
class FrameMesh:
    """One frame as per-cell polygons (see the module docstring for the layout).

    Attributes
    ----------
    points : (N, 3) float64
        The unwrapped vertices of every cell, cell after cell, ``z = 0`` (sqrt(A0)).
    offsets : (C + 1,) int64
        Cell ``c`` owns ``points[offsets[c]:offsets[c + 1]]`` (counterclockwise).
    vertex_id : (N,) int64
        The tissue vertex each point copies.
    cell_data : dict of name -> (C,) or (C, 9) arrays
        The fields of :data:`CELL_FIELDS`, indexed by cell.
    """

    points: np.ndarray
    offsets: np.ndarray
    vertex_id: np.ndarray
    cell_data: dict

    @property
    def n_cells(self) -> int:
        return int(self.offsets.shape[0] - 1)

    @property
    def sides(self) -> np.ndarray:
        return np.diff(self.offsets)

    def polygon(self, cell: int) -> np.ndarray:
        """The (k, 2) unwrapped polygon of ``cell``."""
        return self.points[self.offsets[cell]:self.offsets[cell + 1], :2]

    def polygon_blocks(self) -> tuple[list, dict]:
        """``(cells, cell_data)`` for meshio: one ``"polygon"`` block per side count."""
        from meshio import CellBlock

        sides = self.sides
        cells, data = [], {name: [] for name in self.cell_data}
        for k in np.unique(sides):
            members = np.flatnonzero(sides == k)
            conn = self.offsets[members][:, None] + np.arange(k)
            cells.append(CellBlock("polygon", conn))
            for name, values in self.cell_data.items():
                data[name].append(values[members])
        return cells, data

    def triangle_blocks(self) -> tuple[list, dict]:
        """``(cells, cell_data)`` for meshio: every cell cut into ``sides - 2`` triangles
        (one ``"triangle"`` block, cells in order), each carrying its cell's data."""
        from meshio import CellBlock

        tris, owner = triangulate(self.points[:, :2], self.offsets)
        cells = [CellBlock("triangle", tris)]
        data = {name: [values[owner]] for name, values in self.cell_data.items()}
        return cells, data


def _embed(tensors: np.ndarray) -> np.ndarray:
    """(C, 2, 2) tensors as (C, 9) row-major 3x3 tensors with zero z row and column."""
    out = np.zeros((tensors.shape[0], 3, 3))
    out[:, :2, :2] = tensors
    return out.reshape(-1, 9)


def frame_mesh(tissue, model) -> FrameMesh:
    """The polygon mesh and per-cell data of ``tissue`` under ``model``
    (a :class:`VertexModel`: its shape tensor gives ``q`` and ``Q``, its parameters the
    stress)."""
    geom = model.geometry(tissue)
    polys = cell_polygons(tissue, geom)
    points = np.zeros((polys.points.shape[0], 3))
    points[:, :2] = polys.points
    cell_data = {
        "cell_id": np.arange(tissue.n_cells, dtype=np.int64),
        "sides": polys.sides.astype(np.int64),
        "area": geom.area.copy(),
        "perimeter": geom.perimeter.copy(),
        "q": elongation(geom.q_active),
        "Q": _embed(as_tensors(geom.q_active)),
        "stress": _embed(model.cell_stress(tissue)),
    }
    return FrameMesh(points, polys.offsets, polys.vertex_id, cell_data)


# --------------------------------------------------------------------------- triangles
def _cross(a, b, c) -> float:
    return (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])


def _inside(p, a, b, c) -> bool:
    """``p`` inside or on the counterclockwise triangle ``abc``."""
    return _cross(a, b, p) >= 0 and _cross(b, c, p) >= 0 and _cross(c, a, p) >= 0


def ear_clip(polygon) -> np.ndarray:
    """Triangles (k - 2, 3) of local vertex indices tiling the simple counterclockwise
    ``polygon`` (k, 2), convex or not (ear clipping; counterclockwise triangles)."""
    pts = [tuple(map(float, p)) for p in np.asarray(polygon)[:, :2]]
    idx = list(range(len(pts)))
    out = []
    while len(idx) > 3:
        m = len(idx)
        ear = None
        for a in range(m):
            i0, i1, i2 = idx[a - 1], idx[a], idx[(a + 1) % m]
            if _cross(pts[i0], pts[i1], pts[i2]) <= 0:
                continue  # reflex (or straight) vertex
            if any(_inside(pts[j], pts[i0], pts[i1], pts[i2])
                   for j in idx if j not in (i0, i1, i2)):
                continue
            ear = a
            break
        if ear is None:  # degenerate polygon (collinear runs): clip the most convex vertex
            ear = max(range(m), key=lambda a: _cross(pts[idx[a - 1]], pts[idx[a]],
                                                     pts[idx[(a + 1) % m]]))
        out.append((idx[ear - 1], idx[ear], idx[(ear + 1) % m]))
        del idx[ear]
    out.append(tuple(idx))
    return np.asarray(out, dtype=np.int64)


def triangulate(points, offsets) -> tuple[np.ndarray, np.ndarray]:
    """Cut every polygon ``points[offsets[c]:offsets[c + 1]]`` into triangles.

    Returns ``(triangles (T, 3) of point indices, owner (T,) cell of each)``, cell after
    cell.  Strictly convex cells are fanned from their first vertex (vectorized), the
    others ear-clipped.
    """
    points = np.asarray(points)[:, :2]
    sides = np.diff(offsets)
    tri_parts, owner_parts = [], []
    for k in np.unique(sides):
        members = np.flatnonzero(sides == k)
        idx = offsets[members][:, None] + np.arange(k)
        p = points[idx]
        e = np.roll(p, -1, axis=1) - p  # edge j runs from vertex j to j + 1
        turn = np.roll(e, 1, axis=1)[..., 0] * e[..., 1] - np.roll(e, 1, axis=1)[..., 1] * e[..., 0]
        convex = np.all(turn > 0, axis=1)
        j = np.arange(1, k - 1)
        fan = np.stack([np.zeros_like(j), j, j + 1], axis=1)  # (k - 2, 3)
        if convex.any():
            tri_parts.append((idx[convex][:, fan]).reshape(-1, 3))
            owner_parts.append(np.repeat(members[convex], k - 2))
        for row in np.flatnonzero(~convex):
            tri_parts.append(idx[row][ear_clip(p[row])])
            owner_parts.append(np.full(k - 2, members[row]))
    tris = np.concatenate(tri_parts).astype(np.int64)
    owner = np.concatenate(owner_parts).astype(np.int64)
    order = np.argsort(owner, kind="stable")
    return tris[order], owner[order]
