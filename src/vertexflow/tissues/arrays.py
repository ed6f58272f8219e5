"""Tissues from arrays of positions and polygons (e.g. a segmented image)."""

from __future__ import annotations

from ..errors import ParameterError
from ..mesh import Box, Tissue
from ..mesh.tissue import check_simple


def from_arrays(positions, cells, box_size=None, strain: float = 0.0) -> Tissue:
    """A tissue from vertex positions (n_verts, 2), each cell's counterclockwise vertex
    indices and an optional periodic box size ``(Lx, Ly)`` (``None`` for a free boundary),
    sheared by the Lees-Edwards ``strain``.  The mesh is checked by
    :meth:`~vertexflow.mesh.Tissue.validate`, and no cell may intersect itself; vertex
    indices must be integers.

    Segmented tissues (images) enter here.  A free boundary cannot be sheared, so a
    nonzero ``strain`` without ``box_size`` is an error.
    """
    if box_size is None:
        if strain:
            raise ParameterError(
                f"strain = {strain!r} needs a periodic box: give box_size=(Lx, Ly), or drop "
                "strain for a free boundary"
            )
        box = Box.free()
    else:
        box = Box.periodic_box(*box_size, strain=strain)
    tissue = Tissue.from_polygons(positions, cells, box)
    check_simple(tissue)
    return tissue
