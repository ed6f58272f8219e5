"""Initial tissues: the --init registry and input that must not be silently ignored."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.tissues import INITS, builder


def test_registry_builds_every_init_with_its_box_kind():
    for name, kind in INITS.items():
        tissue = kind.make(kind.default_cells if kind.n_cells else 300, 1)  # 300: rhombi too
        tissue.validate()
        assert tissue.box.periodic == kind.periodic, name
    assert builder("single").n_cells == 1 and not builder("single").periodic
    with pytest.raises(vf.ParameterError, match="unknown init .square.; valid ones are hexagonal"):
        builder("square")


def test_from_arrays_refuses_a_strain_without_a_box():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    with pytest.raises(vf.ParameterError, match="needs a periodic box"):
        vf.from_arrays(square, [[0, 1, 2, 3]], strain=0.1)
    assert vf.from_arrays(square, [[0, 1, 2, 3]]).box.periodic is False


def test_hexagonal_refuses_a_count_that_contradicts_the_shape():
    with pytest.raises(vf.ParameterError, match="makes 100 cells"):
        vf.hexagonal(50, shape=(10, 10))
    assert vf.hexagonal(100, shape=(10, 10), seed=1).n_cells == 100
    assert vf.hexagonal(shape=(4, 6), seed=1).n_cells == 24


def test_four_cell_systems_have_the_supplements_topology():
    from vertexflow.tissues import four_cell_cluster, four_cell_periodic
    cluster = four_cell_cluster(noise=0.0)
    cluster.validate()
    assert not cluster.box.periodic and cluster.n_cells == 4
    assert np.allclose(vf.cell_areas(cluster), 1.0)
    # 5 shared edges, and one central edge whose both ends join three cells
    twins = cluster.he_twin[cluster.he_cell >= 0]
    assert np.count_nonzero(cluster.he_cell[twins] >= 0) == 10
    assert np.count_nonzero(cluster.vertex_degrees() == 3) == 6
    periodic = four_cell_periodic(noise=0.0)
    assert periodic.box.periodic and periodic.n_cells == 4 and periodic.box.area == pytest.approx(4)
    assert builder("four").n_cells == 4 and builder("four-periodic").periodic


def test_rhombile_crystal_keeps_its_six_fold_vertices_and_order_at_beta_0_3():
    crystal = vf.rhombile((4, 4))
    crystal.validate()
    six = np.flatnonzero(crystal.vertex_degrees() == 6)
    assert six.size == 16
    model = vf.VertexModel(beta=0.3)
    vf.prepare_stress_free(crystal, model)
    vf.perturb(crystal, 0.01, seed=1)
    before = vf.Simulation(crystal, model).measure()
    after = vf.Simulation(crystal, model, record_every=20_000).run(20_000)
    crystal.validate()
    np.testing.assert_array_equal(np.flatnonzero(crystal.vertex_degrees() == 6), six)
    assert after["psi6"] == pytest.approx(before["psi6"], abs=0.05) and after["psi6"] > 0.95
    assert after["Z"] == pytest.approx(before["Z"], abs=0.05) and after["Z"] == pytest.approx(4)


def test_rhombile_from_a_cell_count_and_its_default_as_an_init():
    crystal = vf.rhombile(n_cells=300)
    crystal.validate()
    assert crystal.n_cells == 300
    assert np.count_nonzero(crystal.vertex_degrees() == 6) == 100  # one per hexagon
    assert builder("rhombile").default_cells == 972 == vf.rhombile().n_cells
    with pytest.raises(vf.ParameterError, match=r"cannot be tiled by rhombi.*try one of") as info:
        vf.rhombile(n_cells=1000)
    suggested = [int(n) for n in str(info.value).split("try one of ")[1].split(" (")[0].split(", ")]
    assert len(suggested) == 4 and all(vf.rhombile(n_cells=n).n_cells == n for n in suggested)
    with pytest.raises(vf.ParameterError, match="either shape or n_cells"):
        vf.rhombile((4, 4), n_cells=48)
