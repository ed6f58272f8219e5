"""Hexatic order Psi_j and psi6: exact lattice values and the NumPy reference."""

import numpy as np
import pytest

import reference as ref
import vertexflow as vf
from vertexflow import analysis as ob

from patches import honeycomb_patch, shifted, sheared, reference_psi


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


def test_bonds_across_collapsed_edges_can_be_dropped():
    """``min_bond_length`` removes exactly the bond across a short edge: only the two
    cells that share it change, and a perfect rhombile crystal keeps psi6 = 1."""
    from vertexflow.physics import flippable_edges

    hexa = vf.hexagonal(100, noise=0)
    h = int(flippable_edges(hexa)[4])
    tissue = ref.with_short_edge(hexa, h, 0.005)
    every = vf.analysis.cell_hexatic(tissue)
    merged = vf.analysis.cell_hexatic(tissue, min_bond_length=0.01)
    changed = np.flatnonzero(every != merged)
    assert sorted(changed) == sorted([tissue.he_cell[h], tissue.he_cell[tissue.he_twin[h]]])
    assert vf.psi6(vf.rhombile((4, 4)), min_bond_length=0.01) == pytest.approx(1.0)
    with pytest.raises(vf.ParameterError, match="min_bond_length"):
        vf.psi6(tissue, min_bond_length=-1.0)
