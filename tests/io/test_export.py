"""Export to ParaView formats (vertexflow.export): round trips through meshio of the VTU +
PVD and XDMF outputs, frame selection, and the refused inputs."""

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

import reference as ref
import vertexflow as vf
from conftest import quiet_run
from vertexflow.config import RunConfig
from vertexflow.errors import ParameterError, TrajectoryError
from vertexflow.io.export import export_trajectory, read_xdmf
from vertexflow.io.meshes import CELL_FIELDS, frame_mesh, triangulate
from vertexflow.mesh import as_tensors, compute_geometry, elongation

TOL = 1e-12


def assert_same_cell(points, tissue, c):
    """``points`` is cell ``c`` unwrapped whole: the reference polygon (first vertex in the
    box) moved by one periodic image shift, around a vertex mean inside the box."""
    want = ref.cell_polygon(tissue, c)
    shift = points - want
    np.testing.assert_allclose(shift - shift[0], 0.0, rtol=0, atol=TOL)
    np.testing.assert_allclose(ref.displacement(tissue.box, np.zeros(2), shift[0]), 0.0,
                               rtol=0, atol=TOL)
    if tissue.box.periodic:
        mean = points.mean(axis=0)
        assert -TOL <= mean[1] < tissue.box.Ly + TOL


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 4-frame voronoi run (cells of 4 to 8 sides, some crossing the periodic boundary)."""
    path = tmp_path_factory.mktemp("exportrun") / "run.h5"
    quiet_run(RunConfig(init="voronoi", cells=100, steps=300, seed=1, record_every=100,
                        frame_every=100), path)
    return path


def expected(traj, i):
    """What vertexflow computes for frame i: (tissue, {field: per-cell array})."""
    tissue = traj.frame(i)
    geom = compute_geometry(tissue, traj.model.shape_tensor)

    def nine(t):
        out = np.zeros((t.shape[0], 3, 3))
        out[:, :2, :2] = t
        return out.reshape(-1, 9)

    return tissue, {
        "cell_id": np.arange(tissue.n_cells),
        "sides": np.array([len(tissue.cell_vertices(c)) for c in range(tissue.n_cells)]),
        "area": geom.area, "perimeter": geom.perimeter, "q": elongation(geom.q_active),
        "Q": nine(as_tensors(geom.q_active)), "stress": nine(traj.model.cell_stress(tissue)),
    }


def check_cell_data(cell_data, owner, want):
    """Every exported per-cell array equals vertexflow's value of the cell it belongs to."""
    assert set(cell_data) == set(CELL_FIELDS)
    for name in CELL_FIELDS:
        got = np.concatenate(cell_data[name])
        np.testing.assert_allclose(got, want[name][owner], rtol=0, atol=TOL, err_msg=name)
    assert np.concatenate(cell_data["cell_id"]).dtype.kind == "i"


def cross2(u, v):
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def polygon_area(p):
    x, y = p[:, 0], p[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


# --------------------------------------------------------------------------- vtk
def test_vtk_round_trip(run, tmp_path):
    written = export_trajectory(run, tmp_path / "run", format="vtk")
    assert written == [tmp_path / f"run_{i:05d}.vtu" for i in range(4)] + [tmp_path / "run.pvd"]
    with vf.open_trajectory(run) as traj:
        for i in range(traj.n_frames):
            tissue, want = expected(traj, i)
            mesh = meshio.read(written[i])
            sizes = [block.data.shape[1] for block in mesh.cells]
            assert {block.type for block in mesh.cells} == {"polygon"}
            assert sizes == sorted(set(sizes)) and len(sizes) > 1  # one block per side count
            assert sum(len(block) for block in mesh.cells) == tissue.n_cells
            ids = np.concatenate(mesh.cell_data["cell_id"])
            assert sorted(ids) == list(range(tissue.n_cells))
            check_cell_data(mesh.cell_data, ids, want)
            assert mesh.points.shape == (int(want["sides"].sum()), 3)
            assert np.all(mesh.points[:, 2] == 0)
            conn = [row for block in mesh.cells for row in block.data]
            for c, rows in zip(ids, conn):
                assert_same_cell(mesh.points[rows, :2], tissue, c)
                assert np.array_equal(mesh.point_data["vertex_id"][rows], tissue.cell_vertices(c))
                assert polygon_area(mesh.points[rows, :2]) == pytest.approx(want["area"][c],
                                                                            abs=1e-12)
            assert mesh.field_data["TimeValue"].tolist() == [traj.frame_times[i]]
            assert mesh.field_data["step"].tolist() == [traj.frame_steps[i]]


def test_pvd_lists_the_files_and_times(run, tmp_path):
    written = export_trajectory(run, tmp_path / "run.pvd", stride=2)  # .pvd suffix dropped
    pvd = tmp_path / "run.pvd"
    assert written[-1] == pvd
    root = ET.parse(pvd).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    sets = root.find("Collection").findall("DataSet")
    with vf.open_trajectory(run) as traj:
        assert [float(d.get("timestep")) for d in sets] == traj.frame_times[[0, 2]].tolist()
    assert [d.get("file") for d in sets] == ["run_00000.vtu", "run_00002.vtu"]
    for d in sets:
        assert (pvd.parent / d.get("file")).is_file()


def test_boundary_cells_stay_whole(run, tmp_path):
    """Cells crossing the periodic boundary are exported unwrapped: no edge longer than a
    real edge (slivers would span the box)."""
    with vf.open_trajectory(run) as traj:
        tissue = traj.frame(-1)
        mesh = frame_mesh(tissue, traj.model)
    box = tissue.box
    outside = [c for c in range(tissue.n_cells)
               if np.any((mesh.polygon(c) < 0) | (mesh.polygon(c) >= [box.Lx, box.Ly]))]
    assert outside, "the test run should have cells crossing the box edge"
    longest = compute_geometry(tissue).edge_len.max()
    for c in range(tissue.n_cells):
        p = mesh.polygon(c)
        assert np.hypot(*(np.roll(p, -1, axis=0) - p).T).max() <= longest + 1e-12


def test_unwrapping_in_a_sheared_box():
    tissue = vf.voronoi(64, seed=4)
    strain = 0.35
    tissue.positions[:, 0] += strain * tissue.positions[:, 1]
    tissue.box = tissue.box.with_strain(strain)
    tissue.validate()
    polys = vf.mesh.cell_polygons(tissue)
    for c in range(tissue.n_cells):
        assert_same_cell(polys.polygon(c), tissue, c)
        assert np.array_equal(polys.vertex_id[polys.offsets[c]:polys.offsets[c + 1]],
                              tissue.cell_vertices(c))


# --------------------------------------------------------------------------- xdmf
def test_xdmf_round_trip(run, tmp_path, monkeypatch):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # meshio 5.3.5 would put the .h5 in the working directory
    written = export_trajectory(run, out_dir / "series", format="xdmf")
    assert written == [out_dir / "series.xdmf", out_dir / "series.h5"]
    assert all(p.is_file() for p in written) and not any(elsewhere.iterdir())

    steps = read_xdmf(written[0])
    with vf.open_trajectory(run) as traj:
        assert [t for t, _ in steps] == traj.frame_times.tolist()
        for i, (_, mesh) in enumerate(steps):
            tissue, want = expected(traj, i)
            assert [block.type for block in mesh.cells] == ["triangle"]
            tris = mesh.cells[0].data
            owner = np.concatenate(mesh.cell_data["cell_id"])
            assert np.array_equal(np.bincount(owner, minlength=tissue.n_cells), want["sides"] - 2)
            assert np.all(np.diff(owner) >= 0)  # cell after cell
            check_cell_data(mesh.cell_data, owner, want)
            assert np.all(mesh.points[:, 2] == 0)
            offsets = np.concatenate([[0], np.cumsum(want["sides"])])
            a, b, c3 = (mesh.points[tris[:, k], :2] for k in range(3))
            tri_area = 0.5 * cross2(b - a, c3 - a)
            assert np.all(tri_area > 0)
            np.testing.assert_allclose(np.bincount(owner, tri_area), want["area"], rtol=0,
                                       atol=1e-12)
            for c in range(tissue.n_cells):
                own = np.arange(offsets[c], offsets[c + 1])
                assert set(tris[owner == c].ravel()) == set(own)  # the cell's own points only
                assert_same_cell(mesh.points[own, :2], tissue, c)
                assert np.array_equal(mesh.point_data["vertex_id"][own], tissue.cell_vertices(c))


def test_xdmf_plain_meshio_reader_sees_times_and_data(run, tmp_path):
    path, _ = export_trajectory(run, tmp_path / "s.xdmf", format="xdmf", frames=[1, 3])
    with meshio.xdmf.TimeSeriesReader(path) as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == 2
        t, _, cell_data = reader.read_data(1)
    with vf.open_trajectory(run) as traj:
        assert t == traj.frame_times[3]
    assert set(cell_data) == set(CELL_FIELDS)


def test_triangulation_of_non_convex_cells():
    """Ear clipping tiles non-convex polygons (a fan from the first vertex would not)."""
    arrow = np.array([[0, 0], [2, 1], [0, 2], [0.5, 1]], float)   # reflex vertex last
    notch = np.array([[0.5, 1], [0, 0], [2, 0], [2, 2], [0, 2]], float)  # reflex first
    comb = np.array([[0, 0], [3, 0], [3, 2], [2.5, 2], [2.4, 0.5], [1.6, 0.5], [1.5, 2],
                     [0, 2]], float)
    hexagon = np.array([[np.cos(a), np.sin(a)] for a in np.arange(6) * np.pi / 3])
    polys = [arrow, notch, comb, hexagon, notch + 5]
    points = np.concatenate(polys)
    offsets = np.concatenate([[0], np.cumsum([len(p) for p in polys])])
    tris, owner = triangulate(points, offsets)
    assert np.array_equal(np.bincount(owner), [len(p) - 2 for p in polys])
    a, b, c = (points[tris[:, k]] for k in range(3))
    area = 0.5 * cross2(b - a, c - a)
    assert np.all(area > 0)
    np.testing.assert_allclose(np.bincount(owner, area), [polygon_area(p) for p in polys])
    for k, p in enumerate(polys):
        assert set(tris[owner == k].ravel()) == set(range(offsets[k], offsets[k + 1]))


# --------------------------------------------------------------------------- selection
@pytest.mark.parametrize("frames, stride, chosen", [
    (None, 2, [0, 2]),
    (None, 3, [0, 3]),
    ([-1, 1], 1, [1, 3]),
    ([0, 1, 2, 3], 3, [0, 3]),
    (2, 1, [2]),
])
def test_stride_and_frames(run, tmp_path, frames, stride, chosen):
    written = export_trajectory(run, tmp_path / "r", stride=stride, frames=frames)
    assert written == [tmp_path / f"r_{i:05d}.vtu" for i in chosen] + [tmp_path / "r.pvd"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)
    with vf.open_trajectory(run) as traj:
        times = traj.frame_times[chosen].tolist()
        assert [meshio.read(p).field_data["TimeValue"][0] for p in written[:-1]] == times
        xdmf, _ = export_trajectory(traj, tmp_path / "x", format="xdmf", stride=stride,
                                    frames=frames)
        assert traj.n_frames == 4  # an open trajectory is left open
    assert [t for t, _ in read_xdmf(xdmf)] == times


def test_progress_bar(run, tmp_path, capsys):
    export_trajectory(run, tmp_path / "p", frames=[0], progress=True)
    assert "export vtk" in capsys.readouterr().err


# --------------------------------------------------------------------------- errors
@pytest.mark.parametrize("kwargs, message", [
    ({"format": "vtu"}, r"format = 'vtu'; valid formats are 'vtk' .* 'xdmf'"),
    ({"stride": 0}, r"stride = 0; expected an integer >= 1"),
    ({"stride": 1.5}, r"stride = 1.5; expected an integer >= 1"),
    ({"stride": True}, r"stride = True; expected an integer >= 1"),
    ({"frames": [4]}, r"frame 4 out of range: .* has 4 frames; valid indices are 0..3"),
    ({"frames": [-5]}, r"frame -5 out of range"),
    ({"frames": [0, -4]}, r"lists frame\(s\) \[0\] twice"),
    ({"frames": ["last"]}, r"frames contains 'last'; frame indices are integers"),
    ({"frames": []}, r"frames = \[\]; give at least one frame"),
])
def test_bad_arguments(run, tmp_path, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        export_trajectory(run, tmp_path / "bad", **kwargs)
    assert not any(tmp_path.iterdir())


def test_missing_or_unusable_output_folder(run, tmp_path):
    missing = tmp_path / "nope" / "run"
    with pytest.raises(ParameterError, match=r"the folder '.*nope' .* does not exist; create it"):
        export_trajectory(run, missing)
    with pytest.raises(ParameterError, match=r"is a folder; give a path prefix inside it"):
        export_trajectory(run, tmp_path, format="xdmf")
    assert not missing.parent.exists()


def test_never_overwrites_a_trajectory(run, tmp_path):
    with pytest.raises(ParameterError, match=r"would overwrite '.*run.h5', a trajectory"):
        export_trajectory(run, run.with_suffix(""), format="xdmf")
    other = tmp_path / "other.h5"
    quiet_run(RunConfig(cells=16, steps=1, seed=1, record_every=1, frame_every=1, prepare=False),
              other)
    with pytest.raises(ParameterError, match=r"would overwrite '.*other.h5', a trajectory"):
        export_trajectory(run, tmp_path / "other.xdmf", format="xdmf")
    with vf.open_trajectory(other) as traj:
        assert traj.n_frames == 2
    (tmp_path / "junk.h5").write_text("not HDF5")  # cannot be checked: left alone too
    with pytest.raises(ParameterError, match=r"a trajectory \(or a file that cannot be checked\)"):
        export_trajectory(run, tmp_path / "junk", format="xdmf")
    assert (tmp_path / "junk.h5").read_text() == "not HDF5"
    export_trajectory(run, tmp_path / "again", format="xdmf", frames=[0])
    export_trajectory(run, tmp_path / "again", format="xdmf", frames=[1])  # a re-export replaces
    assert [t for t, _ in read_xdmf(tmp_path / "again.xdmf")] == [1.0]


def test_missing_trajectory(tmp_path):
    with pytest.raises(TrajectoryError, match="no trajectory file"):
        export_trajectory(tmp_path / "absent.h5", tmp_path / "out")
