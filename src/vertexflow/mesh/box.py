"""The simulation box: every geometric computation goes through it.

A box is a small immutable object with a float64 parameter vector ``box.vector``
``[Lx, Ly, strain, periodic, 1/Lx, 1/Ly]`` that the numba kernels receive; the minimum
image and the wrapping of points are the kernels of :mod:`vertexflow._kernels.box`.
Three boundary conditions share this one abstraction (docs/model.md, "Boxes"):

* ``Box.periodic_box(Lx, Ly)``: a rectangular periodic box (``strain = 0``);
* ``Box.periodic_box(Lx, Ly, strain=g)``: a Lees-Edwards sheared periodic box: the image
  of the box above is shifted by ``g * Ly`` along x (supplement, Sec. I.C.1);
* ``Box.free()``: no box at all (free boundary); displacements are plain differences.

Lengths are in units of sqrt(A0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels.box import min_image_array, wrap_positions
from ..errors import ParameterError
from ..validation import require_number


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
    def vector(self) -> np.ndarray:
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
        """Minimum-image vectors ``b - a`` for arrays of points of shape (..., 2), through
        the same kernel (:func:`vertexflow._kernels.box.min_image`) the simulation uses."""
        d = np.asarray(b, dtype=np.float64) - np.asarray(a, dtype=np.float64)
        if not self.periodic:
            return d
        flat = np.ascontiguousarray(d.reshape(-1, 2))
        min_image_array(flat, self.vector)
        return flat.reshape(d.shape)

    def wrap(self, positions: np.ndarray) -> None:
        """Wrap the points ``positions`` (n, 2) into the primary cell, in place."""
        wrap_positions(positions, self.vector)

    @property
    def row(self) -> np.ndarray:
        """``[Lx, Ly, strain]``, the box as a trajectory frame stores it."""
        return np.array([self.Lx, self.Ly, self.strain])

    def to_dict(self) -> dict:
        return {"Lx": self.Lx, "Ly": self.Ly, "strain": self.strain, "periodic": self.periodic}

    @classmethod
    def from_vector(cls, vector) -> "Box":
        """Inverse of :attr:`vector`."""
        Lx, Ly, strain, periodic = (float(v) for v in vector[:4])
        if periodic:
            return cls.periodic_box(Lx, Ly, strain)
        return cls.free()

    @classmethod
    def from_row(cls, row, periodic: bool) -> "Box":
        """Inverse of :attr:`row` (a stored frame's box)."""
        return cls.periodic_box(*(float(v) for v in row[:3])) if periodic else cls.free()
