"""A sweep file: the run options every point shares, the grid, and what is measured.

A sweep is a TOML file of three tables::

    [run]                 # any key of RunConfig, the same for every point
    cells = 100
    steps = 100000
    [grid]                # one dimension per key of RunConfig: a list, or a range
    beta = {start = 0.0, stop = 0.6, step = 0.05}
    P0 = [1.0, 2.0, 3.0]
    seed = [1, 2, 3]      # replicas: means and standard errors over seeds
    [measure]
    window = 100          # time at the end over which steady-state values are averaged
    shear_modulus = true  # step-strain G_xy of each point's final state
    yield_stress = false  # quasi-static shear ramp of each point's final state

Grid and run keys are those of :class:`~vertexflow.config.RunConfig` (one source of truth:
an unknown key is refused, listing the valid ones).  A range includes its stop (up to
rounding).  Every point's parameters are checked before anything runs: a grid value that
is invalid at every point it appears in (``cells = -1``) is refused; a combination that
is invalid only together with other values is reported as a failed point.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, fields

from .. import defaults
from ..config import RunConfig, normal_keys, read_toml
from ..errors import ParameterError, VertexflowError
from ..validation import require_integer, require_number

#: Decimals a range value is rounded to (so that 0.1 + 2 * 0.1 is 0.3).
RANGE_DECIMALS = 12


@dataclass(frozen=True)
class Measure:
    """What is measured at every point (the ``[measure]`` table; times in gamma/(K_A A0)).

    ``window``: time at the end of the run over which the steady-state observables are
    averaged (0: the last record); ``shear_modulus``: a step strain of ``strain``,
    relaxed ``relax`` and averaged ``shear_window`` before and after
    (:func:`vertexflow.rheology.step_shear`); ``yield_stress``: a quasi-static shear
    ramp in steps of ``strain_step``, each relaxed ``relax``, up to ``max_strain``
    (:func:`vertexflow.rheology.ramp_shear`).  Both start from the run's final state.
    """

    window: float = defaults.SWEEP_WINDOW
    shear_modulus: bool = False
    yield_stress: bool = False
    strain: float = defaults.SHEAR_STRAIN
    relax: float = defaults.SHEAR_RELAX
    shear_window: float = defaults.SHEAR_WINDOW
    strain_step: float = defaults.SHEAR_STRAIN_STEP
    max_strain: float = defaults.SHEAR_MAX_STRAIN

    def __post_init__(self):
        require_number("window", self.window, minimum=0)
        for name in ("shear_modulus", "yield_stress"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"{name} = {getattr(self, name)!r} in [measure]; "
                                     "expected true or false")
        for name in ("relax", "shear_window", "strain_step", "max_strain"):
            require_number(name, getattr(self, name), minimum=0, strict=True)
        if require_number("strain", self.strain) == 0:
            raise ParameterError("strain = 0 in [measure]; a step shear needs a nonzero "
                                 "strain (e.g. 0.01)")

    @classmethod
    def from_dict(cls, values: dict) -> "Measure":
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(values) - set(names))
        if unknown:
            raise ParameterError(f"unknown key{'s' if len(unknown) > 1 else ''} "
                                 f"{', '.join(map(repr, unknown))} in [measure]; valid ones "
                                 f"are: {', '.join(names)}")
        return cls(**values)

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _range(key: str, spec: dict) -> tuple:
    """The values ``start, start + step, ...`` up to ``stop`` included."""
    if set(spec) != {"start", "stop", "step"}:
        raise ParameterError(f"grid key {key} = {spec!r}; a range is "
                             "{start = ..., stop = ..., step = ...} (or give a list)")
    start, stop = (require_number(f"{key}.{k}", spec[k]) for k in ("start", "stop"))
    step = require_number(f"{key}.step", spec["step"], minimum=0, strict=True)
    n = math.floor((stop - start) / step + 1e-9)
    if n < 0:
        raise ParameterError(f"grid key {key}: stop = {stop:g} is below start = {start:g}")
    require_integer(f"the points of grid key {key}", n + 1, 1, defaults.MAX_SWEEP_POINTS,
                    "use a larger step")
    integral = all(isinstance(spec[k], int) and not isinstance(spec[k], bool) for k in spec)
    return tuple(int(start + k * step) if integral else round(start + k * step, RANGE_DECIMALS)
                 for k in range(n + 1))


def _values(key: str, raw) -> tuple:
    values = _range(key, raw) if isinstance(raw, dict) else raw
    if not isinstance(values, (list, tuple)) or not values:
        raise ParameterError(f"grid key {key} = {raw!r}; expected a non-empty list or a "
                             "range {start = ..., stop = ..., step = ...}")
    if len(set(map(repr, values))) != len(values):
        raise ParameterError(f"grid key {key} repeats a value ({list(values)}); give each once")
    return tuple(values)


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep: ``run`` (shared RunConfig keys), ``grid`` (key -> values, in the
    file's order), ``measure`` and the file's ``text``."""

    run: dict
    grid: dict
    measure: Measure
    text: str = ""

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.grid.values())

    @property
    def n_points(self) -> int:
        return math.prod(self.shape)

    def points(self):
        """Every point as a dict of its grid values, in C order of the grid."""
        keys = list(self.grid)
        for combo in itertools.product(*self.grid.values()):
            yield dict(zip(keys, combo))

    def config(self, point: dict) -> RunConfig:
        """The RunConfig of a point (a :class:`ParameterError` if it is invalid)."""
        return RunConfig.from_dict({**self.run, **point})

    def identity(self) -> str:
        """What must not change between a sweep and its resume: ``[run]`` and ``[measure]``."""
        return json.dumps({"run": self.run, "measure": self.measure.to_dict()}, sort_keys=True)

    @classmethod
    def from_dict(cls, data: dict, text: str = "", where: str = "") -> "Sweep":
        unknown = sorted(set(data) - {"run", "grid", "measure"})
        tables = [name for name in ("run", "grid", "measure")
                  if not isinstance(data.get(name, {}), dict)]
        if tables:
            raise ParameterError(f"{tables[0]} = {data[tables[0]]!r}{where} is not a table; "
                                 f"write it as [{tables[0]}] with key = value lines below")
        if unknown:
            raise ParameterError(f"unknown table{'s' if len(unknown) > 1 else ''} "
                                 f"{', '.join(map(repr, unknown))}{where}; a sweep file has "
                                 "[run], [grid] and [measure]")
        run = normal_keys(data.get("run", {}), where=f" in [run]{where}")
        raw_grid = normal_keys(data.get("grid", {}), where=f" in [grid]{where}")
        if not raw_grid:
            raise ParameterError(f"the [grid] table{where} is empty or missing; give at least "
                                 "one key, e.g. beta = [0.1, 0.2]")
        both = sorted(set(run) & set(raw_grid))
        if both:
            raise ParameterError(f"{', '.join(both)} given both in [run] and [grid]{where}; "
                                 "give each key in one of them")
        if "seed" not in run and "seed" not in raw_grid:
            raise ParameterError(f"no seed{where}: give seed in [run] or [grid] (a sweep must "
                                 "give the same numbers when rerun or resumed)")
        grid = {key: _values(key, raw) for key, raw in raw_grid.items()}
        require_integer("the number of points of the grid", math.prod(map(len, grid.values())),
                        1, defaults.MAX_SWEEP_POINTS, "split the sweep into several files")
        sweep = cls(run, grid, Measure.from_dict(data.get("measure", {})), text)
        sweep.check()
        return sweep if text else cls(run, grid, sweep.measure, sweep.to_toml())

    def to_toml(self) -> str:
        """The sweep as a TOML file (the grid as lists; [measure] in full), which
        :func:`load_sweep` reads back to an equal sweep."""
        def table(name: str, values: dict) -> list[str]:
            return [f"[{name}]", *(f"{key} = {json.dumps(value)}" for key, value in values.items())]

        grid = {key: list(values) for key, values in self.grid.items()}
        return "\n".join(table("run", self.run) + [""] + table("grid", grid) + [""]
                         + table("measure", self.measure.to_dict())) + "\n"

    def check(self) -> None:
        """Refuse a grid value that is invalid at every point it appears in."""
        valid, error = set(), {}
        for point in self.points():
            try:
                self.config(point)
            except VertexflowError as exc:
                for item in point.items():
                    error.setdefault((item[0], repr(item[1])), str(exc))
            else:
                valid.update((key, repr(value)) for key, value in point.items())
        for (key, value), message in error.items():
            if (key, value) not in valid:
                raise ParameterError(f"grid key {key} = {value} is invalid at every point: "
                                     f"{message}")


def load_sweep(path) -> Sweep:
    """The :class:`Sweep` of a TOML file."""
    text, data = read_toml(path, "sweep file", f"{str(path)!r} is not a text file; give a "
                           "TOML sweep file")
    return Sweep.from_dict(data, text, where=f" in {str(path)!r}")
