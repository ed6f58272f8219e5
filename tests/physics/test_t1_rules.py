"""The T1 rules (vertexflow.physics.T1_RULES): which short edges each flips, checked
against independent full-tissue computations; exact undo of rejected flips; long runs
that keep every mesh invariant; the Z cluster distance independent of Delta_T1."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.errors import ParameterError
from reference import with_short_edge
from vertexflow.physics import T1_RULES, apply_t1_rule, flippable_edges, t1_flip

MESH = ("positions", "he_src", "he_tgt", "he_cell", "he_next", "he_prev", "he_twin", "cell_he")


def _state(tissue):
    return {k: getattr(tissue, k).copy() for k in MESH}


def _same(tissue, state):
    return all(np.array_equal(getattr(tissue, k), state[k]) for k in MESH)


def _length(tissue, h):
    d = tissue.box.displacement(tissue.positions[tissue.he_src[h]], tissue.positions[tissue.he_tgt[h]])
    return float(np.hypot(*d))


def _length_rate(tissue, model, h):
    """d l/dt of the edge of ``h`` from the full-tissue forces (gamma = 1)."""
    f = model.forces(tissue)
    a, b = tissue.he_src[h], tissue.he_tgt[h]
    d = tissue.box.displacement(tissue.positions[a], tissue.positions[b])
    return float(np.dot(f[b] - f[a], d) / np.hypot(*d))


def test_rules_are_named_and_unknown_ones_refused():
    assert set(T1_RULES) == {"fixed", "double", "lengthening", "energy"}
    with pytest.raises(ParameterError, match="valid ones are fixed, double"):
        vf.Simulation(vf.hexagonal(16, noise=0), vf.VertexModel(beta=0.0), t1_rule="always")
    with pytest.raises(ParameterError, match="t1_rule"):
        vf.RunConfig(t1_rule="sometimes")


def test_fixed_and_double_rules_flip_a_short_edge_to_their_lengths():
    model = vf.VertexModel(beta=0.0)
    for rule, expected in (("fixed", 0.015), ("double", 0.008)):
        tissue = vf.hexagonal(100, noise=0)
        h = int(flippable_edges(tissue)[7])
        tissue = with_short_edge(tissue, h, 0.004)
        cells = apply_t1_rule(tissue, model, rule, threshold=0.01)
        assert cells.shape == (1, 4)
        assert _length(tissue, h) == pytest.approx(expected)
        tissue.validate()


def test_edges_at_or_above_the_threshold_and_many_fold_vertices_are_left_alone():
    model = vf.VertexModel(beta=0.3)
    tissue = vf.hexagonal(100, noise=0)
    h = int(flippable_edges(tissue)[3])
    tissue = with_short_edge(tissue, h, 0.0101)
    for rule in T1_RULES:
        assert apply_t1_rule(tissue, model, rule, threshold=0.01).shape == (0, 4)
    # every edge of the rhombile crystal has a 6-fold end: none is flipped, however short
    crystal = vf.rhombile((4, 4))
    crystal.positions *= 0.001
    crystal.box = crystal.box.scaled(0.001)
    before = _state(crystal)
    for rule in T1_RULES:
        assert apply_t1_rule(crystal, model, rule, threshold=1.0, new_length=1e-4).shape == (0, 4)
        assert _same(crystal, before)


@pytest.mark.parametrize("shape_tensor", ["edge", "vertex_inertia"])
@pytest.mark.parametrize("beta", [0.0, 0.3])
def test_lengthening_rule_keeps_exactly_the_flips_whose_new_edge_grows(beta, shape_tensor):
    """Decision of the kernel vs the sign of dl/dt from the full force kernel on a flipped
    copy; a rejected flip leaves the mesh bitwise unchanged.  The edge tensor decides
    without touching the mesh, the inertia tensors by a flip and its undo: both paths."""
    model = vf.VertexModel(beta=beta, shape_tensor=shape_tensor)
    base = vf.voronoi(60, seed=3)
    kept = rejected = 0
    for h in flippable_edges(base)[::3]:
        h = int(h)
        trial = base.copy()
        t1_flip(trial, h, 0.015)
        grows = _length_rate(trial, model, h) > 0
        inverted = bool(np.any(vf.cell_areas(trial) <= 0))
        tissue = base.copy()
        before = _state(tissue)
        flips = apply_t1_rule(tissue, model, "lengthening", threshold=10.0, new_length=0.015,
                              edges=[h])
        if grows and not inverted:
            kept += 1
            assert len(flips) == 1
            assert _same(tissue, _state(trial))
        else:
            rejected += 1
            assert len(flips) == 0
            assert _same(tissue, before)
    assert kept > 0 and rejected > 0


@pytest.mark.parametrize("shape_tensor", ["edge", "area_inertia"])
def test_energy_rule_keeps_exactly_the_flips_that_lower_the_energy(shape_tensor):
    model = vf.VertexModel(beta=0.3, P0=3.0, shape_tensor=shape_tensor)
    base = vf.voronoi(60, seed=4)
    e0 = model.energy(base)
    kept = rejected = 0
    for h in flippable_edges(base)[::3]:
        h = int(h)
        trial = base.copy()
        t1_flip(trial, h, 0.015)
        lower = model.energy(trial) < e0
        tissue = base.copy()
        before = _state(tissue)
        flips = apply_t1_rule(tissue, model, "energy", threshold=10.0, new_length=0.015, edges=[h])
        assert len(flips) == int(lower)
        assert _same(tissue, _state(trial) if lower else before)
        kept += lower
        rejected += not lower
    assert kept > 0 and rejected > 0


def test_passive_honeycomb_edge_is_flipped_by_fixed_but_kept_by_lengthening():
    """Under positive line tension (P0 = 1) the flipped edge of a honeycomb shrinks back:
    the lengthening rule leaves the short edge, which then regrows (no T1)."""
    model = vf.VertexModel(beta=0.0)
    tissue = vf.hexagonal(100, noise=0)
    vf.prepare_stress_free(tissue, model)
    h = int(flippable_edges(tissue)[5])
    tissue = with_short_edge(tissue, h, 0.005)
    sim = vf.Simulation(tissue, model, t1_rule="lengthening", record_every=10)
    sim.run(200)
    assert sim.t1.n_total == 0
    assert _length(tissue, h) > 0.1
    fixed = vf.hexagonal(100, noise=0)
    vf.prepare_stress_free(fixed, model)
    fixed = with_short_edge(fixed, h, 0.005)
    assert len(apply_t1_rule(fixed, model, "fixed")) == 1


@pytest.mark.parametrize("rule", sorted(T1_RULES))
def test_long_active_runs_keep_every_mesh_invariant(rule):
    tissue = vf.hexagonal(36, seed=2)
    vf.prepare_stress_free(tissue, vf.VertexModel(beta=0.0))
    vf.perturb(tissue, 0.01, seed=2)
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.4), t1_rule=rule, record_every=10_000)
    for _ in range(10):
        sim.run(10_000)
        tissue.validate()
    assert sim.step == 100_000


def test_z_cluster_distance_is_independent_of_the_t1_threshold():
    tissue = vf.hexagonal(100, noise=0)
    h = int(flippable_edges(tissue)[11])
    tissue = with_short_edge(tissue, h, 0.012)
    assert vf.coordination(tissue, 0.01) == pytest.approx(3.0)
    z = vf.coordination(tissue, 0.015)
    assert z > 3.0
    model = vf.VertexModel(beta=0.0)
    for threshold in (0.001, 0.01, 0.02):
        sim = vf.Simulation(tissue.copy(), model, t1_threshold=threshold, t1_new_length=0.03,
                            z_threshold=0.015)
        assert sim.measure()["Z"] == pytest.approx(z)


def test_rhombile_crystal_is_exact():
    crystal = vf.rhombile((6, 6))
    crystal.validate()
    assert crystal.n_cells == 108
    np.testing.assert_allclose(vf.cell_areas(crystal), 1.0)
    q = vf.shape_tensors(crystal)
    np.testing.assert_allclose(np.sqrt(2 * np.einsum("cij,cji->c", q, q)), 0.5)
    assert np.bincount(crystal.vertex_degrees()).tolist() == [0, 0, 0, 72, 0, 0, 36]
    assert vf.coordination(crystal) == pytest.approx(4.0)
    assert vf.psi6(crystal) == pytest.approx(1.0)


def _sweep(kernel, tissue, model, rule, edges, new_length):
    """One T1 sweep of ``kernel`` over ``edges`` (threshold 0.15) with a fresh geometry and
    memo; returns ``(n_flips, geometry, logged cells)``."""
    from vertexflow._kernels.t1 import NO_DECISIONS, NO_SHORT

    geom = model.geometry(tissue)
    log = (np.zeros(500, np.int64), np.zeros((500, 4), np.int64), np.zeros((500, 2)),
           np.zeros(500, np.int64))
    n, _ = kernel(tissue.positions, tissue.he_src, tissue.he_tgt, tissue.he_cell,
                  tissue.he_next, tissue.he_prev, tissue.he_twin, tissue.cell_he, edges,
                  np.zeros(tissue.n_half_edges, np.int8), tissue.box.vector, T1_RULES[rule],
                  0.15, new_length, model.vector, model.shape_code, geom.edge_vec,
                  geom.edge_len, geom.edge_inv, geom.area, geom.perimeter, geom.q_edge,
                  geom.q_active, *log, 0, 0, NO_DECISIONS, NO_SHORT)
    return n, geom, log[1][:n]


@pytest.mark.parametrize("shape_tensor", ["edge", "vertex_inertia"])
@pytest.mark.parametrize("rule", sorted(T1_RULES))
def test_sweep_leaves_the_geometry_of_the_final_mesh(rule, shape_tensor):
    """The sweep updates the geometry locally after every flip and every undone trial;
    the result equals a full recomputation on the final mesh (the vertex-inertia tensor
    covers the second cell walk)."""
    from vertexflow._kernels.t1 import t1_sweep

    model = vf.VertexModel(beta=0.3, shape_tensor=shape_tensor)
    tissue = vf.voronoi(80, seed=6)
    n, geom, _ = _sweep(t1_sweep, tissue, model, rule, tissue.edges[::4].copy(), 0.015)
    assert n > 0
    tissue.validate()
    full = model.geometry(tissue)
    for name in ("edge_vec", "edge_len", "edge_inv", "area", "perimeter", "q_edge", "q_active"):
        np.testing.assert_array_equal(getattr(geom, name), getattr(full, name), err_msg=name)


@pytest.mark.parametrize("rule", sorted(T1_RULES))
def test_the_in_place_sweep_makes_the_general_sweeps_flips_and_refuses_inertia(rule):
    """t1_sweep_in_place (the default kernels' sweep, which compiles no trial flips and no
    inertia tensors) makes the flips of t1_sweep bit for bit for the edge shape tensor,
    refuses the inertia tensors, and a run with one takes the kernel with the general
    sweep."""
    from vertexflow._kernels import integrate
    from vertexflow._kernels.t1 import t1_sweep, t1_sweep_in_place

    def sweep(kernel, shape_tensor):
        tissue = vf.voronoi(80, seed=6)
        n, _, cells = _sweep(kernel, tissue, vf.VertexModel(beta=0.3, shape_tensor=shape_tensor),
                             rule, tissue.edges, 0.2)
        return n, tissue.positions, tissue.halfedge_table(), cells

    general = sweep(t1_sweep, "edge")
    assert general[0] > 3, "too few flips: the test checks little"
    for a, b in zip(general, sweep(t1_sweep_in_place, "edge")):
        assert np.array_equal(a, b)
    with pytest.raises(ValueError, match="edge shape tensor only"):
        sweep(t1_sweep_in_place, "area_inertia")
    for shape, kernel in (("area_inertia", integrate.advance_inertia),
                          ("edge", integrate.advance)):
        sim = vf.Simulation(vf.voronoi(80, seed=6), vf.VertexModel(shape_tensor=shape),
                            t1_rule=rule)
        assert sim._kernel() is kernel
    sim = vf.Simulation(vf.voronoi(80, seed=6), vf.VertexModel(shape_tensor="area_inertia"))
    sim._kernel = lambda: integrate.advance  # the edge tensor's kernel, for an inertia run
    with pytest.raises(ValueError, match="edge shape tensor only; use advance_inertia"):
        sim.run(1)
