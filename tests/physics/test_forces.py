"""Vertex forces and stresses: energy gradient, active-force identities, Batchelor stress.

Conventions of docs/model.md: F(passive) = -dE/dr, F(act)_i = beta sum_J Q_J . dA_J/dr_i (the
Cauchy rule for sigma_act = -beta Q), stress positive in tension.
"""

import numpy as np
import pytest

import reference as ref
import vertexflow as vf
from vertexflow.mesh import compute_geometry

SHAPES = ("edge", "vertex_inertia", "area_inertia")

# Parameter sets: the defaults, and a stiffer perimeter with P0 near the rigidity
# transition and A0 != 1 (so that both terms give forces of comparable size).
MODELS = [
    vf.VertexModel(beta=0.0),
    vf.VertexModel(K_A=1.3, A0=1.1, K_P=0.4, P0=3.6, beta=0.5, shape_tensor="area_inertia"),
]


def _max_rel_err(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


# --------------------------------------------------------------------------- reference checks
def test_reference_derivatives_are_gradients():
    """The reference dA/dr and dP/dr themselves, against finite differences."""
    rng = np.random.default_rng(0)
    poly = ref.regular_hexagon(lam1=1.3, lam2=0.8) + rng.normal(0, 0.05, (6, 2))
    h = 1e-6
    for fn, grad in ((ref.polygon_area, ref.dA_dr), (ref.polygon_perimeter, ref.dP_dr)):
        g = grad(poly)
        for i in range(6):
            for k in range(2):
                p, m = poly.copy(), poly.copy()
                p[i, k] += h
                m[i, k] -= h
                assert (fn(p) - fn(m)) / (2 * h) == pytest.approx(g[i, k], abs=1e-8)
        if grad is ref.dA_dr:  # sum_i dA/dr_i (x) r_i = A I for any polygon
            np.testing.assert_allclose(g.T @ poly, ref.polygon_area(poly) * np.eye(2), atol=1e-12)


# --------------------------------------------------------------------------- energy gradient
@pytest.mark.parametrize("model", MODELS, ids=["default", "stiff"])
@pytest.mark.parametrize("seed", [4, 5])
def test_passive_forces_are_minus_energy_gradient(model, seed):
    t = vf.voronoi(60, seed=seed, noise=0.03)
    crossing = ref.crossing_cells(t)
    assert len(crossing) > 5
    assert model.energy(t) == pytest.approx(ref.energy(t, model), rel=1e-12)
    f = model.passive_forces(t)
    f_fd = ref.finite_difference_forces(t, model.energy)
    # every vertex, including all vertices of the cells crossing the boundary
    assert _max_rel_err(f, f_fd) < 1e-6
    for c in crossing:
        v = t.cell_vertices(c)
        assert np.abs(f[v] - f_fd[v]).max() < 1e-6 * np.abs(f_fd).max()
    # the energy does not depend on beta, and passive forces ignore it
    np.testing.assert_array_equal(f, model.passive().forces(t))


@pytest.mark.parametrize("strain", [0.3, -0.2])
def test_passive_forces_gradient_in_lees_edwards_box(strain):
    model = MODELS[1]
    t = ref.sheared(vf.voronoi(60, seed=9, noise=0.03), strain)
    f_fd = ref.finite_difference_forces(t, model.energy)
    assert _max_rel_err(model.passive_forces(t), f_fd) < 1e-6


@pytest.mark.parametrize("model", MODELS, ids=["default", "stiff"])
def test_passive_forces_gradient_single_free_cell(model):
    t = vf.single_cell(noise=0.08, seed=3)
    f_fd = ref.finite_difference_forces(t, model.energy)
    assert _max_rel_err(model.passive_forces(t), f_fd) < 1e-6
    f_fd = ref.finite_difference_forces(t, lambda x: ref.energy(x, model))
    assert _max_rel_err(model.passive_forces(t), f_fd) < 1e-6


def test_passive_forces_gradient_free_sheet():
    model = MODELS[1]
    t = ref.free_square_sheet(3, noise=0.08, seed=2)
    f_fd = ref.finite_difference_forces(t, model.energy)
    assert _max_rel_err(model.passive_forces(t), f_fd) < 1e-6


# --------------------------------------------------------------------------- against the reference
def _tissues():
    return {
        "voronoi": vf.voronoi(60, seed=21, noise=0.05),
        "sheared": ref.sheared(vf.voronoi(60, seed=22, noise=0.05), 0.35),
        "free_sheet": ref.free_square_sheet(3, noise=0.1, seed=5),
    }


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("kind", ["voronoi", "sheared", "free_sheet"])
def test_forces_match_reference(shape, kind):
    t = _tissues()[kind]
    model = vf.VertexModel(K_P=0.1, P0=3.0, beta=0.37, shape_tensor=shape)
    f_pas, f_act, f_tot = model.passive_forces(t), model.active_forces(t), model.forces(t)
    np.testing.assert_allclose(f_pas, ref.forces(t, model, "passive"), atol=1e-11)
    np.testing.assert_allclose(f_act, ref.forces(t, model, "active"), atol=1e-11)
    np.testing.assert_allclose(f_tot, ref.forces(t, model, "total"), atol=1e-11)
    np.testing.assert_allclose(f_pas + f_act, f_tot, atol=1e-13)
    assert np.abs(f_act).max() > 1e-3  # the active part is not trivially zero
    if t.box.periodic:  # every cell's forces sum to zero, hence the total does
        assert np.abs(f_tot.sum(axis=0)).max() < 1e-11


def test_active_forces_scale_with_beta_and_vanish_at_zero():
    t = vf.voronoi(40, seed=2, noise=0.05)
    f1 = vf.VertexModel(beta=0.1).active_forces(t)
    f3 = vf.VertexModel(beta=0.3).active_forces(t)
    np.testing.assert_allclose(f3, 3.0 * f1, atol=1e-14)
    assert np.abs(vf.VertexModel(beta=0.0).active_forces(t)).max() == 0.0


# --------------------------------------------------------------------------- cell-stress forces
def test_isotropic_stress_gives_the_pressure_force():
    """sigma_J = -p_J I gives F_i = sum_J p_J dA_J/dr_i = -d(-sum_J p_J A_J)/dr_i, which is
    exactly the area force of the vertex model with p_J = -K_A (A_J - A0)."""
    t = vf.voronoi(60, seed=13, noise=0.05)
    rng = np.random.default_rng(1)
    p = rng.uniform(-1.0, 1.0, t.n_cells)
    f = vf.forces_from_cell_stress(t, -p[:, None, None] * np.eye(2))
    work = lambda x: float(-np.sum(p * compute_geometry(x).area))  # noqa: E731
    assert _max_rel_err(f, ref.finite_difference_forces(t, work)) < 1e-6
    np.testing.assert_allclose(f, ref.forces_of_cell_stress(t, -p[:, None, None] * np.eye(2)),
                               atol=1e-12)
    # the area term of the vertex model is this pressure force
    model = vf.VertexModel(K_A=1.0, A0=1.0, K_P=0.0)
    p_area = -model.K_A * (compute_geometry(t).area - model.A0)
    np.testing.assert_allclose(model.passive_forces(t),
                               vf.forces_from_cell_stress(t, -p_area[:, None, None] * np.eye(2)),
                               atol=1e-13)
    # a uniform pressure in a periodic box does nothing: the areas sum to the fixed box area
    assert np.abs(vf.forces_from_cell_stress(t, -0.7 * np.eye(2))).max() < 1e-12


def test_pressure_pushes_a_free_cell_outward():
    t = vf.single_cell(noise=0.02, seed=4)
    p = 0.5
    f = vf.forces_from_cell_stress(t, -p * np.eye(2))
    poly = ref.cell_polygon(t, 0)
    np.testing.assert_allclose(f, p * ref.dA_dr(poly), atol=1e-14)
    outward = np.einsum("ik,ik->i", f, poly - poly.mean(axis=0))
    assert np.all(outward > 0)


def test_forces_from_cell_stress_random_tensors():
    t = ref.sheared(vf.voronoi(50, seed=14, noise=0.05), -0.3)
    rng = np.random.default_rng(2)
    s = rng.normal(size=(t.n_cells, 2, 2))
    s = s + s.transpose(0, 2, 1)
    np.testing.assert_allclose(vf.forces_from_cell_stress(t, s), ref.forces_of_cell_stress(t, s),
                               atol=1e-12)
    with pytest.raises(ValueError, match="symmetric"):
        vf.forces_from_cell_stress(t, np.array([[0.0, 1.0], [0.0, 0.0]]))


@pytest.mark.parametrize("shape", SHAPES)
def test_active_forces_cell_by_cell_identities(shape):
    """For each cell alone: F^J_i = beta Q_J . dA_J/dr_i; its Batchelor stress
    -(1/A) sum_i F_i (x) r_i equals -beta Q_J; net force and torque vanish."""
    beta = 0.37
    t = ref.sheared(vf.voronoi(40, seed=15, noise=0.05), 0.15)
    model = vf.VertexModel(beta=beta, shape_tensor=shape)
    q = vf.shape_tensors(t, shape)
    assert np.abs(q).max() > 1e-2
    per_cell_sum = np.zeros((t.n_verts, 2))
    for c in range(t.n_cells):
        verts, poly = t.cell_vertices(c), ref.cell_polygon(t, c)
        # the cell's own forces from the reference dA/dr and the kernel's Q ...
        f_ref = beta * ref.dA_dr(poly) @ q[c].T
        # ... and from vertexflow, by giving only this cell the active stress -beta Q_J
        sigma = np.zeros((t.n_cells, 2, 2))
        sigma[c] = -beta * q[c]
        f_all = vf.forces_from_cell_stress(t, sigma)
        others = np.setdiff1d(np.arange(t.n_verts), verts)
        assert np.abs(f_all[others]).max() == 0.0
        np.testing.assert_allclose(f_all[verts], f_ref, atol=1e-13)
        per_cell_sum += f_all
        for f in (f_ref, f_all[verts]):
            np.testing.assert_allclose(ref.batchelor(poly, f), -beta * q[c], atol=1e-12)
            assert np.abs(ref.net_force(f)).max() < 1e-13
            assert abs(ref.net_torque(poly, f)) < 1e-11
            # and about another origin (the torque of a force-free set is origin-free)
            assert abs(ref.net_torque(poly - [7.0, -3.0], f)) < 1e-11
    np.testing.assert_allclose(model.active_forces(t), per_cell_sum, atol=1e-12)


@pytest.mark.parametrize("shape", SHAPES)
def test_active_forces_elongate_an_elongated_cell(shape):
    """Sign check: for beta > 0 the active forces of a cell elongated along x increase its
    Q_xx (positive feedback, docs/model.md)."""
    poly = ref.regular_hexagon(lam1=1.2, lam2=1 / 1.2)
    t = ref.free_polygon(poly)
    model = vf.VertexModel(beta=0.3, shape_tensor=shape)
    q0 = vf.shape_tensors(t, shape)[0, 0, 0]
    assert q0 > 0
    moved = ref.free_polygon(poly + 1e-4 * model.active_forces(t))
    assert vf.shape_tensors(moved, shape)[0, 0, 0] > q0 + 1e-7
    # x-extreme vertices (on the x axis) are pushed outward along x
    f = model.active_forces(t)
    assert f[0, 0] > 0 and f[3, 0] < 0


# --------------------------------------------------------------------------- single-cell stability
def _equilibrium_hexagon_radius(K_P, P0):
    """Largest real root of 9/4 R^3 + (6 K_P - sqrt3/2) R - K_P P0 = 0 (supplement)."""
    roots = np.roots([9 / 4, 0.0, 6 * K_P - np.sqrt(3) / 2, -K_P * P0])
    return float(roots[np.abs(roots.imag) < 1e-12].real.max())


def _max_growth_rate(model, R):
    """Largest real part of the eigenvalues of dF/dr at the regular hexagon of radius R."""
    t = ref.free_polygon(ref.regular_hexagon(R))
    assert np.abs(model.forces(t)).max() < 1e-12  # an equilibrium for every beta
    h = 1e-6
    jac = np.zeros((12, 12))
    for i in range(6):
        for k in range(2):
            t.positions[i, k] += h
            fp = model.forces(t).ravel()
            t.positions[i, k] -= 2 * h
            fm = model.forces(t).ravel()
            t.positions[i, k] += h
            jac[:, 2 * i + k] = (fp - fm) / (2 * h)
    return float(np.linalg.eigvals(jac).real.max())


def test_single_hexagon_destabilizes_at_beta_1():
    """docs/model.md: R_h = 0.588782, beta_1 = K_P P_h (P_h - P0)/A_h = 0.198681; the free regular
    hexagon is linearly stable below beta_1 and unstable above (edge Q)."""
    K_P, P0 = 0.02, 1.0
    R_h = _equilibrium_hexagon_radius(K_P, P0)
    assert R_h == pytest.approx(0.588782, abs=1e-6)
    P_h, A_h = 6 * R_h, 1.5 * np.sqrt(3) * R_h**2
    beta_1 = K_P * P_h * (P_h - P0) / A_h
    assert beta_1 == pytest.approx(0.198681, abs=1e-6)
    # the passive hexagon of radius R_h is stress-free
    t = ref.free_polygon(ref.regular_hexagon(R_h))
    np.testing.assert_allclose(vf.VertexModel(K_P=K_P, P0=P0).cell_stress(t)[0], 0.0, atol=1e-6)
    # growth rates ~ 0.43 (beta - beta_1); the three zero modes (rigid motions) are ~1e-12
    stable = _max_growth_rate(vf.VertexModel(K_P=K_P, P0=P0, beta=beta_1 - 0.002), R_h)
    unstable = _max_growth_rate(vf.VertexModel(K_P=K_P, P0=P0, beta=beta_1 + 0.002), R_h)
    assert stable < 1e-9
    assert unstable > 4e-4


# --------------------------------------------------------------------------- Batchelor stress
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("kind", ["voronoi", "sheared", "free_sheet"])
def test_cell_stress_is_batchelor_stress_of_cell_forces(shape, kind):
    t = _tissues()[kind]
    model = vf.VertexModel(K_A=1.2, A0=0.9, K_P=0.15, P0=3.1, beta=0.33, shape_tensor=shape)
    sigma = model.cell_stress(t)
    assert sigma.shape == (t.n_cells, 2, 2)
    expected = np.array([ref.batchelor(poly, f) for _, poly, f in ref.cell_forces(t, model)])
    np.testing.assert_allclose(sigma, expected, atol=1e-11)
    np.testing.assert_allclose(vf.cell_stress(t, model), sigma, atol=0)
    # the docs/model.md closed form, with the reference geometry
    a, p = ref.areas(t), ref.perimeters(t)
    line = model.K_P * p * (p - model.P0) / a
    closed = ((model.K_A * (a - model.A0) + 0.5 * line)[:, None, None] * np.eye(2)
              + line[:, None, None] * ref.shape_tensors(t, "edge")
              - model.beta * ref.shape_tensors(t, shape))
    np.testing.assert_allclose(sigma, closed, atol=1e-11)
    # tissue stress: the area-weighted mean
    mean = np.einsum("c,cij->ij", a, expected) / a.sum()
    np.testing.assert_allclose(model.tissue_stress(t), mean, atol=1e-12)
    np.testing.assert_allclose(vf.tissue_stress(t, model), mean, atol=1e-12)


def test_cell_stress_active_part_is_minus_beta_Q():
    t = vf.voronoi(40, seed=31, noise=0.05)
    for shape in SHAPES:
        m1 = vf.VertexModel(beta=0.4, shape_tensor=shape)
        diff = m1.cell_stress(t) - m1.passive().cell_stress(t)
        np.testing.assert_allclose(diff, -0.4 * vf.shape_tensors(t, shape), atol=1e-13)


def test_tissue_stress_of_a_uniform_honeycomb():
    """Every cell of a noise-free honeycomb has sigma = [K_A (1 - A0) + K_P P (P - P0)/2] I."""
    t = vf.hexagonal(shape=(6, 8), noise=0.0)
    model = vf.VertexModel(A0=1.2, K_P=0.05, P0=2.0, beta=0.3)
    P = 6 * ref.R_UNIT_HEX
    iso = model.K_A * (1.0 - model.A0) + 0.5 * model.K_P * P * (P - model.P0)
    np.testing.assert_allclose(model.cell_stress(t), np.broadcast_to(iso * np.eye(2),
                                                                       (t.n_cells, 2, 2)),
                               atol=1e-12)
    np.testing.assert_allclose(model.tissue_stress(t), iso * np.eye(2), atol=1e-12)
