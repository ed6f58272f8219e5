"""Pictures of defects: comet and trefoil markers along the orientation, the detection
figure and the defect-centred maps (supplement Sec. V, main text Fig. 3)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import vertexflow as vf  # noqa: E402
from vertexflow.analysis.defects import DefectMaps  # noqa: E402
from vertexflow.analysis.nematic import Defects, find_defects, nematic_field  # noqa: E402
from vertexflow.mesh import Box  # noqa: E402
from vertexflow.plot.defects import (DEFECT_COLORS, draw_defects, plot_defect_detection,  # noqa: E402
                                     plot_defect_maps)


def two_defects():
    return Defects(np.array([0.5, -0.5]), np.array([[1.0, 2.0], [4.0, 4.0]]),
                   np.array([np.pi / 3, 0.2]), np.zeros(2, dtype=np.int64))


def test_comet_tail_and_trefoil_arms_point_along_the_orientation():
    ax = Figure().subplots()
    draw_defects(ax, two_defects(), size=1.0)
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    comet, trefoil = (np.array(c.get_segments()) for c in lines)
    np.testing.assert_allclose(comet, [[[1, 2], [1 + np.cos(np.pi / 3), 2 + np.sin(np.pi / 3)]]])
    arms = trefoil[:, 1] - trefoil[:, 0]
    np.testing.assert_allclose(trefoil[:, 0], np.tile([4.0, 4.0], (3, 1)))
    np.testing.assert_allclose(np.hypot(*arms.T), 0.6)
    np.testing.assert_allclose(np.sort(np.arctan2(arms[:, 1], arms[:, 0]) % (2 * np.pi)),
                               np.sort((0.2 + 2 * np.pi / 3 * np.arange(3)) % (2 * np.pi)))
    assert np.allclose(lines[0].get_colors()[0][:3], matplotlib.colors.to_rgb(DEFECT_COLORS[0.5]))
    labels = [c.get_label() for c in ax.collections if not isinstance(c, LineCollection)]
    assert labels == ["+1/2 (1)", "-1/2 (1)"]


def test_detection_figure_shows_cells_field_and_defects(tmp_path):
    tissue = vf.voronoi(80, seed=4)
    vf.perturb(tissue, 0.1, seed=1)
    field = nematic_field(tissue)
    defects = find_defects(field)
    assert len(defects) > 0
    fig = plot_defect_detection(tissue, field, defects, title="test")
    cells, field_ax = fig.axes[:2]
    assert len(cells.collections[0].get_paths()) == tissue.n_cells
    assert "+1/2 (" in cells.get_legend().get_texts()[0].get_text()
    mesh = field_ax.collections[0]
    np.testing.assert_allclose(np.asarray(mesh.get_array()).reshape(field.grid.shape),
                               field.elongation)
    fig.savefig(tmp_path / "d.png", dpi=40)
    assert (tmp_path / "d.png").stat().st_size > 1000


@pytest.mark.parametrize("stress", [True, False])
def test_maps_figure_has_a_row_per_charge_with_its_count(stress):
    maps = DefectMaps(window=6.0, sigma=0.75, cutoff=2.25, points=21)
    rng = np.random.default_rng(0)
    cells = rng.uniform(-4, 4, (200, 2))
    maps.add(two_defects(), Box.free(), cells, rng.normal(size=(200, 2)) * 0.1,
             sigma_iso=rng.normal(size=200) if stress else None,
             velocities=rng.normal(size=(200, 2)), t1_xy=cells[:20], t1_span=10.0)
    ds = maps.dataset()
    ds.attrs.update({"window": 6.0, "sigma": 0.75, "tau": 10.0})
    fig = plot_defect_maps(ds)
    columns = 3 if stress else 2
    assert len(fig.axes) == 2 * 2 * columns  # the panels, then one colorbar each
    axes = np.array(fig.axes[:2 * columns]).reshape(2, columns)
    assert axes[0, 0].get_ylabel().startswith("+1/2, n = 1")
    assert axes[1, 0].get_ylabel().startswith("-1/2, n = 1")
