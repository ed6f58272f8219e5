"""Run parameters: one validated dataclass, read from TOML files and the command line.

Every key of :class:`RunConfig` is accepted in a TOML file (``--config run.toml``) with
underscores or dashes (``record_every`` or ``record-every``); command-line options
override the file.  An unknown key is an error that lists the valid ones.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path

from .errors import ParameterError
from .geometry import SHAPE_TENSORS
from .topology import DEFAULT_T1_RULE, T1_RULES
from .validation import require_choice, require_integer, require_number

INITS = ("hexagonal", "voronoi", "single")


@dataclass(frozen=True)
class RunConfig:
    """Everything that defines a run (units: lengths sqrt(A0), time gamma/(K_A A0)).

    ``init``: initial tissue (hexagonal, voronoi or single free cell); ``cells``: number
    of cells (default 1000, or 1 for a single cell); ``beta``, ``p0``, ``ka``, ``kp``, ``a0``, ``gamma``: the model's beta, P0,
    K_A, K_P, A0 and the vertex friction; ``shape_tensor``: edge, vertex_inertia or
    area_inertia; ``dt``: time step; ``steps``: total steps of the run;
    ``record_every``: observables and checkpoint every this many steps; ``frame_every``:
    stored frames every this many steps (a multiple of record_every);
    ``t1_threshold``: Delta_T1 (0 disables T1s); ``t1_rule``: the T1 rule
    (fixed, double, lengthening or energy; see :mod:`vertexflow.topology`); ``t1_new_length``: length of a flipped
    edge (default 1.5 Delta_T1); ``t1_window``: window tau of k_T1; ``z_threshold``:
    vertex-cluster distance for Z; ``noise``: initial Gaussian vertex noise; ``seed``:
    random seed (None draws one, which is stored); ``prepare``: stress-free preparation
    of periodic tissues (supplement Sec. I.B).
    """

    init: str = "hexagonal"
    cells: int | None = None
    beta: float = 0.3
    p0: float = 1.0
    ka: float = 1.0
    kp: float = 0.02
    a0: float = 1.0
    gamma: float = 1.0
    shape_tensor: str = "edge"
    dt: float = 0.01
    steps: int = 100_000
    record_every: int = 100
    frame_every: int = 1000
    t1_threshold: float = 0.01
    t1_rule: str = DEFAULT_T1_RULE
    t1_new_length: float | None = None
    t1_window: float = 100.0
    z_threshold: float = 0.01
    noise: float = 0.01
    seed: int | None = None
    prepare: bool = True

    def __post_init__(self):
        require_choice("init", self.init, INITS)
        if self.cells is None:  # 1000 cells, or the one cell of init = "single"
            object.__setattr__(self, "cells", 1 if self.init == "single" else 1000)
        require_choice("shape_tensor", self.shape_tensor, tuple(SHAPE_TENSORS))
        require_choice("t1_rule", self.t1_rule, tuple(T1_RULES))
        require_integer("cells", self.cells, 1)
        require_integer("steps", self.steps, 0)
        require_integer("record_every", self.record_every, 1)
        require_integer("frame_every", self.frame_every, 1)
        if self.frame_every % self.record_every:
            raise ParameterError(
                f"frame_every = {self.frame_every} must be a multiple of record_every = "
                f"{self.record_every} (frames are taken at record steps)"
            )
        require_number("beta", self.beta)
        for name in ("ka", "a0", "gamma", "dt", "t1_window", "z_threshold"):
            require_number(name, getattr(self, name), minimum=0, strict=True)
        for name in ("kp", "p0", "t1_threshold", "noise"):
            require_number(name, getattr(self, name), minimum=0)
        if self.t1_new_length is not None:
            require_number("t1_new_length", self.t1_new_length, minimum=0, strict=True)
        if self.seed is not None:
            require_integer("seed", self.seed, 0)
        if not isinstance(self.prepare, bool):
            raise ParameterError(f"prepare = {self.prepare!r}; expected true or false")
        if self.init == "single" and self.cells != 1:
            raise ParameterError(
                f"init = 'single' makes one free cell but cells = {self.cells}; pass --cells 1"
            )

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def replace(self, **changes) -> "RunConfig":
        check_keys(changes)
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, values: dict) -> "RunConfig":
        values = {_normal(k): v for k, v in values.items()}
        check_keys(values)
        return cls(**values)

    @classmethod
    def from_toml(cls, path) -> "RunConfig":
        return cls.from_dict(load_toml(path))


def _normal(key: str) -> str:
    return key.replace("-", "_")


def check_keys(values: dict, where: str = "") -> None:
    """Refuse unknown keys, listing the valid ones."""
    unknown = sorted(set(values) - set(RunConfig.keys()))
    if unknown:
        raise ParameterError(
            f"unknown parameter{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}"
            f"{where}; valid ones are: {', '.join(RunConfig.keys())}"
        )


def load_toml(path) -> dict:
    """The key/value pairs of a TOML run file (flat, or under a ``[run]`` table)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ParameterError(f"cannot read the config file {str(path)!r}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{str(path)!r} is not valid TOML: {exc}") from None
    if set(data) == {"run"} and isinstance(data["run"], dict):
        data = data["run"]
    values = {_normal(k): v for k, v in data.items()}
    check_keys(values, where=f" in {str(path)!r}")
    return values
