"""Bond-orientational correlation g6(r): the honeycomb, the NumPy reference, bad bins."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow import analysis as ob
from vertexflow.errors import ParameterError

from patches import honeycomb_patch, reference_g6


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
