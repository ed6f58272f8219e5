"""The ``vertexflow`` command line, one module per command group: :mod:`.run` (``run``,
``info``), :mod:`.shear` (``shear step|ramp``), :mod:`.activity` (``activity-ramp``,
alias ``ramp``), :mod:`.media` (``plot``, ``movie``, ``export``), :mod:`.theory`
(``theory``), :mod:`.sweep` (``sweep``, ``phase-diagram``, ``curves``), :mod:`.defects`
(``defects``), :mod:`.labels` (``analyze-labels``).

Parameters come from :mod:`vertexflow.defaults`, then a TOML file (``--config``), then the
command line.  The library stays quiet; the command line asks for progress bars and
prints.  Errors print one line naming the problem and the fix and exit with 2.
"""

from __future__ import annotations

import re
import shlex
import sys

from .._version import __version__
from ..errors import Interrupted, VertexflowError
from ..io.files import reason
from . import activity, defects, labels, media, run, shear, sweep, theory
from .common import Parser

#: The command groups, in the order ``vertexflow --help`` lists them.
GROUPS = (run, shear, media, activity, theory, sweep, defects, labels)


def build_parser() -> Parser:
    """The parser; ``parser.subcommands`` maps each command to its own parser."""
    parser = Parser(prog="vertexflow",
                    description="Simulate and analyse active vertex models of epithelial tissue.")
    parser.add_argument("--version", action="version", version=f"vertexflow {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=Parser, required=True)
    parser.subcommands = {}
    for group in GROUPS:
        parser.subcommands.update(group.add_parsers(sub))
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # report unknown options against the subcommand, listing its valid ones
        name = args.command + (f" {args.protocol}" if args.command == "shear" else "")
        parser.subcommands[name].error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return args.handler(args)
    except Interrupted as exc:
        print(f"\nvertexflow: {exc}{continuation(exc)}", file=sys.stderr)
        return 130
    except VertexflowError as exc:
        command = args.command + (f" {args.protocol}" if args.command == "shear" else "")
        print(f"vertexflow: error: {as_option(str(exc), parser.subcommands[command])}",
              file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `vertexflow info --json run.h5 | head`
        sys.stderr.close()
        return 0
    except OSError as exc:  # a file the command reads or writes (vertexflow's own are checked)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"vertexflow: error: {where}{reason(exc)}; check the path and its permissions",
              file=sys.stderr)
        return 2
    except MemoryError:
        print("vertexflow: error: out of memory; use fewer --cells, or fewer frames",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\nvertexflow: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        if not _after_ctrl_c(exc):
            raise
        # e.g. numba interrupted while compiling a kernel fails on its half-built library
        print("\nvertexflow: interrupted", file=sys.stderr)
        return 130


def _after_ctrl_c(exc: BaseException) -> bool:
    """Whether ``exc`` was raised while a Ctrl-C (KeyboardInterrupt) was being handled."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def as_option(message: str, parser) -> str:
    """``message`` with a leading parameter name (``strain_step = 0``) spelt as the
    command's option (``--strain-step = 0``), so that the user sees what to change."""
    match = re.match(r"(\w+) = ", message)
    if match:
        flags = {a.dest: a.option_strings[-1] for a in parser._actions if a.option_strings}
        if match.group(1) in flags:
            return flags[match.group(1)] + message[len(match.group(1)):]
    return message


#: How an interrupted trajectory of each protocol is continued.
CONTINUE = {None: "vertexflow run --out {path} --resume",
            "shear_ramp": "vertexflow shear ramp --out {path} --resume",
            "activity_ramp": "vertexflow activity-ramp --out {path} --resume"}


def continuation(exc: Interrupted) -> str:
    """What to do after an interruption, on the command line."""
    if exc.path is None:
        return ""
    if exc.kind not in CONTINUE:
        return "; this protocol cannot be continued: rerun it"
    return f"; continue it with: {CONTINUE[exc.kind].format(path=shlex.quote(exc.path))}"
