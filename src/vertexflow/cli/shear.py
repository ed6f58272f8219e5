"""``vertexflow shear step|ramp``: shear modulus and yield stress in a Lees-Edwards box."""

from __future__ import annotations

from .. import defaults
from ..config import RunConfig
from ..errors import ParameterError
from ..runner import resume_shear_ramp, run_shear_ramp, run_step_shear
from .common import (Parser, add_protocol_options, add_run_options, command_line_values,
                     print_json, protocol_values, run_config)

#: The options of each protocol: (flag, default, help).
RELAX = (("--relax", defaults.SHEAR_RELAX,
          "relaxation time after the strain step(s), gamma/(K_A A0)"),)
STEP_OPTIONS = (
    ("--strain", defaults.SHEAR_STRAIN, "step strain"),
    ("--window", defaults.SHEAR_WINDOW, "averaging window before and after, gamma/(K_A A0)"),
)
RAMP_OPTIONS = (
    ("--strain-step", defaults.SHEAR_STRAIN_STEP, "strain increment"),
    ("--max-strain", defaults.SHEAR_MAX_STRAIN, "total strain"),
)


def add_parsers(sub) -> dict:
    shear = sub.add_parser("shear", help="shear modulus and yield stress (Lees-Edwards box)",
                           description="Shear a relaxed tissue in a Lees-Edwards box.")
    kinds = shear.add_subparsers(dest="protocol", parser_class=Parser, required=True)
    step = kinds.add_parser(
        "step", help="step strain: long-time shear modulus G_xy",
        description="Average sigma_xy over --window, impose --strain, relax for --relax, "
                    "average again: G_xy = (<sigma_xy>_after - <sigma_xy>_before)/strain.")
    add_protocol_options(step, STEP_OPTIONS)
    ramp = kinds.add_parser(
        "ramp", help="quasi-static shear ramp: stress-strain curve, yield stress",
        description="Raise the strain by --strain-step, relax for --relax, record sigma_xy; "
                    "up to --max-strain. Reports the yield stress (max sigma_xy) and G_xy.")
    add_protocol_options(ramp, RAMP_OPTIONS)
    ramp.add_argument("--resume", action="store_true", help="continue the ramp stored in --out")
    for p, default_out in ((step, None), (ramp, "ramp.h5")):
        p.add_argument("source", nargs="?", help="trajectory whose last frame is sheared "
                       "(default: a new tissue from the run options below)")
        add_protocol_options(p, RELAX)
        p.add_argument("--out", default=default_out, help="trajectory file of the protocol"
                       + (" (default: none, nothing is saved)" if default_out is None
                          else f" (default {default_out})"))
        p.add_argument("--json", action="store_true", help="print the result as one JSON object")
        p.add_argument("--overwrite", action="store_true", help="replace an existing --out")
        p.add_argument("--quiet", action="store_true", help="no progress bar")
        add_run_options(p)
        p.set_defaults(handler=cmd_shear)
    return {"shear step": step, "shear ramp": ramp}


def _shear_config(args) -> RunConfig | None:
    given = command_line_values(args)
    if args.source is not None:
        if given or args.config:
            raise ParameterError(
                f"{', '.join('--' + k.replace('_', '-') for k in given) or '--config'} "
                f"describe a new tissue, but {args.source!r} is given: its physics is used "
                "(drop those options, or the file)"
            )
        return None
    return run_config(args)


def cmd_shear(args) -> int:
    progress = not args.quiet
    log = None if args.json else print
    if args.protocol == "step":
        result = run_step_shear(args.source, _shear_config(args), out=args.out,
                                progress=progress, overwrite=args.overwrite, log=log,
                                **protocol_values(args, STEP_OPTIONS + RELAX))
        if args.json:
            print_json(result.to_dict())
        else:
            error = (f"{result.G_xy_err:.2g}" if result.G_xy_err == result.G_xy_err else
                     "? (a window holds fewer than two samples: lengthen --window)")
            print(f"G_xy = {result.G_xy:.6g} +- {error}  (strain {result.strain:g}; "
                  f"sigma_xy {result.sigma_before:.4g} -> {result.sigma_after:.4g})")
        return 0
    if args.resume:
        if args.source is not None or command_line_values(args) or args.config:
            raise ParameterError("--resume continues the ramp stored in --out with its own "
                                 "source and parameters; drop the source file and run options")
        result = resume_shear_ramp(args.out, progress,
                                   protocol_values(args, RAMP_OPTIONS + RELAX, given_only=True))
    else:
        result = run_shear_ramp(args.source, _shear_config(args), out=args.out,
                                progress=progress, overwrite=args.overwrite, log=log,
                                **protocol_values(args, RAMP_OPTIONS + RELAX))
    if args.json:
        print_json(result.to_dict())
    else:
        if result.yielded:
            print(f"yield stress {result.yield_stress:.6g} at strain {result.yield_strain:g}; "
                  f"G_xy (initial slope) = {result.G_xy:.6g}")
        else:
            print(f"no yield up to strain {result.strain[-1]:g} (sigma_xy was still rising, "
                  f"at {result.yield_stress:.6g}; raise --max-strain); G_xy (initial slope) = "
                  f"{result.G_xy:.6g}")
        print(f"stress-strain curve written to {args.out}")
    return 0
