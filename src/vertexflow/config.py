"""Run parameters: one validated dataclass, read from TOML files and the command line.

Keys are the paper's symbols (``K_A``, ``A0``, ``K_P``, ``P0``, ``beta``, ``gamma``,
``dt``, ...) and the defaults are those of :mod:`vertexflow.defaults`.  Every key of
:class:`RunConfig` is accepted in a TOML file (``--config run.toml``) with underscores or
dashes (``record_every`` or ``record-every``); command-line options override the file.
An unknown key is an error that lists the valid ones.  The lower-case keys of older
versions (``ka``, ``kp``, ``a0``, ``p0``; :data:`LEGACY_KEYS`), which older trajectory
files store, are read as the new ones.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path

from . import defaults
from .errors import ParameterError
from .mesh import SHAPE_TENSORS
from .physics import T1_RULES
from .tissues import builder
from .validation import require_choice, require_integer, require_number

#: Keys of earlier vertexflow versions and the keys they are now.
LEGACY_KEYS = {"ka": "K_A", "kp": "K_P", "a0": "A0", "p0": "P0"}


@dataclass(frozen=True)
class RunConfig:
    """Everything that defines a run (units: lengths sqrt(A0), time gamma/(K_A A0)).

    ``init``: initial tissue, a name of :data:`vertexflow.tissues.INITS` (hexagonal,
    voronoi, single); ``cells``: number of cells (default 1000, or the fixed count of a
    small system such as the single cell); ``K_A``, ``A0``, ``K_P``, ``P0``, ``beta``:
    the model (main text Eqs. 1-3); ``gamma``: the vertex friction; ``shape_tensor``:
    edge, vertex_inertia or area_inertia; ``dt``: time step; ``steps``: total steps of
    the run; ``record_every``: observables and checkpoint every this many steps;
    ``frame_every``: stored frames every this many steps, a multiple of record_every
    (default: the smallest multiple of record_every that is at least 1000);
    ``t1_threshold``: Delta_T1 (0 disables T1s); ``t1_rule``: the T1 rule (fixed,
    double, lengthening or energy; see :mod:`vertexflow.physics.t1`); ``t1_new_length``:
    length of a flipped edge (default 1.5 Delta_T1); ``t1_window``: window tau of k_T1;
    ``z_threshold``: vertex-cluster distance for Z; ``noise``: initial Gaussian vertex
    noise; ``seed``: random seed (None draws one, which is stored); ``prepare``:
    stress-free preparation of periodic tissues (supplement Sec. I.B).
    """

    init: str = "hexagonal"
    cells: int | None = None
    K_A: float = defaults.K_A
    A0: float = defaults.A0
    K_P: float = defaults.K_P
    P0: float = defaults.P0
    beta: float = defaults.BETA
    gamma: float = defaults.GAMMA
    shape_tensor: str = defaults.SHAPE_TENSOR
    dt: float = defaults.DT
    steps: int = defaults.STEPS
    record_every: int = defaults.RECORD_EVERY
    frame_every: int | None = None
    t1_threshold: float = defaults.T1_THRESHOLD
    t1_rule: str = defaults.DEFAULT_T1_RULE
    t1_new_length: float | None = None
    t1_window: float = defaults.T1_WINDOW
    z_threshold: float = defaults.Z_THRESHOLD
    noise: float = defaults.NOISE
    seed: int | None = None
    prepare: bool = True

    def __post_init__(self):
        kind = builder(self.init)
        if self.cells is None:
            object.__setattr__(self, "cells", kind.default_cells)
        require_choice("shape_tensor", self.shape_tensor, tuple(SHAPE_TENSORS))
        require_choice("t1_rule", self.t1_rule, tuple(T1_RULES))
        require_integer("cells", self.cells, 1, defaults.MAX_CELLS,
                        "a million cells need about 1 GB and a second a step")
        require_integer("steps", self.steps, 0, defaults.MAX_STEPS,
                        "10^9 steps of 1000 cells take about a day; continue a run with "
                        "--resume and a larger --steps")
        require_integer("record_every", self.record_every, 1, defaults.MAX_STEPS,
                        "the most steps of a run")
        if self.frame_every is None:
            object.__setattr__(self, "frame_every", defaults.frame_every_for(self.record_every))
        require_integer("frame_every", self.frame_every, 1, defaults.MAX_STEPS,
                        "the most steps of a run")
        if self.frame_every % self.record_every:
            raise ParameterError(
                f"frame_every = {self.frame_every} must be a multiple of record_every = "
                f"{self.record_every} (frames are taken at record steps); e.g. frame_every = "
                f"{defaults.frame_every_for(self.record_every)}, or leave it out"
            )
        require_number("beta", self.beta)
        for name in ("K_A", "A0", "gamma", "dt", "t1_window", "z_threshold"):
            require_number(name, getattr(self, name), minimum=0, strict=True)
        for name in ("K_P", "P0", "t1_threshold", "noise"):
            require_number(name, getattr(self, name), minimum=0)
        if self.t1_new_length is not None:
            require_number("t1_new_length", self.t1_new_length, minimum=0, strict=True)
        if self.seed is not None:
            require_integer("seed", self.seed, 0, defaults.MAX_SEED,
                            "seeds are stored as 64-bit integers")
        if not isinstance(self.prepare, bool):
            raise ParameterError(f"prepare = {self.prepare!r}; expected true or false")
        kind.check_cells(self.init, self.cells)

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
        """A config from keys with dashes or underscores, legacy keys included."""
        return cls(**normal_keys(values))

    @classmethod
    def from_toml(cls, path) -> "RunConfig":
        return cls.from_dict(load_toml(path))


def normal_keys(values: dict, where: str = "") -> dict:
    """``values`` with dashes turned into underscores and legacy keys renamed; unknown
    keys, and a key given both in its new and its legacy spelling, are refused."""
    out = {}
    for key, value in values.items():
        name = key.replace("-", "_")
        name = LEGACY_KEYS.get(name, name)
        if name in out:
            raise ParameterError(f"{name} is given twice{where} (as {key!r} and under another "
                                 "spelling); give it once")
        out[name] = value
    check_keys(out, where)
    return out


def check_keys(values: dict, where: str = "") -> None:
    """Refuse unknown keys, listing the valid ones."""
    unknown = sorted(set(values) - set(RunConfig.keys()))
    if unknown:
        raise ParameterError(
            f"unknown parameter{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))}"
            f"{where}; valid ones are: {', '.join(RunConfig.keys())}"
        )


def read_toml(path, what: str, not_text: str) -> tuple[str, dict]:
    """The text of the TOML file ``path`` and its tables; ``what`` names the file in the
    error of an unreadable one, ``not_text`` is the error of a file that is not text."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"cannot read the {what} {str(path)!r}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ParameterError(not_text) from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{str(path)!r} is not valid TOML: {exc}") from None


def load_toml(path) -> dict:
    """The key/value pairs of a TOML run file (flat, or under a ``[run]`` table)."""
    _, data = read_toml(path, "config file", f"--config {str(path)!r} is not a text file; give "
                        "a TOML file of run parameters")
    if set(data) == {"run"} and isinstance(data["run"], dict):
        data = data["run"]
    return normal_keys(data, where=f" in {str(path)!r}")

