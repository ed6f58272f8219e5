"""Dynamics: the time step, the run loop and the physics numbers of docs/model.md (single
free cell, 100-cell hexagonal tissue)."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.dynamics import prepare_stress_free
from vertexflow.dynamics import Simulation, Writer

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


@pytest.mark.parametrize("shape", ["edge", "area_inertia"])
@pytest.mark.parametrize("rule", ["fixed", "lengthening"])
def test_a_step_with_flips_moves_by_the_forces_of_the_flipped_mesh(rule, shape):
    """A step sweeps first, then moves every vertex by the forces of the mesh the sweep
    left, bit for bit, the forces of the flipped cells included; every step sums its
    forces from zero (the kernel zeroes them in its Euler loop, for the next step)."""
    model = vf.VertexModel(beta=0.45, shape_tensor=shape)
    threshold, dt = 0.15, 0.01
    tissue = vf.voronoi(80, seed=6)
    swept = tissue.copy()
    n_flips = 0
    for _ in range(2):  # two steps in one kernel call: its work arrays serve both
        n_flips += len(vf.physics.apply_t1_rule(swept, model, rule, threshold=threshold))
        swept.positions += dt * model.forces(swept)
    assert n_flips > 2, "too few flips: the test checks little"
    swept.box.wrap(swept.positions)  # as a run does at its end
    Simulation(tissue, model, dt=dt, t1_rule=rule, t1_threshold=threshold).run(2)
    np.testing.assert_array_equal(tissue.positions, swept.positions)
    np.testing.assert_array_equal(tissue.he_next, swept.he_next)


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
    assert sink.steps == [0, 30, 60, 90, 100]  # and the final state (issue 9, defect 6)
    sim.run(20, writers=[sink])  # 100 -> 120
    assert sink.steps == [0, 30, 60, 90, 100, 120]
    assert sim.step == 120 and sim.time == pytest.approx(1.2)


def test_a_run_without_writers_measures_only_after_its_steps(monkeypatch):
    """Its observables at the start would go nowhere (the run returns those of its end):
    one measurement per record step, so that runs called in a loop pay for no extra one."""
    sim = Simulation(vf.hexagonal(100, seed=1), vf.VertexModel(beta=0.0), record_every=30)
    measured = []
    real = sim._measure
    monkeypatch.setattr(sim, "_measure", lambda check: measured.append(sim.step) or real(check))
    obs = sim.run(60)
    assert measured == [30, 60] and obs["step"] == 60
    assert sim.run(60)["step"] == 120 and measured == [30, 60, 90, 120]
    assert sim.run(0)["step"] == 120 and measured == [30, 60, 90, 120, 120]
    sim = Simulation(vf.hexagonal(100, seed=1), vf.VertexModel(beta=0.0))
    sim.tissue.positions[:, 0] *= -1.0  # every cell clockwise: negative areas
    with pytest.raises(vf.SimulationError, match="at step 0"):  # found by the first step
        sim.run(10)


def test_same_seed_same_run():
    runs = []
    for _ in range(2):
        tissue = vf.voronoi(60, seed=9)
        Simulation(tissue, vf.VertexModel(beta=0.4), record_every=100).run(500)
        runs.append(tissue.positions.copy())
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.allclose(vf.voronoi(60, seed=10).positions[:5], vf.voronoi(60, seed=9).positions[:5])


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


# ---------------------------------------------------------------------- triggers, updaters
def test_periodic_trigger_fires_and_knows_its_next_step():
    trigger = vf.Periodic(30, phase=10)
    assert [s for s in range(100) if trigger(s)] == [10, 40, 70]
    assert [trigger.next_step(s) for s in (0, 10, 11, 40, 41)] == [10, 10, 40, 40, 70]


def test_activity_ramp_updater_sets_beta_before_the_steps_it_fires_at():
    from vertexflow.dynamics import ActivityRamp

    class Betas(Writer):
        def __init__(self):
            self.beta = {}

        def record(self, obs, flips, tissue):
            self.beta[obs["step"]] = obs["beta"]

    ramp = ActivityRamp([0.1, 0.2, 0.3], relax_steps=20)
    sim = Simulation(vf.hexagonal(100, seed=1), vf.VertexModel(beta=0.1), record_every=10)
    betas = Betas()
    sim.run(ramp.n_steps, writers=[betas], updaters=[ramp])
    # a record at step s shows the beta the steps before s ran with
    assert betas.beta == {0: 0.1, 10: 0.1, 20: 0.1, 30: 0.2, 40: 0.2, 50: 0.3, 60: 0.3}
    resumed = Simulation(vf.hexagonal(100, seed=1), vf.VertexModel(beta=0.1), step=50)
    resumed.run(0, updaters=[ramp])  # attaching brings a resumed run to its beta
    assert resumed.model.beta == 0.3


def test_run_refuses_what_is_not_a_writer_or_updater():
    sim = Simulation(vf.hexagonal(100, seed=1), vf.VertexModel(beta=0.0))
    with pytest.raises(vf.ParameterError, match="expected Writer objects"):
        sim.run(10, writers=[object()])
    with pytest.raises(vf.ParameterError, match="expected Updater objects"):
        sim.run(10, updaters=[object()])


def test_short_kernel_chunks_for_ctrl_c_change_no_bit(monkeypatch):
    """The kernel returns to Python every CHUNK_VERTEX_STEPS vertex updates (issue 9,
    defect 11); the result is bitwise that of one long call."""
    from vertexflow.dynamics import simulation

    def final(chunk):
        monkeypatch.setattr(simulation, "CHUNK_VERTEX_STEPS", chunk)
        sim = Simulation(vf.voronoi(100, seed=2), vf.VertexModel(beta=0.45), record_every=500)
        sim.run(1000, strain_rate=0.01)
        return sim.tissue.positions.copy()

    assert np.array_equal(final(10**12), final(1000))


def test_the_t1_memo_outlives_kernel_calls_but_not_an_updater_that_flips(monkeypatch):
    """A run keeps the T1 sweep's eligibility memo from kernel call to kernel call (a
    10^5-cell run returns every 10 steps) and forgets it when an updater acts: the call
    after the updater gets an empty memo, and the run is bitwise the run split there
    (each run starts afresh)."""
    from vertexflow.dynamics import simulation
    from vertexflow.dynamics.triggers import Periodic, Updater
    from vertexflow.physics.t1 import flippable_edges, t1_flip

    monkeypatch.setattr(simulation, "CHUNK_VERTEX_STEPS", 3000)  # calls of 10 steps
    memo_at = {}  # first step of every kernel call -> whether its memo held anything

    def recording(kernel):
        def call(*args):
            memo_at[args[-2]] = bool(args[-1].any())
            return kernel(*args)
        return call

    def flip_some(tissue):
        for h in flippable_edges(tissue)[:40:4]:
            if h in flippable_edges(tissue):
                t1_flip(tissue, h, 0.05)

    class Flipper(Updater):
        trigger = Periodic(10**9, phase=150)

        def update(self, sim):
            flip_some(sim.tissue)

    def simulation_of(seed=2):
        return Simulation(vf.voronoi(150, seed=seed), vf.VertexModel(beta=0.45),
                          record_every=500, t1_threshold=0.05, t1_new_length=0.08)

    whole = simulation_of()
    kernel = whole._kernel()
    monkeypatch.setattr(whole, "_kernel", lambda: recording(kernel))
    whole.run(400, updaters=[Flipper()])
    assert sorted(memo_at)[:3] == [0, 10, 20] and 150 in memo_at
    assert not memo_at[0] and memo_at[140] and memo_at[160]  # kept from call to call
    assert not memo_at[150]  # forgotten after the updater
    split = simulation_of()
    split.run(150)
    flip_some(split.tissue)
    split.run(250)
    assert whole.t1.n_total > 10, "too few flips: the memo hardly matters"
    whole.tissue.validate()
    assert np.array_equal(whole.tissue.positions, split.tissue.positions)
    assert np.array_equal(whole.tissue.he_next, split.tissue.he_next)


def test_run_checks_the_arrays_at_its_start_and_after_every_updater():
    """The records no longer check the tissue's arrays (the kernels alone write them
    between records); the run does, before any kernel and after each updater."""
    from vertexflow.dynamics.triggers import Periodic, Updater

    class Breaker(Updater):
        trigger = Periodic(50)

        def update(self, sim):
            if sim.step == 50:
                sim.tissue.he_next[0] = sim.tissue.n_half_edges + 7

    sim = Simulation(vf.voronoi(40, seed=1), vf.VertexModel(beta=0.2), record_every=100)
    with pytest.raises(vf.MeshError, match="he_next"):
        sim.run(200, updaters=[Breaker()])
    assert sim.step == 50  # stopped right after the updater, before the next kernel call
    sim = Simulation(vf.voronoi(40, seed=1), vf.VertexModel(beta=0.2), record_every=100)
    sim.run(20)  # between records
    sim.tissue.he_twin[3] = -2
    with pytest.raises(vf.MeshError, match="he_twin"):
        sim.run(10)


def test_observables_share_one_polygon_computation():
    from vertexflow.analysis import coordination, psi6

    sim = Simulation(vf.voronoi(60, seed=3), vf.VertexModel(beta=0.3))
    sim.run(200)
    obs = sim.measure()
    t, g = sim.tissue, sim._geom
    assert obs["psi6"] == psi6(t, g) and obs["Z"] == coordination(t, sim.z_threshold, g)
    speeds = np.linalg.norm(sim.model.forces(t), axis=1) / sim.gamma
    assert obs["rms_speed"] == pytest.approx(np.sqrt(np.mean(speeds ** 2)), rel=1e-13)
