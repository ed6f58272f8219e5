"""Defect-centred averages (supplement Sec. V, main text Fig. 3): hand-made cases with a
known answer for the stress, flow and orientation maps, the normalisation and time window
of the T1 rate chi, cell velocities, and analyze_defects on a simulated trajectory."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.analysis.defects import (CHARGES, DefectMaps, analyze_defects, cell_velocities,
                                         defect_frame)
from vertexflow.analysis.nematic import Defects
from vertexflow.errors import ParameterError
from vertexflow.mesh import Box
from vertexflow.physics import T1Records

SIGMA, CUTOFF = 0.75, 2.25


def defects(charges, positions, orientations):
    n = len(charges)
    return Defects(np.asarray(charges, float), np.asarray(positions, float).reshape(n, 2),
                   np.asarray(orientations, float), np.zeros(n, dtype=np.int64))


def gaussian(r):
    return np.where(r < CUTOFF, np.exp(-r ** 2 / (2 * SIGMA ** 2)), 0.0)


def node_distance(ds, point):
    x, y = np.meshgrid(ds["x"].values, ds["y"].values)
    return np.hypot(x - point[0], y - point[1])


# ---------------------------------------------------------------------- hand-made maps
def test_one_cell_seen_from_a_turned_defect():
    """A +1/2 defect at (3, 4) pointing along +y sees a cell at (3, 5) at (1, 0) of its
    own frame; the cell's velocity (0, 1) becomes (1, 0) and its Q = (0.1, 0) turns by
    -2 psi into (-0.1, 0).  With one cell the average is its value within the cut-off."""
    maps = DefectMaps(window=8.0, sigma=SIGMA, cutoff=CUTOFF, points=33)
    maps.add(defects([0.5], [(3.0, 4.0)], [np.pi / 2]), Box.free(), [(3.0, 5.0)],
             [(0.1, 0.0)], sigma_iso=[2.0], velocities=[(0.0, 1.0)])
    ds = maps.dataset()
    plus = ds.sel(charge=0.5)
    inside = node_distance(ds, (1.0, 0.0)) < CUTOFF
    for name, value in (("sigma_iso", 2.0), ("vx", 1.0), ("vy", 0.0), ("Qxx", -0.1),
                        ("Qxy", 0.0)):
        np.testing.assert_allclose(plus[name].values[inside], value, atol=1e-12)
        assert np.isnan(plus[name].values[~inside]).all()
    assert np.isnan(ds.sel(charge=-0.5)["sigma_iso"].values).all()
    assert ds["n_defects"].values.tolist() == [1, 0]


def test_two_cells_are_weighted_by_the_gaussian():
    maps = DefectMaps(window=6.0, sigma=SIGMA, cutoff=CUTOFF, points=25)
    # a -1/2 defect pointing along -x: cells at (-1, 0) and (+1, 0) of the lab appear at
    # (+1, 0) and (-1, 0) of its frame
    maps.add(defects([-0.5], [(0.0, 0.0)], [np.pi]), Box.free(), [(-1.0, 0.0), (1.0, 0.0)],
             np.zeros((2, 2)), sigma_iso=[2.0, -2.0])
    ds = maps.dataset().sel(charge=-0.5)
    w_a = gaussian(node_distance(ds, (1.0, 0.0)))   # the first cell, in the defect frame
    w_b = gaussian(node_distance(ds, (-1.0, 0.0)))
    with np.errstate(invalid="ignore"):
        want = (2.0 * w_a - 2.0 * w_b) / (w_a + w_b)
    np.testing.assert_allclose(ds["sigma_iso"].values, want, atol=1e-12)
    assert abs(ds["sigma_iso"].values[12, 12]) < 1e-12  # the core, midway
    assert np.isnan(ds["vx"].values).all()  # no velocities given


def test_averages_over_defects_and_periodic_images():
    """Two +1/2 defects, each with one cell at (1, 0) of its own frame, one across the
    periodic boundary: the map at that point is the mean of the two cells."""
    box = Box.periodic_box(10.0, 10.0)
    d = defects([0.5, 0.5], [(0.5, 5.0), (5.0, 9.8)], [np.pi, np.pi / 2])
    cells = [(9.5, 5.0), (5.0, 0.8)]  # (-1, 0) and (0, +1) of the lab from each defect
    np.testing.assert_allclose(defect_frame(d, box, cells)[[0, 1], [0, 1]], [(1, 0), (1, 0)],
                               atol=1e-12)
    maps = DefectMaps(window=4.0, sigma=SIGMA, cutoff=CUTOFF, points=21)
    maps.add(d, box, cells, np.zeros((2, 2)), sigma_iso=[1.0, 3.0])
    ds = maps.dataset().sel(charge=0.5)
    near = node_distance(ds, (1.0, 0.0)) < 0.1
    np.testing.assert_allclose(ds["sigma_iso"].values[near], 2.0, atol=1e-9)
    assert int(maps.dataset()["n_defects"].values[0]) == 2


# ---------------------------------------------------------------------- the T1 rate
def test_chi_is_t1s_per_area_and_time():
    """One T1 at the core of one of two +1/2 defects in a window tau = 50: chi = 1 /
    (pi r_c^2 * 2 tau) within r_c of the core, 0 beyond."""
    maps = DefectMaps(window=8.0, sigma=SIGMA, cutoff=CUTOFF, points=41)
    d = defects([0.5, 0.5], [(2.0, 2.0), (20.0, 20.0)], [0.3, 1.0])
    maps.add(d, Box.free(), np.zeros((0, 2)), np.zeros((0, 2)), t1_xy=[(2.0, 2.0)], t1_span=50.0)
    ds = maps.dataset()
    chi = ds.sel(charge=0.5)["chi"].values
    inside = node_distance(ds, (0.0, 0.0)) < CUTOFF
    np.testing.assert_allclose(chi[inside], 1.0 / (np.pi * CUTOFF ** 2 * 2 * 50.0), rtol=1e-12)
    assert np.all(chi[~inside] == 0)
    assert ds["t1_time"].values.tolist() == [100.0, 0.0]
    assert np.isnan(ds.sel(charge=-0.5)["chi"].values).all()


def test_chi_of_uniform_t1s_is_their_density_rate():
    """T1s on a square lattice of density rho over a window tau, seen from defects of
    random orientation: chi = rho / tau (to the counting error of a lattice in a disc)."""
    rng = np.random.default_rng(3)
    a = 0.1
    g = np.arange(-12.0, 12.0 + a / 2, a)
    t1 = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    maps = DefectMaps(window=6.0, sigma=SIGMA, cutoff=CUTOFF, points=13)
    maps.add(defects([0.5] * 5 + [-0.5] * 5, rng.uniform(-1, 1, (10, 2)), rng.uniform(-3, 3, 10)),
             Box.free(), np.zeros((0, 2)), np.zeros((0, 2)), t1_xy=t1, t1_span=200.0)
    chi = maps.dataset()["chi"].values
    np.testing.assert_allclose(chi, 1.0 / (a * a) / 200.0, rtol=0.01)


def test_maps_refuse_an_even_size_and_a_tiny_window():
    with pytest.raises(ParameterError, match="odd"):
        DefectMaps(10.0, SIGMA, CUTOFF, points=40)
    with pytest.raises(ParameterError, match="window = 0.001 is too small"):
        DefectMaps(1e-3, SIGMA, CUTOFF)


# ---------------------------------------------------------------------- trajectories
class HandTrajectory:
    """A trajectory made by hand: the given tissues at the given times, a T1 log."""

    def __init__(self, tissues, times, t1=None, model=None, ids=None, protocol=None):
        self.tissues, self.frame_times = tissues, np.asarray(times, float)
        self.frame_steps = np.round(self.frame_times / 0.01).astype(np.int64)
        self.t1_log = t1 if t1 is not None else T1Records.empty()
        self.model = model or vf.VertexModel(beta=0.4)
        self.ids = ids
        self.protocol = protocol or {}

    def cell_ids(self, index):
        return np.arange(self.tissues[index].n_cells) if self.ids is None else self.ids[index]

    @property
    def n_frames(self):
        return len(self.tissues)

    def frame(self, index):
        return self.tissues[index].copy()

    def model_at(self, step):
        return self.model


def translated(tissue, shift):
    out = tissue.copy()
    out.positions = out.positions + shift
    out.box.wrap(out.positions)
    return out


def test_cell_velocities_of_a_uniformly_moving_tissue():
    tissue = vf.voronoi(40, seed=5)
    v = np.array([0.3, -0.2])
    times = [0.0, 1.0, 3.0, 6.0]
    traj = HandTrajectory([translated(tissue, v * t) for t in times], times)  # crosses the box
    for frame in range(4):
        np.testing.assert_allclose(cell_velocities(traj, frame), np.tile(v, (40, 1)), atol=1e-9)
    np.testing.assert_allclose(cell_velocities(traj, -1), cell_velocities(traj, 3))
    assert np.isnan(cell_velocities(HandTrajectory([tissue], [0.0]), 0)).all()
    with pytest.raises(ParameterError, match="out of range"):
        cell_velocities(traj, 4)


def test_cell_velocities_follow_track_ids_not_indices():
    """A segmented movie: the cells of each frame in another order; in the last frame the
    cell of track 4 has a new track id (it left and another came in)."""
    tissue = vf.voronoi(20, seed=7)
    v = np.array([0.1, 0.05])
    rng = np.random.default_rng(1)
    frames, ids = [], []
    for t in (0.0, 1.0, 2.0):
        moved = translated(tissue, v * t)
        order = rng.permutation(20)
        polygons = vf.mesh.cell_polygons(moved)
        frames.append(vf.from_arrays(moved.positions, [list(polygons.vertex_id[
            polygons.offsets[c]:polygons.offsets[c + 1]]) for c in order],
            box_size=(moved.box.Lx, moved.box.Ly)))
        ids.append(np.where(order == 4, 99, order) if t == 2 else order)
    traj = HandTrajectory(frames, [0.0, 1.0, 2.0], ids=ids)
    middle = cell_velocities(traj, 1)
    gone = ids[1] == 4
    np.testing.assert_allclose(middle[~gone], np.tile(v, (19, 1)), atol=1e-9)
    assert np.isnan(middle[gone]).all()
    last = cell_velocities(traj, 2)
    np.testing.assert_allclose(last[ids[2] != 99], np.tile(v, (19, 1)), atol=1e-9)
    assert np.isnan(last[ids[2] == 99]).all()


def test_cell_velocities_central_difference():
    tissue = vf.voronoi(30, seed=6)
    # x(t) = t^2 / 10 along x: the central difference is exact for a parabola
    times = [1.0, 2.0, 3.0]
    traj = HandTrajectory([translated(tissue, [t * t / 10, 0.0]) for t in times], times)
    np.testing.assert_allclose(cell_velocities(traj, 1)[:, 0], 0.4, atol=1e-9)
    np.testing.assert_allclose(cell_velocities(traj, 0)[:, 0], 0.3, atol=1e-9)  # forward


def test_analyze_defects_counts_t1s_in_the_window_before_each_frame():
    tissue = vf.voronoi(100, seed=1)
    vf.perturb(tissue, 0.1, seed=2)
    frames = [tissue, tissue, tissue]
    times = [0.0, 100.0, 300.0]
    first = analyze_defects(HandTrajectory(frames, times), maps=False)
    d = first["defect_frame"].values == 1
    core = np.array([first["defect_x"].values[d][0], first["defect_y"].values[d][0]])
    # T1s at that defect's core: t = 50 (in frame 1's window (0, 100]), t = 150 (in frame
    # 2's window (100, 300]); the second at t = 150 repeats the same four cells: not counted
    t1 = T1Records(np.array([5000, 15000, 15000]), np.array([50.0, 150.0, 150.0]),
                   np.array([[0, 1, 2, 3], [4, 5, 6, 7], [7, 6, 5, 4]]), np.tile(core, (3, 1)))
    ds = analyze_defects(HandTrajectory(frames, times, t1), tau=200.0)
    per_frame = np.bincount(first["defect_frame"].values, minlength=3)
    charges = first["defect_charge"].values
    for index, charge in enumerate(CHARGES):
        n = [np.count_nonzero((first["defect_frame"].values == f) & (charges == charge))
             for f in range(3)]
        assert int(ds["n_defects"].values[index]) == sum(n)
        # windows: frame 0 none (no elapsed time), frame 1 100, frame 2 200
        assert ds["t1_time"].values[index] == pytest.approx(100.0 * n[1] + 200.0 * n[2])
    assert per_frame[0] == per_frame[1] == per_frame[2]
    # every defect of that charge within r_c of `core` sees one T1 at the centre of its map
    # in frame 1 and one in frame 2
    k = first["defect_charge"].values[d][0]
    index = CHARGES.index(k)
    same = (charges == k)
    r = np.hypot(*(tissue.box.displacement(
        core, np.stack([first["defect_x"].values, first["defect_y"].values], 1)).T))
    seen = same & (r < ds.attrs["r_cutoff"])
    count = np.sum(seen & (first["defect_frame"].values > 0))
    c = ds.sizes["x"] // 2
    want = count / (np.pi * ds.attrs["r_cutoff"] ** 2 * ds["t1_time"].values[index])
    assert ds["chi"].values[index, c, c] == pytest.approx(want, rel=1e-12)


def test_analyze_defects_on_a_simulated_run(t1_run, tmp_path):
    import xarray as xr

    from vertexflow.analysis.nematic import find_defects, nematic_field

    _, path = t1_run
    with vf.open_trajectory(path) as traj:
        ds = analyze_defects(traj, frames=[-2, -1])
        field_defects = find_defects(nematic_field(traj.frame(-1)))
        n = traj.n_frames
    assert ds["frame"].values.tolist() == [n - 2, n - 1]
    last = ds["defect_frame"].values == n - 1
    np.testing.assert_allclose(ds["defect_x"].values[last], field_defects.position[:, 0])
    np.testing.assert_array_equal(ds["defect_charge"].values[last], field_defects.charge)
    for index, charge in enumerate(CHARGES):
        assert ds["n_defects"].values[index] == np.count_nonzero(ds["defect_charge"] == charge)
    assert {"sigma_iso", "vx", "vy", "Qxx", "Qxy", "chi"} <= set(ds.data_vars)
    assert np.isfinite(ds["sigma_iso"].values[:, 20, 20]).all()
    # the stress fluctuation has zero area-weighted mean per frame, so it is small
    assert np.nanmax(np.abs(ds["sigma_iso"].values)) < 0.05
    ds.to_netcdf(tmp_path / "d.nc", engine="h5netcdf")
    back = xr.open_dataset(tmp_path / "d.nc", engine="h5netcdf")
    xr.testing.assert_identical(back.load(), ds)
    with pytest.raises(ParameterError, match="expected an open trajectory"):
        analyze_defects(str(path))
    with pytest.raises(ParameterError, match="out of range"):
        with vf.open_trajectory(path) as traj:
            analyze_defects(traj, frames=[n])


def test_cells_of_no_common_track_have_no_velocity_and_a_movie_needs_no_stress():
    """Two frames of a segmented movie with no track in common: velocities unknown; a
    segmented movie (protocol "labels", no model) gets no stress map."""
    a, b = vf.voronoi(40, seed=1), vf.voronoi(42, seed=2)
    traj = HandTrajectory([a, b], [0.0, 1.0], ids=[np.arange(40), 100 + np.arange(42)],
                          protocol={"kind": "labels"})
    assert np.isnan(cell_velocities(traj, 0)).all()
    ds = analyze_defects(traj)
    assert "sigma_iso" not in ds and "chi" in ds
    assert "sigma_iso" in analyze_defects(traj, stress=True, frames=[0])
    assert np.isnan(ds["vx"].values).all() and ds["n_defects_flow"].values.tolist() == [0, 0]
    assert ds["n_defects"].values.sum() == ds.sizes["defect"] - np.count_nonzero(
        np.abs(ds["defect_charge"].values) != 0.5)
