"""Dynamics: the time step, T1 transitions, the stress-free preparation and the physics
numbers of docs/model.md (single free cell, 100-cell hexagonal tissue)."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.dynamics.preparation import prepare_stress_free, traceless_scale_factor
from vertexflow.dynamics import Simulation, Writer
from vertexflow._kernels.t1 import can_flip
from vertexflow.physics import flippable_edges, t1_flip

K_P, P0 = 0.02, 1.0


def relax_single_cell(beta, steps_max=600_000, tol=1e-10):
    """Run a free hexagonal cell until its rms vertex speed is below ``tol``."""
    tissue = vf.single_cell(seed=3)
    sim = Simulation(tissue, vf.VertexModel(K_P=K_P, P0=P0, beta=beta), record_every=50_000)
    while sim.step < steps_max:
        obs = sim.run(50_000)
        if obs["rms_speed"] < tol:
            return tissue, obs
    raise AssertionError(f"beta = {beta}: no steady state after {steps_max} steps")


# ---------------------------------------------------------------------- the time step
def test_one_step_is_explicit_euler():
    tissue = vf.voronoi(50, seed=4)
    model = vf.VertexModel(beta=0.3)
    before = tissue.positions.copy()
    forces = model.forces(tissue)
    Simulation(tissue, model, dt=0.01, gamma=2.0, t1_threshold=0.0).run(1)
    moved = tissue.box.displacement(before, tissue.positions)
    np.testing.assert_allclose(moved, 0.01 / 2.0 * forces, rtol=1e-12, atol=1e-15)


def test_records_at_multiples_of_record_every():
    class Collect(Writer):
        def __init__(self):
            self.steps = []

        def has_step(self, step):
            return step in self.steps

        def record(self, obs, flips, tissue):
            self.steps.append(obs["step"])

    sink = Collect()
    sim = Simulation(vf.hexagonal(100, seed=1), vf.VertexModel(beta=0.0), record_every=30)
    sim.run(100, writers=[sink])
    assert sink.steps == [0, 30, 60, 90]
    sim.run(20, writers=[sink])  # 100 -> 120
    assert sink.steps == [0, 30, 60, 90, 120]
    assert sim.step == 120 and sim.time == pytest.approx(1.2)


def test_same_seed_same_run():
    runs = []
    for _ in range(2):
        tissue = vf.voronoi(60, seed=9)
        Simulation(tissue, vf.VertexModel(beta=0.4), record_every=100).run(500)
        runs.append(tissue.positions.copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.allclose(vf.voronoi(60, seed=10).positions[:5], vf.voronoi(60, seed=9).positions[:5])


# ---------------------------------------------------------------------- T1 topology
def _short_flips(tissue, rng, n, max_length=0.25, new_length=0.05):
    done = 0
    for _ in range(n):
        edges = flippable_edges(tissue)
        d = tissue.box.displacement(tissue.positions[tissue.he_src[edges]],
                                    tissue.positions[tissue.he_tgt[edges]])
        edges = edges[np.hypot(d[:, 0], d[:, 1]) < max_length]
        if edges.size == 0:
            break
        t1_flip(tissue, rng.choice(edges), new_length)
        done += 1
    return done


def test_many_random_flips_keep_every_invariant():
    tissue = vf.voronoi(200, seed=3)
    rng = np.random.default_rng(0)
    sides_before = np.bincount(tissue.he_cell[tissue.he_cell >= 0]).sum()
    assert _short_flips(tissue, rng, 400) == 400
    tissue.validate()  # twins, cycles, orientation, Euler characteristic, area sum
    assert vf.cell_areas(tissue).sum() == pytest.approx(tissue.box.area, rel=1e-12)
    sides = np.bincount(tissue.he_cell[tissue.he_cell >= 0], minlength=tissue.n_cells)
    assert sides.min() >= 3 and sides.sum() == sides_before
    assert np.all(tissue.vertex_degrees() == 3)


def _polygons(tissue):
    """Every cell as its sorted, rounded vertex positions (labels ignored)."""
    out = []
    for c in range(tissue.n_cells):
        pts = tissue.positions[tissue.cell_vertices(c)]
        out.append(tuple(sorted(map(tuple, np.round(pts, 9)))))
    return out


def test_flip_then_flip_back_restores_the_mesh():
    tissue = vf.voronoi(100, seed=5)
    original = tissue.copy()
    neighbours = _neighbour_sets(tissue)
    for h in flippable_edges(tissue)[:20]:
        d = tissue.box.displacement(tissue.positions[tissue.he_src[h]], tissue.positions[tissue.he_tgt[h]])
        length = float(np.hypot(*d))
        c1, c2, c3, c4 = t1_flip(tissue, h, length)
        after = _neighbour_sets(tissue)
        assert c2 not in after[c1] and c4 in after[c3]
        t1_flip(tissue, h, length)  # rotating by another 90 degrees restores the edge
        tissue.validate()
        assert _neighbour_sets(tissue) == neighbours
    assert _polygons(tissue) == _polygons(original)


def _neighbour_sets(tissue):
    out = [set() for _ in range(tissue.n_cells)]
    for h in range(tissue.n_half_edges):
        a, b = tissue.he_cell[h], tissue.he_cell[tissue.he_twin[h]]
        if a >= 0 and b >= 0:
            out[a].add(int(b))
    return out


def test_flip_moves_the_edge_and_sets_its_length():
    tissue = vf.hexagonal(100, noise=0)
    h = int(flippable_edges(tissue)[0])
    a, b = tissue.he_src[h], tissue.he_tgt[h]
    d_before = tissue.box.displacement(tissue.positions[a], tissue.positions[b])
    mid = tissue.positions[a] + 0.5 * d_before
    t1_flip(tissue, h, 0.015)
    d_after = tissue.box.displacement(tissue.positions[a], tissue.positions[b])
    assert np.hypot(*d_after) == pytest.approx(0.015)
    assert np.dot(d_after, d_before) == pytest.approx(0.0, abs=1e-12)  # rotated by 90 degrees
    new_mid = tissue.positions[a] + 0.5 * d_after
    np.testing.assert_allclose(tissue.box.displacement(mid, new_mid), 0.0, atol=1e-12)


def test_no_flip_leaves_a_cell_below_three_sides():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    # a free patch: a triangle next to a square sharing one edge
    positions = np.vstack([square, [[0.5, -0.8]]])
    tissue = vf.from_arrays(positions, [[0, 1, 2, 3], [0, 4, 1]])
    for h in range(tissue.n_half_edges):
        assert not can_flip(tissue.he_cell, tissue.he_next, tissue.he_prev, tissue.he_twin, h)
    with pytest.raises(ValueError, match="cannot be flipped"):
        t1_flip(tissue, 0, 0.01)


def test_run_logs_t1s_with_step_time_position_and_cells():
    tissue = vf.voronoi(100, seed=2)
    sim = Simulation(tissue, vf.VertexModel(beta=0.45), record_every=100)

    class Log(Writer):
        def __init__(self):
            self.flips = []

        def record(self, obs, flips, tissue):
            self.record_t1(flips)

        def record_t1(self, flips):
            self.flips.append(flips)

    log = Log()
    obs = sim.run(3000, writers=[log])
    steps = np.concatenate([f.step for f in log.flips])
    cells = np.concatenate([f.cells for f in log.flips])
    assert steps.size > 0 and obs["n_T1"] == steps.size
    assert np.all(np.diff(steps) >= 0) and steps.max() < 3000
    np.testing.assert_allclose(np.concatenate([f.time for f in log.flips]), steps * 0.01)
    assert cells.shape[1] == 4 and np.all(cells >= 0)
    assert all(len(set(row)) == 4 for row in cells.tolist())
    tissue.validate()


# ---------------------------------------------------------------------- preparation
def test_scale_factor_makes_the_stress_traceless():
    tissue = vf.voronoi(200, seed=1)
    model = vf.VertexModel(beta=0.0)
    lam = traceless_scale_factor(tissue, model)
    tissue.positions *= lam
    tissue.box = tissue.box.scaled(lam)
    assert np.trace(model.tissue_stress(tissue)) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("builder", [vf.hexagonal, vf.voronoi])
def test_stress_free_preparation(builder):
    tissue = builder(100, seed=2)
    report = prepare_stress_free(tissue, vf.VertexModel(beta=0.3))
    assert report.converged and report.rounds >= 1
    assert np.abs(vf.VertexModel(beta=0.0).tissue_stress(tissue)).max() < 0.01
    tissue.validate()


def test_preparation_refuses_a_free_tissue():
    with pytest.raises(vf.ParameterError, match="periodic box"):
        prepare_stress_free(vf.single_cell(), vf.VertexModel(beta=0.0))


# ---------------------------------------------------------------------- docs/model.md numbers
def test_single_cell_stays_hexagonal_below_beta1():
    tissue, obs = relax_single_cell(0.19)
    assert obs["q"] < 1e-4
    # regular hexagon of docs/model.md: A_h = 0.900659, P_h = 3.532690
    assert obs["mean_area"] == pytest.approx(0.900659, abs=2e-6)
    assert obs["mean_perimeter"] == pytest.approx(3.532690, abs=2e-6)


def test_single_cell_elongates_above_beta1_to_the_true_equilibrium():
    beta = 0.21
    tissue, obs = relax_single_cell(beta)
    A, P = obs["mean_area"], obs["mean_perimeter"]
    assert obs["q"] == pytest.approx(0.215, abs=1e-3)
    assert A == pytest.approx(1.0 - beta / 2.0, abs=1e-8)  # A = A0 - beta/(2 K_A)
    assert K_P * P * (P - P0) == pytest.approx(beta * A, rel=1e-7)


@pytest.mark.parametrize("beta, q", [(0.25, 0.424)])
def test_single_cell_elongation_far_above_onset(beta, q):
    _, obs = relax_single_cell(beta)
    assert obs["q"] == pytest.approx(q, abs=1e-3)


def _tissue_q(beta, steps):
    tissue = vf.hexagonal(100, seed=1)
    model = vf.VertexModel(K_P=K_P, P0=P0, beta=beta)
    prepare_stress_free(tissue, model)
    return Simulation(tissue, model, record_every=steps).run(steps)


def test_hexagonal_tissue_stays_isotropic_at_beta_015():
    obs = _tissue_q(0.15, 60_000)
    assert obs["q"] < 0.005 and obs["psi6"] > 0.99 and obs["Z"] == 3.0


def test_hexagonal_tissue_elongates_at_beta_025():
    obs = _tissue_q(0.25, 80_000)
    assert obs["q"] > 0.2


def test_local_refresh_after_flips_equals_full_recompute():
    from vertexflow._kernels.geometry import refresh_around
    from vertexflow.mesh.geometry import Geometry, fill_geometry

    tissue = vf.voronoi(150, seed=8)
    geom = Geometry.empty(tissue.n_half_edges, tissue.n_cells)
    fill_geometry(tissue, geom, 1)  # vertex-inertia Q, so the second walk is covered too
    flipped = flippable_edges(tissue)[[3, 40, 41, 90]]
    for h in flipped:
        t1_flip(tissue, h, 0.015)
    bad = refresh_around(tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_next,
                         tissue.he_prev, tissue.he_twin, tissue.he_cell, tissue.cell_he,
                         tissue.box.params, 1, True, flipped, geom.edge_vec, geom.edge_len,
                         geom.edge_inv, geom.area, geom.perimeter, geom.q_edge, geom.q_active,
                         geom.centre)
    assert bad == -1
    full = vf.compute_geometry(tissue, "vertex_inertia")
    for name in ("edge_vec", "edge_len", "area", "perimeter", "q_edge", "q_active", "centre"):
        np.testing.assert_allclose(getattr(geom, name), getattr(full, name), rtol=0, atol=1e-12,
                                   err_msg=name)
