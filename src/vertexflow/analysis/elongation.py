"""Mean cell elongation q (main text Eq. 3; docs/model.md, "Observables")."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..mesh import Geometry, elongation


def mean_elongation(geom: Geometry, tensor: str = "edge") -> float:
    """Mean cell elongation q (dimensionless, in [0, 1) for the edge tensor).

    .. math::

        q = \\frac{1}{N} \\sum_J q_J, \\qquad q_J = \\sqrt{2 \\, \\mathrm{tr} Q_J^2}

    (main text Eq. 3 and the definition of q after it; docs/model.md "Observables").

    Parameters
    ----------
    geom : Geometry
        From :func:`~vertexflow.mesh.compute_geometry` or ``model.geometry(tissue)``.
    tensor : {"edge", "active"}
        ``"edge"`` (default) uses the edge shape tensor of the main text; ``"active"`` the
        tensor that drives the active stress (``geom.q_active``, e.g. the vertex-inertia
        tensor of supplement Sec. IV).
    """
    if not isinstance(geom, Geometry):
        raise ParameterError(
            f"geom is a {type(geom).__name__}; expected a Geometry "
            "(vf.compute_geometry(tissue) or model.geometry(tissue))"
        )
    if tensor == "edge":
        q = geom.q_edge
    elif tensor == "active":
        q = geom.q_active
    else:
        raise ParameterError(f"tensor = {tensor!r}; expected 'edge' or 'active'")
    return float(np.mean(elongation(q)))
