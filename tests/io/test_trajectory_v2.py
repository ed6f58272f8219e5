"""Trajectory schema version 2 (issue 12): frames of different sizes with per-frame
counts and cell track ids; version-1 files (fixed-size frames, no ids) still read, and
resume bit for bit, upgraded in place."""

import shutil

import h5py
import numpy as np
import pytest

import vertexflow as vf
from conftest import assert_same_trajectory, quiet_run
from vertexflow.cli import main
from vertexflow.errors import ParameterError, TrajectoryError
from vertexflow.io.trajectory import SCHEMA_VERSION, TrajectoryWriter, open_trajectory
from vertexflow.physics import T1Records
from vertexflow.runner import resume_run
from vertexflow.tissues.labels import from_labels, to_labels


def to_version_1(path) -> None:
    """Rewrite the trajectory ``path`` in the layout of schema version 1: fixed-size
    frame datasets (as version 1 created them), no counts, no cell ids."""
    with h5py.File(path, "r+") as f:
        frames = f["frames"]
        for name, extra in (("positions", {}),
                            ("halfedges", {"compression": "lzf", "shuffle": True})):
            data = frames[name][...]
            del frames[name]
            frames.create_dataset(name, data=data, maxshape=(None, *data.shape[1:]),
                                  chunks=(1, *data.shape[1:]), fletcher32=True, **extra)
        del frames["counts"], frames["cell_ids"]
        f.attrs["schema_version"] = 1


def test_version_1_files_read_as_before(tmp_path, t1_run):
    _, path = t1_run
    old = tmp_path / "v1.h5"
    shutil.copy(path, old)
    to_version_1(old)
    with open_trajectory(path) as new, open_trajectory(old) as v1:
        assert_same_trajectory(new, v1)
        v1.verify()
        for i in range(v1.n_frames):
            np.testing.assert_array_equal(v1.cell_ids(i), np.arange(v1.frame(i).n_cells))
            np.testing.assert_array_equal(new.cell_ids(i), v1.cell_ids(i))
    assert main(["info", str(old)]) == 0


def test_version_1_run_resumes_bitwise_and_is_upgraded(tmp_path, t1_run):
    config, full = t1_run
    path = tmp_path / "split.h5"
    quiet_run(config.replace(steps=1500), path)
    to_version_1(path)
    resume_run(path, steps=config.steps, progress=False)
    with open_trajectory(full) as a, open_trajectory(path) as b:
        assert_same_trajectory(a, b)
        for i in range(b.n_frames):
            np.testing.assert_array_equal(b.cell_ids(i), np.arange(config.cells))
    with h5py.File(path, "r") as f:
        assert int(f.attrs["schema_version"]) == SCHEMA_VERSION == 2
        assert f["frames/counts"].shape == (f["frames/step"].shape[0], 3)


def test_a_later_schema_version_is_refused(tmp_path, hex_run):
    _, path = hex_run
    copy = tmp_path / "future.h5"
    shutil.copy(path, copy)
    with h5py.File(copy, "r+") as f:
        f.attrs["schema_version"] = 3
    with pytest.raises(TrajectoryError, match="reads versions 1, 2"):
        open_trajectory(copy)


def segmented_tissues():
    """Free tissues of different sizes (segmented images of Voronoi tissues)."""
    return [from_labels(to_labels(vf.voronoi(n, noise=0.0, seed=n), 10), pixel_size=0.1)
            for n in (30, 80, 20)]


def test_frames_of_different_sizes_round_trip(tmp_path):
    tissues = segmented_tissues()
    sizes = [(t.n_verts, t.n_half_edges, t.n_cells) for t in tissues]
    assert len(set(sizes)) == 3 and sizes[1] > sizes[0] > sizes[2]
    ids = [np.arange(t.n_cells)[::-1] * 3 + 7 for t in tissues]
    path = tmp_path / "ragged.h5"
    with TrajectoryWriter.create(path, tissues[0], vf.VertexModel(), {"frame_every": 1}, 0, 1,
                                 observables=["step", "time"]) as writer:
        for k, (tissue, cell_ids) in enumerate(zip(tissues, ids)):
            writer.record({"step": k, "time": 0.5 * k}, T1Records.empty(), tissue,
                          cell_ids=cell_ids)
    with open_trajectory(path) as traj:
        traj.verify()
        assert traj.n_frames == 3 and traj.observable_names == ["step", "time"]
        for k, (tissue, cell_ids) in enumerate(zip(tissues, ids)):
            back = traj.frame(k)
            back.validate()
            for name in ("positions", "he_src", "he_tgt", "he_cell", "he_next", "he_prev",
                         "he_twin", "cell_he"):
                np.testing.assert_array_equal(getattr(back, name), getattr(tissue, name))
            np.testing.assert_array_equal(traj.cell_ids(k), cell_ids)
        assert traj.beta_at(2) == vf.VertexModel().beta  # no beta recorded: the model's
    with h5py.File(path, "r") as f:
        fr = f["frames"]
        np.testing.assert_array_equal(fr["counts"][...], sizes)
        V, H, C = sizes[1]
        assert fr["positions"].shape == (3, V, 2) and fr["halfedges"].shape == (3, H, 5)
        assert fr["cell_ids"].shape == (3, C)
        nv, nh, nc = sizes[2]  # a smaller frame is padded
        assert np.isnan(fr["positions"][2, nv:]).all()
        assert (fr["halfedges"][2, nh:] == -1).all() and (fr["cell_ids"][2, nc:] == -1).all()


def test_cell_ids_and_observables_are_checked(tmp_path):
    tissue = segmented_tissues()[0]
    with TrajectoryWriter.create(tmp_path / "a.h5", tissue, vf.VertexModel(), {}, 0, 1,
                                 observables=["step", "time"]) as writer:
        with pytest.raises(ParameterError, match="one id per cell"):
            writer.record({"step": 0, "time": 0.0}, T1Records.empty(), tissue,
                          cell_ids=np.arange(tissue.n_cells - 1))
        with pytest.raises(ParameterError, match="one id per cell"):
            writer.record({"step": 0, "time": 0.0}, T1Records.empty(), tissue,
                          cell_ids=np.zeros(tissue.n_cells))
    with pytest.raises(ParameterError, match="no observable named 'curl'"):
        TrajectoryWriter.create(tmp_path / "b.h5", tissue, vf.VertexModel(), {}, 0, 1,
                                observables=["step", "curl"])
