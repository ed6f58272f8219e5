"""The table of recorded observables: one entry per observable, and nothing else to edit.

Every recorded observable is one :class:`Observable` in :data:`OBSERVABLES` (name,
function, dtype, shape, unit, description, plot label).  The run loop measures exactly
these (:func:`measure`), the trajectory file stores one series per entry, ``vertexflow
info`` prints them, ``vertexflow plot --observables`` draws a panel for each entry with a
label, and the README's table is :func:`markdown_table`.  Adding an observable is one
:func:`register` call with its function, which reads a :class:`State`.

Definitions: docs/model.md, "Observables".  Units: lengths sqrt(A0), time
gamma/(K_A A0), energy K_A A0^2, stress K_A A0.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable

import numpy as np

from .._kernels.forces import distribute_forces, energy_kernel, model_cell_coefficients
from .._kernels.stress import cell_stress_kernel
from ..errors import ParameterError
from ..mesh import Geometry, Polygons, cell_polygons, elongation
from .coordination import coordination
from .hexatic import psi6


@dataclass(frozen=True)
class State:
    """What an observable's function reads: a tissue at one step, its geometry under the
    model's shape tensor, and the run's T1 history.

    ``geometry`` is up to date with ``tissue``; ``t1`` is the run's
    :class:`~vertexflow.analysis.T1RateCounter`; ``gamma`` the vertex friction and
    ``z_threshold`` the cluster distance of Z.  :attr:`polygons` is computed once, for
    every observable that needs it.
    """

    tissue: Any
    model: Any
    geometry: Geometry
    step: int
    time: float
    gamma: float
    z_threshold: float
    t1: Any

    @cached_property
    def polygons(self) -> Polygons:
        """The tissue's unwrapped cell polygons (:func:`~vertexflow.mesh.cell_polygons`)."""
        return cell_polygons(self.tissue, self.geometry)


@dataclass(frozen=True)
class Observable:
    """One recorded observable.

    ``function(state)`` returns its value; ``dtype`` (``"f8"`` or ``"i8"``) and ``shape``
    (``()`` for a number) fix the stored series; ``label`` (matplotlib text) gives it a
    panel in ``vertexflow plot --observables`` (None: no panel).
    """

    name: str
    function: Callable[[State], Any]
    dtype: str
    unit: str
    description: str
    shape: tuple = ()
    label: str | None = None

    def __post_init__(self):
        if self.dtype not in ("f8", "i8"):
            raise ParameterError(f"dtype = {self.dtype!r} of observable {self.name!r}; "
                                 "expected 'f8' or 'i8'")

    def value(self, state: State):
        """The function's value as the stored type: int, float or a float64 array."""
        raw = self.function(state)
        if self.shape:
            return np.asarray(raw, dtype=np.float64).reshape(self.shape)
        return int(raw) if self.dtype == "i8" else float(raw)


def _forces(s: State) -> np.ndarray:
    g, t = s.geometry, s.tissue
    area_stress = np.empty((t.n_cells, 3))
    tension = np.empty(t.n_cells)
    model_cell_coefficients(g.area, g.perimeter, g.q_active, s.model.vector, area_stress, tension)
    forces = np.empty((t.n_verts, 2))
    distribute_forces(t.he_src, t.he_tgt, t.he_cell, t.he_twin, t.edges, g.edge_vec, g.edge_inv,
                      area_stress, tension, forces)
    return forces


def _rms(vectors: np.ndarray) -> float:
    """``sqrt(mean_i |v_i|^2)`` of the rows of ``vectors`` (n, 2), as one sum over the flat
    array (a sum along rows of a (n, 2) array is slow).  Not ``flat @ flat``: that calls
    BLAS, whose threads then spin on the cores a threaded run's kernels need (a 10^4-cell
    step on two threads took 2.5 times as long)."""
    flat = vectors.ravel()
    return float(np.sqrt(np.sum(flat * flat) / vectors.shape[0]))


def _stress(s: State) -> np.ndarray:
    g = s.geometry
    out = np.empty((s.tissue.n_cells, 3))
    xx, xy, yy = cell_stress_kernel(g.area, g.perimeter, g.q_edge, g.q_active, s.model.vector, out)
    return np.array([[xx, xy], [xy, yy]])


#: Every recorded observable, in the order it is recorded, stored and shown.
OBSERVABLES: dict[str, Observable] = {}


def register(observable: Observable) -> Observable:
    """Add ``observable`` to the table (from then on it is measured, stored, shown)."""
    if not isinstance(observable, Observable):
        raise ParameterError(f"{observable!r} is not an Observable; build one with "
                             "Observable(name, function, dtype, unit, description)")
    if observable.name in OBSERVABLES:
        raise ParameterError(f"an observable named {observable.name!r} is already registered; "
                             "choose another name or unregister it first")
    OBSERVABLES[observable.name] = observable
    return observable


def unregister(name: str) -> None:
    """Remove the observable ``name`` from the table."""
    if name not in OBSERVABLES:
        raise ParameterError(f"no observable named {name!r}; registered: {', '.join(OBSERVABLES)}")
    del OBSERVABLES[name]


for _entry in (
    Observable("step", lambda s: s.step, "i8", "1", "step number"),
    Observable("time", lambda s: s.time, "f8", "gamma/(K_A A0)", "time, step * dt"),
    Observable("strain", lambda s: s.tissue.box.strain, "f8", "1",
               "Lees-Edwards simple shear strain of the box"),
    Observable("beta", lambda s: s.model.beta, "f8", "K_A A0",
               "activity beta (it changes during an activity ramp)"),
    Observable("q", lambda s: elongation(s.geometry.q_active).mean(), "f8", "1",
               "mean cell elongation sqrt(2 tr Q^2) of the model's shape tensor", label="q"),
    Observable("psi6", lambda s: psi6(s.tissue, s.geometry, polygons=s.polygons), "f8", "1",
               "hexatic order", label=r"$\psi_6$"),
    Observable("Z", lambda s: coordination(s.tissue, s.z_threshold, s.geometry, s.polygons),
               "f8", "1", "mean coordination of vertex clusters", label="Z"),
    Observable("k_T1", lambda s: s.t1.rate(s.time), "f8", "per cell per unit time",
               "rate of non-repeated T1s over the window tau", label=r"$k_{T1}$"),
    Observable("n_T1", lambda s: s.t1.n_total, "i8", "1", "all T1 flips so far, repeats included"),
    Observable("energy", lambda s: energy_kernel(s.geometry.area, s.geometry.perimeter,
                                                 s.model.vector), "f8", "K_A A0^2",
               "vertex-model energy E", label="energy"),
    Observable("stress", _stress, "f8", "K_A A0", "tissue stress (2x2), active part included",
               shape=(2, 2), label=r"$\sigma$"),
    Observable("mean_area", lambda s: s.geometry.area.mean(), "f8", "A0", "mean cell area"),
    Observable("mean_perimeter", lambda s: s.geometry.perimeter.mean(), "f8", "sqrt(A0)",
               "mean cell perimeter"),
    Observable("rms_speed", lambda s: _rms(_forces(s)) / s.gamma,
               "f8", "sqrt(A0) K_A A0/gamma", "rms vertex speed, sqrt(mean of F_i^2)/gamma"),
):
    register(_entry)


@dataclass(frozen=True, eq=False)
class Observables(Mapping):
    """The observables of one state, read as ``obs["q"]`` or ``obs.q`` (names of
    :data:`OBSERVABLES`).  Compares like the dict of its values."""

    values: dict = field(repr=True)

    def __getitem__(self, name):
        return self.values[name]

    def __iter__(self):
        return iter(self.values)

    def __len__(self) -> int:
        return len(self.values)

    def __getattr__(self, name):
        try:
            return self.__dict__["values"][name]
        except KeyError:
            raise AttributeError(f"no observable {name!r}; recorded: "
                                 f"{', '.join(self.__dict__.get('values', {}))}") from None


def measure(state: State) -> Observables:
    """Every observable of :data:`OBSERVABLES` at ``state``."""
    return Observables({name: entry.value(state) for name, entry in OBSERVABLES.items()})


def markdown_table() -> str:
    """The README's table of recorded observables (one row per entry; a test checks that
    the README holds exactly this)."""
    rows = ["| observable | stored as | unit | meaning |", "|---|---|---|---|"]
    for o in OBSERVABLES.values():
        kind = {"f8": "float64", "i8": "int64"}[o.dtype]
        shape = f"(R, {', '.join(map(str, o.shape))})" if o.shape else "(R,)"
        rows.append(f"| `{o.name}` | {shape} {kind} | {o.unit} | {o.description} |")
    return "\n".join(rows)
