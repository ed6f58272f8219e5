"""vertexflow.theory against docs/model.md's numbers and against the simulator itself
(forces, stresses and the measured shear modulus are computed by the model, not by
the theory)."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow import theory as th
from vertexflow.analysis import edges_per_cell, min_cell_angle
from vertexflow.dynamics import shape_ramp
from vertexflow.mesh import cell_polygons
from vertexflow.rheology import step_shear


# ---------------------------------------------------------------- the regular hexagon, beta_1
def test_stress_free_hexagon_and_beta_1_are_docs_model_numbers():
    h = th.stress_free_hexagon()
    assert h.R == pytest.approx(0.588782, abs=1e-6)
    assert h.area == pytest.approx(0.900659, abs=1e-6)
    assert h.perimeter == pytest.approx(3.532690, abs=1e-6)
    assert th.beta_1() == pytest.approx(0.198681, abs=1e-6)
    assert th.beta_1() == pytest.approx(8 * np.sqrt(3) * 0.02 * (1 - 1 / (6 * h.R)), rel=1e-12)
    assert th.p0_star() == pytest.approx(3.7224, abs=1e-4)
    assert th.stress_free_hexagon(exact=False).R == pytest.approx(np.sqrt(2 * np.sqrt(3)) / 3)
    assert th.beta_1(exact=False) == pytest.approx(0.02 * th.p0_star() * (th.p0_star() - 1))


@pytest.mark.parametrize("K_P, P0, K_A, A0", [(0.02, 1.0, 1.0, 1.0), (0.05, 3.0, 2.0, 1.5),
                                              (0.01, 0.0, 1.0, 1.0)])
def test_the_hexagon_of_the_cubic_is_stress_free_in_the_model(K_P, P0, K_A, A0):
    h = th.stress_free_hexagon(K_P, P0, K_A, A0)
    cell = vf.single_cell(area=h.area, noise=0.0)
    model = vf.VertexModel(K_P=K_P, P0=P0, K_A=K_A, A0=A0, beta=0.0)
    np.testing.assert_allclose(model.cell_stress(cell), 0.0, atol=1e-12)
    assert np.abs(model.forces(cell)).max() < 1e-12
    # the elongated branch A = A0 - beta/(2 K_A) meets the hexagon exactly at beta_1
    assert h.area == pytest.approx(A0 - th.beta_1(K_P, P0, K_A, A0) / (2 * K_A), rel=1e-12)


# ---------------------------------------------------------------- E_eff, q_min, G_aff
@pytest.mark.parametrize("exact", [True, False])
def test_q_min_is_the_minimum_of_the_effective_energy(exact):
    q = np.linspace(0, 1, 200_001)
    for beta in (0.15, 0.21, 0.25):
        expected = q[np.argmin(th.effective_energy(q, beta, exact=exact))]
        assert th.q_min(beta, exact=exact) == pytest.approx(expected, abs=1e-5)
    assert th.q_min(0.19) == 0.0
    assert th.effective_energy(0.3, th.beta_1()) == pytest.approx(
        0.02 * th.p0_star() * (2 * th.p0_star() - 1) * 0.3 ** 4 / 18)


@pytest.mark.parametrize("beta, P0", [(0.0, 1.0), (0.1, 2.0)])
def test_measured_honeycomb_modulus_is_two_thirds_of_G_aff(beta, P0):
    tissue = vf.hexagonal(shape=(4, 4), noise=0.0)
    model = vf.VertexModel(beta=beta, P0=P0)
    vf.prepare_stress_free(tissue, model)
    result = step_shear(vf.Simulation(tissue, model), strain=1e-3, relax=200, window=50)
    assert result.G_xy == pytest.approx(th.G_nonaffine(beta, P0=P0), rel=1e-4)
    assert th.G_nonaffine(beta, P0=P0) == pytest.approx(2 * th.G_aff(beta, P0=P0) / 3)
    # the main text's incompressible G_aff is 2 to 20 % off at these points
    assert abs(result.G_xy / th.G_nonaffine(beta, P0=P0, exact=False) - 1) > 0.01


# ---------------------------------------------------------------- the free cell's equilibria
@pytest.mark.parametrize("beta, q", [(0.21, 0.215), (0.23, 0.344), (0.25, 0.424), (0.27, 0.483)])
def test_single_cell_equilibrium_q_is_docs_model_numbers(beta, q):
    assert th.single_cell_equilibrium(beta).q == pytest.approx(q, abs=5e-4)


@pytest.mark.parametrize("beta", [0.21, 0.25, 0.27])
@pytest.mark.parametrize("phi", [0.0, 1.0, 2.5, np.pi])
def test_every_member_of_the_family_balances_the_models_forces(beta, phi):
    eq = th.single_cell_equilibrium(beta, phi=phi)
    cell = vf.from_arrays(eq.polygon(), [list(range(6))])
    model = vf.VertexModel(beta=beta)
    assert np.abs(model.forces(cell)).max() < 1e-12
    assert vf.cell_areas(cell)[0] == pytest.approx(1 - beta / 2, abs=1e-12)
    assert eq.q == pytest.approx(th.single_cell_equilibrium(beta).q, abs=1e-12)
    assert vf.elongation(vf.compute_geometry(cell).q_edge)[0] == pytest.approx(eq.q, abs=1e-12)
    assert min_cell_angle(cell) == pytest.approx(120.0)


def test_short_edges_collapse_to_the_calisson_at_0_2769():
    beta_c = th.edge_collapse_beta()
    assert beta_c == pytest.approx(0.2769, abs=5e-5)
    eq = th.single_cell_equilibrium(beta_c)
    assert eq.L_min == pytest.approx(0.0, abs=1e-9) and eq.q == pytest.approx(0.5, abs=1e-6)
    cell = vf.from_arrays(eq.polygon(), [list(range(6))])
    assert edges_per_cell(cell) == 4 and min_cell_angle(cell) == pytest.approx(60.0, abs=1e-4)
    assert th.single_cell_equilibrium(beta_c - 0.01).n_edges == 6
    with pytest.raises(vf.ParameterError, match="lost its shortest edges.*collapsed_cell"):
        th.single_cell_equilibrium(beta_c + 0.01)
    # the other mirror-symmetric member (phi = pi) keeps its edges longer
    assert th.single_cell_equilibrium(beta_c + 0.01, phi=np.pi).L_min > 0.3


@pytest.mark.parametrize("beta", [0.28, 0.30, 0.35])
@pytest.mark.parametrize("ratio", [1.0, 1.2, 1.5])
def test_the_collapsed_cell_is_a_parallelogram_in_equilibrium(beta, ratio):
    cell_eq = th.collapsed_cell(beta, ratio=ratio)
    cell = vf.from_arrays(cell_eq.polygon(), [[0, 1, 2, 3]])
    assert np.abs(vf.VertexModel(beta=beta).forces(cell)).max() < 1e-12
    assert min_cell_angle(cell) == pytest.approx(cell_eq.theta_M)
    assert vf.elongation(vf.compute_geometry(cell).q_edge)[0] == pytest.approx(cell_eq.q)
    rhombus = th.collapsed_cell(beta)
    assert rhombus.q == pytest.approx(np.cos(np.radians(rhombus.theta_M)))
    assert cell_eq.theta_M >= rhombus.theta_M - 1e-12 and cell_eq.q <= rhombus.q + 1e-12


def test_the_collapsed_rhombus_starts_as_the_calisson():
    assert th.collapsed_cell(th.edge_collapse_beta()).theta_M == pytest.approx(60, abs=1e-3)
    assert th.collapsed_cell(0.30).theta_M == pytest.approx(53.79, abs=0.01)
    with pytest.raises(vf.ParameterError, match="a parallelogram only from the edge collapse"):
        th.collapsed_cell(0.25)
    with pytest.raises(vf.ParameterError, match="has sides this unequal"):
        th.collapsed_cell(0.28, ratio=3.0)


@pytest.mark.parametrize("call, match", [
    (lambda: th.beta_1(K_P=-1), "K_P = -1; expected a finite number > 0"),
    (lambda: th.q_min(float("nan")), "beta = nan"),
    (lambda: th.q_min(0.3, P0=8.0), "P0 < 2 P0"),
    (lambda: th.single_cell_equilibrium(0.25, phi="x"), "phi = 'x'"),
])
def test_bad_input_is_refused(call, match):
    with pytest.raises(vf.ParameterError, match=match):
        call()


# ---------------------------------------------------------------- simulation beside theory
def _ramp(tissue, betas, relax):
    return shape_ramp(vf.Simulation(tissue, vf.VertexModel(beta=0.1), record_every=relax),
                      betas, relax)


def test_single_cell_ramp_follows_theory_and_its_short_edges_vanish_at_0_2769():
    """A coarse ramp (6 plateaus of t = 3000, relaxed to 1e-5), started from a hexagon
    stretched by 1e-3 along x so that it follows the phi = 0 member."""
    beta_c = th.edge_collapse_beta()
    cell = vf.single_cell(noise=0.0)
    cell.positions[:, 0] *= 1.001
    betas = [0.21, 0.23, 0.25, 0.27, beta_c - 0.005, beta_c + 0.005, 0.30]
    ramp = _ramp(cell, betas, 300_000)
    for k, beta in enumerate(betas[:-2]):
        eq = th.single_cell_equilibrium(beta)
        assert ramp.q[k] == pytest.approx(eq.q, abs=0.01)
        assert ramp.L_min[k] == pytest.approx(eq.L_min, abs=1e-3)
        assert ramp.edges_per_cell[k] == 6 and ramp.theta_M[k] == pytest.approx(120, abs=0.1)
    assert ramp.L_min[-3] > 0.01
    assert ramp.L_min[-2] < 0.002 and ramp.edges_per_cell[-2] == 4 and ramp.theta_M[-2] < 62
    rhombus = th.collapsed_cell(0.30)  # past the collapse: the rhombus of that A and P (a
    # symmetric start keeps the parallelogram a rhombus)
    assert ramp.q[-1] == pytest.approx(rhombus.q, abs=0.005)
    assert ramp.theta_M[-1] == pytest.approx(rhombus.theta_M, abs=0.5)


@pytest.mark.parametrize("seed", [3, 4])
def test_a_noisy_single_cell_relaxes_onto_the_family(seed):
    ramp = shape_ramp(vf.Simulation(vf.single_cell(seed=seed), vf.VertexModel(beta=0.1),
                                    record_every=1_000_000), [0.21, 0.25], 1_000_000,
                      keep_tissues=True)
    tissue = ramp.tissues[-1]
    p = cell_polygons(tissue).polygon(0)
    lengths = np.hypot(*(np.roll(p, -1, axis=0) - p).T)
    np.testing.assert_allclose(lengths[:3], lengths[3:], atol=1e-6)  # centrally symmetric
    assert min_cell_angle(tissue) == pytest.approx(120, abs=1e-3)
    eq = th.single_cell_equilibrium(0.25)
    assert ramp.q[-1] == pytest.approx(eq.q, abs=0.01)
    assert sum(lengths[:3]) == pytest.approx(eq.perimeter / 2, abs=1e-6)
    assert lengths.min() >= eq.L_min - 1e-6  # phi = 0 has the shortest edges of the family


def test_no_stress_free_hexagon_is_a_clear_error():
    """With P0 = 0 and a strong perimeter modulus the line tension wins at every size
    (the cubic has no positive root): a ParameterError naming the fix, on the command
    line a one-line error (found by the CLI fuzzer)."""
    with pytest.raises(vf.ParameterError, match="lower --kp or raise --p0"):
        th.stress_free_hexagon(K_P=0.3, P0=0.0)


def test_edge_collapse_refuses_parameters_that_overflow():
    """Found by the CLI fuzzer: `vertexflow theory --a0 1e300` ended in scipy's ValueError."""
    with pytest.raises(vf.ParameterError, match="overflows in floating point"):
        th.edge_collapse_beta(A0=1e300)
