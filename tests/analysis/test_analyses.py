"""Tests of vertexflow.analysis: exact lattice values and slow NumPy references."""

import numpy as np
import pytest

import reference as ref
import vertexflow as vf
from vertexflow import analysis as ob
from vertexflow.errors import ParameterError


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


def with_short_edge(tissue, h, length):
    """The tissue with the edge of half-edge ``h`` shrunk about its midpoint to ``length``."""
    out = tissue.copy()
    s, t = out.he_src[h], out.he_tgt[h]
    d = out.box.displacement(out.positions[s], out.positions[t])
    mid = out.positions[s] + 0.5 * d
    u = d / np.hypot(*d)
    out.positions[s] = mid - 0.5 * length * u
    out.positions[t] = mid + 0.5 * length * u
    out.validate()
    return out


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


# ---------------------------------------------------------------------- hexatic order
def test_psi6_honeycomb_is_one():
    hexa = vf.hexagonal(100, noise=0)
    assert abs(ob.psi6(hexa) - 1.0) < 1e-12
    np.testing.assert_allclose(ob.cell_hexatic(hexa), 1.0, atol=1e-12)


def test_psi6_honeycomb_across_periodic_boundary():
    hexa = shifted(vf.hexagonal(100, noise=0), (0.37, 0.29))
    centres = vf.compute_geometry(hexa).centre
    # cells do cross the boundary: some polygon reaches outside the box
    reach = [ref.cell_polygon(hexa, c).max(axis=0) for c in range(hexa.n_cells)]
    assert np.max(np.array(reach)[:, 0]) > hexa.box.Lx
    assert centres.min() >= 0
    assert abs(ob.psi6(hexa) - 1.0) < 1e-12
    np.testing.assert_allclose(ob.cell_hexatic(hexa), 1.0, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 0.1, np.pi / 7, 1.0, 2.5, -0.3])
def test_psi6_rotated_honeycomb_patch_is_one(angle):
    patch = honeycomb_patch(5, 4, angle=angle, shift=(3.0, -2.0))
    psi = ob.cell_hexatic(patch)
    # unrotated bonds point at 0, 60, ... degrees: every cell has Psi_j = exp(6 i angle)
    np.testing.assert_allclose(psi, np.exp(6j * angle), atol=1e-12)
    assert abs(ob.psi6(patch) - 1.0) < 1e-12


def test_psi_single_free_cell_has_no_bonds():
    cell = vf.single_cell()
    assert ob.cell_hexatic(cell)[0] == 0
    assert ob.psi6(cell) == 0.0


@pytest.mark.parametrize("seed", [3, 11])
def test_psi_matches_numpy_reference_on_voronoi(seed):
    tissue = vf.voronoi(200, seed=seed)
    psi = ob.cell_hexatic(tissue)
    ref = reference_psi(tissue)
    np.testing.assert_allclose(psi, ref, atol=1e-10)
    assert abs(ob.psi6(tissue) - abs(ref.mean())) < 1e-12
    assert 0 < ob.psi6(tissue) < 0.5


def test_psi_matches_reference_in_sheared_box():
    tissue = sheared(vf.voronoi(200, seed=5), 0.3)
    np.testing.assert_allclose(ob.cell_hexatic(tissue), reference_psi(tissue), atol=1e-10)
    hexa = sheared(vf.hexagonal(100, noise=0), 0.2)
    np.testing.assert_allclose(ob.cell_hexatic(hexa), reference_psi(hexa), atol=1e-10)


# ---------------------------------------------------------------------- g6
def test_g6_honeycomb_is_one():
    hexa = vf.hexagonal(100, noise=0)
    r, g = ob.g6(hexa, bins=40)
    assert r.shape == g.shape == (40,)
    assert np.isclose(r[-1], 0.5 * min(hexa.box.Lx, hexa.box.Ly) * (1 - 0.5 / 40))
    populated = ~np.isnan(g)
    assert populated.sum() >= 8
    np.testing.assert_allclose(g[populated], 1.0, atol=1e-12)


def test_g6_matches_numpy_reference():
    tissue = vf.voronoi(200, seed=7)
    r, g = ob.g6(tissue, bins=25)
    edges = np.linspace(0.0, 0.5 * tissue.box.Lx, 26)
    np.testing.assert_allclose(r, 0.5 * (edges[1:] + edges[:-1]))
    np.testing.assert_allclose(g, reference_g6(tissue, edges), atol=1e-10, equal_nan=True)
    edges = np.array([0.5, 1.0, 2.0, 3.5, 6.0])
    _, g = ob.g6(tissue, bins=edges)
    np.testing.assert_allclose(g, reference_g6(tissue, edges), atol=1e-10, equal_nan=True)


def test_g6_free_patch_default_range_covers_all_pairs():
    patch = honeycomb_patch(4, 4, angle=0.4)
    r, g = ob.g6(patch, bins=30)
    centres = vf.compute_geometry(patch).centre
    d = np.hypot(*(centres[:, None, :] - centres[None, :, :]).transpose(2, 0, 1))
    assert r[-1] + 0.5 * (r[1] - r[0]) > d.max()
    populated = ~np.isnan(g)
    np.testing.assert_allclose(g[populated], 1.0, atol=1e-12)


def test_g6_rejects_bad_bins():
    hexa = vf.hexagonal(100, noise=0)
    with pytest.raises(ParameterError, match="bins"):
        ob.g6(hexa, bins=0)
    with pytest.raises(ParameterError, match="increasing"):
        ob.g6(hexa, bins=[0.0, 2.0, 1.0])
    with pytest.raises(ParameterError, match="r_max"):
        ob.g6(hexa, bins=[0.0, 1.0], r_max=2.0)
    with pytest.raises(ParameterError, match="r_max"):
        ob.g6(hexa, bins=10, r_max=-1.0)


# ---------------------------------------------------------------------- coordination
def test_z_honeycomb_is_three():
    hexa = vf.hexagonal(100, noise=0)
    assert ob.coordination(hexa) == 3.0
    labels, coord = ob.vertex_clusters(hexa)
    np.testing.assert_array_equal(labels, np.arange(hexa.n_verts))
    assert np.all(coord == 3)


def test_z_short_edge_gives_a_four_fold_cluster():
    hexa = vf.hexagonal(100, noise=0)
    h = int(np.flatnonzero(hexa.he_src == 17)[0])
    tissue = with_short_edge(hexa, h, 0.005)
    s, t = tissue.he_src[h], tissue.he_tgt[h]
    labels, coord = ob.vertex_clusters(tissue, threshold=0.01)
    assert labels[s] == labels[t]
    assert len(coord) == tissue.n_verts - 1
    assert coord[labels[s]] == 4
    assert np.sum(coord == 4) == 1 and np.sum(coord == 3) == tissue.n_verts - 2
    expected = (3 * (tissue.n_verts - 2) + 4) / (tissue.n_verts - 1)
    assert ob.coordination(tissue) == pytest.approx(expected, abs=1e-14)
    z_i = ob.vertex_coordination(tissue)
    assert z_i[s] == z_i[t] == 4 and np.sum(z_i > 3) == 2
    # the edge is longer than a smaller threshold: two 3-fold vertices again
    assert ob.coordination(tissue, threshold=0.004) == 3.0


def test_z_short_edge_across_periodic_boundary():
    hexa = vf.hexagonal(100, noise=0)
    vec = hexa.box.displacement(hexa.positions[hexa.he_src], hexa.positions[hexa.he_tgt])
    raw = hexa.positions[hexa.he_tgt] - hexa.positions[hexa.he_src]
    h = int(np.flatnonzero(np.any(np.abs(vec - raw) > 1.0, axis=1))[0])  # crosses the boundary
    tissue = with_short_edge(hexa, h, 0.005)
    expected = (3 * (tissue.n_verts - 2) + 4) / (tissue.n_verts - 1)
    assert ob.coordination(tissue) == pytest.approx(expected, abs=1e-14)


def test_z_genuine_six_fold_vertex():
    patch = six_triangles()
    labels, coord = ob.vertex_clusters(patch)
    assert coord[labels[0]] == 6
    assert np.all(coord[labels[1:]] == 3)  # ring vertices: two boundary edges and a spoke
    assert ob.coordination(patch) == pytest.approx(24 / 7, abs=1e-14)


def test_z_rosette_of_four_vertices_is_six():
    patch = rosette()
    labels, coord = ob.vertex_clusters(patch)
    assert len(set(labels[6:].tolist())) == 1  # o, p, q, r form one cluster
    assert coord[labels[6]] == 6  # k + 2 for k = 4
    assert len(coord) == 7
    assert ob.coordination(patch) == pytest.approx(24 / 7, abs=1e-14)
    assert ob.coordination(patch, threshold=1e-3) == 3.0  # all ten vertices 3-fold


def test_z_perfect_rhombile_is_four():
    tissue, hexa = rhombile((4, 4))
    labels, coord = ob.vertex_clusters(tissue)
    assert ob.coordination(tissue) == pytest.approx(4.0, abs=1e-14)
    assert np.sum(coord == 6) == hexa.n_cells and np.sum(coord == 3) == 2 * hexa.n_cells


def test_z_matches_brute_force_on_voronoi():
    tissue = vf.voronoi(200, seed=2, noise=0.01)
    for threshold in (0.01, 0.05, 0.2):
        labels, coord = ob.vertex_clusters(tissue, threshold)
        ref_labels, ref_coord = reference_clusters(tissue, threshold)
        # same partition, same coordination (labels may be numbered differently)
        pairs = set(zip(labels.tolist(), ref_labels.tolist()))
        assert len(pairs) == len(coord) == len(ref_coord)
        mapping = dict(pairs)
        np.testing.assert_array_equal(ref_coord[[mapping[i] for i in range(len(coord))]], coord)


def test_z_rejects_bad_threshold():
    hexa = vf.hexagonal(100, noise=0)
    for bad in (0.0, -0.01, np.nan, np.inf, "0.01", True):
        with pytest.raises(ParameterError, match="threshold"):
            ob.coordination(hexa, threshold=bad)
    with pytest.raises(ParameterError, match="Tissue"):
        ob.psi6(hexa.positions)


# ---------------------------------------------------------------------- elongation
def test_mean_elongation():
    hexa = vf.hexagonal(100, noise=0)
    assert ob.mean_elongation(vf.compute_geometry(hexa)) < 1e-12
    tissue = vf.voronoi(200, seed=1)
    geom = vf.compute_geometry(tissue, "vertex_inertia")
    assert ob.mean_elongation(geom) == pytest.approx(np.mean(vf.elongation(geom.q_edge)))
    assert ob.mean_elongation(geom, "active") == pytest.approx(
        np.mean(vf.elongation(geom.q_active)))
    with pytest.raises(ParameterError, match="tensor"):
        ob.mean_elongation(geom, "area")
    with pytest.raises(ParameterError, match="Geometry"):
        ob.mean_elongation(tissue)


# ---------------------------------------------------------------------- T1 rate
def test_t1_repeats_excluded():
    c = ob.T1RateCounter(n_cells=10, window=100.0)
    new = c.add([1.0, 2.0, 3.0], [[0, 1, 2, 3], [3, 2, 1, 0], [4, 5, 6, 7]])
    np.testing.assert_array_equal(new, [True, False, True])
    new = c.add([4.0], [[1, 0, 3, 2]])  # the same set again, much later batch
    np.testing.assert_array_equal(new, [False])
    assert c.n_total == 4 and c.n_unique == 2
    assert c.count(10.0) == 2
    assert c.rate(10.0) == pytest.approx(2 / (10 * 10.0))


def test_t1_window_respected():
    c = ob.T1RateCounter(n_cells=5, window=10.0, t_start=5.0)
    assert c.rate(5.0) == 0.0  # no elapsed time
    c.add([6.0, 8.0, 15.0, 15.0, 20.0],
          [[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 3, 4], [0, 2, 3, 4], [1, 2, 3, 4]])
    assert c.rate(7.0) == pytest.approx(1 / (5 * 2.0))  # early time: elapsed 2 < window
    assert c.count(15.0) == 4  # (5, 15]
    assert c.rate(15.0) == pytest.approx(4 / (5 * 10.0))
    assert c.count(16.0) == 3  # (6, 16]: the T1 at exactly t = 6 has left
    assert c.count(18.0) == 2  # (8, 18]
    assert c.count(25.0) == 1  # (15, 25]: the two T1s at exactly t = 15 have left
    assert c.count(24.9) == 3
    assert c.rate(25.0) == pytest.approx(1 / (5 * 10.0))
    assert c.count(40.0) == 0


def test_t1_restore_from_log_equals_incremental():
    rng = np.random.default_rng(0)
    n_cells = 20
    times = np.sort(rng.uniform(0.0, 500.0, 300))
    cells = np.array([rng.choice(6, 4, replace=False) for _ in range(300)])  # many repeats
    inc = ob.T1RateCounter(n_cells, window=100.0)
    flags = []
    for lo in range(0, 300, 37):
        flags.append(inc.add(times[lo:lo + 37], cells[lo:lo + 37]))
    inc.add([], np.empty((0, 4), dtype=np.int64))
    restored = ob.T1RateCounter.from_log(times, cells, n_cells, window=100.0)
    assert restored.n_total == inc.n_total == 300
    assert restored.n_unique == inc.n_unique == 15  # C(6, 4) distinct sets
    np.testing.assert_array_equal(restored.unique_times, inc.unique_times)
    for t in (0.0, 1.0, 50.0, 100.0, 250.0, 500.0, 700.0):
        assert restored.rate(t) == inc.rate(t)
    # slow reference: first occurrence of every frozenset, counted in (t - tau, t]
    seen, first = set(), []
    for t, row in zip(times, cells):
        if frozenset(row.tolist()) not in seen:
            seen.add(frozenset(row.tolist()))
            first.append(t)
    first = np.array(first)
    np.testing.assert_array_equal(np.concatenate(flags), np.isin(times, first))
    for t in (50.0, 250.0, 500.0):
        n = np.sum((first > t - 100.0) & (first <= t))
        assert inc.rate(t) == pytest.approx(n / (n_cells * min(100.0, t)))


def test_t1_rejects_bad_input():
    with pytest.raises(ParameterError, match="n_cells"):
        ob.T1RateCounter(0)
    with pytest.raises(ParameterError, match="window"):
        ob.T1RateCounter(10, window=0.0)
    c = ob.T1RateCounter(10, t_start=1.0)
    with pytest.raises(ParameterError, match=r"\(n, 4\)"):
        c.add([2.0], [[0, 1, 2]])
    with pytest.raises(ParameterError, match="one time per T1"):
        c.add([2.0, 3.0], [[0, 1, 2, 3]])
    with pytest.raises(ParameterError, match="0..9"):
        c.add([2.0], [[0, 1, 2, 10]])
    with pytest.raises(ParameterError, match="integer"):
        c.add([2.0], [[0.0, 1.0, 2.0, 3.0]])
    with pytest.raises(ParameterError, match="t_start"):
        c.add([0.5], [[0, 1, 2, 3]])
    with pytest.raises(ParameterError, match="increasing"):
        c.add([3.0, 2.0], [[0, 1, 2, 3], [4, 5, 6, 7]])
    c.add([3.0], [[0, 1, 2, 3]])
    with pytest.raises(ParameterError, match="last T1"):
        c.add([2.0], [[4, 5, 6, 7]])
    with pytest.raises(ParameterError, match="before t_start"):
        c.rate(0.0)
    assert c.n_total == 1  # failed batches change nothing
