"""The simulation box: every geometric computation goes through it.

A box is a small immutable object with a float64 parameter vector ``box.params``
``[Lx, Ly, strain, periodic, 1/Lx, 1/Ly]`` that the numba kernels receive.  Two kernel functions,
:func:`min_image` (the displacement between two points) and :func:`wrap` (the image of a
point inside the box), are the only places where periodicity enters the code, in the
spirit of jax-md's ``space`` module.

Three boundary conditions share this one abstraction:

* ``Box.periodic(Lx, Ly)``: a rectangular periodic box (``strain = 0``);
* ``Box.periodic(Lx, Ly, strain=g)``: a Lees-Edwards sheared periodic box: the image of
  the box above is shifted by ``g * Ly`` along x (supplement, Sec. I.C.1);
* ``Box.free()``: no box at all (free boundary); displacements are plain differences.

Lengths are in units of sqrt(A0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import ParameterError
from .validation import require_number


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


@dataclass(frozen=True)
class Box:
    """A periodic (optionally sheared) rectangular box, or no box (free boundary).

    Parameters
    ----------
    Lx, Ly : float
        Box side lengths in units of sqrt(A0) (ignored for a free boundary).
    strain : float
        Lees-Edwards simple shear strain gamma_xy (dimensionless).
    periodic : bool
        False for a free boundary (no box).
    """

    Lx: float = 0.0
    Ly: float = 0.0
    strain: float = 0.0
    periodic: bool = False

    @classmethod
    def periodic_box(cls, Lx: float, Ly: float, strain: float = 0.0) -> "Box":
        """A periodic box of sides ``Lx`` x ``Ly`` with Lees-Edwards ``strain``."""
        Lx = require_number("box side Lx", Lx, minimum=0, strict=True)
        Ly = require_number("box side Ly", Ly, minimum=0, strict=True)
        return cls(Lx, Ly, require_number("box strain", strain), True)

    @classmethod
    def free(cls) -> "Box":
        """No box: a free boundary, where edges may have a cell on one side only."""
        return cls(0.0, 0.0, 0.0, False)

    @property
    def params(self) -> np.ndarray:
        """The vector ``[Lx, Ly, strain, periodic, 1/Lx, 1/Ly]`` passed to the numba kernels."""
        if not self.periodic:
            return np.zeros(6)
        return np.array([self.Lx, self.Ly, self.strain, 1.0, 1.0 / self.Lx, 1.0 / self.Ly])

    @property
    def area(self) -> float:
        """Box area ``Lx * Ly`` (a sheared box keeps its area); ``nan`` without a box."""
        return self.Lx * self.Ly if self.periodic else float("nan")

    def scaled(self, factor: float) -> "Box":
        """The box with both sides multiplied by ``factor`` (the strain is unchanged)."""
        if not self.periodic:
            return self
        return Box(self.Lx * factor, self.Ly * factor, self.strain, True)

    def with_strain(self, strain: float) -> "Box":
        """The same box with Lees-Edwards strain ``strain``."""
        if not self.periodic:
            raise ParameterError("a free boundary (no box) cannot be sheared; use a periodic box")
        return Box.periodic_box(self.Lx, self.Ly, strain)

    def displacement(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Minimum-image vectors ``b - a`` for arrays of points of shape (..., 2)."""
        d = np.asarray(b, dtype=np.float64) - np.asarray(a, dtype=np.float64)
        if not self.periodic:
            return d
        d = d.copy()
        ny = np.floor(d[..., 1] / self.Ly + 0.5)
        d[..., 1] -= ny * self.Ly
        d[..., 0] -= ny * self.strain * self.Ly
        d[..., 0] -= np.floor(d[..., 0] / self.Lx + 0.5) * self.Lx
        return d

    def to_dict(self) -> dict:
        return {"Lx": self.Lx, "Ly": self.Ly, "strain": self.strain, "periodic": self.periodic}

    @classmethod
    def from_params(cls, params) -> "Box":
        """Inverse of :attr:`params`."""
        Lx, Ly, strain, periodic = (float(v) for v in params[:4])
        if periodic:
            return cls.periodic_box(Lx, Ly, strain)
        return cls.free()
