"""Input checks shared by the analyses."""

from __future__ import annotations

from ..errors import ParameterError
from ..mesh import Geometry, Tissue, compute_geometry


def check_tissue(tissue) -> None:
    if not isinstance(tissue, Tissue):
        raise ParameterError(
            f"tissue is a {type(tissue).__name__}; expected a vertexflow Tissue "
            "(e.g. vf.hexagonal(...), vf.voronoi(...) or vf.from_arrays(...))"
        )


def geometry_of(tissue, geom: Geometry | None) -> Geometry:
    """``geom`` if given (it must belong to ``tissue``'s current state), else computed."""
    check_tissue(tissue)
    return compute_geometry(tissue) if geom is None else geom
