"""The ``vertexflow`` command line, one module per command group: :mod:`.run` (``run``,
``info``), :mod:`.shear` (``shear step|ramp``), :mod:`.activity` (``activity-ramp``,
alias ``ramp``), :mod:`.media` (``plot``, ``movie``, ``export``), :mod:`.theory`
(``theory``).

Parameters come from :mod:`vertexflow.defaults`, then a TOML file (``--config``), then the
command line.  The library stays quiet; the command line asks for progress bars and
prints.  Errors print one line naming the problem and the fix and exit with 2.
"""

from __future__ import annotations

import sys

from .._version import __version__
from ..errors import VertexflowError
from . import activity, media, run, shear, theory
from .common import Parser

#: The command groups, in the order ``vertexflow --help`` lists them.
GROUPS = (run, shear, media, activity, theory)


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
    except VertexflowError as exc:
        print(f"vertexflow: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. `vertexflow info --json run.h5 | head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("\nvertexflow: interrupted; the trajectory keeps every recorded step: continue it "
              "with --resume", file=sys.stderr)
        return 130
