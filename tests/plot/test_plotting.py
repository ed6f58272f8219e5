"""Pictures and movies."""

import matplotlib

matplotlib.use("Agg")

import imageio_ffmpeg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import vertexflow as vf  # noqa: E402
from vertexflow.config import RunConfig  # noqa: E402
from vertexflow.plot import write_movie  # noqa: E402
from vertexflow.plot import plot_observables  # noqa: E402
from vertexflow.plot.tissue import cell_values, draw_tissue, tissue_polygons  # noqa: E402

from conftest import quiet_run, run_cli  # noqa: E402


def shoelace(polys):
    x, y = polys[:, :, 0], polys[:, :, 1]
    return 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("plot") / "run.h5"
    quiet_run(RunConfig(init="voronoi", cells=100, beta=0.45, steps=600, seed=2,
                        record_every=100, frame_every=100), path)
    return path


@pytest.mark.parametrize("strain", [0.0, 0.3])
def test_drawn_cells_are_whole_and_tile_the_box(strain):
    tissue = vf.voronoi(100, seed=3)
    sim = vf.Simulation(tissue, vf.VertexModel(beta=0.0))
    sim.set_strain(strain)
    fig, ax = plt.subplots()
    draw_tissue(tissue, ax=ax, color="area")
    main, extra = ax.collections[0], ax.collections[1]
    assert len(main.get_paths()) == tissue.n_cells  # one polygon per cell
    cells, images, owner = tissue_polygons(tissue)
    # every cell is drawn whole (no sliver): the polygon areas are the cell areas and
    # add up to the box area
    np.testing.assert_allclose(shoelace(cells), vf.cell_areas(tissue), rtol=1e-10)
    assert shoelace(cells).sum() == pytest.approx(tissue.box.area, rel=1e-10)
    extent = cells.max(axis=1) - cells.min(axis=1)
    assert extent.max() < 0.4 * min(tissue.box.Lx, tissue.box.Ly)  # no sliver across the box
    # the copies of crossing cells are their periodic images, clipped to the box
    assert len(extra.get_paths()) == len(images) > 0
    np.testing.assert_allclose(shoelace(images), vf.cell_areas(tissue)[owner], rtol=1e-10)
    plt.close(fig)


def test_colorbar_range_is_the_data_range():
    tissue = vf.voronoi(60, seed=1)
    fig, ax = plt.subplots()
    draw_tissue(tissue, ax=ax, color="q")
    q = vf.elongation(vf.compute_geometry(tissue).q_active)
    lo, hi = ax.collections[0].get_clim()
    assert lo == pytest.approx(q.min()) and hi == pytest.approx(q.max())
    assert len(fig.axes) == 2  # the colorbar
    plt.close(fig)
    fig, ax = plt.subplots()
    draw_tissue(tissue, ax=ax, color="orientation", bars=True, colorbar=False)
    assert ax.collections[0].get_clim() == (0.0, 180.0) and len(fig.axes) == 1
    plt.close(fig)


def test_cell_values():
    tissue = vf.hexagonal(100, noise=0)
    np.testing.assert_allclose(cell_values(tissue, "q"), 0.0, atol=1e-12)
    np.testing.assert_allclose(cell_values(tissue, "area"), 1.0)
    model = vf.VertexModel(beta=0.0)
    sigma = model.cell_stress(tissue)
    np.testing.assert_allclose(cell_values(tissue, "pressure", model),
                               -0.5 * (sigma[:, 0, 0] + sigma[:, 1, 1]))
    with pytest.raises(vf.ParameterError, match="needs the model"):
        cell_values(tissue, "pressure")
    with pytest.raises(vf.ParameterError, match="valid values"):
        cell_values(tissue, "colour")


def test_rosettes_are_marked():
    tissue = vf.hexagonal(100, noise=0)
    # shrink one edge below the cluster distance: its two vertices form a 4-fold cluster
    h = int(tissue.edges[0])
    a, b = tissue.he_src[h], tissue.he_tgt[h]
    d = tissue.box.displacement(tissue.positions[a], tissue.positions[b])
    tissue.positions[b] = tissue.positions[a] + 0.005 * d / np.linalg.norm(d)
    fig, ax = plt.subplots()
    draw_tissue(tissue, ax=ax)
    marked = ax.collections[3].get_offsets()
    assert len(marked) == 2
    plt.close(fig)


def test_cli_plot_frame_and_observables(small_run, tmp_path, capsys):
    for extra in ([], ["--observables"], ["--color", "pressure", "--bars", "--t1"]):
        out = tmp_path / f"p{len(extra)}.png"
        code, _, err = run_cli(capsys, "plot", small_run, "-o", out, *extra)
        assert code == 0, err
        assert out.stat().st_size > 1000
    code, _, err = run_cli(capsys, "plot", small_run, "--frame", "50", "-o", tmp_path / "x.png")
    assert code == 2 and "out of range" in err
    with vf.open_trajectory(small_run) as traj:
        fig = plot_observables(traj)
        assert len(fig.axes) == 6
        plt.close(fig)


def test_movie_frames_and_size(small_run, tmp_path):
    out = tmp_path / "m.mp4"
    n = write_movie(small_run, out, fps=10, stride=2, size=320, progress=False)
    assert n == 4  # frames 0, 2, 4, 6 of 7
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = list(reader)
    assert tuple(meta["size"]) == (320, 320) and len(frames) == 4
    assert len(frames[0]) == 320 * 320 * 3


def test_pictures_leave_matplotlib_global_state_alone(small_run, tmp_path, monkeypatch):
    backend, figures = matplotlib.get_backend(), plt.get_fignums()
    monkeypatch.setattr(matplotlib, "use", lambda *a, **k: pytest.fail("switched the backend"))
    write_movie(small_run, tmp_path / "g.mp4", stride=3, size=128)
    ax = draw_tissue(vf.hexagonal(100, seed=1))
    with vf.open_trajectory(small_run) as traj:
        plot_observables(traj)
    assert ax.figure.get_axes() and matplotlib.get_backend() == backend
    assert plt.get_fignums() == figures  # nothing registered with pyplot
