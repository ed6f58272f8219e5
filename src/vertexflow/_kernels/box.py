"""Minimum image and wrapping: the only kernels where periodicity enters the code.

Every kernel receives the box as the float64 vector ``[Lx, Ly, strain, periodic, 1/Lx,
1/Ly]`` (:attr:`vertexflow.mesh.Box.vector`).  :func:`min_image` is the displacement
between two points, :func:`wrap` the image of a point in the primary cell, in the spirit of
jax-md's ``space`` module (docs/model.md, "Boxes").

Both are compiled kernels of their own, which LLVM inlines into the kernels that call
them; numba's own inlining (``inline="always"``) would type them again at every call site,
about 0.5 s of a cold start.  The threaded kernels, whose loop bodies LLVM does not
inline into, use inlined twins (:func:`vertexflow._kernels.inline_twins`).
"""

from __future__ import annotations

import numpy as np

from . import inner_kernel, kernel


#: Displacements longer than this many box lengths are not between neighbours of a tissue
#: kept in its box (the run loop wraps the positions between kernel calls): :func:`min_image`
#: returns NaN for them, which stops a run as a blow-up (a cell with a NaN area).
MAX_IMAGES = 4.0


@inner_kernel
def box_scalars(box):
    """The box vector as a tuple of its six floats, which :func:`min_image` and :func:`wrap`
    take as well.  In a loop that stores to float64 arrays LLVM reloads an array's entries
    after every store (the store might alias them) but keeps a tuple's in registers: the
    edge pass of 1000 cells took 10.1-10.5 µs with it, against 12.4-12.8 with the array."""
    return box[0], box[1], box[2], box[3], box[4], box[5]


@kernel
def min_image(dx, dy, box):
    """Minimum-image displacement ``(dx, dy)`` in the box ``box = [Lx, Ly, strain, periodic, 1/Lx, 1/Ly]``.

    Lees-Edwards convention (supplement, Sec. I.C.1): first the y image is removed,
    shifting x by ``strain * Ly`` per image, then the x image.  For ``strain = 0`` this is
    the ordinary rectangular minimum image; for ``periodic = 0`` it returns ``(dx, dy)``.
    Constant time: a displacement of more than :data:`MAX_IMAGES` box lengths in y (or in
    x beyond what the strain shifts) returns NaN, as does non-finite input.
    """
    if box[3] == 0.0:
        return dx, dy
    # Image shifts by repeated subtraction: exact, and about twice as fast as floor() in
    # the hot loops, since nearly every vector needs no shift (positions are kept near
    # the box); the bounds below keep the loops to a few rounds.
    if not abs(dy) < MAX_IMAGES * box[1]:
        return np.nan, np.nan
    half_y = 0.5 * box[1]
    while dy >= half_y:
        dy -= box[1]
        dx -= box[2] * box[1]
    while dy < -half_y:
        dy += box[1]
        dx += box[2] * box[1]
    if not abs(dx) < MAX_IMAGES * box[0]:
        # far in x: a large Lees-Edwards strain, or a point that left the box
        if not abs(dx) < MAX_IMAGES * (box[0] + abs(box[2]) * box[1]):
            return np.nan, np.nan
        dx -= np.floor(dx * box[4]) * box[0]
        if not abs(dx) < MAX_IMAGES * box[0]:  # too far for float64 to place it
            return np.nan, np.nan
    half_x = 0.5 * box[0]
    while dx >= half_x:
        dx -= box[0]
    while dx < -half_x:
        dx += box[0]
    return dx, dy


@kernel
def wrap(x, y, box):
    """Image of the point ``(x, y)`` inside the primary cell ``[0, Lx) x [0, Ly)``."""
    if box[3] == 0.0:
        return x, y
    ny = np.floor(y * box[5])
    y = y - ny * box[1]
    if y >= box[1]:  # y * (1/Ly) may round across an integer
        y -= box[1]
        ny += 1.0
    elif y < 0.0:
        y += box[1]
        ny -= 1.0
    x = x - ny * box[2] * box[1]
    x = x - np.floor(x * box[4]) * box[0]
    if x >= box[0]:
        x -= box[0]
    elif x < 0.0:
        x += box[0]
    return x, y


@kernel
def wrap_positions(positions, box):
    """Wrap every row of ``positions`` (n, 2) into the primary cell, in place.  A point
    strictly inside the box, as nearly all are, is left as it is: :func:`wrap` returns it
    unchanged, bit for bit (8 times faster than wrapping every point)."""
    lx = box[0]
    ly = box[1]
    for i in range(positions.shape[0]):
        x = positions[i, 0]
        y = positions[i, 1]
        if not (0.0 < x < lx and 0.0 < y < ly):
            positions[i, 0], positions[i, 1] = wrap(x, y, box)



@kernel
def min_image_array(d, box):
    """Minimum image of every row of the displacements ``d`` (n, 2), in place: any
    finite displacement, also one of many box lengths (whose images are first removed
    with ``floor``, in constant time; non-finite rows become NaN)."""
    for i in range(d.shape[0]):
        dx, dy = d[i, 0], d[i, 1]
        if box[3] != 0.0 and abs(dy) >= MAX_IMAGES * box[1] and abs(dy) < np.inf:
            n = np.floor(dy * box[5])
            dy -= n * box[1]
            dx -= n * box[2] * box[1]
        if box[3] != 0.0 and abs(dx) >= MAX_IMAGES * box[0] and abs(dx) < np.inf:
            dx -= np.floor(dx * box[4]) * box[0]
        d[i, 0], d[i, 1] = min_image(dx, dy, box)
