"""Label images to tissues and back (issue 12, "How we will know it is right"): Voronoi
tissues rasterised at 20 pixels per cell length and imported back keep their adjacency
and q; membrane skeletons import with the same adjacency; exact values for small images;
the cleaning makes any label image traceable; bad input is refused clearly."""

import numpy as np
import pytest

import vertexflow as vf
from vertexflow.errors import ParameterError
from vertexflow.mesh import Box, Tissue, compute_geometry, elongation
from vertexflow.tissues.labels import (clean_labels, from_labels, labels_from_skeleton,
                                       read_image, read_labels, segment, to_labels)
from vertexflow.tissues.tracking import area_centroids, contacts

#: Pixels per cell length (sqrt(A0)) of the round trips, as the issue asks.
P = 20


def pairs(tissue, ids):
    """The set of neighbouring pairs (by id) of a tissue."""
    return set(contacts(tissue, ids))


def edge_lengths(tissue):
    """{(cell a, cell b): length of their shared edge(s)} of a tissue."""
    g = compute_geometry(tissue)
    out = {}
    for h in range(tissue.n_half_edges):
        a, b = int(tissue.he_cell[h]), int(tissue.he_cell[tissue.he_twin[h]])
        if 0 <= a < b:
            out[(a, b)] = out.get((a, b), 0.0) + g.edge_len[h]
    return out


def round_trip(tissue, p=P, border="drop"):
    """(imported Segmented, the original cell of each imported cell)."""
    seg = segment(to_labels(tissue, p), pixel_size=1 / p, border=border)
    return seg, seg.labels - 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_voronoi_round_trip_keeps_the_adjacency(seed):
    tissue = vf.voronoi(60, noise=0.0, seed=seed)
    seg, orig = round_trip(tissue)
    seg.tissue.validate()
    assert seg.tissue.n_cells >= 35  # the cells cut by the image edge are dropped
    kept = set(orig.tolist())
    lengths = edge_lengths(tissue)
    before = {pr for pr in lengths if pr[0] in kept and pr[1] in kept}
    after = {tuple(sorted(pr)) for pr in pairs(seg.tissue, orig)}
    # a contact shorter than two pixels may be seen as a four-fold vertex, or the other
    # way round: the only differences are at edges below the resolution
    for a, b in before - after:
        assert lengths[(a, b)] * P < 2, (a, b, lengths[(a, b)] * P)
    short = [pr for pr, length in lengths.items() if length * P < 2]
    for c, d in after - before:  # gained across a short edge: c and d are its end cells
        assert any(c in nb and d in nb for nb in (set(_cells_at_edge(tissue, pr)) for pr in short))
    assert len(before ^ after) <= len(short)


def _cells_at_edge(tissue, pair):
    """The cells around the ends of the edge between the two cells of ``pair``."""
    out = set()
    for h in range(tissue.n_half_edges):
        if (int(tissue.he_cell[h]), int(tissue.he_cell[tissue.he_twin[h]])) == pair:
            for v in (tissue.he_src[h], tissue.he_tgt[h]):
                out |= set(tissue.he_cell[tissue.he_src == v].tolist())
    return out


def test_round_trip_without_short_edges_gives_the_same_adjacency_exactly():
    # a noisy honeycomb has no edge below the resolution (shortest about 0.4 = 8 pixels)
    tissue = vf.hexagonal(64, noise=0.04, seed=3)
    assert compute_geometry(tissue).edge_len.min() * P > 4
    seg, orig = round_trip(tissue)
    kept = set(orig.tolist())
    before = {pr for pr in edge_lengths(tissue) if pr[0] in kept and pr[1] in kept}
    assert {tuple(sorted(pr)) for pr in pairs(seg.tissue, orig)} == before


def test_round_trip_q_per_cell():
    """q of every imported cell against the original's.  The junctions are placed from
    the pixels to about 0.2 pixel (an edge along a pixel row is only known to half a
    pixel), which at 20 pixels per cell length moves q by up to 0.02 for 9 cells in 10
    and by up to about 0.06 for the worst (measured over 8 tissues of 100 cells, in
    docs/labels.md); at 40 pixels per cell length 99 % of the cells are within 0.02."""
    dq = {20: [], 40: []}
    for seed in (0, 1):
        tissue = vf.voronoi(80, noise=0.0, seed=seed)
        q0 = elongation(compute_geometry(tissue).q_active)
        for p in dq:
            seg, orig = round_trip(tissue, p)
            dq[p].append(np.abs(elongation(compute_geometry(seg.tissue).q_active) - q0[orig]))
    d20, d40 = np.concatenate(dq[20]), np.concatenate(dq[40])
    assert d20.mean() < 0.01 and np.mean(d20 <= 0.02) >= 0.9 and d20.max() < 0.07
    assert d40.mean() < 0.004 and np.mean(d40 <= 0.02) >= 0.98 and d40.max() < 0.03


def test_areas_and_centres_of_imported_cells():
    tissue = vf.voronoi(60, noise=0.0, seed=4)
    seg, orig = round_trip(tissue)
    g0, g1 = compute_geometry(tissue), compute_geometry(seg.tissue)
    perimeter_px = g0.perimeter[orig] * P
    # a cell's pixels miss or add at most about half a pixel along its perimeter
    assert np.all(np.abs(g1.area - g0.area[orig]) * P ** 2 < 0.5 * perimeter_px)
    # the same place (the image origin is the box's): area centroids, as vertex means
    # move with the extra vertices of the free boundary
    centre0 = area_centroids(tissue)[orig]
    shift = (centre0 - area_centroids(seg.tissue) + 0.5 * tissue.box.Lx) % tissue.box.Lx
    assert np.abs(shift - 0.5 * tissue.box.Lx).max() * P < 1.0  # within a pixel


def test_border_keep_tiles_the_image_exactly():
    from skimage.measure import label

    tissue = vf.voronoi(40, noise=0.0, seed=5)
    image = to_labels(tissue, P)
    assert set(np.unique(image)) == set(range(1, 41))  # a periodic box fills the image
    image = label(image, connectivity=1)  # the two sides of a cell cut by the box edge
    seg = segment(image, pixel_size=0.5, border="keep")
    seg.tissue.validate()
    assert seg.tissue.n_cells == image.max() > 40
    area = compute_geometry(seg.tissue).area
    assert area.sum() == pytest.approx(image.size * 0.25, rel=1e-12)  # the image, exactly
    # every cell's area is its pixel count up to half a pixel per boundary pixel
    count = np.bincount(image.ravel())[seg.labels]
    assert np.all(np.abs(area / 0.25 - count) < 0.5 * compute_geometry(seg.tissue).perimeter / 0.5)


@pytest.mark.parametrize("width", [1, 2])
def test_skeleton_image_imports_with_the_same_adjacency(width):
    tissue = vf.hexagonal(64, noise=0.04, seed=3)
    masks = to_labels(tissue, P)
    # a Tissue Analyzer style skeleton: white membranes 1 pixel wide (the pixel before
    # each boundary) or 2 (both pixels at it), black cells
    membrane = np.zeros(masks.shape, dtype=bool)
    membrane[:-1] |= masks[:-1] != masks[1:]
    membrane[:, :-1] |= masks[:, :-1] != masks[:, 1:]
    if width == 2:
        membrane[1:] |= masks[:-1] != masks[1:]
        membrane[:, 1:] |= masks[:, :-1] != masks[:, 1:]
    skeleton = np.where(membrane, 255, 0).astype(np.uint8)
    labels = labels_from_skeleton(skeleton)
    assert labels[membrane].max() == 0
    seg = segment(labels, pixel_size=1 / P)
    seg.tissue.validate()
    # the skeleton's cells are unnamed: name each after the mask cell it overlaps most
    names = np.array([np.bincount(masks[seg.image == lab]).argmax() - 1 for lab in seg.labels])
    direct, orig = round_trip(tissue)
    common = set(names.tolist()) & set(orig.tolist())
    assert len(common) >= 0.9 * len(orig)
    sub = lambda s: {pr for pr in s if pr[0] in common and pr[1] in common}  # noqa: E731
    assert sub({tuple(sorted(p)) for p in pairs(seg.tissue, names)}) \
        == sub({tuple(sorted(p)) for p in pairs(direct.tissue, orig)})


def test_a_square_cell_exactly():
    square = Tissue.from_polygons([[0.2, 0.2], [0.8, 0.2], [0.8, 0.8], [0.2, 0.8]],
                                  [[0, 1, 2, 3]], Box.free())
    image = to_labels(square, 10, origin=(0.0, 0.0), shape=(10, 10))
    expected = np.zeros((10, 10), dtype=np.int32)
    expected[2:8, 2:8] = 1  # the pixels whose centres (k + 0.5) / 10 lie inside
    np.testing.assert_array_equal(image, expected)
    back = from_labels(image, pixel_size=0.1, border="keep")
    assert back.n_cells == 1 and back.n_verts == 4
    np.testing.assert_allclose(sorted(map(tuple, back.positions)),
                               [(0.2, 0.2), (0.2, 0.8), (0.8, 0.2), (0.8, 0.8)], atol=1e-12)
    assert compute_geometry(back).area[0] == pytest.approx(0.36, rel=1e-12)


def test_four_labels_meeting_at_a_corner_share_one_vertex():
    image = np.zeros((12, 12), dtype=np.int64)
    image[2:6, 2:6], image[2:6, 6:10], image[6:10, 2:6], image[6:10, 6:10] = 1, 2, 3, 4
    t = from_labels(image, border="keep")
    t.validate()
    centre = np.flatnonzero(np.all(t.positions == [6.0, 6.0], axis=1))
    assert centre.size == 1 and t.vertex_degrees()[centre[0]] == 4
    assert pairs(t, np.arange(1, 5)) == {(1, 2), (1, 3), (2, 4), (3, 4)}


def test_cleaning_repairs_what_cannot_be_traced():
    image = np.zeros((20, 20), dtype=np.int64)
    image[2:18, 2:18] = 1
    image[6:9, 6:9] = 2          # a cell inside another: given to it
    image[12, 12] = 0            # a hole: filled
    image[2:6, 14:18] = 3
    image[15:17, 3:5] = 3        # a second piece of label 3: dropped
    image[10, 10], image[11, 11] = 4, 4   # two pixels touching diagonally
    cleaned = clean_labels(image, border="keep")
    assert set(np.unique(cleaned)) <= {0, 1, 3, 4}
    assert cleaned[7, 7] == 1 and cleaned[12, 12] == 1 and cleaned[15, 3] == 1
    segment(image, border="keep").tissue.validate()


@pytest.mark.parametrize("seed", range(40))
def test_any_label_image_gives_a_valid_tissue(seed):
    """Blocky random labels (2 to 12 blocks a side of 2 to 6 pixels) with up to 30 % of
    the pixels random: holes, background, cells of one or two pixels, checkerboards.  The
    cleaning makes them traceable and the tissue passes validate() (both border
    treatments; 2000 more such images were checked once; seeds 221 and 285 of them found
    collinear and folded tiny cells)."""
    gen = np.random.default_rng(seed)
    n, k = gen.integers(2, 12), gen.integers(2, 7)
    image = np.kron(gen.integers(0, gen.integers(2, 12), (n, n)), np.ones((k, k), dtype=np.int64))
    noise = gen.random(image.shape) < gen.uniform(0, 0.3)
    image[noise] = gen.integers(0, 12, noise.sum())
    for border in ("keep", "drop"):
        try:
            seg = segment(image, pixel_size=0.3, border=border, max_gap=int(gen.integers(0, 3)))
        except ParameterError as exc:  # dropping the border cells may leave none
            assert border == "drop" and "border='keep'" in str(exc) or "holds no cell" in str(exc)
            continue
        seg.tissue.validate()
        assert seg.tissue.n_cells == seg.labels.size == np.unique(seg.image[seg.image > 0]).size


@pytest.mark.parametrize("seed", [221, 285])
def test_tiny_cells_neither_collinear_nor_folded(seed):
    """A two-pixel cell whose three junctions lie on one pixel edge (seed 221), and one
    that its refined junctions would fold (285): both come out valid."""
    test_any_label_image_gives_a_valid_tissue(seed)


# ------------------------------------------------------------------------ refused input
@pytest.mark.parametrize("image, words", [
    (np.ones((5, 5)), "dtype float64"),
    (np.ones((5, 5), dtype=bool), "boolean mask"),
    (np.zeros((5, 5), dtype=int), "holds no cell"),
    (np.zeros((0, 5), dtype=int), "holds no cell"),
    (np.ones((2, 5, 5), dtype=int), "a stack of frames"),
    (-np.ones((5, 5), dtype=int), "negative label"),
])
def test_bad_images_are_refused(image, words):
    with pytest.raises(ParameterError, match=words):
        from_labels(image)


@pytest.mark.parametrize("size", [0, -1.0, float("nan"), float("inf"), "1", None])
def test_bad_pixel_sizes_are_refused(size):
    with pytest.raises(ParameterError, match="pixel_size"):
        from_labels(np.ones((5, 5), dtype=int), pixel_size=size)


def test_bad_border_and_all_cells_at_the_border():
    with pytest.raises(ParameterError, match="border"):
        from_labels(np.ones((5, 5), dtype=int), border="cut")
    with pytest.raises(ParameterError, match="border='keep'"):
        from_labels(np.ones((5, 5), dtype=int), border="drop")


def test_unreadable_files_are_refused(tmp_path):
    with pytest.raises(ParameterError, match="is not a file"):
        read_image(tmp_path / "missing.tif")
    bad = tmp_path / "bad.tif"
    bad.write_text("not an image")
    with pytest.raises(ParameterError, match="cannot read"):
        read_image(bad)
    import tifffile

    floats = tmp_path / "floats.tif"
    tifffile.imwrite(floats, np.ones((4, 4), dtype=np.float32))
    with pytest.raises(ParameterError, match="skeleton=True"):
        read_labels(floats)
    grey = tmp_path / "grey.tif"
    tifffile.imwrite(grey, np.arange(16, dtype=np.uint8).reshape(4, 4))
    with pytest.raises(ParameterError, match="two pixel values"):
        read_labels(grey, skeleton=True)


def test_label_files_read_back(tmp_path):
    import imageio.v3 as iio
    import tifffile

    image = to_labels(vf.voronoi(30, noise=0.0, seed=1), 10).astype(np.uint16)
    tifffile.imwrite(tmp_path / "a.tif", image)
    iio.imwrite(tmp_path / "a.png", image)
    for name in ("a.tif", "a.png"):
        np.testing.assert_array_equal(read_labels(tmp_path / name), image)


def test_euler_numbers_count_holes():
    from vertexflow.tissues.labels import _euler_numbers

    image = np.zeros((12, 14), dtype=np.int64)
    image[1:11, 1:13] = 1           # a cell with two holes: one filled by cell 2, one empty
    image[3:5, 3:5] = 2
    image[6:8, 8:10] = 0
    image[2, 12] = 3                # a lone pixel: no hole
    np.testing.assert_array_equal(_euler_numbers(image)[1:], [-1, 1, 1])
