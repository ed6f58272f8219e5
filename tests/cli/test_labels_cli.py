"""`vertexflow analyze-labels` end to end (issue 12): a small synthetic segmented movie
becomes a trajectory whose observables, cell ids and T1 log are right and that `info`,
`plot`, `movie` and `export` read; bad input exits 2 with one line."""

import json

import numpy as np
import pytest

import vertexflow as vf
from conftest import central_t1, run_cli
from vertexflow.cli.labels import WITHOUT_MODEL
from vertexflow.io import open_trajectory
from vertexflow.mesh import compute_geometry, elongation
from vertexflow.tissues.labels import from_labels, to_labels
from vertexflow.tissues.tracking import area_centroids

P = 20
INTERVAL = 2.0


@pytest.fixture(scope="module")
def movie(tmp_path_factory):
    """(folder, frames, T1 cells): a 3D TIFF of three frames of a Voronoi tissue: as
    built, after a T1 at its centre, and that shifted by a pixel."""
    import tifffile

    tissue = vf.voronoi(60, noise=0.0, seed=1)
    after, cells = central_t1(tissue)
    shifted = after.copy()
    shifted.positions += 1.0 / P
    shifted.box.wrap(shifted.positions)
    frames = np.stack([to_labels(t, P) for t in (tissue, after, shifted)]).astype(np.uint16)
    folder = tmp_path_factory.mktemp("labels")
    tifffile.imwrite(folder / "movie.tif", frames, photometric="minisblack")
    return folder, frames, cells


@pytest.fixture(scope="module")
def analysis(movie):
    folder, _, _ = movie
    out = folder / "analysis.h5"
    from vertexflow.cli import main

    assert main(["analyze-labels", str(folder / "movie.tif"), "--pixel-size", str(1 / P),
                 "--frame-interval", str(INTERVAL), "--out", str(out), "--quiet"]) == 0
    return out


def test_the_trajectory_holds_the_movie(movie, analysis):
    _, frames, (c1, c2, c3, c4) = movie
    with open_trajectory(analysis) as traj:
        traj.verify()
        assert traj.n_frames == 3 and traj.protocol == {"kind": "labels"}
        assert traj.params["pixel_size"] == 1 / P and traj.params["frame_interval"] == INTERVAL
        assert traj.params["track"] == "label"  # the labels were tracked already
        np.testing.assert_array_equal(traj.frame_times, [0.0, 2.0, 4.0])
        obs = traj.observables
        assert not set(WITHOUT_MODEL) & set(obs)  # no model: no stress, energy, beta, speed
        for f, frame in enumerate(frames):
            tissue = from_labels(frame, pixel_size=1 / P)
            stored = traj.frame(f)
            np.testing.assert_array_equal(stored.positions, tissue.positions)
            assert obs["q"][f] == pytest.approx(
                elongation(compute_geometry(tissue).q_active).mean(), rel=1e-12)
            assert obs["psi6"][f] == pytest.approx(vf.psi6(tissue), rel=1e-12)
            assert obs["mean_area"][f] == pytest.approx(compute_geometry(tissue).area.mean())
            assert 3.0 <= obs["Z"][f] < 3.2  # three-fold junctions, a few close pairs
            # tracked by label: the ids are the labels (the label under each cell's centroid)
            xy = (area_centroids(stored) * P).astype(int)
            np.testing.assert_array_equal(traj.cell_ids(f), frame[xy[:, 1], xy[:, 0]])
        log = traj.t1_log
        assert log.step.tolist() == [1] and log.time.tolist() == [INTERVAL]
        assert {*log.cells[0, :2]} == {c1 + 1, c2 + 1} and {*log.cells[0, 2:]} == {c3 + 1, c4 + 1}
        assert obs["n_T1"].tolist() == [0, 1, 1]
        # one new T1 over the elapsed time (less than the window of 10 frame intervals)
        n_cells = traj.frame(1).n_cells
        assert obs["k_T1"][1] == pytest.approx(1 / (n_cells * INTERVAL))
        assert obs["k_T1"][2] == pytest.approx(1 / (traj.frame(2).n_cells * 2 * INTERVAL))


def test_info_plot_movie_and_export_read_it(analysis, tmp_path, capsys):
    code, out, err = run_cli(capsys, "info", analysis)
    assert code == 0, err
    assert "protocol labels" in out and "pixel_size" in out
    code, out, err = run_cli(capsys, "info", "--json", analysis)
    data = json.loads(out)
    assert data["n_frames"] == 3 and "energy" not in data and data["n_T1"] == 1
    for argv in (("plot", analysis, "-o", tmp_path / "a.png", "--bars", "--t1"),
                 ("plot", analysis, "--observables", "-o", tmp_path / "b.png"),
                 ("movie", analysis, "-o", tmp_path / "m.mp4", "--size", "96", "--quiet"),
                 ("export", analysis, "-o", tmp_path / "ex", "--quiet")):
        code, out, err = run_cli(capsys, *argv)
        assert code == 0, (argv, err)
    assert (tmp_path / "a.png").stat().st_size > 0 and (tmp_path / "m.mp4").stat().st_size > 0


def test_defects_and_tracked_velocities_of_the_movie(analysis, capsys):
    """analyze-labels also writes the defects with their defect-centred maps (no stress:
    images have no model); the velocities follow the track ids: the last frame is the one
    before it shifted by a pixel along x and y in one frame interval."""
    import xarray as xr

    from vertexflow.analysis.defects import cell_velocities

    with xr.open_dataset(analysis.with_name("analysis_defects.nc"), engine="h5netcdf") as ds:
        assert ds.sizes["frame"] == 3 and "defect_charge" in ds and "chi" in ds
        assert "sigma_iso" not in ds
        assert set(np.unique(ds["defect_charge"].values)) <= {-0.5, 0.5}
    with open_trajectory(analysis) as traj:
        v = cell_velocities(traj, 2)
    known = np.isfinite(v[:, 0])
    assert known.mean() > 0.8
    np.testing.assert_allclose(np.median(v[known], axis=0), [1 / (P * INTERVAL)] * 2, atol=2e-3)
    code, out, err = run_cli(capsys, "defects", analysis, "--json")
    assert code == 0, err
    assert len(json.loads(out)["frames"]) == 3


def test_a_folder_of_shuffled_frames_is_tracked_by_overlap(movie, tmp_path, capsys):
    import imageio.v3 as iio

    _, frames, _ = movie
    gen = np.random.default_rng(3)
    perms = []
    for k, frame in enumerate(frames):
        perms.append(np.concatenate([[0], gen.permutation(np.arange(1, frame.max() + 1))]))
        iio.imwrite(tmp_path / f"t{k}.png", perms[-1][frame].astype(np.uint16))
    out = tmp_path / "b.h5"
    code, _, err = run_cli(capsys, "analyze-labels", tmp_path, "--pixel-size", 1 / P,
                           "--out", out, "--quiet")
    assert code == 0, err
    with open_trajectory(out) as traj:
        assert traj.t1_log.step.tolist() == [1] and traj.params["track"] == "overlap"
        cell_of_track = {}  # every track follows one cell: its original label in all frames
        for f, frame in enumerate(frames):
            xy = (area_centroids(traj.frame(f)) * P).astype(int)
            for track, cell in zip(traj.cell_ids(f).tolist(), frame[xy[:, 1], xy[:, 0]].tolist()):
                assert cell_of_track.setdefault(track, cell) == cell
        assert len(set(traj.cell_ids(0)) & set(traj.cell_ids(2))) > 0.9 * traj.frame(0).n_cells


def test_one_skeleton_image(movie, tmp_path, capsys):
    """A single Tissue Analyzer style handCorrection image (white 1-pixel membranes)."""
    import imageio.v3 as iio

    _, frames, _ = movie
    masks = frames[0]
    membrane = np.zeros(masks.shape, dtype=bool)
    membrane[:-1] |= masks[:-1] != masks[1:]
    membrane[:, :-1] |= masks[:, :-1] != masks[:, 1:]
    iio.imwrite(tmp_path / "handCorrection.png", np.where(membrane, 255, 0).astype(np.uint8))
    out = tmp_path / "one.h5"
    code, _, err = run_cli(capsys, "analyze-labels", tmp_path / "handCorrection.png",
                           "--skeleton", "--pixel-size", 1 / P, "--out", out, "--quiet")
    assert code == 0, err
    with open_trajectory(out) as traj:
        direct = from_labels(masks, pixel_size=1 / P)
        assert traj.n_frames == 1 and abs(traj.frame(0).n_cells - direct.n_cells) <= 2
        assert traj.observables["q"][0] == pytest.approx(
            elongation(compute_geometry(direct).q_active).mean(), abs=0.02)
        assert traj.observables["k_T1"][0] == 0 and traj.params["skeleton"] is True


def test_bad_input_exits_2_with_one_line(movie, tmp_path, capsys):
    import tifffile

    folder, frames, _ = movie
    tifffile.imwrite(tmp_path / "float.tif", frames[0].astype(np.float32), photometric="minisblack")
    cases = [
        (("analyze-labels", tmp_path / "float.tif", "--pixel-size", "1"), "dtype float32"),
        (("analyze-labels", tmp_path / "missing.tif", "--pixel-size", "1"), "is not a file"),
        (("analyze-labels", folder / "movie.tif", "--pixel-size", "0"), "--pixel-size = 0"),
        (("analyze-labels", folder / "movie.tif", "--pixel-size", "nan"), "--pixel-size"),
        (("analyze-labels", folder / "movie.tif", "--pixel-size", "1", "--skeleton"),
         "two pixel values"),
        (("analyze-labels", folder / "movie.tif", "--pixel-size", "1", "--frame-interval",
          "-1"), "--frame-interval"),
        (("analyze-labels", folder / "movie.tif", "--pixel-size", "1", "--out",
          folder / "analysis.h5"), "exists"),
    ]
    for argv, words in cases:
        code, out, err = run_cli(capsys, *argv, "--quiet")
        assert code == 2, (argv, err)
        assert words in err and len(err.strip().splitlines()) == 1, (argv, err)
