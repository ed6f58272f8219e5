"""Minimum image and wrapping: the only kernels where periodicity enters the code.

Every kernel receives the box as the float64 vector ``[Lx, Ly, strain, periodic, 1/Lx,
1/Ly]`` (:attr:`vertexflow.mesh.Box.vector`).  :func:`min_image` is the displacement
between two points, :func:`wrap` the image of a point in the primary cell, in the spirit of
jax-md's ``space`` module (docs/model.md, "Boxes").
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always", error_model="numpy")
def min_image(dx, dy, box):
    """Minimum-image displacement ``(dx, dy)`` in the box ``box = [Lx, Ly, strain, periodic, 1/Lx, 1/Ly]``.

    Lees-Edwards convention (supplement, Sec. I.C.1): first the y image is removed,
    shifting x by ``strain * Ly`` per image, then the x image.  For ``strain = 0`` this is
    the ordinary rectangular minimum image; for ``periodic = 0`` it returns ``(dx, dy)``.
    """
    if box[3] == 0.0:
        return dx, dy
    # Image shifts by repeated subtraction: exact, and about twice as fast as floor() in
    # the hot loops, since nearly every vector needs no shift (positions are kept near
    # the box).  Non-finite input returns NaN instead of looping forever.
    if not (abs(dx) + abs(dy) < 1e300):
        return np.nan, np.nan
    half_y = 0.5 * box[1]
    while dy >= half_y:
        dy -= box[1]
        dx -= box[2] * box[1]
    while dy < -half_y:
        dy += box[1]
        dx += box[2] * box[1]
    half_x = 0.5 * box[0]
    while dx >= half_x:
        dx -= box[0]
    while dx < -half_x:
        dx += box[0]
    return dx, dy


@njit(cache=True, inline="always", error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def wrap_positions(positions, box):
    """Wrap every row of ``positions`` (n, 2) into the primary cell, in place."""
    for i in range(positions.shape[0]):
        positions[i, 0], positions[i, 1] = wrap(positions[i, 0], positions[i, 1], box)



@njit(cache=True, error_model="numpy")
def min_image_array(d, box):
    """Minimum image of every row of the displacements ``d`` (n, 2), in place."""
    for i in range(d.shape[0]):
        d[i, 0], d[i, 1] = min_image(d[i, 0], d[i, 1], box)
