"""Tissues from segmented microscopy (label images), and label images from tissues.

A *label image* is a 2D integer array in which every cell is the set of pixels holding
its label (> 0) and 0 marks what is not a cell: the background around the tissue, or the
membranes of a skeleton segmentation (Tissue Analyzer / EPySeg ``handCorrection.tif``,
read with :func:`read_labels` ``skeleton=True``).  Cellpose masks (cells touching, no
membrane pixels) are label images as they are.

:func:`from_labels` turns one into a vertex-model :class:`~vertexflow.mesh.Tissue` with a
free boundary (docs/labels.md):

1. *cleaning* (:func:`clean_labels`): zero-valued lines at most ``max_gap`` pixels wide
   (membranes) are given to the nearest cells; cells touching the image edge are dropped
   (``border="drop"``, they are cut by the field of view) or kept (``"keep"``); every
   label is made one 4-connected region without holes, holes in the tissue are filled,
   pixels touching only diagonally are joined or separated (no "checkerboard" corners),
   and the largest connected group of cells is kept;
2. *junctions*: the cell boundaries are the cracks between pixels of different labels;
   a pixel corner where three or more labels meet (the background counting as one) is a
   junction, a vertex shared by every cell around it (tri- or higher-cellular);
3. *edges*: straight segments between junctions, as in the vertex model; on the free
   boundary (cells against the background) the cracks are followed within
   ``LABELS_BOUNDARY_TOLERANCE`` pixels (Douglas-Peucker), giving extra 2-fold vertices;
   a cell with fewer than three vertices, or with its vertices on one line, gets the
   corner of its outline farthest from their chords;
4. *sub-pixel junctions*: each junction is moved to the least-squares intersection
   of the straight lines fitted to the boundary segments that meet there (the straight
   edges of the vertex model), if that lies within 1.5 pixels of its corner (and folds
   no tiny cell: those keep their pixel corners).

Coordinates: pixel ``(row, col)`` covers ``col <= x / s <= col + 1`` and
``row <= y / s <= row + 1`` for the pixel size ``s``: x runs along columns and y along
rows, from the image's top-left corner, so that ``imshow(image, origin="lower")`` draws
the image as vertexflow's plots draw the tissue.  Lengths are in the image's unit (the
unit of ``pixel_size``), areas in its square.

:func:`to_labels` is the inverse, a rasteriser (for tests and synthetic data): every
pixel gets the label ``c + 1`` of the cell ``c`` containing its centre.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..defaults import LABELS_BOUNDARY_TOLERANCE, LABELS_MAX_GAP
from ..errors import MeshError, ParameterError
from ..mesh import Box, Tissue, cell_polygons
from ..validation import require_choice, require_integer, require_number

#: The treatments of the cells that touch the image edge (``border=``).
BORDERS = ("drop", "keep")
#: Image files read with tifffile (others with imageio).
TIFF_SUFFIXES = (".tif", ".tiff")
#: The files of a folder of frames that are read (:func:`vertexflow.tissues.tracking.read_movie`).
IMAGE_SUFFIXES = TIFF_SUFFIXES + (".png",)
#: Largest distance, in pixels, a junction moves from its pixel corner when refined.
MAX_JUNCTION_SHIFT = 1.5
#: Fewest boundary cracks a segment needs for its line to refine a junction.
MIN_FIT_CRACKS = 3
#: Most rounds of the cleaning (each round repairs what the previous one changed).
MAX_CLEANING_ROUNDS = 50


class Segmented(NamedTuple):
    """A label image as a tissue: ``tissue``, the image ``label`` of each of its cells
    (``labels[c]`` for cell ``c``, increasing), and the cleaned label image ``image``
    (each cell's pixels, 0 elsewhere) that the tissue was traced from."""

    tissue: Tissue
    labels: np.ndarray
    image: np.ndarray


def from_labels(label_image, pixel_size: float = 1.0, border: str = "drop",
                max_gap: int = LABELS_MAX_GAP) -> Tissue:
    """The vertex-model tissue of a 2D label image (see the module docstring).

    Parameters
    ----------
    label_image : (rows, cols) integer array
        Cell labels > 0; 0 for background and membrane pixels.
    pixel_size : float
        Side of a pixel in the unit lengths are to have (e.g. micrometres).
    border : {"drop", "keep"}
        Cells touching the image edge are dropped (default) or kept as a free boundary
        along the edge.
    max_gap : int
        Zero-valued lines at most this many pixels wide are membranes, given to the cells
        on either side (0: none are).

    Returns a :class:`~vertexflow.mesh.Tissue` with a free boundary (no box), checked by
    :meth:`~vertexflow.mesh.Tissue.validate`; cell ``c`` is the ``c``-th label in increasing
    order (:func:`segment` also returns the labels).
    """
    return segment(label_image, pixel_size, border, max_gap).tissue


def segment(label_image, pixel_size: float = 1.0, border: str = "drop",
            max_gap: int = LABELS_MAX_GAP) -> Segmented:
    """:func:`from_labels` with the label of every cell and the cleaned image
    (a :class:`Segmented`)."""
    image = checked_labels(label_image)
    pixel_size = require_number("pixel_size", pixel_size, minimum=0, strict=True)
    require_choice("border", border, BORDERS)
    max_gap = require_integer("max_gap", max_gap, 0)
    image = clean_labels(image, border, max_gap)
    if not image.any():
        raise ParameterError(
            f"no cell is left of the {label_image.shape[0]} x {label_image.shape[1]} label "
            "image after dropping the cells at the image edge; use border='keep'"
        )
    positions, cells, labels = _trace(image)
    try:
        tissue = Tissue.from_polygons(positions * pixel_size, cells, Box.free())
    except MeshError as exc:
        raise MeshError(f"the label image gives no valid tissue ({exc}); please report it "
                        "with the image") from None
    return Segmented(tissue, labels, image)


# ---------------------------------------------------------------------- reading
def checked_labels(label_image) -> np.ndarray:
    """``label_image`` as an int64 array, refused with a clear message unless it is a
    non-empty 2D array of non-negative integers."""
    image = np.asarray(label_image)
    if image.ndim != 2:
        hint = (" (a stack of frames: give one frame, or use vertexflow.tissues.tracking."
                "segment_movie)" if image.ndim == 3 else "")
        raise ParameterError(f"label_image.shape = {image.shape}; expected a 2D image "
                             f"(rows, cols){hint}")
    if image.dtype == bool:
        raise ParameterError("label_image is a boolean mask; expected integer labels: label "
                             "its cells first (skimage.measure.label), or read a membrane "
                             "skeleton with read_labels(path, skeleton=True)")
    if image.dtype.kind not in "iu":
        raise ParameterError(f"label_image has dtype {image.dtype}; expected integer labels "
                             "(segment an intensity or probability image first; labels stored "
                             "as floats: convert with .astype(int))")
    if image.size == 0 or not image.any():
        raise ParameterError(f"the label image ({image.shape[0]} x {image.shape[1]}) holds no "
                             "cell: every pixel is 0")
    if image.min() < 0:
        raise ParameterError(f"the label image holds the negative label {int(image.min())}; "
                             "expected labels >= 0 (0: no cell)")
    return image.astype(np.int64)


def read_image(path) -> np.ndarray:
    """The pixels of the image file ``path`` (TIFF through tifffile, any other format
    through imageio): a 2D image, or a 3D stack of frames (frames first)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f"{str(path)!r} is not a file; give the path of a label image "
                             "(TIFF or PNG)")
    try:
        if path.suffix.lower() in TIFF_SUFFIXES:
            import tifffile

            data = tifffile.imread(path)
        else:
            import imageio.v3 as iio

            data = iio.imread(path)
    except Exception as exc:  # each reader raises its own kinds of errors on a bad file
        raise ParameterError(f"cannot read {str(path)!r} as an image ({type(exc).__name__}: "
                             f"{exc}); give a TIFF or PNG label image") from None
    data = np.asarray(data)
    if data.ndim == 3 and data.shape[-1] in (3, 4) and path.suffix.lower() not in TIFF_SUFFIXES:
        raise ParameterError(f"{str(path)!r} is a colour image; expected a label image (one "
                             "integer per pixel)")
    return np.squeeze(data)


def labels_from_skeleton(image) -> np.ndarray:
    """The label image of a membrane skeleton (Tissue Analyzer / EPySeg
    ``handCorrection.tif``): bright membranes (the larger of the two pixel values) on a
    dark background; cells are the 4-connected dark regions (4-connected, so that a
    1-pixel diagonal membrane separates them), membranes get 0."""
    from skimage.measure import label

    image = np.asarray(image)
    values = np.unique(image)
    if image.ndim != 2 or values.size != 2:
        raise ParameterError(f"a skeleton image has two pixel values (membranes and cells) "
                             f"but this one has {values.size} ({image.ndim}D); give the binary "
                             "membrane image (e.g. handCorrection.tif)")
    return label(image == values[0], connectivity=1, background=0).astype(np.int64)


def read_labels(path, skeleton: bool = False) -> np.ndarray:
    """The label image (or stack of them) in the file ``path``; ``skeleton=True`` reads a
    binary membrane skeleton (:func:`labels_from_skeleton`, frame by frame)."""
    data = read_image(path)
    if skeleton:
        if data.ndim == 3:
            return np.stack([labels_from_skeleton(frame) for frame in data])
        return labels_from_skeleton(data)
    if data.dtype.kind not in "iu":
        raise ParameterError(f"{str(path)!r} holds pixels of dtype {data.dtype}; expected "
                             "integer labels (a membrane skeleton: pass skeleton=True, "
                             "--skeleton on the command line)")
    return data


# ---------------------------------------------------------------------- cleaning
def clean_labels(image, border: str = "drop", max_gap: int = LABELS_MAX_GAP) -> np.ndarray:
    """The label image made traceable (step 1 of the module docstring): a copy in which
    membranes are filled, border cells dropped (``border="drop"``), every label is one
    simply connected, 4-connected region, no two pixels of a label (or of the background)
    touch only diagonally across a corner of two other pixels, the background has no
    holes, and only the largest group of touching cells is left."""
    from scipy import ndimage
    from skimage.segmentation import expand_labels

    lab = checked_labels(image).copy()
    require_choice("border", border, BORDERS)
    max_gap = require_integer("max_gap", max_gap, 0)
    if max_gap:
        zero = lab == 0
        side = max_gap + 1  # a square of this side fits in no line up to max_gap wide
        padded = np.pad(zero, side, mode="edge")
        wide = ndimage.binary_opening(padded, np.ones((side, side), bool))[side:-side, side:-side]
        thin = zero & ~wide
        if thin.any():
            lab[thin] = expand_labels(lab, distance=max_gap + 1)[thin]
    if border == "drop":
        edge = np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]]))
        lab[np.isin(lab, edge[edge > 0])] = 0
    for _ in range(MAX_CLEANING_ROUNDS):
        if not lab.any():
            return lab
        changed = _one_region_per_label(lab)
        changed |= _fill_holes(lab)
        changed |= _separate_diagonals(lab)
        if not changed:
            break
    else:
        raise MeshError(f"the label image could not be cleaned in {MAX_CLEANING_ROUNDS} rounds; "
                        "please report it with the image")
    _keep_largest_tissue(lab)
    return lab


def _one_region_per_label(lab: np.ndarray) -> bool:
    """Keep only the largest 4-connected region of every label (the others become 0)."""
    from skimage.measure import label

    regions = label(lab, background=0, connectivity=1)
    n_regions = int(regions.max())
    label_of = np.zeros(n_regions + 1, dtype=np.int64)
    label_of[regions.ravel()] = lab.ravel()
    if np.unique(label_of[1:]).size == n_regions:
        return False
    size = np.bincount(regions.ravel(), minlength=n_regions + 1)
    by_size = np.argsort(-size[1:], kind="stable") + 1
    _, first = np.unique(label_of[by_size], return_index=True)
    keep = np.zeros(n_regions + 1, dtype=bool)
    keep[by_size[first]] = True
    lab[~keep[regions]] = 0
    return True


def _fill_holes(lab: np.ndarray) -> bool:
    """Give holes of the background inside the tissue to the nearest cells, and
    everything a cell encloses (other cells included) to that cell."""
    from scipy import ndimage
    from skimage.segmentation import expand_labels

    changed = False
    zero_regions, n = ndimage.label(lab == 0)
    if n:
        edge = np.unique(np.concatenate([zero_regions[0], zero_regions[-1],
                                         zero_regions[:, 0], zero_regions[:, -1]]))
        holes = (zero_regions > 0) & ~np.isin(zero_regions, edge)
        if holes.any():
            lab[holes] = expand_labels(lab, distance=max(lab.shape))[holes]
            changed = True
    euler = _euler_numbers(lab)
    present = np.bincount(lab.ravel(), minlength=euler.size) > 0
    holed = np.flatnonzero((euler < 1) & present)
    holed = holed[holed > 0]
    if holed.size:
        boxes = ndimage.find_objects(lab)
        for label in holed.tolist():
            window = lab[boxes[label - 1]]
            mine = window == label
            window[ndimage.binary_fill_holes(mine) & ~mine] = label
        changed = True
    return changed


def _euler_numbers(lab: np.ndarray) -> np.ndarray:
    """The Euler characteristic V - E + F of every label's pixels (closed unit squares),
    by label: 1 for a region without holes, 1 - h for one with h holes (a label that is
    one region)."""
    P = np.pad(lab, 1)
    n = int(P.max()) + 1
    faces = np.bincount(P.ravel(), minlength=n)
    edges = np.zeros(n, dtype=np.int64)
    for a, b in ((P[:-1, :], P[1:, :]), (P[:, :-1], P[:, 1:])):  # the two sides of each edge
        edges += np.bincount(a.ravel(), minlength=n) + np.bincount(b.ravel(), minlength=n)
        same = a == b
        edges -= np.bincount(a[same], minlength=n)
    blocks = np.sort(np.stack([P[:-1, :-1], P[:-1, 1:], P[1:, :-1], P[1:, 1:]]), axis=0)
    distinct = np.concatenate([blocks[:1], np.where(blocks[1:] != blocks[:-1], blocks[1:], -1)])
    corners = np.bincount(distinct[distinct >= 0], minlength=n)
    return corners - edges + faces


def _separate_diagonals(lab: np.ndarray) -> bool:
    """Remove every 2 x 2 block whose diagonal pixels hold one value and whose other two
    pixels hold others (the boundary of that value would pass the corner twice): a cell
    diagonal is joined through its upper-right (or upper-left) pixel, a background
    diagonal is cut by giving one of its pixels to a neighbouring cell."""
    a, b, c, d = lab[:-1, :-1], lab[:-1, 1:], lab[1:, :-1], lab[1:, 1:]
    main = (a == d) & (b != a) & (c != a)
    if main.any():
        i, j = np.nonzero(main)
        cell = a[i, j] > 0
        lab[i[cell], j[cell] + 1] = a[i[cell], j[cell]]      # join through b
        lab[i[~cell], j[~cell]] = b[i[~cell], j[~cell]]      # cut: a takes b's label
        return True
    anti = (b == c) & (a != b) & (d != b)
    if anti.any():
        i, j = np.nonzero(anti)
        cell = b[i, j] > 0
        lab[i[cell], j[cell]] = b[i[cell], j[cell]]          # join through a
        lab[i[~cell], j[~cell] + 1] = a[i[~cell], j[~cell]]  # cut: b takes a's label
        return True
    return False


def _keep_largest_tissue(lab: np.ndarray) -> None:
    """Keep the largest group of cells connected through shared boundaries."""
    from scipy import ndimage

    groups, n = ndimage.label(lab > 0)
    if n > 1:
        size = np.bincount(groups.ravel())
        size[0] = 0
        lab[groups != np.argmax(size)] = 0


# ---------------------------------------------------------------------- tracing
def _trace(lab: np.ndarray):
    """``(positions (n, 2) in pixels, cells (vertex indices, counterclockwise), labels)``
    of a cleaned label image (steps 2-4 of the module docstring)."""
    P = np.pad(lab, 1)
    H2, W2 = P.shape
    stride = W2 + 1  # corner (i, j), at x = j - 1, y = i - 1, has the index i * stride + j

    # half-cracks: every pixel side between two labels, once for each side, directed with
    # its label on the left (counterclockwise around the label)
    r, c = np.nonzero(P[:, :-1] != P[:, 1:])           # between (r, c) and (r, c + 1)
    v_lo, v_hi = r * stride + c + 1, (r + 1) * stride + c + 1
    v_left, v_right = P[r, c], P[r, c + 1]
    r2, c2 = np.nonzero(P[:-1, :] != P[1:, :])         # between (r, c) and (r + 1, c)
    h_lo, h_hi = (r2 + 1) * stride + c2, (r2 + 1) * stride + c2 + 1
    h_top, h_bottom = P[r2, c2], P[r2 + 1, c2]
    cell = np.concatenate([v_left, v_right, h_bottom, h_top])
    other = np.concatenate([v_right, v_left, h_top, h_bottom])
    start = np.concatenate([v_lo, v_hi, h_lo, h_hi])
    end = np.concatenate([v_hi, v_lo, h_hi, h_lo])
    inner = cell > 0
    cell, other, start, end = cell[inner], other[inner], start[inner], end[inner]

    # junctions: corners with three or more labels around them
    blocks = np.sort(np.stack([P[:-1, :-1], P[:-1, 1:], P[1:, :-1], P[1:, 1:]]), axis=0)
    n_labels = 1 + np.count_nonzero(np.diff(blocks, axis=0), axis=0)
    is_vertex = np.zeros((H2 + 1) * stride, dtype=bool)
    ii, jj = np.nonzero(n_labels >= 3)
    is_vertex[(ii + 1) * stride + jj + 1] = True
    is_junction = is_vertex.copy()

    # the boundary cycle of every cell, in order (list ranking by pointer jumping)
    n_corners = is_vertex.size
    key = cell * n_corners + start
    order = np.argsort(key, kind="stable")
    cell, other, start, end, key = cell[order], other[order], start[order], end[order], key[order]
    succ = np.searchsorted(key, cell * n_corners + end)
    if np.any(succ >= key.size) or np.any(key[np.minimum(succ, key.size - 1)]
                                           != cell * n_corners + end):
        raise MeshError("a cell boundary of the cleaned label image is not closed; please "
                        "report it with the image")
    labels, first, length = np.unique(cell, return_index=True, return_counts=True)
    group = np.repeat(np.arange(labels.size), length)
    is_first = np.zeros(key.size, dtype=bool)
    is_first[first] = True
    last = np.flatnonzero(is_first[succ])               # the cracks before each first one
    nxt = succ.copy()
    nxt[last] = last
    dist = np.ones(key.size, dtype=np.int64)
    dist[last] = 0
    while np.any(nxt[nxt] != nxt):
        dist, nxt = dist + dist[nxt], nxt[nxt]
    dist = dist + dist[nxt]  # the last jump (nxt points at a terminal, whose dist is 0)
    rank = length[group] - 1 - dist
    walk = np.lexsort((rank, group))
    start, other = start[walk], other[walk]
    x = (start % stride - 1).astype(np.float64)
    y = (start // stride - 1).astype(np.float64)
    crack_mid = np.stack([(x + (end[walk] % stride - 1)) / 2,
                          (y + (end[walk] // stride - 1)) / 2], axis=1)
    bounds = np.append(first, key.size)

    # free boundary: follow the cracks within the tolerance (marks extra vertices)
    free = (np.add.reduceat((other == 0).astype(np.int64), first) > 0) \
        | (np.add.reduceat(is_vertex[start].astype(np.int64), first) == 0)
    for k in np.flatnonzero(free).tolist():
        s, e = bounds[k], bounds[k + 1]
        _mark_free_boundary(start[s:e], other[s:e], x[s:e], y[s:e], is_vertex)
    # every cell needs three vertices spanning an area: add the corner farthest from the
    # chord of its run of cracks (a 2-fold vertex shared with the neighbour on that run)
    for k in np.flatnonzero(_flat_cells(is_vertex[start], x, y, group, labels.size)).tolist():
        s, e = bounds[k], bounds[k + 1]
        while (np.count_nonzero(is_vertex[start[s:e]]) < 3
               or _signed_area(np.stack([x[s:e], y[s:e]], axis=1)[is_vertex[start[s:e]]]) <= 0):
            is_vertex[start[s + _farthest_corner(is_vertex[start[s:e]], x[s:e], y[s:e])]] = True

    vertex_corner = np.flatnonzero(is_vertex)
    index_of = np.full(n_corners, -1, dtype=np.int64)
    index_of[vertex_corner] = np.arange(vertex_corner.size)
    positions = np.stack([vertex_corner % stride - 1, vertex_corner // stride - 1],
                         axis=1).astype(np.float64)
    on_vertex = is_vertex[start]
    cells = [index_of[start[s:e][on_vertex[s:e]]] for s, e in zip(bounds[:-1], bounds[1:])]
    corner = positions.copy()
    _refine_junctions(positions, index_of, is_junction, start, other, crack_mid, on_vertex,
                      np.repeat(labels, length), bounds)
    # a tiny cell may fold when its junctions move: those go back to their pixel corners
    for _ in range(MAX_CLEANING_ROUNDS):
        folded = [vs for vs in cells if _signed_area(positions[vs]) <= 0]
        if not folded:
            break
        back = np.concatenate(folded)
        positions[back] = corner[back]
    return positions, cells, labels


def _signed_area(points: np.ndarray) -> float:
    return 0.5 * float(np.sum(points[:, 0] * np.roll(points[:, 1], -1)
                              - np.roll(points[:, 0], -1) * points[:, 1]))


def _mark_free_boundary(start, other, x, y, is_vertex) -> None:
    """Mark the vertices of one cell's free boundary (runs of cracks against the
    background, or its whole boundary if it has no vertex yet) in ``is_vertex``."""
    from skimage.measure import approximate_polygon

    n = start.size
    marked = np.flatnonzero(is_vertex[start])
    if marked.size == 0:  # a lone cell: its whole outline
        pts = np.stack([x, y], axis=1)
        keep = approximate_polygon(np.vstack([pts, pts[:1]]), LABELS_BOUNDARY_TOLERANCE)[:-1]
        chosen = _rows_of(pts, keep)
        if chosen.size < 3:
            chosen = np.array([0, n // 3, 2 * n // 3])
        is_vertex[start[chosen]] = True
        return
    ends = np.append(marked, marked[0] + n)
    for a, b in zip(ends[:-1], ends[1:]):
        idx = np.arange(a, b + 1) % n
        if other[a % n] != 0 or b - a < 2:
            continue
        pts = np.stack([x[idx], y[idx]], axis=1)
        keep = approximate_polygon(pts, LABELS_BOUNDARY_TOLERANCE)
        is_vertex[start[idx[_rows_of(pts, keep)]]] = True


def _flat_cells(marked: np.ndarray, x: np.ndarray, y: np.ndarray, group: np.ndarray,
                n_cells: int) -> np.ndarray:
    """Which cells have fewer than three vertices or vertices that span no area (the
    polygon of the ``marked`` corners of each cell's boundary cycle, cells ``group``)."""
    sel = np.flatnonzero(marked)
    g = group[sel]
    count = np.bincount(g, minlength=n_cells)
    starts = np.r_[True, g[1:] != g[:-1]]
    ends = np.r_[g[1:] != g[:-1], True]
    nxt = np.arange(sel.size) + 1
    nxt[ends] = np.flatnonzero(starts)
    cross = x[sel] * y[sel[nxt]] - x[sel[nxt]] * y[sel]
    return (count < 3) | (np.bincount(g, cross, n_cells) <= 0)


def _farthest_corner(marked: np.ndarray, x: np.ndarray, y: np.ndarray) -> int:
    """The corner of a cell's boundary cycle (corners ``x, y``, vertices ``marked``,
    at least one) farthest from the chord between the vertices before and after it."""
    n = marked.size
    at = np.flatnonzero(marked)
    best, where = -1.0, 0
    for a, b in zip(at, np.append(at[1:], at[0] + n)):
        inside = np.arange(a + 1, b) % n
        if inside.size == 0:
            continue
        p0 = np.array([x[a], y[a]])
        chord = np.array([x[b % n], y[b % n]]) - p0
        rel = np.stack([x[inside], y[inside]], axis=1) - p0
        length = np.hypot(*chord)
        dist = (np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / length if length
                else np.hypot(rel[:, 0], rel[:, 1]))
        if dist.max() > best:
            best, where = float(dist.max()), int(inside[np.argmax(dist)])
    return where


def _rows_of(points: np.ndarray, subset: np.ndarray) -> np.ndarray:
    """The indices of the rows of ``subset`` in ``points`` (exact integer coordinates)."""
    width = int(points[:, 0].max() - points[:, 0].min()) + 2
    code = lambda p: (p[:, 1] * width + (p[:, 0] - points[:, 0].min())).astype(np.int64)  # noqa: E731
    lookup = {k: i for i, k in enumerate(code(points).tolist())}
    return np.array([lookup[k] for k in code(subset).tolist()], dtype=np.int64)


def _refine_junctions(positions, index_of, is_junction, start, other, crack_mid, on_vertex,
                      cell, bounds) -> None:
    """Move every junction to the least-squares intersection of the lines fitted to the
    boundary segments (runs of cracks between vertices) that meet there, if that lies
    within :data:`MAX_JUNCTION_SHIFT` pixels (in place).

    A segment's line passes through the mean of its crack midpoints along their
    principal axis; the junction x minimises sum_k w_k (n_k . (x - c_k))^2 over its
    segments k (normal n_k, centre c_k, weight w_k = number of cracks)."""
    n = start.size
    # segment of every crack: a new one starts at each vertex (and at each cell's start)
    first_of_cell = np.zeros(n, dtype=bool)
    first_of_cell[bounds[:-1]] = True
    seg = np.cumsum(on_vertex | first_of_cell) - 1
    # a cell's cycle need not start at a vertex: the cracks before its first vertex
    # continue the segment that ends the cycle
    group = np.cumsum(first_of_cell) - 1
    count = np.cumsum(on_vertex)
    before = count - (count - on_vertex)[bounds[:-1]][group]  # vertices so far in the cell
    head = before == 0
    seg[head] = seg[bounds[1:] - 1][group[head]]
    # every physical segment once: the side of the smaller label, or the one against the
    # background
    use = (other == 0) | (cell < other)
    seg_ids = seg[use]
    pts = crack_mid[use]
    n_seg = int(seg.max()) + 1
    w = np.bincount(seg_ids, minlength=n_seg).astype(np.float64)
    mean = np.stack([np.bincount(seg_ids, pts[:, k], n_seg) for k in (0, 1)], axis=1)
    mean /= np.maximum(w, 1)[:, None]
    d = pts - mean[seg_ids]
    sxx = np.bincount(seg_ids, d[:, 0] ** 2, n_seg)
    sxy = np.bincount(seg_ids, d[:, 0] * d[:, 1], n_seg)
    syy = np.bincount(seg_ids, d[:, 1] ** 2, n_seg)
    angle = 0.5 * np.arctan2(2 * sxy, sxx - syy)
    normal = np.stack([-np.sin(angle), np.cos(angle)], axis=1)
    # the two end corners of every segment
    seg_start = np.full(n_seg, -1, dtype=np.int64)
    seg_end = np.full(n_seg, -1, dtype=np.int64)
    vstart = np.flatnonzero(on_vertex)
    seg_start[seg[vstart]] = start[vstart]
    nxt = np.arange(n) + 1
    nxt[bounds[1:] - 1] = bounds[:-1]  # the crack after the last of a cell is its first
    ends_here = on_vertex[nxt]
    seg_end[seg[ends_here]] = start[nxt[ends_here]]
    good = (w >= MIN_FIT_CRACKS) & (seg_start >= 0) & (seg_end >= 0)
    k = np.flatnonzero(good)
    corners = np.concatenate([seg_start[k], seg_end[k]])
    k = np.concatenate([k, k])
    keep = is_junction[corners]
    vert, k = index_of[corners[keep]], k[keep]
    nn = normal[k]
    wk = w[k]
    proj = np.sum(nn * mean[k], axis=1)
    n_v = positions.shape[0]
    a = np.bincount(vert, wk * nn[:, 0] ** 2, n_v)
    b = np.bincount(vert, wk * nn[:, 0] * nn[:, 1], n_v)
    c = np.bincount(vert, wk * nn[:, 1] ** 2, n_v)
    r0 = np.bincount(vert, wk * nn[:, 0] * proj, n_v)
    r1 = np.bincount(vert, wk * nn[:, 1] * proj, n_v)
    det = a * c - b * b
    ok = det > 1e-6 * np.maximum(a + c, 1e-300) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        fit = np.stack([(c * r0 - b * r1) / det, (a * r1 - b * r0) / det], axis=1)
    ok &= np.hypot(*(fit - positions).T) <= MAX_JUNCTION_SHIFT
    positions[ok] = fit[ok]


# ---------------------------------------------------------------------- rasterising
def to_labels(tissue, pixels_per_length: float, origin=None, shape=None) -> np.ndarray:
    """A label image of ``tissue``: pixel ``(row, col)`` gets the label ``c + 1`` of the
    cell ``c`` that contains its centre ``origin + ((col + 0.5), (row + 0.5)) /
    pixels_per_length``, 0 if none does.

    A periodic tissue is drawn over its box ``[0, Lx] x [0, Ly]`` (``origin`` (0, 0),
    ``shape`` ``(ceil(Ly p), ceil(Lx p))`` by default; a sheared box tiles the plane with
    the same rectangle), cells crossing the box edge appearing on both sides; a free
    tissue over its bounding box with a margin of two pixels of background.  The inverse
    of :func:`from_labels` with ``pixel_size = 1 / pixels_per_length`` (up to the
    origin), used to make synthetic segmented data (examples/analyze_labels.py).
    """
    from skimage.draw import polygon as fill_polygon

    if not isinstance(tissue, Tissue):
        raise ParameterError(f"tissue is a {type(tissue).__name__}; expected a vertexflow Tissue")
    p = require_number("pixels_per_length", pixels_per_length, minimum=0, strict=True)
    box = tissue.box
    if origin is None:
        origin = (np.zeros(2) if box.periodic
                  else np.floor(tissue.positions.min(axis=0) * p - 2) / p)
    origin = np.asarray(origin, dtype=np.float64).reshape(2)
    if shape is None:
        top = (np.array([box.Lx, box.Ly]) if box.periodic
               else tissue.positions.max(axis=0) + 2 / p)
        shape = tuple(int(v) for v in np.ceil((top - origin) * p)[::-1])
    shape = tuple(require_integer("shape", int(s), 1) for s in shape)
    if shape[0] * shape[1] > 2 ** 31:
        raise ParameterError(f"a {shape[0]} x {shape[1]} image is too large; use fewer "
                             "pixels_per_length")
    polys = cell_polygons(tissue)
    image = np.zeros(shape, dtype=np.int32)
    shifts = [np.zeros(2)]
    if box.periodic:
        shifts = [np.array([i * box.Lx + j * box.strain * box.Ly, j * box.Ly])
                  for j in (-1, 0, 1) for i in range(-2, 3)]
    lo_view = origin
    hi_view = origin + np.array(shape[::-1]) / p
    for c in range(tissue.n_cells):
        pts = polys.polygon(c)
        for shift in shifts:
            q = pts + shift
            if np.any(q.max(axis=0) < lo_view) or np.any(q.min(axis=0) > hi_view):
                continue
            rows, cols = fill_polygon((q[:, 1] - origin[1]) * p - 0.5,
                                      (q[:, 0] - origin[0]) * p - 0.5, shape)
            image[rows, cols] = c + 1
    return image
