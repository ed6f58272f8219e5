"""The half-edge mesh (Tissue, validate, from_polygons) and the builders."""

import numpy as np
import pytest

import reference as ref
import vertexflow as vf
from vertexflow.errors import MeshError
from vertexflow.mesh import compute_geometry


def _valid_tissues():
    return {
        "hexagonal": vf.hexagonal(shape=(6, 8), seed=1),
        "voronoi": vf.voronoi(50, seed=2),
        "sheared": ref.sheared(vf.voronoi(50, seed=3), 0.4),
        "single_cell": vf.single_cell(seed=4),
        "free_sheet": ref.free_square_sheet(3, seed=5),
    }


# --------------------------------------------------------------------------- invariants
@pytest.mark.parametrize("kind", ["hexagonal", "voronoi", "sheared", "single_cell", "free_sheet"])
def test_valid_tissues_pass_and_satisfy_invariants(kind):
    t = _valid_tissues()[kind]
    t.validate()
    h = np.arange(t.n_half_edges)
    assert np.all(t.he_twin[t.he_twin] == h) and np.all(t.he_twin != h)
    assert np.all(t.he_src[t.he_twin] == t.he_tgt)
    assert np.all(t.he_prev[t.he_next] == h) and np.all(t.he_next[t.he_prev] == h)
    assert np.all(t.he_src[t.he_next] == t.he_tgt)
    assert np.all(t.he_cell[t.he_next] == t.he_cell)
    euler = t.n_verts - t.n_edges + t.n_cells
    assert euler == (0 if t.box.periodic else 1)
    assert np.all(t.vertex_degrees() >= 2)
    # every cell polygon: unwrapped, first vertex in the box, consecutive vertices one edge apart
    geom = compute_geometry(t)
    for c in range(t.n_cells):
        verts, poly = t.cell_vertices(c), ref.cell_polygon(t, c)
        np.testing.assert_array_equal(poly[0], t.positions[verts[0]])
        d = t.box.displacement(t.positions[verts], poly)
        assert np.abs(d).max() < 1e-9  # each unwrapped point is an image of its vertex
        steps = np.linalg.norm(np.diff(np.vstack([poly, poly[:1]]), axis=0), axis=1)
        assert steps.max() < 0.5 * (min(t.box.Lx, t.box.Ly) if t.box.periodic else np.inf)
        assert ref.polygon_area(poly) == pytest.approx(geom.area[c], rel=1e-12)
    if t.box.periodic:
        assert geom.area.sum() == pytest.approx(t.box.area, rel=1e-12)
        assert np.all(t.he_cell >= 0)


def test_honeycomb_counts():
    t = vf.hexagonal(shape=(6, 8), seed=1)
    assert t.n_cells == 48
    assert t.n_verts == 2 * t.n_cells and t.n_edges == 3 * t.n_cells
    assert np.all(t.vertex_degrees() == 3)
    assert all(len(t.cell_vertices(c)) == 6 for c in range(t.n_cells))


def test_copy_is_deep():
    t = vf.voronoi(30, seed=1)
    c = t.copy()
    c.positions[0] += 0.1
    c.he_next[0] = 0
    assert not np.array_equal(c.positions, t.positions)
    t.validate()


def test_index_arrays_are_int32_whatever_they_are_built_from():
    t = vf.voronoi(30, seed=1)
    names = ("he_src", "he_tgt", "he_cell", "he_next", "he_prev", "he_twin", "cell_he")
    wide = vf.Tissue(t.positions, *(getattr(t, n).astype(np.int64) for n in names), box=t.box)
    for name in names:
        assert getattr(wide, name).dtype == vf.mesh.INDEX == np.int32
        assert np.array_equal(getattr(wide, name), getattr(t, name))
    assert wide.edges.dtype == np.int32
    wide.validate()
    # a tissue pickled by a version with int64 indices (the state pickle restores)
    old = vf.Tissue.__new__(vf.Tissue)
    state = {n: getattr(t, n).astype(np.int64) for n in names}
    state.update(positions=t.positions.copy(), box=t.box, _edges=t.edges.astype(np.int64))
    old.__setstate__(state)
    assert all(getattr(old, n).dtype == np.int32 for n in names) and old.edges.dtype == np.int32
    old.check_arrays()
    wide.he_next = wide.he_next.astype(np.int64)  # replaced after construction: refused
    with pytest.raises(MeshError, match="expected a C-contiguous int32"):
        wide.check_arrays()


def _broken_twin(t):
    t.he_twin[0] = t.he_twin[1]


def _broken_next(t):
    # point the first half-edge of cell 0 at a half-edge of another cell
    h = int(t.cell_he[0])
    other = int(np.flatnonzero(t.he_cell == 1)[0])
    t.he_next[h] = other


def _broken_prev(t):
    h = int(t.cell_he[0])
    t.he_prev[int(t.he_next[h])] = int(t.he_next[int(t.he_next[h])])


def _clockwise(t):
    # mirror x: same topology, every cell now runs clockwise
    t.positions = np.ascontiguousarray(np.c_[t.box.Lx - t.positions[:, 0], t.positions[:, 1]])
    t.positions[:, 0] %= t.box.Lx


def _extra_vertex(t):
    # an isolated vertex: V - E + F = 1 on the torus
    t.positions = np.vstack([t.positions, [[0.5, 0.5]]])


def _nan_position(t):
    t.positions[7] = [np.nan, 1.0]


def _inf_position(t):
    t.positions[3, 1] = np.inf


def _double_cover(t):
    # the same honeycomb in a box of half the width: every point is covered twice, all cells
    # stay counterclockwise and edges short, V - E + F is still 0
    t.box = vf.Box.periodic_box(t.box.Lx / 2, t.box.Ly)
    t.positions[:, 0] %= t.box.Lx


def _foreign_cell_he(t):
    t.cell_he[0] = int(np.flatnonzero(t.he_cell == 1)[0])


def _index_out_of_range(t):
    t.he_src[0] = t.n_verts


def _truncated_array(t):
    t.he_prev = t.he_prev[:-1]


def _two_cycles(t):
    # the last cell's half-edges given to cell 0, which then has two boundary cycles
    last = t.n_cells - 1
    t.he_cell[t.he_cell == last] = 0
    t.cell_he = t.cell_he[:-1].copy()


def _self_loop(t):
    # a half-edge from a vertex to itself (and its twin), nothing else changed
    h = 0
    tw = int(t.he_twin[h])
    t.he_tgt[h] = t.he_src[h]
    t.he_src[tw] = t.he_src[h]


CORRUPTIONS = [
    (_broken_twin, "twin of twin"),
    (_broken_next, "next"),
    (_broken_prev, r"prev\[next\[h\]\] != h"),
    (_clockwise, "counterclockwise"),
    (_extra_vertex, r"Euler characteristic V - E \+ F = .* = 1; expected 0"),
    (_nan_position, "non-finite position"),
    (_inf_position, "non-finite position"),
    (_double_cover, "cell areas sum to .* but the box area is .*overlap"),
    (_foreign_cell_he, r"cell_he\[0\] is a half-edge of another cell"),
    (_index_out_of_range, "he_src holds indices outside"),
    (_truncated_array, r"he_prev.shape = .*; expected"),
    (_self_loop, "twin does not run backwards|joins a vertex to itself|next does not start"),
    (_two_cycles, r"cell 0: its next-cycle visits 6 half-edges but 12 .*not one closed cycle"),
]


@pytest.mark.parametrize("corrupt,match", CORRUPTIONS, ids=[c.__name__[1:] for c, _ in CORRUPTIONS])
def test_validate_names_the_broken_invariant(corrupt, match):
    original = vf.hexagonal(shape=(8, 6), seed=3)
    t = original.copy()
    corrupt(t)
    with pytest.raises(vf.MeshError, match=match):
        t.validate()
    original.validate()  # the corruption did not leak into the original


def test_validate_free_sheet_euler_and_orientation():
    t = ref.free_square_sheet(2, seed=1)
    bad = t.copy()
    _extra_vertex(bad)
    with pytest.raises(vf.MeshError, match=r"= 2; expected 1 for a free sheet"):
        bad.validate()
    bad = t.copy()
    bad.positions = np.ascontiguousarray(bad.positions * [-1.0, 1.0])
    with pytest.raises(vf.MeshError, match="counterclockwise"):
        bad.validate()


def test_validate_rejects_edges_longer_than_half_the_box():
    t = vf.hexagonal(shape=(4, 4), noise=0.0)
    bad = t.copy()
    bad.box = vf.Box.periodic_box(t.box.Lx * 0.6, t.box.Ly * 0.6)
    with pytest.raises(vf.MeshError, match=r"length .* >= half the box .*minimum images"):
        bad.validate()


# --------------------------------------------------------------------------- from_polygons
SQUARE = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
TWO_SQUARES = (np.array([[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]], dtype=float),
               [[0, 1, 4, 3], [1, 2, 5, 4]])


def test_from_polygons_builds_a_free_two_cell_sheet():
    pos, polys = TWO_SQUARES
    t = vf.Tissue.from_polygons(pos, polys)
    assert (t.n_verts, t.n_edges, t.n_cells) == (6, 7, 2)
    np.testing.assert_allclose(vf.cell_areas(t), [1.0, 1.0])
    assert np.sum(t.he_cell == -1) == 6  # one boundary half-edge per outer edge


@pytest.mark.parametrize("positions,cells,box,match", [
    (SQUARE, [[0, 1]], None, "cell 0 has 2 vertices; a cell needs at least 3"),
    (SQUARE, [[0, 1, 2, 4]], None, r"cell 0 refers to vertex 4; valid indices are 0\.\.3"),
    (SQUARE, [[0, 1, -1]], None, "refers to vertex -1"),
    (SQUARE, [[0, 1, 1, 2]], None, "lists a vertex twice"),
    (SQUARE, [[0, 3, 2, 1]], None, "counterclockwise"),
    (TWO_SQUARES[0], [[0, 1, 4, 3], [1, 4, 5, 2]], None,
     "appears in two cells .* not counterclockwise"),
    (SQUARE, [[0, 1, 2, 3]], vf.Box.periodic_box(4.0, 4.0), "shared by two cells"),
    (SQUARE.ravel(), [[0, 1, 2]], None, r"positions.shape = \(8,\); expected \(n_verts, 2\)"),
    (SQUARE, [], None, "no cells given"),
])
def test_from_polygons_errors_are_clear(positions, cells, box, match):
    with pytest.raises(vf.MeshError, match=match):
        vf.Tissue.from_polygons(positions, cells, box)


def test_from_arrays_periodic_roundtrip():
    t = vf.voronoi(30, seed=8)
    cells = [t.cell_vertices(c) for c in range(t.n_cells)]
    t2 = vf.from_arrays(t.positions, cells, box_size=(t.box.Lx, t.box.Ly))
    np.testing.assert_allclose(vf.cell_areas(t2), vf.cell_areas(t), rtol=1e-13)
    with pytest.raises(vf.ParameterError, match="box side Lx"):
        vf.from_arrays(t.positions, cells, box_size=(-1.0, t.box.Ly))


# --------------------------------------------------------------------------- builders
def _best_honeycomb_aspect(n):
    """Independent enumeration: Lx/Ly = nx sqrt(3) R / (1.5 R ny), nx ny = n, ny even."""
    options = [nx * np.sqrt(3) / (1.5 * (n // nx)) for nx in range(1, n + 1)
               if n % nx == 0 and (n // nx) % 2 == 0]
    return min(options, key=lambda a: abs(np.log(a)))


def test_hexagonal_1000():
    t = vf.hexagonal(1000, seed=1)
    assert t.n_cells == 1000
    assert t.box.area == pytest.approx(1000.0, rel=1e-12)
    assert vf.cell_areas(t).mean() == pytest.approx(1.0, rel=1e-12)
    assert np.all(t.vertex_degrees() == 3)
    aspect = t.box.Lx / t.box.Ly
    # The brief asked for 0.8 <= Lx/Ly <= 1.25, but no periodic honeycomb of 1000 regular
    # hexagons achieves it: Lx/Ly = (2/sqrt3) nx/ny with nx ny = 1000 and ny even allows
    # only ..., 0.289, 0.722, 2.887, ... (the rotated honeycomb gives 1.386).  We therefore
    # require the best achievable aspect (0.722) and a looser bound that states so.
    assert aspect == pytest.approx(_best_honeycomb_aspect(1000), rel=1e-12)
    assert 1 / 1.4 < aspect < 1.4


@pytest.mark.parametrize("n", [400, 48, 1024])
def test_hexagonal_near_square_when_possible(n):
    t = vf.hexagonal(n, noise=0.0)
    assert t.n_cells == n
    aspect = t.box.Lx / t.box.Ly
    assert aspect == pytest.approx(_best_honeycomb_aspect(n), rel=1e-12)
    assert 0.8 <= aspect <= 1.25
    np.testing.assert_allclose(vf.cell_areas(t), 1.0, atol=1e-12)


def test_hexagonal_impossible_count_suggests_alternatives():
    try:
        with pytest.raises(vf.ParameterError, match=r"n_cells = 997 .*try one of \d+") as err:
            vf.hexagonal(997)
    except RecursionError:  # reported as a plain failure instead of a 1000-frame traceback
        pytest.fail("vf.hexagonal(997) raised RecursionError instead of ParameterError: "
                    "builders.hexagonal_shape -> _has_good_shape -> hexagonal_shape recurses "
                    "while building the list of suggested cell counts")
    suggested = [int(s) for s in str(err.value).split("try one of ")[1].split(",")[0:1]]
    assert vf.hexagonal(suggested[0], noise=0.0).n_cells == suggested[0]


def test_hexagonal_bad_shape_is_refused():
    with pytest.raises(vf.ParameterError, match="ny must be even"):
        vf.hexagonal(shape=(4, 5))
    with pytest.raises(vf.ParameterError, match="noise"):
        vf.hexagonal(shape=(4, 4), noise=-0.1)


def test_hexagonal_noise_is_reproducible_and_sized():
    a = vf.hexagonal(shape=(10, 10), seed=5)
    b = vf.hexagonal(shape=(10, 10), seed=5)
    c = vf.hexagonal(shape=(10, 10), seed=6)
    exact = vf.hexagonal(shape=(10, 10), noise=0.0)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.allclose(a.positions, c.positions)
    d = exact.box.displacement(exact.positions, a.positions)
    assert 0.007 < d.std() < 0.013  # Gaussian noise of standard deviation 0.01 per coordinate


def test_voronoi_reproducible_three_fold_unit_mean_area():
    a = vf.voronoi(200, seed=42)
    b = vf.voronoi(200, seed=42)
    c = vf.voronoi(200, seed=43)
    np.testing.assert_array_equal(a.positions, b.positions)
    for name in ("he_src", "he_tgt", "he_next", "he_twin", "he_cell", "cell_he"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.n_verts != c.n_verts or not np.allclose(a.positions, c.positions)
    assert a.n_cells == 200
    assert np.all(a.vertex_degrees() == 3)
    assert a.n_verts == 2 * a.n_cells  # 3-fold vertices on a torus
    areas = vf.cell_areas(a)
    assert areas.mean() == pytest.approx(1.0, rel=1e-12)
    assert areas.std() > 0.1  # a random tessellation, not a crystal
    assert a.box.Lx == pytest.approx(a.box.Ly)
    aspect = vf.voronoi(100, seed=1, aspect=2.0)
    assert aspect.box.Lx / aspect.box.Ly == pytest.approx(2.0)
    assert aspect.box.area == pytest.approx(100.0)


def test_single_cell_area_within_noise():
    t = vf.single_cell(seed=1)
    assert t.n_cells == 1 and t.n_verts == 6 and not t.box.periodic
    # noise 0.01 per coordinate moves the area by ~ 0.01 * P / sqrt(6) ~ 0.015
    assert abs(vf.cell_areas(t)[0] - 1.0) < 0.06
    np.testing.assert_array_equal(t.positions, vf.single_cell(seed=1).positions)
    sq = vf.single_cell(n_sides=4, area=2.5, noise=0.0)
    assert vf.cell_areas(sq)[0] == pytest.approx(2.5, rel=1e-13)
    with pytest.raises(vf.ParameterError):
        vf.single_cell(n_sides=2)


# --------------------------------------------------------------------------- issue 9, defect 13
def test_public_functions_check_the_arrays_before_a_kernel_runs():
    t = vf.hexagonal(100, seed=1)
    model = vf.VertexModel()
    short = t.copy()
    short.positions = short.positions[:-5].copy()
    with pytest.raises(MeshError, match="he_src holds indices outside"):
        model.forces(short)
    scrambled = t.copy()
    scrambled.he_next = np.random.default_rng(0).permutation(scrambled.he_next)
    with pytest.raises(MeshError, match="next does not start"):
        model.forces(scrambled)
    floats = t.copy()
    floats.positions = floats.positions.astype(np.float32)
    with pytest.raises(MeshError, match="expected a C-contiguous float64"):
        vf.cell_areas(floats)
    with pytest.raises(MeshError, match="the geometry holds"):
        model.forces(t, vf.compute_geometry(vf.hexagonal(36, seed=1)))


def test_from_arrays_refuses_float_indices_and_self_intersecting_cells():
    with pytest.raises(MeshError, match="vertex index 2.7; expected integers"):
        vf.from_arrays([[0, 0], [1, 0], [0, 1]], [[0, 1, 2.7]])
    with pytest.raises(MeshError, match="intersects itself"):
        vf.from_arrays([[0, 0], [2, 0], [2, 2], [1, -1], [0, 2]], [[0, 1, 2, 3, 4]])


def _first(mask) -> int:
    return int(np.flatnonzero(mask)[0])


def _link_corruptions():
    """(name, corrupt(t), expected message(t)) for every check of LINK_FAILURES, each
    failing alone; the expected half-edge is found by the check's NumPy definition."""
    def index_of(t):
        return np.arange(t.n_half_edges)

    def set_at(name, i, value):
        def corrupt(t):
            getattr(t, name)[i] = value(t)
        return corrupt

    return [
        ("he_src", set_at("he_src", 5, lambda t: t.n_verts),
         lambda t: f"he_src holds indices outside 0..{t.n_verts - 1}"),
        ("he_tgt", set_at("he_tgt", 7, lambda t: -1),
         lambda t: f"he_tgt holds indices outside 0..{t.n_verts - 1}"),
        ("he_next", set_at("he_next", 3, lambda t: t.n_half_edges),
         lambda t: f"he_next holds indices outside 0..{t.n_half_edges - 1}"),
        ("he_prev", set_at("he_prev", 9, lambda t: -2),
         lambda t: f"he_prev holds indices outside 0..{t.n_half_edges - 1}"),
        ("he_twin", set_at("he_twin", 4, lambda t: t.n_half_edges + 3),
         lambda t: f"he_twin holds indices outside 0..{t.n_half_edges - 1}"),
        ("cell_he", set_at("cell_he", 2, lambda t: t.n_half_edges),
         lambda t: f"cell_he holds indices outside 0..{t.n_half_edges - 1}"),
        ("he_cell", set_at("he_cell", 6, lambda t: t.n_cells),
         lambda t: f"he_cell holds values outside -1..{t.n_cells - 1}"),
        ("twin of twin", set_at("he_twin", 40, lambda t: t.he_twin[12]),
         lambda t: f"half-edge {_first(t.he_twin[t.he_twin] != index_of(t))}: twin of twin "
                   "is not the half-edge itself"),
        ("src of next", set_at("he_tgt", 33, lambda t: (t.he_tgt[33] + 1) % t.n_verts),
         lambda t: f"half-edge {_first(t.he_src[t.he_next] != t.he_tgt)}: next does not "
                   "start where the half-edge ends (src[next] != tgt)"),
        ("prev of next", set_at("he_prev", 21, lambda t: t.he_prev[22]),
         lambda t: f"half-edge {_first(t.he_prev[t.he_next] != index_of(t))}: "
                   "prev[next[h]] != h"),
        ("cell of next", set_at("he_cell", 50, lambda t: (t.he_cell[50] + 1) % t.n_cells),
         lambda t: f"half-edge {_first(t.he_cell[t.he_next] != t.he_cell)}: next leaves "
                   "the cell (cell[next] != cell)"),
        ("edge list", lambda t: t.__dict__.__setitem__(
            "_edges", np.where(np.arange(t.n_edges) == 8, t.he_twin[t.edges], t.edges)),
         lambda t: "the edge list does not match the twins (rebuild the tissue)"),
    ]


@pytest.mark.parametrize("name, corrupt, message", _link_corruptions(),
                         ids=[c[0] for c in _link_corruptions()])
def test_every_link_check_names_its_first_failure(name, corrupt, message):
    """The one-kernel checks of check_arrays (vertexflow._kernels.links) give the message,
    and the first failing half-edge, of the check's NumPy definition."""
    from vertexflow._kernels.links import LINK_FAILURES

    assert len(_link_corruptions()) == len(LINK_FAILURES), "a check without its corruption"
    t = vf.hexagonal(30, seed=1)
    t.check_arrays()
    corrupt(t)
    expected = message(t)
    with pytest.raises(MeshError) as caught:
        t.check_arrays()
    assert str(caught.value) == expected
