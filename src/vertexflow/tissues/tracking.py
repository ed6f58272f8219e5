"""Segmented movies: label images frame by frame as tissues whose cells are tracked.

:func:`read_movie` reads the frames (a 3D TIFF stack, a folder of images, a list of
files or arrays); :func:`segment_movie` turns each into a tissue
(:func:`~vertexflow.tissues.labels.segment`), gives every cell a *track id* that is the
same in every frame it appears in (:func:`track`), and finds the T1 transitions between
frames from the changes of neighbours (:func:`t1_transitions`), as a
:class:`Movie` with the cells' velocities (:meth:`Movie.velocities`).  docs/labels.md.

Tracking: by label when the labels are already tracked (the same label is the same cell
in every frame, as TrackMate or Tissue Analyzer's tracking give them), otherwise by
maximum overlap: a cell of frame t+1 continues the cell of frame t it shares most pixels
with, if they share at least ``min_overlap`` of the smaller one's pixels and neither is
taken by a larger overlap (greedy one-to-one matching in decreasing overlap); the other
cells of frame t+1 start new tracks (e.g. a daughter after a division).  Track ids of
overlap tracking start with the labels of the first frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .._progress import progress_bar
from ..defaults import LABELS_MAX_GAP, LABELS_T1_MIN_PIXELS, TRACK_MIN_OVERLAP
from ..errors import ParameterError
from ..mesh import Tissue, cell_polygons
from ..validation import require_choice, require_number
from .labels import IMAGE_SUFFIXES, read_labels, segment

#: How cells are followed from frame to frame (``track=``).
TRACKING = ("auto", "label", "overlap")
#: ``track="auto"`` tracks by label when at least this fraction of the cells of every
#: frame overlap most with the cell of the same label in the previous frame.
LABELS_TRACKED = 0.5


class Transitions(NamedTuple):
    """The T1 transitions of a movie, with the fields of
    :class:`vertexflow.physics.T1Records` (``T1Records(*transitions)`` makes one): the
    index of the later frame (``step``), its ``time``, the four track ids ``cells``
    (n, 4) and the new edge's midpoint ``xy`` (n, 2)."""

    step: np.ndarray
    time: np.ndarray
    cells: np.ndarray
    xy: np.ndarray


@dataclass
class Movie:
    """A segmented movie: one tissue per frame, the track id of every cell of every frame
    (``ids[f][c]`` for cell ``c`` of frame ``f``), its label in the frame's image
    (``labels[f][c]``), the frame times, how the cells were tracked (``tracking``: "label"
    or "overlap"), and the T1
    transitions between consecutive frames (``t1.step`` is the index of the later frame,
    ``t1.cells`` holds track ids: the two cells that lose contact, then the two that gain
    it; ``t1.xy`` the midpoint of the new edge)."""

    tissues: list
    ids: list
    labels: list
    times: np.ndarray
    tracking: str
    t1: Transitions

    @property
    def n_frames(self) -> int:
        return len(self.tissues)

    def velocities(self) -> list:
        """The velocity of every cell of every frame, ``(n_cells, 2)`` per frame in length
        units per time unit: the displacement of its area centroid between the frames
        before and after (central difference), or to the one neighbouring frame it is in
        (one-sided); NaN for a cell seen in one frame only."""
        centres = [area_centroids(t) for t in self.tissues]
        out = []
        for f in range(self.n_frames):
            lo, lo_t = self._neighbouring(f, max(f - 1, 0), centres)
            hi, hi_t = self._neighbouring(f, min(f + 1, self.n_frames - 1), centres)
            with np.errstate(invalid="ignore", divide="ignore"):
                v = (hi - lo) / (hi_t - lo_t)[:, None]
            v[hi_t == lo_t] = np.nan
            out.append(v)
        return out

    def _neighbouring(self, f: int, g: int, centres: list):
        """The centres of frame ``f``'s cells in frame ``g`` and the time of ``g``, or
        their centres and time in ``f`` for the cells not in ``g``."""
        ids, there = self.ids[f], self.ids[g]
        order = np.argsort(there)
        k = order[np.minimum(np.searchsorted(there, ids, sorter=order), there.size - 1)]
        found = there[k] == ids
        return (np.where(found[:, None], centres[g][k], centres[f]),
                np.where(found, self.times[g], self.times[f]))


def area_centroids(tissue: Tissue) -> np.ndarray:
    """The area centroid of every cell polygon, ``(n_cells, 2)``:
    ``c = sum_k (r_k + r_k+1) (r_k x r_k+1) / (6 A)``."""
    polys = cell_polygons(tissue)
    p = polys.points
    nxt = np.arange(p.shape[0]) + 1
    nxt[polys.offsets[1:] - 1] = polys.offsets[:-1]
    cross = p[:, 0] * p[nxt, 1] - p[nxt, 0] * p[:, 1]
    cell = np.repeat(np.arange(tissue.n_cells), polys.sides)
    area = np.bincount(cell, cross, tissue.n_cells) / 2
    return np.stack([np.bincount(cell, (p[:, k] + p[nxt, k]) * cross, tissue.n_cells)
                     for k in (0, 1)], axis=1) / (6 * area[:, None])


# ---------------------------------------------------------------------- reading
def read_movie(sources, skeleton: bool = False) -> list:
    """The label images of a movie, a list of 2D integer arrays, from ``sources``: one
    path (a 3D TIFF stack, frames first, or a folder whose images, sorted by name, are the
    frames), a list of paths (one frame each, or stacks, in order), a 3D array, or a list
    of 2D arrays.  ``skeleton=True`` reads membrane skeletons
    (:func:`~vertexflow.tissues.labels.labels_from_skeleton`)."""
    if isinstance(sources, np.ndarray):
        frames = [sources] if sources.ndim == 2 else list(sources)
    else:
        if isinstance(sources, (str, Path)):
            sources = [sources]
        frames = []
        for source in sources:
            if isinstance(source, np.ndarray):
                frames.append(source)
                continue
            path = Path(source)
            if path.is_dir():
                files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
                if not files:
                    raise ParameterError(f"the folder {str(path)!r} holds no image "
                                         f"({', '.join(IMAGE_SUFFIXES)}); give label images")
                frames.extend(f for p in files for f in _frames_of(read_labels(p, skeleton)))
            else:
                frames.extend(_frames_of(read_labels(path, skeleton)))
    if not frames:
        raise ParameterError("no frames given; give label images (files, a folder or a stack)")
    for k, frame in enumerate(frames):
        if np.ndim(frame) != 2:
            raise ParameterError(f"frame {k} has shape {np.shape(frame)}; expected 2D label "
                                 "images")
    return frames


def _frames_of(data: np.ndarray) -> list:
    return [data] if data.ndim == 2 else list(data)


# ---------------------------------------------------------------------- a movie
def segment_movie(frames, pixel_size: float = 1.0, frame_interval: float = 1.0,
                  border: str = "drop", track: str = "auto",
                  min_overlap: float = TRACK_MIN_OVERLAP, max_gap: int = LABELS_MAX_GAP,
                  min_t1_length: float = LABELS_T1_MIN_PIXELS, progress: bool = False) -> Movie:
    """The :class:`Movie` of a list of label images (see :func:`read_movie`).

    ``pixel_size``, ``border`` and ``max_gap`` as in
    :func:`~vertexflow.tissues.labels.from_labels`; ``frame_interval`` is the time between
    frames (its unit is the time unit of the results); ``track`` is "label", "overlap" or
    "auto" (by label if the labels are tracked already, see the module docstring);
    ``min_t1_length`` (pixels) is the length a contact must reach to count for the T1s
    (:func:`t1_transitions`).
    """
    frame_interval = require_number("frame_interval", frame_interval, minimum=0, strict=True)
    require_choice("track", track, TRACKING)
    frames = read_movie(frames)
    segmented = []
    bar = progress_bar(len(frames), progress, unit="frame", desc="segment")
    for k, frame in enumerate(frames):
        try:
            segmented.append(segment(frame, pixel_size, border, max_gap))
        except ParameterError as exc:
            raise ParameterError(f"frame {k}: {exc}") from None
        bar.update(1)
    bar.close()
    ids, tracking = track_cells(segmented, track, min_overlap)
    times = frame_interval * np.arange(len(frames), dtype=np.float64)
    frame, cells, xy = t1_transitions([s.tissue for s in segmented], ids,
                                      min_t1_length * pixel_size)
    t1 = Transitions(frame, times[frame], cells, xy)
    return Movie([s.tissue for s in segmented], ids, [s.labels for s in segmented], times,
                 tracking, t1)


def track_cells(segmented: list, method: str = "auto",
                min_overlap: float = TRACK_MIN_OVERLAP) -> tuple:
    """``(ids, method)``: the track id of every cell of every frame (a list of int64
    arrays) of a list of :class:`~vertexflow.tissues.labels.Segmented` frames, and the
    method used ("label" or "overlap"; ``method="auto"`` chooses, see the module
    docstring)."""
    require_choice("track", method, TRACKING)
    min_overlap = require_number("min_overlap", min_overlap, minimum=0, strict=True)
    if min_overlap > 1:
        raise ParameterError(f"min_overlap = {min_overlap!r}; expected a fraction in (0, 1]")
    pairs = [overlaps(a.image, b.image) for a, b in zip(segmented[:-1], segmented[1:])]
    if method == "auto":
        method = "label" if all(_same_label_fraction(*p) >= LABELS_TRACKED
                                for p in pairs) else "overlap"
    if method == "label":
        return [s.labels.astype(np.int64) for s in segmented], method
    ids = [segmented[0].labels.astype(np.int64)]
    next_id = int(ids[0].max()) + 1
    for f, (la, lb, shared) in enumerate(pairs, start=1):
        prev = dict(zip(segmented[f - 1].labels.tolist(), ids[f - 1].tolist()))
        area_a = np.bincount(segmented[f - 1].image.ravel())
        area_b = np.bincount(segmented[f].image.ravel())
        fraction = shared / np.minimum(area_a[la], area_b[lb])
        taken_a, matched = set(), {}
        for k in np.lexsort((lb, la, -shared)):  # largest overlap first
            if fraction[k] < min_overlap:
                continue
            a, b = int(la[k]), int(lb[k])
            if a not in taken_a and b not in matched:
                taken_a.add(a)
                matched[b] = prev[a]
        frame_ids = np.empty(segmented[f].labels.size, dtype=np.int64)
        for k, label in enumerate(segmented[f].labels.tolist()):
            if label in matched:
                frame_ids[k] = matched[label]
            else:
                frame_ids[k] = next_id
                next_id += 1
        ids.append(frame_ids)
    return ids, method


def overlaps(image_a, image_b):
    """``(labels_a, labels_b, pixels)``: every pair of labels (> 0) of two label images
    of the same shape that share pixels, and how many."""
    a, b = np.asarray(image_a), np.asarray(image_b)
    if a.shape != b.shape:
        raise ParameterError(f"frames of shapes {a.shape} and {b.shape}; the frames of a "
                             "movie must have one shape")
    both = (a > 0) & (b > 0)
    code = a[both].astype(np.int64) * (int(b.max()) + 1) + b[both]
    pairs, counts = np.unique(code, return_counts=True)
    return pairs // (int(b.max()) + 1), pairs % (int(b.max()) + 1), counts


def _same_label_fraction(la, lb, shared) -> float:
    """The fraction of the labels of the later frame whose largest overlap in the
    earlier frame is with the same label."""
    if la.size == 0:
        return 0.0
    order = np.lexsort((-shared, lb))
    _, first = np.unique(lb[order], return_index=True)
    best = order[first]
    return float(np.mean(la[best] == lb[best]))


# ---------------------------------------------------------------------- T1 transitions
def contacts(tissue: Tissue, ids) -> dict:
    """``{(a, b): length}``: every pair of neighbouring cells (track ids, ``a < b``) and
    the total length of the edges they share."""
    ids = np.asarray(ids, dtype=np.int64)
    h = np.flatnonzero((tissue.he_cell >= 0) & (tissue.he_cell[tissue.he_twin] >= 0))
    a, b = ids[tissue.he_cell[h]], ids[tissue.he_cell[tissue.he_twin[h]]]
    keep = a < b
    d = tissue.positions[tissue.he_tgt[h[keep]]] - tissue.positions[tissue.he_src[h[keep]]]
    base = int(ids.max()) + 1 if ids.size else 1
    pairs, which = np.unique(a[keep] * base + b[keep], return_inverse=True)
    length = np.bincount(which, np.hypot(d[:, 0], d[:, 1]), pairs.size)
    return dict(zip(zip((pairs // base).tolist(), (pairs % base).tolist()), length.tolist()))


def t1_transitions(tissues: list, ids: list, min_length: float = 0.0):
    """The T1 transitions of a sequence of frames, from their neighbour changes:
    ``(frame (n,), cells (n, 4), xy (n, 2))``, cells as track ids ``(C1, C2, C3, C4)``.

    A contact is *confirmed* once its shared edge is at least ``min_length`` long, and
    stays confirmed as long as the two cells touch; C1 and C2 *lose* their contact in the
    frame where a confirmed contact is gone, C3 and C4 *gain* theirs in the frame where
    their contact is confirmed.  A loss and a later (or simultaneous) gain make a T1 when
    C3 and C4 were common neighbours of C1 and C2 before the loss and C1 and C2 are common
    neighbours of C3 and C4 at the gain (the four cells of one neighbour exchange); the
    frames between may show neither contact (a four-fold vertex) or short ones.  A loss
    is forgotten when the contact of C1 and C2 is confirmed again first, or one of them
    leaves the field of view.  ``frame``
    is the frame of the gain, ``xy`` the midpoint of the new edge C3-C4 there.  Contacts
    shorter than ``min_length`` (e.g. 1-2 pixels: the pixels resolve them one way or the
    other) therefore make no T1 by flickering.
    """
    if len(tissues) != len(ids):
        raise ParameterError(f"{len(tissues)} tissues but {len(ids)} arrays of ids; expected one "
                             "each")
    min_length = require_number("min_length", min_length, minimum=0)
    frames, cells, xy = [], [], []
    before = contacts(tissues[0], ids[0]) if tissues else {}
    confirmed = {p for p, length in before.items() if length >= min_length}
    pending: dict = {}  # lost contact -> the common neighbours of its cells before the loss
    for f in range(1, len(tissues)):
        now = contacts(tissues[f], ids[f])
        present = set(ids[f].tolist())
        near_before, near_now = _neighbour_sets(before), _neighbour_sets(now)
        for a, b in sorted(confirmed - set(now)):
            if a in present and b in present:
                pending[(a, b)] = near_before.get(a, set()) & near_before.get(b, set())
        gained = sorted(p for p, length in now.items()
                        if p not in confirmed and length >= min_length)
        confirmed = {p for p in confirmed if p in now} | set(gained)
        pending = {p: common for p, common in pending.items()
                   if p not in confirmed and p[0] in present and p[1] in present}
        for c, d in gained:
            both = near_now.get(c, set()) & near_now.get(d, set())
            match = next((p for p, common in sorted(pending.items())
                          if c in common and d in common and p[0] in both and p[1] in both), None)
            if match is not None:
                del pending[match]
                frames.append(f)
                cells.append((*match, c, d))
                xy.append(_edge_midpoints(tissues[f], np.asarray(ids[f]), [(c, d)])[0])
        before = now
    if not cells:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 4), dtype=np.int64), np.zeros((0, 2))
    return np.asarray(frames, dtype=np.int64), np.asarray(cells, dtype=np.int64), np.asarray(xy)


def _neighbour_sets(pairs: dict) -> dict:
    out: dict = {}
    for a, b in pairs:
        out.setdefault(a, set()).add(b)
        out.setdefault(b, set()).add(a)
    return out


def _edge_midpoints(tissue: Tissue, ids: np.ndarray, pairs) -> np.ndarray:
    """The mean midpoint of the edges between the two cells (track ids) of every pair."""
    h = np.flatnonzero((tissue.he_cell >= 0) & (tissue.he_cell[tissue.he_twin] >= 0))
    left, right = ids[tissue.he_cell[h]], ids[tissue.he_cell[tissue.he_twin[h]]]
    mid = 0.5 * (tissue.positions[tissue.he_src[h]] + tissue.positions[tissue.he_tgt[h]])
    out = np.empty((len(pairs), 2))
    for k, (c, d) in enumerate(pairs):
        out[k] = mid[((left == c) & (right == d)) | ((left == d) & (right == c))].mean(axis=0)
    return out
