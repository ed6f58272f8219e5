"""Small tissues and slow NumPy references shared by the analysis tests."""

import numpy as np

import vertexflow as vf


# ---------------------------------------------------------------------- meshes
def honeycomb_patch(nx=5, ny=4, angle=0.0, shift=(0.0, 0.0)):
    """A free honeycomb patch of nx * ny regular unit-area hexagons, rotated by ``angle``."""
    R = vf.tissues.HEX_RADIUS
    w = np.sqrt(3.0) * R
    corners_ang = np.deg2rad(90.0 + 60.0 * np.arange(6))
    corners = R * np.stack([np.cos(corners_ang), np.sin(corners_ang)], axis=1)
    centres = np.array([[(i + 0.5 * (j % 2)) * w, j * 1.5 * R]
                        for j in range(ny) for i in range(nx)])
    points = (centres[:, None, :] + corners[None, :, :]).reshape(-1, 2)
    _, first, index = np.unique(np.round(points, 6), axis=0, return_index=True, return_inverse=True)
    positions = points[first]
    c, s = np.cos(angle), np.sin(angle)
    positions = positions @ np.array([[c, s], [-s, c]]) + np.asarray(shift)
    return vf.from_arrays(positions, index.reshape(-1, 6))


def shifted(tissue, shift):
    """The same periodic tissue translated by ``shift`` and wrapped into the box."""
    out = tissue.copy()
    out.positions = out.positions + np.asarray(shift)
    out.box.wrap(out.positions)
    out.validate()
    return out


def sheared(tissue, strain):
    """The tissue affinely sheared by ``strain`` in a Lees-Edwards box of that strain."""
    out = tissue.copy()
    out.positions = out.positions.copy()
    out.positions[:, 0] += strain * out.positions[:, 1]
    out.box = tissue.box.with_strain(strain)
    out.validate()
    return out


def rhombile(shape=(4, 4)):
    """Perfect periodic rhombile tiling: every honeycomb cell split into three rhombi."""
    hexa = vf.hexagonal(shape=shape, noise=0)
    centres = vf.compute_geometry(hexa).centre
    cells = []
    n_v = hexa.n_verts
    for c in range(hexa.n_cells):
        v = hexa.cell_vertices(c)  # corners at 90, 150, ... degrees (builder order)
        m = n_v + c
        cells += [[m, v[0], v[1], v[2]], [m, v[2], v[3], v[4]], [m, v[4], v[5], v[0]]]
    positions = np.vstack([hexa.positions, centres])
    return vf.from_arrays(positions, cells, box_size=(hexa.box.Lx, hexa.box.Ly)), hexa


def six_triangles():
    """Free patch of six triangles around a genuine 6-fold vertex 0."""
    ang = np.deg2rad(60.0 * np.arange(6))
    positions = np.vstack([[0.0, 0.0], np.stack([np.cos(ang), np.sin(ang)], axis=1)])
    cells = [[0, 1 + i, 1 + (i + 1) % 6] for i in range(6)]
    return vf.from_arrays(positions, cells)


def rosette(eps=0.002):
    """The six-triangle patch with its centre split into four 3-fold vertices (a star
    o-p, o-q, o-r of three edges of length ``eps``): a cluster of coordination 6."""
    ring = np.deg2rad(60.0 * np.arange(6))
    leaf = np.deg2rad([30.0, 150.0, 270.0])
    positions = np.vstack([
        np.stack([np.cos(ring), np.sin(ring)], axis=1),      # 0..5: ring at 0, 60, ... deg
        [[0.0, 0.0]],                                        # 6: o
        eps * np.stack([np.cos(leaf), np.sin(leaf)], axis=1),  # 7, 8, 9: p, q, r
    ])
    o, p, q, r = 6, 7, 8, 9
    cells = [[p, 0, 1], [p, 1, 2, q, o], [q, 2, 3], [q, 3, 4, r, o], [r, 4, 5], [r, 5, 0, p, o]]
    return vf.from_arrays(positions, cells)


# ---------------------------------------------------------------------- references
def reference_psi(tissue):
    """Slow Psi_j: distinct neighbour cells, minimum-image centre differences."""
    centres = vf.compute_geometry(tissue).centre
    psi = np.zeros(tissue.n_cells, dtype=complex)
    for j in range(tissue.n_cells):
        nbrs = set()
        for h in np.flatnonzero(tissue.he_cell == j):
            k = tissue.he_cell[tissue.he_twin[h]]
            if k >= 0:
                nbrs.add(int(k))
        if nbrs:
            d = tissue.box.displacement(centres[j], centres[sorted(nbrs)])
            psi[j] = np.mean(np.exp(6j * np.arctan2(d[:, 1], d[:, 0])))
    return psi


def reference_g6(tissue, edges):
    centres = vf.compute_geometry(tissue).centre
    psi = reference_psi(tissue)
    n = tissue.n_cells
    i, j = np.triu_indices(n, k=1)
    d = tissue.box.displacement(centres[i], centres[j])
    r = np.hypot(d[:, 0], d[:, 1])
    corr = (psi[i] * np.conj(psi[j])).real
    b = np.digitize(r, edges) - 1
    ok = (b >= 0) & (b < len(edges) - 1)
    sums = np.bincount(b[ok], corr[ok], minlength=len(edges) - 1)
    counts = np.bincount(b[ok], minlength=len(edges) - 1)
    with np.errstate(invalid="ignore"):
        mean = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return mean / np.mean(np.abs(psi) ** 2)


def reference_clusters(tissue, threshold):
    """Brute force over all vertex pairs (not just pairs of a common cell)."""
    n = tissue.n_verts
    i, j = np.triu_indices(n, k=1)
    d = tissue.box.displacement(tissue.positions[i], tissue.positions[j])
    close = np.hypot(d[:, 0], d[:, 1]) < threshold
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    g = coo_matrix((np.ones(close.sum()), (i[close], j[close])), shape=(n, n))
    _, labels = connected_components(g, directed=False)
    edges = {tuple(sorted(e)) for e in zip(tissue.he_src.tolist(), tissue.he_tgt.tolist())}
    coord = np.zeros(labels.max() + 1, dtype=int)
    for a, b in edges:
        if labels[a] != labels[b]:
            coord[labels[a]] += 1
            coord[labels[b]] += 1
    return labels, coord
