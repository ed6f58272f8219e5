"""Rheology: Lees-Edwards boxes, step shear (G_xy), shear ramps (yield stress)."""

import json

import h5py
import numpy as np
import pytest

import vertexflow as vf
from vertexflow.config import RunConfig
from vertexflow.rheology import block_mean, ramp_shear, step_shear
from vertexflow.runner import resume_shear_ramp, run_shear_ramp

from conftest import run_cli


def relaxed(P0, beta=0.0, steps=20_000, builder=vf.hexagonal, seed=1):
    tissue = builder(100, seed=seed)
    model = vf.VertexModel(P0=P0, beta=beta)
    vf.prepare_stress_free(tissue, model)
    sim = vf.Simulation(tissue, model, record_every=100)
    sim.run(steps)
    return sim


# ---------------------------------------------------------------------- Lees-Edwards box
def sheared_voronoi(strain=0.17):
    tissue = vf.voronoi(80, seed=4)
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.3))
    sim.set_strain(strain)
    tissue.validate()
    return tissue


@pytest.mark.parametrize("image", [(1, 0), (0, 1), (-1, -1), (2, 1)])
def test_moving_a_vertex_by_a_box_image_changes_nothing(image):
    tissue = sheared_voronoi()
    model = vf.VertexModel(beta=0.3, shape_tensor="area_inertia")
    box = tissue.box
    e0, f0, s0 = model.energy(tissue), model.forces(tissue), model.tissue_stress(tissue)
    moved = tissue.copy()
    i, j = image
    moved.positions[7] += [i * box.Lx + j * box.strain * box.Ly, j * box.Ly]
    assert model.energy(moved) == pytest.approx(e0, rel=1e-12)
    np.testing.assert_allclose(model.forces(moved), f0, atol=1e-11)
    np.testing.assert_allclose(model.tissue_stress(moved), s0, atol=1e-12)


def test_energy_gradient_in_a_sheared_box():
    tissue = sheared_voronoi(0.31)
    model = vf.VertexModel(P0=3.2)
    forces = model.passive_forces(tissue)
    h = 1e-6
    for v in (0, 5, 17, 40):
        for d in (0, 1):
            plus, minus = tissue.copy(), tissue.copy()
            plus.positions[v, d] += h
            minus.positions[v, d] -= h
            numeric = -(model.energy(plus) - model.energy(minus)) / (2 * h)
            assert forces[v, d] == pytest.approx(numeric, rel=1e-6, abs=1e-8)


def test_set_strain_maps_affinely_and_keeps_the_mesh_valid():
    sim = relaxed(1.0, steps=100)
    before = sim.tissue.copy()
    sim.set_strain(0.25)
    assert sim.strain == 0.25 and sim.tissue.box.strain == 0.25
    sim.tissue.validate()
    # every edge vector is sheared exactly: dx -> dx + 0.25 dy
    e0 = vf.compute_geometry(before).edge_vec
    e1 = vf.compute_geometry(sim.tissue).edge_vec
    np.testing.assert_allclose(e1[:, 0], e0[:, 0] + 0.25 * e0[:, 1], atol=1e-12)
    np.testing.assert_allclose(e1[:, 1], e0[:, 1], atol=1e-12)
    np.testing.assert_allclose(vf.cell_areas(sim.tissue), vf.cell_areas(before), atol=1e-12)


def test_shear_rate_ramps_the_strain_during_a_run():
    sim = relaxed(1.0, steps=100)
    sim.run(1000, strain_rate=0.02)  # 1000 steps of dt = 0.01: strain 0.2
    assert sim.strain == pytest.approx(0.2, rel=1e-12)
    sim.tissue.validate()
    assert sim.measure()["strain"] == pytest.approx(0.2)
    assert sim.measure()["stress"][0, 1] > 0


def test_a_free_tissue_cannot_be_sheared():
    sim = vf.Simulation(vf.single_cell(), vf.VertexModel(beta=0.0))
    with pytest.raises(vf.ParameterError, match="free boundary"):
        sim.set_strain(0.1)
    with pytest.raises(vf.ParameterError, match="free boundary"):
        sim.run(10, strain_rate=0.1)


# ---------------------------------------------------------------------- linear response
def test_affine_strain_changes_sigma_xy_linearly():
    sim = relaxed(1.0)
    model = sim.model
    sigma0 = model.tissue_stress(sim.tissue)[0, 1]
    slopes = []
    for strain in (1e-4, 5e-4, 1e-3):
        t = sim.tissue.copy()
        t.positions[:, 0] += strain * t.positions[:, 1]
        t.box = t.box.with_strain(strain)
        slopes.append((model.tissue_stress(t)[0, 1] - sigma0) / strain)
    assert slopes[0] > 0
    np.testing.assert_allclose(slopes, slopes[0], rtol=5e-3)


def test_shear_modulus_does_not_depend_on_the_amplitude():
    moduli = []
    for strain in (1e-3, 3e-3, 1e-2):
        sim = relaxed(1.0)
        moduli.append(step_shear(sim, strain=strain, relax=100, window=20).G_xy)
    assert moduli[0] > 0
    np.testing.assert_allclose(moduli, moduli[0], rtol=0.05)
    # the non-affine modulus is about 2/3 of the mean-field affine one (main text, Eq. 6)
    g_affine = 3 / 8 * 0.02 * 3.722 * (3.722 - 1.0)
    assert moduli[0] == pytest.approx(2 / 3 * g_affine, rel=0.05)


def test_rigidity_transition_of_the_passive_hexagonal_tissue():
    # above P0* the floppy tissue needs a long relaxation: before it and after the step
    # (G(3.9) is still 6e-4 after only 20000 steps before and 100 time units after)
    g_solid = step_shear(relaxed(3.5, steps=50_000), strain=0.01, relax=300, window=50).G_xy
    g_fluid = step_shear(relaxed(3.9, steps=50_000), strain=0.01, relax=300, window=50).G_xy
    assert g_solid > 0
    assert abs(g_fluid) < 0.1 * g_solid  # P0* = 3.722 lies between


def test_step_shear_reports_errors_and_series():
    res = step_shear(relaxed(1.0, beta=0.3, steps=2000), strain=0.01, relax=10, window=10)
    d = res.to_dict()
    assert {"G_xy", "G_xy_err", "strain"} <= set(d) and d["G_xy_err"] >= 0
    assert set(res.phase.tolist()) == {0, 1, 2}
    assert len(d["series"]["time"]) == len(d["series"]["sigma_xy"]) == res.phase.size
    assert np.all(np.diff(res.time) > 0)


def test_block_mean_error():
    rng = np.random.default_rng(0)
    mean, err = block_mean(rng.normal(2.0, 1.0, 10_000))
    assert mean == pytest.approx(2.0, abs=0.05) and err == pytest.approx(0.01, rel=0.5)
    assert block_mean(np.full(50, 3.0)) == (3.0, 0.0)


# ---------------------------------------------------------------------- ramp and yield
def test_stress_strain_curve_rises_then_drops_at_yield():
    sim = relaxed(1.0, steps=5000)
    curve = ramp_shear(sim, strain_step=0.01, relax=10, max_strain=1.5)
    linear = curve.strain <= 0.3
    np.testing.assert_allclose(curve.sigma_xy[linear], curve.G_xy * curve.strain[linear],
                               rtol=0.03, atol=1e-6)
    k = int(np.argmax(curve.sigma_xy))
    assert 0.3 < curve.yield_strain < 1.5 and curve.yield_stress == curve.sigma_xy[k]
    assert curve.sigma_xy[k + 1] < 0.5 * curve.sigma_xy[k]   # a sharp drop ...
    assert curve.n_T1[k + 1] > curve.n_T1[k] and curve.n_T1[k] == 0  # ... made by T1s


def test_interrupted_ramp_resumes_to_the_same_curve(tmp_path):
    config = RunConfig(cells=100, steps=2000, seed=3, beta=0.2)
    full = run_shear_ramp(None, config, 0.02, 5.0, 0.2, tmp_path / "full.h5", progress=False,
                    log=lambda *a: None)
    part = tmp_path / "part.h5"
    run_shear_ramp(None, config, 0.02, 5.0, 0.1, part, progress=False, log=lambda *a: None)
    with h5py.File(part, "r+") as f:  # as if it had been stopped halfway to 0.2
        protocol = json.loads(f.attrs["protocol"])
        f.attrs["protocol"] = json.dumps({**protocol, "max_strain": 0.2})
    resumed = resume_shear_ramp(part, progress=False)
    np.testing.assert_array_equal(resumed.strain, full.strain)
    np.testing.assert_array_equal(resumed.sigma_xy, full.sigma_xy)


def test_cli_shear_step_and_ramp_json(tmp_path, capsys):
    base = ["--cells", "100", "--steps", "1000", "--seed", "1", "--quiet", "--json"]
    code, out, err = run_cli(capsys, "shear", "step", *base, "--relax", "10", "--window", "10")
    assert code == 0, err
    step = json.loads(out)
    assert {"G_xy", "G_xy_err", "strain"} <= set(step) and step["strain"] == 0.01
    code, out, err = run_cli(capsys, "shear", "ramp", *base, "--relax", "5", "--max-strain",
                             "0.05", "--out", tmp_path / "r.h5")
    assert code == 0, err
    ramp = json.loads(out)
    assert {"yield_stress", "yield_strain", "G_xy"} <= set(ramp) and len(ramp["strain"]) == 6
    with vf.open_trajectory(tmp_path / "r.h5") as traj:
        np.testing.assert_allclose(traj.observables["strain"], ramp["strain"], atol=1e-12)
        assert traj.n_frames == 6


def test_cli_shear_refuses_physics_options_with_a_source(tmp_path, capsys):
    path = tmp_path / "a.h5"
    assert run_cli(capsys, "run", "--out", path, "--cells", "100", "--steps", "200", "--quiet")[0] == 0
    code, _, err = run_cli(capsys, "shear", "step", path, "--beta", "0.2")
    assert code == 2 and "--beta" in err and "physics" in err
