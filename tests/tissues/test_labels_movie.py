"""Segmented movies (issue 12): a T1 made between two rasterised frames is found with its
four cells, tracking by overlap recovers shuffled labels, velocities of a rigid motion,
and the frames are read from stacks, folders and lists."""

import numpy as np
import pytest

import vertexflow as vf
from conftest import central_t1
from vertexflow.errors import ParameterError
from vertexflow.tissues.labels import to_labels
from vertexflow.tissues.tracking import read_movie, segment_movie

P = 20


def as_pairs(cells):
    """T1 cells as (the pair that loses contact, the pair that gains it)."""
    return [({a, b}, {c, d}) for a, b, c, d in cells.tolist()]


@pytest.fixture(scope="module")
def t1_pair():
    before = vf.voronoi(60, noise=0.0, seed=1)
    after, cells = central_t1(before)
    return to_labels(before, P), to_labels(after, P), cells


def test_t1_between_two_frames_is_found_with_its_four_cells(t1_pair):
    first, second, (c1, c2, c3, c4) = t1_pair
    movie = segment_movie([first, second], pixel_size=1 / P, frame_interval=2.5, track="label")
    assert as_pairs(movie.t1.cells) == [({c1 + 1, c2 + 1}, {c3 + 1, c4 + 1})]  # ids = labels
    assert movie.t1.step.tolist() == [1] and movie.t1.time.tolist() == [2.5]
    # at the new edge: the midpoint of the edge between C3 and C4 after the flip
    tissue = movie.tissues[1]
    ids = movie.ids[1]
    h = [k for k in range(tissue.n_half_edges) if tissue.he_cell[k] >= 0
         and {ids[tissue.he_cell[k]], ids[tissue.he_cell[tissue.he_twin[k]]]} == {c3 + 1, c4 + 1}]
    assert len(h) == 2
    mid = tissue.positions[[tissue.he_src[h[0]], tissue.he_tgt[h[0]]]].mean(axis=0)
    np.testing.assert_allclose(movie.t1.xy[0], mid)


def test_a_t1_through_an_unresolved_contact_is_found_once_and_flicker_is_not():
    """A new edge of 0.06 (1.2 pixels) is shorter than LABELS_T1_MIN_PIXELS (2 pixels):
    the exchange counts when the edge has grown past it, a frame later; an exchange that
    goes back before that is no T1 (with no minimum length it makes two)."""
    before = vf.voronoi(60, noise=0.0, seed=1)
    short, cells = central_t1(before, new_length=0.06)
    long, _ = central_t1(before, new_length=0.4)
    a, s, l = (to_labels(t, P) for t in (before, short, long))
    grown = segment_movie([a, s, l], pixel_size=1 / P, track="label")
    assert grown.t1.step.tolist() == [2]
    assert as_pairs(grown.t1.cells) == [({cells[0] + 1, cells[1] + 1}, {cells[2] + 1, cells[3] + 1})]
    assert segment_movie([a, s, a, s, a], pixel_size=1 / P, track="label").t1.step.size == 0
    every = segment_movie([a, s, a], pixel_size=1 / P, track="label", min_t1_length=0)
    assert every.t1.step.tolist() == [1, 2]  # there and back again


def test_no_t1_between_identical_frames(t1_pair):
    first, _, _ = t1_pair
    movie = segment_movie([first, first.copy()], pixel_size=1 / P)
    assert movie.t1.cells.shape == (0, 4)


def shuffled(image, gen):
    """``image`` with its labels > 0 permuted at random, and the permutation."""
    perm = np.concatenate([[0], gen.permutation(np.arange(1, image.max() + 1))])
    return perm[image], perm


def test_overlap_tracking_recovers_shuffled_labels(t1_pair):
    first, second, (c1, c2, c3, c4) = t1_pair
    gen = np.random.default_rng(7)
    frames, perms = zip(*(shuffled(f, gen) for f in (first, second, second)))
    movie = segment_movie(list(frames), pixel_size=1 / P, track="auto")  # detects overlap
    assert movie.tracking == "overlap"
    # the cell behind every track: the original label of its shuffled label, every frame
    identity = {}
    for f, perm in enumerate(perms):
        original = np.argsort(perm)[movie.labels[f]]
        for track_id, cell in zip(movie.ids[f].tolist(), original.tolist()):
            assert identity.setdefault(track_id, cell) == cell
    assert len(identity) == movie.tissues[0].n_cells  # no track lost or split
    # the T1, in track ids (those of the first frame are its shuffled labels)
    track_of = {cell: t for t, cell in identity.items()}
    assert as_pairs(movie.t1.cells) == [({track_of[c1 + 1], track_of[c2 + 1]},
                                         {track_of[c3 + 1], track_of[c4 + 1]})]


def test_tracked_labels_are_used_as_they_are(t1_pair):
    first, second, _ = t1_pair
    movie = segment_movie([first, second], pixel_size=1 / P, track="auto")
    assert movie.tracking == "label"
    for ids, labels in zip(movie.ids, movie.labels):
        np.testing.assert_array_equal(ids, labels)
    assert set(movie.ids[0].tolist()) == set(movie.ids[1].tolist())


def test_velocities_of_a_rigid_motion():
    tissue = vf.voronoi(60, noise=0.0, seed=2)
    step = np.array([0.05, -0.1])  # 1 and 2 pixels a frame (tracking by overlap needs
    # the cells to move much less than their size between frames)
    frames = []
    for k in range(3):
        moved = tissue.copy()
        moved.positions += k * step
        moved.box.wrap(moved.positions)
        frames.append(to_labels(moved, P))
    movie = segment_movie(frames, pixel_size=1 / P, frame_interval=0.5, track="overlap")
    for v in movie.velocities():
        v = v[np.all(np.isfinite(v), axis=1)]
        assert v.shape[0] > 30
        # every cell moves with the tissue: its pixels move by whole pixels, and its
        # polygon with them, but for the cells whose neighbours at the free boundary
        # differ between frames (within half a pixel a frame)
        exact = np.all(np.abs(v - step / 0.5) < 1e-9, axis=1)
        assert exact.mean() > 0.8
        assert np.abs(v - step / 0.5).max() < 0.5 / P / 0.5


def test_a_new_cell_gets_a_new_track():
    image = np.zeros((30, 30), dtype=np.int64)
    image[5:15, 5:15], image[5:15, 15:25], image[15:25, 5:25] = 1, 2, 3
    split = image.copy()
    split[15:25, 15:25] = 4  # cell 3 divides: its larger half keeps the track
    split[15:25, 5:16] = 3
    movie = segment_movie([image, split], track="overlap")
    assert sorted(movie.ids[0].tolist()) == [1, 2, 3]
    assert sorted(movie.ids[1].tolist()) == [1, 2, 3, 4]  # 4 = the next free id
    v = movie.velocities()
    assert np.isnan(v[1][movie.ids[1] == 4]).all()


def test_frames_from_stacks_folders_and_lists(tmp_path, t1_pair):
    import imageio.v3 as iio
    import tifffile

    first, second, _ = t1_pair
    stack = np.stack([first, second]).astype(np.uint16)
    tifffile.imwrite(tmp_path / "stack.tif", stack, photometric="minisblack")
    folder = tmp_path / "frames"
    folder.mkdir()
    for k, frame in enumerate(stack):
        iio.imwrite(folder / f"frame_{k:03d}.png", frame)
    (folder / "notes.txt").write_text("not a frame")
    for source in (tmp_path / "stack.tif", str(folder),
                   [folder / "frame_000.png", folder / "frame_001.png"], stack, list(stack)):
        frames = read_movie(source)
        assert len(frames) == 2
        for a, b in zip(frames, stack):
            np.testing.assert_array_equal(a, b)
    movie = segment_movie([folder / "frame_000.png", folder / "frame_001.png"], pixel_size=1 / P)
    assert movie.n_frames == 2 and movie.t1.step.tolist() == [1]
    with pytest.raises(ParameterError, match="holds no image"):
        read_movie(_empty(tmp_path))
    with pytest.raises(ParameterError, match="one shape"):
        segment_movie([first, first[:-3]], pixel_size=1 / P, track="overlap")
    with pytest.raises(ParameterError, match="frame 1: "):
        segment_movie([first, np.zeros_like(first)], pixel_size=1 / P)
    with pytest.raises(ParameterError, match="track"):
        segment_movie([first], track="nearest")


def _empty(tmp_path):
    folder = tmp_path / "empty"
    folder.mkdir()
    return folder


def test_a_drawn_t1_exactly():
    """Four cells drawn by hand: 1 and 2 share the middle edge, then 3 and 4 do."""
    from vertexflow.tissues.tracking import overlaps, t1_transitions
    from vertexflow.tissues.labels import segment

    before = np.zeros((40, 40), dtype=np.int64)
    before[:, :10], before[:, 30:] = 3, 4
    before[:20, 10:30], before[20:, 10:30] = 1, 2
    after = before.copy()
    after[18:22, 10:20], after[18:22, 20:30] = 3, 4
    a, b = segment(before, border="keep"), segment(after, border="keep")
    frame, cells, xy = t1_transitions([a.tissue, b.tissue], [a.labels, b.labels])
    assert frame.tolist() == [1]
    assert as_pairs(cells) == [({1, 2}, {3, 4})]
    np.testing.assert_allclose(xy, [[20.0, 20.0]], atol=1e-9)
    la, lb, shared = overlaps(before, after)
    table = {(int(x), int(y)): int(n) for x, y, n in zip(la, lb, shared)}
    assert table == {(1, 1): 360, (1, 3): 20, (1, 4): 20, (2, 2): 360, (2, 3): 20, (2, 4): 20,
                     (3, 3): 400, (4, 4): 400}
