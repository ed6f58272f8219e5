"""Cell geometry and the three shape tensors: exact cases and the NumPy reference.

Exact cases: a regular unit-area hexagon, an affinely stretched hexagon (supplement
Eqs. A_Afine, P_lambda, Q_lambda), rectangles, an L-shaped (non-convex) cell, a right
triangle.  Every kernel result on random polygons and on periodic Voronoi tissues (plain and
Lees-Edwards sheared, including cells crossing the boundary) is compared with
``tests/reference.py``.
"""

import numpy as np
import pytest

import reference as ref
import vertexflow as vf
from vertexflow.mesh import compute_geometry

SHAPES = ("edge", "vertex_inertia", "area_inertia")
R = ref.R_UNIT_HEX


def kernel_q(tissue, name):
    return vf.shape_tensors(tissue, name)


# --------------------------------------------------------------------------- exact cases
def test_unit_hexagon_radius_constant():
    assert R == pytest.approx(np.sqrt(2.0 / (3.0 * np.sqrt(3.0))), rel=1e-15)
    assert 1.5 * np.sqrt(3.0) * R**2 == pytest.approx(1.0, rel=1e-14)


@pytest.mark.parametrize("theta", [0.0, 0.3, np.pi / 6, 2.0])
@pytest.mark.parametrize("offset", [(0.0, 0.0), (12.5, -7.25)])
def test_regular_hexagon_of_unit_area(theta, offset):
    t = ref.free_polygon(ref.regular_hexagon(theta=theta) + offset)
    geom = compute_geometry(t)
    assert geom.area[0] == pytest.approx(1.0, abs=1e-13)
    assert geom.perimeter[0] == pytest.approx(6.0 * R, abs=1e-13)
    for name in SHAPES:
        q = kernel_q(t, name)
        assert np.abs(q).max() < 1e-13, name
        assert vf.elongation(q)[0] < 1e-13, name


def test_single_cell_builder_is_unit_regular_hexagon():
    t = vf.single_cell(noise=0.0)
    assert t.n_cells == 1 and t.n_verts == 6
    assert vf.cell_areas(t)[0] == pytest.approx(1.0, abs=1e-13)
    assert vf.cell_perimeters(t)[0] == pytest.approx(6.0 * R, abs=1e-13)
    for name in SHAPES:
        assert np.abs(kernel_q(t, name)).max() < 1e-13, name


def _stretch_cases():
    cases = [(lam, 1.0 / lam) for lam in (1.05, 1.3, 2.0, 0.6)]  # area preserving
    cases += [(1.4, 0.9), (0.8, 1.7)]                              # general
    return cases


@pytest.mark.parametrize("lam1,lam2", _stretch_cases())
def test_stretched_hexagon_matches_supplement_closed_form(lam1, lam2):
    """Supplement Eqs. (A_Afine), (P_lambda), (Q_lambda) for {x, y} -> {lam1 x, lam2 y}.

    The closed form P = 2R(lam1 + sqrt(lam1^2 + 3 lam2^2)) holds for the hexagon with two
    edges parallel to x (vertices at 0, 60, ... degrees), which is the orientation used.
    """
    t = ref.free_polygon(ref.regular_hexagon(lam1=lam1, lam2=lam2))
    geom = compute_geometry(t)
    s = np.sqrt(lam1**2 + 3.0 * lam2**2)
    assert geom.area[0] == pytest.approx(1.5 * np.sqrt(3.0) * R**2 * lam1 * lam2, rel=1e-13)
    assert geom.perimeter[0] == pytest.approx(2.0 * R * (lam1 + s), rel=1e-13)
    q = kernel_q(t, "edge")[0]
    qxx = lam1 / s - 0.5
    np.testing.assert_allclose(q, [[qxx, 0.0], [0.0, -qxx]], atol=1e-13)
    assert vf.elongation(q[None])[0] == pytest.approx(2.0 * abs(qxx), abs=1e-13)
    # The inertia tensors of a regular hexagon are isotropic, so under the stretch they
    # become diag(lam1^2, lam2^2) times a constant: Q_xx = c (lam1^2/(lam1^2+lam2^2) - 1/2)
    # with c = 1/2 (vertex inertia) and 5/8 (area inertia).
    anis = lam1**2 / (lam1**2 + lam2**2) - 0.5
    for name, c in (("vertex_inertia", 0.5), ("area_inertia", 0.625)):
        np.testing.assert_allclose(kernel_q(t, name)[0], c * anis * np.diag([1.0, -1.0]),
                                   atol=1e-13, err_msg=name)


def test_hexagon_orientation_matters_for_closed_form():
    """The other orientation (two edges parallel to y, as in the builders) has a different Q
    under the same stretch, so the test above really pins the orientation."""
    lam = 1.3
    pointy = ref.regular_hexagon(theta=np.pi / 2) * [lam, 1.0 / lam]
    q = kernel_q(ref.free_polygon(pointy), "edge")[0]
    s = np.sqrt(lam**2 + 3.0 / lam**2)
    assert abs(q[0, 0] - (lam / s - 0.5)) > 1e-3


@pytest.mark.parametrize("theta", [0.4, 1.0, -2.2])
def test_shape_tensors_rotate_as_tensors(theta):
    base = ref.regular_hexagon(lam1=1.5, lam2=0.8)
    base[2] += [0.05, -0.03]  # break the symmetry so that Q_xy of the rotated cell is generic
    rot = ref.rotation(theta)
    t0 = ref.free_polygon(base)
    t1 = ref.free_polygon(base @ rot.T + [3.0, -1.0])
    for name in SHAPES:
        q0 = kernel_q(t0, name)[0]
        q1 = kernel_q(t1, name)[0]
        np.testing.assert_allclose(q1, rot @ q0 @ rot.T, atol=1e-13, err_msg=name)
        assert abs(q1[0, 1]) > 1e-3, name


@pytest.mark.parametrize("a,b", [(1.0, 1.0), (2.0, 0.5), (0.3, 1.7)])
def test_rectangle_exact(a, b):
    poly = ref.rectangle(a, b, centre=(4.0, -2.0))
    # the reference itself: area-moment tensor J = diag(a^3 b/12, a b^3/12)
    area, centroid, j = ref.area_moments(poly)
    assert area == pytest.approx(a * b, rel=1e-14)
    np.testing.assert_allclose(centroid, [4.0, -2.0], atol=1e-13)
    np.testing.assert_allclose(j, np.diag([a**3 * b / 12, a * b**3 / 12]), atol=1e-14)

    t = ref.free_polygon(poly)
    geom = compute_geometry(t)
    assert geom.area[0] == pytest.approx(a * b, rel=1e-13)
    assert geom.perimeter[0] == pytest.approx(2 * (a + b), rel=1e-13)
    dev = np.diag([1.0, -1.0])
    # edge: sum l t t = diag(2a, 2b), P = 2(a + b)
    np.testing.assert_allclose(kernel_q(t, "edge")[0], (a / (a + b) - 0.5) * dev, atol=1e-13)
    # vertex inertia: corners (+-a/2, +-b/2), M = diag(a^2, b^2)
    anis = a**2 / (a**2 + b**2) - 0.5
    np.testing.assert_allclose(kernel_q(t, "vertex_inertia")[0], 0.5 * anis * dev, atol=1e-13)
    # area inertia: Q = 5/8 (J/trJ - I/2) with the J above
    jj = np.diag([a**3 * b / 12, a * b**3 / 12])
    np.testing.assert_allclose(kernel_q(t, "area_inertia")[0],
                               0.625 * (jj / np.trace(jj) - 0.5 * np.eye(2)), atol=1e-13)


def test_reference_area_moments_right_triangle():
    """Check the reference itself: right triangle with legs a (x) and b (y)."""
    a, b = 2.0, 1.5
    area, c, j = ref.area_moments(np.array([[0, 0], [a, 0], [0, b]], dtype=float))
    assert area == pytest.approx(a * b / 2)
    np.testing.assert_allclose(c, [a / 3, b / 3], atol=1e-14)
    np.testing.assert_allclose(j, [[a**3 * b / 36, -a**2 * b**2 / 72],
                                   [-a**2 * b**2 / 72, a * b**3 / 36]], atol=1e-14)


def test_nonconvex_L_shape_area_inertia():
    """L shape = union of rectangles [0,2]x[0,1] and [0,1]x[1,3]; J by the parallel-axis rule."""
    poly = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 3], [0, 3]], dtype=float) + [5.0, 5.0]
    rects = [((1.0, 0.5), 2.0, 1.0), ((0.5, 2.0), 1.0, 2.0)]
    area = sum(w * h for _, w, h in rects)
    centroid = sum(np.array(c) * w * h for c, w, h in rects) / area + 5.0
    j = np.zeros((2, 2))
    for c, w, h in rects:
        d = np.array(c) + 5.0 - centroid
        j += np.diag([w**3 * h / 12, w * h**3 / 12]) + w * h * np.outer(d, d)
    t = ref.free_polygon(poly)
    assert vf.cell_areas(t)[0] == pytest.approx(area, rel=1e-13)
    expected = 0.625 * (j / np.trace(j) - 0.5 * np.eye(2))
    np.testing.assert_allclose(kernel_q(t, "area_inertia")[0], expected, atol=1e-13)
    np.testing.assert_allclose(ref.area_inertia_tensor(poly), expected, atol=1e-13)
    assert abs(expected[0, 1]) > 1e-2  # the off-diagonal part is really tested


def _random_polygon(rng, k):
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    ang += np.linspace(0, 0.5, k)  # avoid nearly coincident angles
    ang = np.sort(np.mod(ang, 2 * np.pi))
    rad = rng.uniform(0.5, 1.5, k)
    return np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1) + rng.uniform(-30, 30, 2)


@pytest.mark.parametrize("seed", range(6))
def test_random_polygons_vs_reference(seed):
    rng = np.random.default_rng(seed)
    for k in (3, 4, 5, 7, 9):
        poly = _random_polygon(rng, k)
        if ref.polygon_area(poly) <= 0.05:
            continue
        t = ref.free_polygon(poly)
        geom = compute_geometry(t)
        assert geom.area[0] == pytest.approx(ref.polygon_area(poly), rel=1e-11)
        assert geom.perimeter[0] == pytest.approx(ref.polygon_perimeter(poly), rel=1e-12)
        np.testing.assert_allclose(geom.centre[0], poly.mean(axis=0), atol=1e-12)
        for name in SHAPES:
            np.testing.assert_allclose(kernel_q(t, name)[0], ref.shape_tensor(poly, name),
                                       atol=1e-11, err_msg=f"{name}, k={k}")


def test_clockwise_cell_has_negative_area():
    poly = ref.regular_hexagon()[::-1]
    t = ref.free_polygon(ref.regular_hexagon())
    t.positions = np.ascontiguousarray(poly)  # same topology, vertices now run clockwise
    assert compute_geometry(t).area[0] == pytest.approx(-1.0, abs=1e-13)


# --------------------------------------------------------------------------- tissues
def _assert_tissue_matches_reference(t, tol=1e-11):
    geom = compute_geometry(t)
    np.testing.assert_allclose(geom.area, ref.areas(t), rtol=tol, atol=tol)
    np.testing.assert_allclose(geom.perimeter, ref.perimeters(t), rtol=tol, atol=tol)
    for name in SHAPES:
        q = kernel_q(t, name)
        qr = ref.shape_tensors(t, name)
        np.testing.assert_allclose(q, qr, atol=tol, err_msg=name)
        np.testing.assert_allclose(vf.elongation(q), [ref.elongation(x) for x in qr], atol=tol)
        np.testing.assert_allclose(vf.elongation(compute_geometry(t, name).q_active),
                                   [ref.elongation(x) for x in qr], atol=tol)
    # vertex-mean centres: the same point as the reference, up to a periodic image
    d = t.box.displacement(ref.vertex_means(t), geom.centre)
    assert np.abs(d).max() < tol
    if t.box.periodic:
        assert np.all((geom.centre[:, 1] >= 0) & (geom.centre[:, 1] < t.box.Ly))
        assert np.all((geom.centre[:, 0] >= 0) & (geom.centre[:, 0] < t.box.Lx))
    # half-edge vectors and lengths of every cell
    for c in range(t.n_cells):
        h0 = h = int(t.cell_he[c])
        poly = ref.cell_polygon(t, c)
        k = 0
        while True:
            np.testing.assert_allclose(geom.edge_vec[h], poly[(k + 1) % len(poly)] - poly[k],
                                       atol=tol)
            assert geom.edge_len[h] == pytest.approx(np.hypot(*geom.edge_vec[h]), rel=1e-14)
            h = int(t.he_next[h])
            k += 1
            if h == h0:
                break


@pytest.mark.parametrize("seed", [1, 2])
def test_voronoi_tissue_vs_reference(seed):
    t = vf.voronoi(80, seed=seed, noise=0.05)
    assert len(ref.crossing_cells(t)) > 5  # cells crossing the boundary are covered
    _assert_tissue_matches_reference(t)
    assert compute_geometry(t).area.sum() == pytest.approx(t.box.area, rel=1e-12)


@pytest.mark.parametrize("strain", [0.2, -0.45])
def test_lees_edwards_sheared_tissue_vs_reference(strain):
    base = vf.voronoi(80, seed=7, noise=0.02)
    t = ref.sheared(base, strain)
    t.validate()
    assert len(ref.crossing_cells(t)) > 5
    _assert_tissue_matches_reference(t)
    # an affine shear keeps every area
    np.testing.assert_allclose(vf.cell_areas(t), vf.cell_areas(base), rtol=1e-10)


def test_hexagonal_tissue_is_exact_everywhere():
    t = vf.hexagonal(shape=(6, 8), noise=0.0)
    assert len(ref.crossing_cells(t)) > 0
    geom = compute_geometry(t)
    np.testing.assert_allclose(geom.area, 1.0, atol=1e-12)
    np.testing.assert_allclose(geom.perimeter, 6.0 * R, atol=1e-12)
    for name in SHAPES:
        assert np.abs(kernel_q(t, name)).max() < 1e-12, name


def test_sheared_honeycomb_every_cell_like_the_sheared_hexagon():
    """An affinely sheared honeycomb in a Lees-Edwards box: every cell, including those
    crossing the (sheared) boundary, equals the sheared free hexagon."""
    g = 0.3
    t = ref.sheared(vf.hexagonal(shape=(6, 8), noise=0.0), g)
    cell = vf.single_cell(noise=0.0).positions @ np.array([[1.0, g], [0.0, 1.0]]).T
    free = ref.free_polygon(cell)
    for name in SHAPES:
        q = kernel_q(t, name)
        np.testing.assert_allclose(q, np.broadcast_to(kernel_q(free, name), q.shape), atol=1e-12,
                                   err_msg=name)
        assert np.abs(q[:, 0, 1]).min() > 1e-2  # shear really shows up in Q_xy


@pytest.mark.parametrize("shift", [(0.37, 0.0), (0.0, -2.9), (3.3, 1.7), (-41.2, 17.9)])
@pytest.mark.parametrize("strain", [0.0, 0.25])
def test_translation_across_periodic_boundary(shift, strain):
    base = vf.voronoi(60, seed=11, noise=0.03)
    if strain:
        base = ref.sheared(base, strain)
    moved = ref.translated(base, shift)
    moved.validate()
    assert np.all((moved.positions >= 0) & (moved.positions < [moved.box.Lx, moved.box.Ly]))
    g0, g1 = compute_geometry(base), compute_geometry(moved)
    # some cells change from crossing to not crossing the boundary
    assert set(ref.crossing_cells(base)) != set(ref.crossing_cells(moved))
    np.testing.assert_allclose(g1.area, g0.area, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(g1.perimeter, g0.perimeter, rtol=1e-11, atol=1e-12)
    assert g1.area.sum() == pytest.approx(moved.box.area, rel=1e-12)
    for name in SHAPES:
        np.testing.assert_allclose(kernel_q(moved, name), kernel_q(base, name), atol=1e-11,
                                   err_msg=name)
    d = moved.box.displacement(g0.centre + np.asarray(shift), g1.centre)
    assert np.abs(d).max() < 1e-10


def test_elongation_accepts_both_layouts():
    t = vf.voronoi(40, seed=3, noise=0.05)
    geom = compute_geometry(t)
    q2 = geom.q_edge
    q22 = kernel_q(t, "edge")
    expected = np.sqrt(2.0 * np.einsum("cij,cji->c", q22, q22))
    np.testing.assert_allclose(vf.elongation(q2), expected, rtol=1e-13)
    np.testing.assert_allclose(vf.elongation(q22), expected, rtol=1e-13)
    assert np.all((expected >= 0) & (expected < 1))
    # q_edge is always the edge tensor, whatever the active one
    np.testing.assert_allclose(compute_geometry(t, "area_inertia").q_edge, q2, atol=1e-15)


def test_unknown_shape_tensor_is_refused():
    t = vf.single_cell()
    with pytest.raises(vf.ParameterError, match="valid ones are edge, vertex_inertia, area_inertia"):
        vf.shape_tensors(t, "inertia")
    with pytest.raises(vf.ParameterError, match="unknown shape tensor"):
        vf.VertexModel(shape_tensor="Edge")
