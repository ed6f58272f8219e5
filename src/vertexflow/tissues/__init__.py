"""The tissues room: every way to make an initial tissue, and the registry of ``--init`` names.

Tissues from segmented images: :mod:`.labels` (a label image to a tissue, and back) and
:mod:`.tracking` (a segmented movie: tracked cells, velocities, T1 transitions).

:data:`INITS` maps the name a run gives (``RunConfig.init``, ``vertexflow run --init``) to
a :class:`Builder`: the function and the kind of box it makes.  Everything else asks the
registry (the default number of cells, whether a tissue can be sheared or prepared
stress-free), so that a new kind of tissue is one entry here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..defaults import N_CELLS, RHOMBILE_SHAPE
from ..errors import ParameterError
from ..validation import lookup
from .arrays import from_arrays
from .clusters import four_cell_cluster, four_cell_periodic
from .labels import from_labels, to_labels
from .lattices import HEX_RADIUS, hexagonal, hexagonal_shape, merge_periodic_points, rhombile
from .noise import perturb
from .single import single_cell
from .voronoi import voronoi


@dataclass(frozen=True)
class Builder:
    """One ``--init`` choice.

    ``make(n_cells, seed)`` builds the tissue without vertex noise (a run adds the noise
    after the stress-free preparation); ``periodic`` says whether it lies in a periodic
    box (only those are prepared stress-free and can be sheared); ``n_cells`` is the
    fixed number of cells of a small system (None: any number, ``default`` if none is
    given).
    """

    make: Callable
    periodic: bool
    description: str
    n_cells: int | None = None
    default: int = N_CELLS

    @property
    def small_system(self) -> bool:
        """Whether this is a small system of a fixed number of cells (one cell, four
        cells): its activity ramp is that of Movies S4-S5."""
        return self.n_cells is not None

    @property
    def default_cells(self) -> int:
        return self.default if self.n_cells is None else self.n_cells

    def check_cells(self, name: str, cells: int) -> None:
        """Refuse a number of cells this builder cannot make."""
        if self.n_cells is not None and cells != self.n_cells:
            raise ParameterError(
                f"init = {name!r} makes {self.n_cells} cell(s) but cells = {cells}; pass "
                f"--cells {self.n_cells} (or leave --cells out)"
            )


#: Every ``--init`` name and its builder.
INITS = {
    "hexagonal": Builder(lambda n, seed: hexagonal(n, noise=0.0, seed=seed), True,
                         "periodic honeycomb of regular hexagons"),
    "voronoi": Builder(lambda n, seed: voronoi(n, noise=0.0, seed=seed), True,
                       "random periodic Voronoi tessellation"),
    "rhombile": Builder(lambda n, seed: rhombile(n_cells=n), True,
                        "perfect rhombile (calisson) crystal with 6-fold vertices; a multiple "
                        "of 3 cells", default=3 * RHOMBILE_SHAPE[0] * RHOMBILE_SHAPE[1]),
    "single": Builder(lambda n, seed: single_cell(noise=0.0, seed=seed), False,
                      "one free regular hexagon (no box)", n_cells=1),
    "four": Builder(lambda n, seed: four_cell_cluster(noise=0.0, seed=seed), False,
                    "four free regular hexagons in a 2 x 2 cluster (no box)", n_cells=4),
    "four-periodic": Builder(lambda n, seed: four_cell_periodic(noise=0.0, seed=seed), True,
                             "the 2 x 2 periodic honeycomb", n_cells=4),
}


def builder(name: str) -> Builder:
    """The :class:`Builder` of the ``--init`` name ``name``."""
    return lookup("init", name, INITS)


__all__ = ["Builder", "INITS", "builder", "from_arrays", "hexagonal", "hexagonal_shape",
           "rhombile", "voronoi", "single_cell", "four_cell_cluster", "four_cell_periodic",
           "perturb", "merge_periodic_points", "HEX_RADIUS", "from_labels", "to_labels"]
