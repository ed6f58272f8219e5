"""The active vertex model: parameters, energy, forces and stress on a tissue.

.. math::

    E = \\sum_J \\tfrac{K_A}{2} (A_J - A_0)^2 + \\tfrac{K_P}{2} (P_J - P_0)^2,
    \\qquad \\sigma^{act}_J = -\\beta Q_J,

    F_i = -\\partial E/\\partial r_i + \\beta \\sum_J Q_J \\cdot \\partial A_J/\\partial r_i

(main text Eqs. 1-3; docs/model.md, "Energy" and "Forces").  Units: lengths sqrt(A0), energy K_A A0^2, stress K_A A0.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from .. import defaults
from .._kernels.forces import distribute_forces, energy_kernel, model_cell_coefficients
from ..mesh import SHAPE_TENSORS, Geometry, compute_geometry, shape_tensor_code
from ..mesh.geometry import check_geometry
from ..validation import require_number
from .stress import cell_stress, tissue_stress


@dataclass(frozen=True)
class VertexModel:
    """Parameters of the active vertex model (the paper's symbols).

    Parameters
    ----------
    K_A : float
        Area modulus (sets the unit of stress, default 1).
    A0 : float
        Preferred cell area (sets the unit of area, default 1).
    K_P : float
        Perimeter modulus, units K_A A0 (default 0.02).
    P0 : float
        Preferred perimeter, units sqrt(A0) (default 1).
    beta : float
        Active stress amplitude, ``sigma_act = -beta Q``, units K_A A0 (default 0.3, the
        paper's rhombile regime; ``beta=0`` or :meth:`passive` for the passive model).

    Defaults are those of :mod:`vertexflow.defaults`.
    shape_tensor : {"edge", "vertex_inertia", "area_inertia"}
        Which Q drives the active stress (main text Eq. 3, supplement Sec. IV).

    Example
    -------
    >>> import vertexflow as vf
    >>> tissue = vf.hexagonal(100, seed=1)
    >>> model = vf.VertexModel(beta=0.3)
    >>> forces = model.forces(tissue)        # (n_verts, 2)
    """

    K_A: float = defaults.K_A
    A0: float = defaults.A0
    K_P: float = defaults.K_P
    P0: float = defaults.P0
    beta: float = defaults.BETA
    shape_tensor: str = defaults.SHAPE_TENSOR

    def __post_init__(self):
        require_number("beta", self.beta)
        for name in ("K_A", "A0"):
            require_number(name, getattr(self, name), minimum=0, strict=True)
        for name in ("K_P", "P0"):
            require_number(name, getattr(self, name), minimum=0)
        shape_tensor_code(self.shape_tensor)

    # ------------------------------------------------------------------ helpers
    @property
    def vector(self) -> np.ndarray:
        """``[K_A, A0, K_P, P0, beta]`` as the float64 vector the kernels read."""
        return np.array([self.K_A, self.A0, self.K_P, self.P0, self.beta], dtype=np.float64)

    @property
    def shape_code(self) -> int:
        """The kernel code of :attr:`shape_tensor`."""
        return SHAPE_TENSORS[self.shape_tensor]

    def passive(self) -> "VertexModel":
        """The same model with ``beta = 0``."""
        return replace(self, beta=0.0)

    def to_dict(self) -> dict:
        return asdict(self)

    def geometry(self, tissue) -> Geometry:
        """Geometry of ``tissue`` with this model's shape tensor."""
        return compute_geometry(tissue, self.shape_tensor)

    # ------------------------------------------------------------------ physics
    def energy(self, tissue) -> float:
        """Mechanical energy E (units K_A A0^2); the active stress has no energy."""
        geom = self.geometry(tissue)
        return float(energy_kernel(geom.area, geom.perimeter, self.vector))

    def forces(self, tissue, geom: Geometry | None = None) -> np.ndarray:
        """Total vertex forces ``F = -dE/dr + beta sum_J Q_J . dA_J/dr``, shape (n_verts, 2)."""
        return _model_forces(tissue, self.vector, geom or self.geometry(tissue))

    def passive_forces(self, tissue) -> np.ndarray:
        """``-dE/dr``, the standard vertex-model forces (units K_A A0^(3/2))."""
        return self.passive().forces(tissue)

    def active_forces(self, tissue) -> np.ndarray:
        """``beta sum_J Q_J . dA_J/dr_i``, the forces of the active stress -beta Q."""
        params = np.array([0.0, self.A0, 0.0, self.P0, self.beta])
        return _model_forces(tissue, params, self.geometry(tissue))

    def cell_stress(self, tissue) -> np.ndarray:
        """Batchelor stress of every cell (n_cells, 2, 2), active part included."""
        return cell_stress(tissue, self)

    def tissue_stress(self, tissue) -> np.ndarray:
        """Area-weighted tissue stress (2, 2), active part included."""
        return tissue_stress(tissue, self)


def _model_forces(tissue, params: np.ndarray, geom: Geometry) -> np.ndarray:
    check_geometry(tissue, geom)  # a geometry given by the caller may not fit
    area_stress = np.empty((tissue.n_cells, 3))
    tension = np.empty(tissue.n_cells)
    model_cell_coefficients(geom.area, geom.perimeter, geom.q_active, params, area_stress, tension)
    forces = np.empty((tissue.n_verts, 2))
    distribute_forces(tissue.he_src, tissue.he_tgt, tissue.he_cell, tissue.he_twin, tissue.edges,
                      geom.edge_vec, geom.edge_inv, area_stress, tension, forces)
    return forces
