"""The coarse-grained nematic field and its defects (supplement Sec. V; issue 12, "How we
will know it is right"): synthetic fields theta = k phi + theta0, charges on the torus,
rotations of a free tissue, and the field against a plain-NumPy reference."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import vertexflow as vf
from vertexflow.analysis.nematic import (Grid, NematicField, cell_length, find_defects,
                                         kernel_average, kernel_sums, nematic_field)
from vertexflow.errors import ParameterError
from vertexflow.mesh import Box

from patches import honeycomb_patch


def director_field(theta):
    """(Q_xx, Q_xy) of unit elongation along the angles ``theta``."""
    return 0.5 * np.stack([np.cos(2 * theta), np.sin(2 * theta)], axis=-1)


def angle_difference(a, b, period):
    """a - b wrapped into [-period/2, period/2)."""
    return (a - b + 0.5 * period) % period - 0.5 * period


def single_defect_field(grid, k, theta0, core, box=None):
    d = (grid.nodes() - core) if box is None else box.displacement(core, grid.nodes())
    return NematicField(grid, director_field(k * np.arctan2(d[..., 1], d[..., 0]) + theta0))


def period_of(k):
    return 2 * np.pi if k > 0 else 2 * np.pi / 3


# ---------------------------------------------------------------------- synthetic fields
@pytest.mark.parametrize("k", [0.5, -0.5])
@pytest.mark.parametrize("theta0", [0.0, 0.4, 1.3, -2.2, 3.0])
def test_one_defect_of_the_right_charge_place_and_orientation(k, theta0):
    grid = Grid((-1.0, -2.0), 0.5, 0.5, 0.0, 30, 28, Box.free())
    core = np.array([6.37, 4.12])
    defects = find_defects(single_defect_field(grid, k, theta0, core))
    assert len(defects) == 1
    assert defects.charge[0] == k
    # the plaquette that holds the core: its centre is within half a spacing
    assert np.all(np.abs(defects.position[0] - core) <= 0.25)
    # off the plaquette centre the loop average of the derivatives is only close
    assert abs(angle_difference(defects.orientation[0], theta0 / (1 - k), period_of(k))) < 0.05


@pytest.mark.parametrize("k", [0.5, -0.5])
@pytest.mark.parametrize("theta0", [0.0, 0.7, -1.9])
def test_orientation_exact_with_the_core_at_a_plaquette_centre(k, theta0):
    grid = Grid((0.0, 0.0), 0.4, 0.4, 0.0, 20, 20, Box.free())
    core = np.array([9.5, 9.5]) * 0.4
    defects = find_defects(single_defect_field(grid, k, theta0, core))
    np.testing.assert_allclose(defects.position, [core], atol=1e-12)
    assert abs(angle_difference(defects.orientation[0], theta0 / (1 - k), period_of(k))) < 1e-12


def test_orientation_convention_plus_half_points_along_its_radial_tail():
    # theta = phi/2: along +x the director is radial (the tail), along -x tangential
    grid = Grid((-5.0, -5.0), 0.5, 0.5, 0.0, 21, 21, Box.free())
    defects = find_defects(single_defect_field(grid, 0.5, 0.0, np.array([0.25, 0.25])))
    assert abs(defects.orientation[0]) < 1e-12
    field = single_defect_field(grid, 0.5, 0.0, np.array([0.25, 0.25]))
    tail, head = field.angle[10, 18], field.angle[10, 2]  # nodes at (4, 0) and (-4, 0)
    assert abs(np.sin(tail)) < 0.1 and abs(np.cos(head)) < 0.1


@pytest.mark.parametrize("k", [0.5, -0.5])
def test_single_defect_on_a_periodic_grid(k):
    """theta = k phi of the minimum-image angle phi: on the torus the jumps of phi at the
    seams add three compensating defects far from the core (where the seams cross); near
    the core there is exactly the one defect, and all charges add up to zero."""
    box = Box.periodic_box(12.0, 10.0)
    grid = Grid.for_box(box, 0.5)
    core = np.array([5.1, 6.3])
    defects = find_defects(single_defect_field(grid, k, 0.4, core, box))
    distance = np.hypot(*box.displacement(core, defects.position).T)
    near = distance < 2.5
    assert near.sum() == 1 and defects.charge[near][0] == k
    assert defects.total_charge == 0.0
    assert abs(angle_difference(defects.orientation[near][0], 0.4 / (1 - k), period_of(k))) < 0.1


@pytest.mark.parametrize("theta0", [0.0, 0.5])
def test_four_defects_of_a_smooth_periodic_field(theta0):
    """Q = e^{2 i theta0} (sin(2 pi (x - x1)/L) + i sin(2 pi (y - y1)/L)) is smooth on the
    torus with zeros at x1 + {0, L/2}, y1 + {0, L/2}: +1/2 where both sines rise or both
    fall, -1/2 elsewhere.  Near each zero Q is linear: theta = phi/2 + theta0 at (x1, y1),
    phi/2 + pi/2 + theta0 at (x1 + L/2, y1 + L/2), -phi/2 + pi/2 + theta0 at
    (x1 + L/2, y1) and -phi/2 + theta0 at (x1, y1 + L/2)."""
    L = 12.0
    box = Box.periodic_box(L, L)
    grid = Grid.for_box(box, 0.5)
    x1, y1 = 2.25, 3.75  # plaquette centres
    nodes = grid.nodes()
    z = (np.sin(2 * np.pi * (nodes[..., 0] - x1) / L)
         + 1j * np.sin(2 * np.pi * (nodes[..., 1] - y1) / L)) * np.exp(2j * theta0)
    defects = find_defects(NematicField(grid, np.stack([z.real, z.imag], axis=-1)))
    assert len(defects) == 4
    expected = {(x1, y1): (0.5, 2 * theta0), (x1 + L / 2, y1 + L / 2): (0.5, 2 * theta0 + np.pi),
                (x1 + L / 2, y1): (-0.5, (np.pi / 2 + theta0) / 1.5),
                (x1, y1 + L / 2): (-0.5, theta0 / 1.5)}
    for (x, y), (k, psi) in expected.items():
        hit = np.flatnonzero(np.hypot(defects.position[:, 0] - x, defects.position[:, 1] - y) < 1e-9)
        assert hit.size == 1, (x, y)
        assert defects.charge[hit[0]] == k
        assert abs(angle_difference(defects.orientation[hit[0]], psi, period_of(k))) < 1e-9


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), strain=st.sampled_from([0.0, 0.3, -0.7]),
       nx=st.integers(4, 30), ny=st.integers(4, 30))
def test_charges_on_the_torus_sum_to_zero(seed, strain, nx, ny):
    box = Box.periodic_box(0.5 * nx, 0.5 * ny, strain)
    grid = Grid.for_box(box, 0.5)
    q = np.random.default_rng(seed).normal(size=(grid.ny, grid.nx, 2))
    defects = find_defects(NematicField(grid, q))
    # a random field may have no defect at all (seed 653 on 4 x 4 nodes): such an example
    # checks nothing and is discarded (hypothesis fails the test if most of them are)
    assume(len(defects) > 0)
    assert defects.total_charge == 0.0
    assert set(defects.charge) <= {0.5, -0.5, 1.0}


def test_a_free_grid_skips_plaquettes_without_a_value():
    grid = Grid((0.0, 0.0), 1.0, 1.0, 0.0, 12, 12, Box.free())
    field = single_defect_field(grid, 0.5, 0.0, np.array([5.5, 5.5]))
    q = field.q.copy()
    q[5, 5] = np.nan  # a corner of the core's plaquette
    assert len(find_defects(NematicField(grid, q))) == 0


# ---------------------------------------------------------------------- rotations
def rotated(tissue, angle, centre=(0.0, 0.0)):
    out = tissue.copy()
    c, s = np.cos(angle), np.sin(angle)
    out.positions = np.ascontiguousarray((tissue.positions - centre) @ np.array([[c, s], [-s, c]]))
    return out


@pytest.fixture(scope="module")
def noisy_patch():
    patch = honeycomb_patch(14, 14, shift=(2.0, -1.0))
    vf.perturb(patch, 0.12, seed=4)
    return patch


@pytest.mark.parametrize("quarter_turns", [1, 2, 3])
def test_rotating_a_free_tissue_rotates_positions_and_orientations_only(noisy_patch, quarter_turns):
    angle = quarter_turns * np.pi / 2
    before = find_defects(nematic_field(noisy_patch, spacing=0.3))
    after = find_defects(nematic_field(rotated(noisy_patch, angle), spacing=0.3))
    assert len(before) > 4 and len(after) == len(before)
    c, s = np.cos(angle), np.sin(angle)
    moved = before.position @ np.array([[c, s], [-s, c]])
    for k, p, o in zip(before.charge, moved, before.orientation):
        hit = np.flatnonzero(np.hypot(*(after.position - p).T) < 1e-8)
        assert hit.size == 1
        assert after.charge[hit[0]] == k
        assert abs(angle_difference(after.orientation[hit[0]], o + angle, period_of(k))) < 1e-8


def test_rotating_by_any_angle_moves_the_isolated_defects_with_it(noisy_patch):
    """For an angle the grid does not share, the field is sampled at other points: the
    defects that are far from any other (and from the tissue's edge) reappear within a
    grid spacing, with the same charge and the orientation turned by the angle."""
    angle = 0.7
    spacing = 0.15
    before = find_defects(nematic_field(noisy_patch, spacing=spacing))
    after = find_defects(nematic_field(rotated(noisy_patch, angle), spacing=spacing))
    centres = vf.compute_geometry(noisy_patch).centre
    c, s = np.cos(angle), np.sin(angle)
    checked = 0
    for i, (k, p, o) in enumerate(zip(before.charge, before.position, before.orientation)):
        others = np.delete(before.position, i, axis=0)
        inside = np.all((p > centres.min(axis=0) + 3) & (p < centres.max(axis=0) - 3))
        if not inside or np.min(np.hypot(*(others - p).T)) < 1.5:
            continue
        q = p @ np.array([[c, s], [-s, c]])
        hit = np.flatnonzero(np.hypot(*(after.position - q).T) < 1.5 * spacing)
        assert hit.size == 1
        assert after.charge[hit[0]] == k
        assert abs(angle_difference(after.orientation[hit[0]], o + angle, period_of(k))) < 0.15
        checked += 1
    assert checked >= 3


# ---------------------------------------------------------------------- the field itself
def reference_field(points, values, nodes, sigma, cutoff, box):
    """Gaussian kernel average at ``nodes`` over every periodic image within the cut-off,
    by brute force (plain NumPy)."""
    images = [(0.0, 0.0)]
    if box.periodic:
        images = [(i * box.Lx + j * box.strain * box.Ly, j * box.Ly)
                  for i in range(-3, 4) for j in range(-3, 4)]
    flat = nodes.reshape(-1, 2)
    num = np.zeros((flat.shape[0], values.shape[1]))
    den = np.zeros(flat.shape[0])
    for shift in images:
        d = flat[:, None, :] - (points + shift)[None, :, :]
        r2 = np.sum(d * d, axis=-1)
        w = np.where(r2 < cutoff ** 2, np.exp(-r2 / (2 * sigma ** 2)), 0.0)
        num += w @ values
        den += w.sum(axis=1)
    with np.errstate(invalid="ignore"):
        out = num / den[:, None]
    return out.reshape(nodes.shape[:-1] + (values.shape[1],))


@pytest.mark.parametrize("strain", [0.0, 0.37])
def test_field_matches_the_numpy_reference_in_a_periodic_box(strain):
    rng = np.random.default_rng(7)
    box = Box.periodic_box(7.0, 6.0, strain)
    points = rng.uniform(0, 1, (60, 2)) * [7.0, 6.0]
    values = rng.normal(size=(60, 2))
    grid = Grid.for_box(box, 0.45)
    got = kernel_average(*kernel_sums(points, values, grid, 0.75, 2.25))
    want = reference_field(points, values, grid.nodes(), 0.75, 2.25, box)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)


def test_field_matches_the_numpy_reference_on_a_free_grid():
    rng = np.random.default_rng(8)
    points = rng.uniform(-3, 5, (40, 2))
    points[:5] += 30.0  # a far group: nodes between the groups have no value
    values = rng.normal(size=(40, 3))
    grid = Grid.covering(points, 0.5)
    got = kernel_average(*kernel_sums(points, values, grid, 0.6, 1.8))
    want = reference_field(points, values, grid.nodes(), 0.6, 1.8, Box.free())
    assert np.isnan(got).any()
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)


def test_top_hat_counts_points_within_the_cut_off():
    grid = Grid((-2.0, -2.0), 0.5, 0.5, 0.0, 9, 9, Box.free())
    _, weights = kernel_sums(np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]), np.ones((3, 1)),
                             grid, 1.0, 1.2, tophat=True)
    r_first = np.hypot(*grid.nodes().transpose(2, 0, 1))
    r_last = np.hypot(*(grid.nodes() - [1.0, 0.0]).transpose(2, 0, 1))
    np.testing.assert_array_equal(weights, 2.0 * (r_first < 1.2) + (r_last < 1.2))


def test_nematic_field_of_a_tissue_uses_its_cells():
    tissue = vf.voronoi(60, seed=2)
    geom = vf.compute_geometry(tissue)
    length = cell_length(geom)
    assert abs(length - 1.0) < 1e-9  # the box has area n_cells
    field = nematic_field(tissue)
    assert field.grid.periodic and abs(field.grid.dx - 0.5) < 0.05
    want = reference_field(geom.centre, geom.q_edge, field.grid.nodes(), 0.75, 2.25, tissue.box)
    np.testing.assert_allclose(field.q, want, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(field.elongation, 2 * np.hypot(want[..., 0], want[..., 1]))


def test_grid_of_a_sheared_box_tiles_it():
    box = Box.periodic_box(8.0, 6.0, 0.25)
    grid = Grid.for_box(box, 0.5)
    assert (grid.nx, grid.ny) == (16, 12) and grid.shear == 0.25
    nodes = grid.nodes()
    # the row above the last is the first row's Lees-Edwards image
    above = nodes[-1] + [grid.shear * grid.dy, grid.dy]
    np.testing.assert_allclose(above, nodes[0] + [box.strain * box.Ly, box.Ly])


@pytest.mark.parametrize("kwargs, message", [
    (dict(spacing=1e-6), "use a larger spacing"),
    (dict(spacing=5.0), "at least 4 x 4"),
    (dict(sigma=-1.0), "sigma = -1.0"),
    (dict(sigma=500.0), "use a smaller sigma"),
    (dict(cutoff=float("nan")), "cutoff = nan"),
])
def test_bad_parameters_are_refused_with_the_fix(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        nematic_field(vf.voronoi(30, seed=1), **kwargs)


def reference_defects(q, periodic, dx, dy, shear):
    """Winding number and orientation of every plaquette, vectorised plain NumPy:
    (2k, psi) arrays over the plaquettes' lower-left nodes (ny', nx')."""
    theta = 0.5 * np.arctan2(q[..., 1], q[..., 0])
    a, b = theta, np.roll(theta, -1, axis=1)
    c, d = np.roll(b, -1, axis=0), np.roll(theta, -1, axis=0)
    step = lambda u, v: (v - u + np.pi / 2) % np.pi - np.pi / 2  # noqa: E731  in [-pi/2, pi/2)
    total = step(a, b) + step(b, c) + step(c, d) + step(d, a)
    twice = np.rint(total / np.pi).astype(int)
    qa, qb = q, np.roll(q, -1, axis=1)
    qc, qd = np.roll(qb, -1, axis=0), np.roll(q, -1, axis=0)
    d_x = 0.5 * (qb - qa + qc - qd) / dx
    d_y = 0.5 * (qd - qa + qc - qb) / dy - shear * d_x
    sign = np.sign(twice)
    k = 0.5 * sign
    with np.errstate(invalid="ignore", divide="ignore"):
        psi = k / (1 - k) * np.arctan2(sign * d_x[..., 1] - d_y[..., 0],
                                       d_x[..., 0] + sign * d_y[..., 1])
    if not periodic:
        twice, psi = twice[:-1, :-1], psi[:-1, :-1]
    return twice, psi


@pytest.mark.parametrize("periodic, strain", [(True, 0.0), (True, 0.45), (False, 0.0)])
def test_defect_kernel_matches_the_numpy_reference(periodic, strain):
    rng = np.random.default_rng(11)
    if periodic:
        grid = Grid.for_box(Box.periodic_box(9.0, 7.0, strain), 0.5)
    else:
        grid = Grid((1.0, 2.0), 0.3, 0.3, 0.0, 25, 19, Box.free())
    q = rng.normal(size=(grid.ny, grid.nx, 2))
    got = find_defects(NematicField(grid, q))
    twice, psi = reference_defects(q, periodic, grid.dx, grid.dy, grid.shear)
    j, i = np.nonzero(twice)
    assert got.plaquette.tolist() == (j * grid.nx + i).tolist()
    np.testing.assert_array_equal(2 * got.charge, twice[j, i])
    half = np.abs(twice[j, i]) == 1
    np.testing.assert_allclose(got.orientation[half], psi[j, i][half], rtol=1e-12, atol=1e-12)
