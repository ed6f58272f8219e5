"""The mesh room: the box, the half-edge tissue and its geometry.

``Box`` (periodic, Lees-Edwards sheared or free) carries every minimum image; ``Tissue``
holds positions and half-edges, builds itself from polygons, (de)serialises and validates
itself; ``Geometry`` and :func:`cell_polygons` are the per-cell geometry and the one
polygon unwrapper.
"""

from .box import Box
from .geometry import (SHAPE_TENSORS, Geometry, Polygons, as_tensors, cell_areas, cell_centres,
                       cell_perimeters, cell_polygons, compute_geometry, elongation,
                       shape_tensor_code, shape_tensors)
from .tissue import INDEX, NO_CELL, Tissue

__all__ = ["Box", "Tissue", "INDEX", "NO_CELL", "Geometry", "Polygons", "SHAPE_TENSORS",
           "as_tensors", "cell_areas", "cell_centres", "cell_perimeters", "cell_polygons",
           "compute_geometry", "elongation", "shape_tensor_code", "shape_tensors"]
