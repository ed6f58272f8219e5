"""What every command shares: the parser class, the run options and how their values
are gathered (defaults, then a TOML file, then the command line)."""

from __future__ import annotations

import argparse
import json
import math

from .. import defaults
from ..config import RunConfig, load_toml
from ..mesh import SHAPE_TENSORS
from ..physics import T1_RULES
from ..tissues import INITS


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors list the valid options."""

    def error(self, message):
        options = sorted({o for a in self._actions for o in a.option_strings if o.startswith("--")})
        hint = f"\nvalid options: {' '.join(options)}" if "unrecognized" in message else ""
        if "required: command" in message:
            commands = [c.dest for a in self._actions if a.dest == "command"
                        for c in a._choices_actions]
            hint = f"\ncommands: {', '.join(commands)}; see vertexflow COMMAND --help"
        self.exit(2, f"{self.prog}: error: {message}{hint}\n")


#: (option, RunConfig key, type, help) of every run parameter on the command line.
RUN_OPTIONS = (
    ("--init", "init", str, "initial tissue: " + "; ".join(
        f"{name} ({kind.description})" for name, kind in INITS.items()) + " (default hexagonal)"),
    ("--cells", "cells", int, f"number of cells (default {defaults.N_CELLS}; 1 for --init single)"),
    ("--beta", "beta", float,
     f"active stress amplitude beta, sigma_act = -beta Q (default {defaults.BETA:g})"),
    ("--p0", "P0", float, f"preferred perimeter P0 in sqrt(A0) (default {defaults.P0:g})"),
    ("--ka", "K_A", float, f"area modulus K_A (default {defaults.K_A:g})"),
    ("--kp", "K_P", float, f"perimeter modulus K_P in K_A A0 (default {defaults.K_P:g})"),
    ("--a0", "A0", float, f"preferred area A0 (default {defaults.A0:g})"),
    ("--gamma", "gamma", float, f"vertex friction gamma (default {defaults.GAMMA:g})"),
    ("--shape-tensor", "shape_tensor", str,
     f"shape tensor of the active stress: {', '.join(SHAPE_TENSORS)} "
     f"(default {defaults.SHAPE_TENSOR})"),
    ("--dt", "dt", float, f"time step in gamma/(K_A A0) (default {defaults.DT:g})"),
    ("--steps", "steps", int, f"total number of steps (default {defaults.STEPS})"),
    ("--record-every", "record_every", int,
     f"record observables every N steps (default {defaults.RECORD_EVERY})"),
    ("--frame-every", "frame_every", int,
     f"store a frame every N steps, a multiple of --record-every (default: the smallest "
     f"multiple of it that is >= {defaults.FRAME_STEPS})"),
    ("--t1-threshold", "t1_threshold", float,
     f"T1 edge-length threshold Delta_T1 (default {defaults.T1_THRESHOLD:g})"),
    ("--t1-rule", "t1_rule", str,
     f"T1 rule: {', '.join(T1_RULES)} (default {defaults.DEFAULT_T1_RULE}; see docs/rhombile.md)"),
    ("--t1-new-length", "t1_new_length", float,
     f"length of a flipped edge (default {defaults.T1_NEW_LENGTH_FACTOR:g} Delta_T1)"),
    ("--t1-window", "t1_window", float,
     f"window tau of the T1 rate k_T1 (default {defaults.T1_WINDOW:g})"),
    ("--z-threshold", "z_threshold", float,
     f"vertex cluster distance for Z (default {defaults.Z_THRESHOLD:g})"),
    ("--noise", "noise", float, f"initial Gaussian vertex noise (default {defaults.NOISE:g})"),
    ("--seed", "seed", int, "random seed (default: drawn and stored in the file)"),
)


#: The valid values of the run options that name something.
CHOICES = {"init": tuple(INITS), "shape_tensor": tuple(SHAPE_TENSORS), "t1_rule": tuple(T1_RULES)}


def add_run_options(parser, skip=()) -> None:
    """The run parameters (all but the keys in ``skip``), ``--config`` and ``--no-prepare``."""
    parser.add_argument("--config", help="TOML file of run parameters (command-line values win)")
    for option, key, kind, text in RUN_OPTIONS:
        if key not in skip:
            parser.add_argument(option, dest=key, type=kind, default=None, help=text,
                                choices=CHOICES.get(key))
    parser.add_argument("--no-prepare", dest="prepare", action="store_false", default=None,
                        help="skip the stress-free preparation of periodic tissues "
                             "(default: prepare them, supplement Sec. I.B)")


def add_protocol_options(parser, options) -> None:
    """Float options ``(flag, default, help)`` of a protocol.  They are stored as None
    when not given, so that a resume can tell the options given (which must repeat the
    stored protocol) from the defaults (:func:`protocol_values`)."""
    for flag, default, text in options:
        shown = default if isinstance(default, str) else format(default, "g")
        parser.add_argument(flag, type=float, default=None, help=f"{text} (default {shown})")


def protocol_values(args, options, given_only: bool = False) -> dict:
    """The values of the protocol ``options`` by key: those given, or all with defaults."""
    out = {}
    for flag, default, _ in options:
        key = flag.lstrip("-").replace("-", "_")
        value = getattr(args, key)
        if value is not None or not given_only:
            out[key] = default if value is None else value
    return out


def command_line_values(args) -> dict:
    """The run parameters given on the command line."""
    keys = [key for _, key, _, _ in RUN_OPTIONS] + ["prepare"]
    return {k: getattr(args, k) for k in keys if getattr(args, k, None) is not None}


def config_values(args) -> dict:
    """The run parameters of ``--config`` overridden by those on the command line."""
    values = load_toml(args.config) if args.config else {}
    values.update(command_line_values(args))
    return values


def run_config(args) -> RunConfig:
    return RunConfig.from_dict(config_values(args))


def finite_or_none(value):
    """``value`` with every non-finite float (NaN, inf) replaced by None, recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    return value


def print_json(data, indent=None) -> None:
    """Print ``data`` as strict JSON (a non-finite number, which JSON lacks, as null)."""
    print(json.dumps(finite_or_none(data), indent=indent, allow_nan=False))
