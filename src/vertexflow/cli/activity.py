"""``vertexflow activity-ramp``: beta raised step by step in one trajectory (Movie S1).

``vertexflow ramp`` is the old name, kept as an alias for one release.
"""

from __future__ import annotations

from .. import defaults
from ..runner import resume_activity_ramp, run_activity_ramp
from .common import add_run_options, run_config

#: Names of the command; the second is deprecated and goes in the next release.
NAMES = ("activity-ramp", "ramp")


def add_parsers(sub) -> dict:
    ramp = sub.add_parser(
        NAMES[0], aliases=[NAMES[1]],
        help="activity ramp: beta raised step by step (Movie S1); "
             f"'{NAMES[1]}' is an alias kept for one release",
        description="Raise beta by --dbeta from --beta-start to --beta-end, relaxing "
                    "--t-relax after each step, in one trajectory.  'vertexflow ramp' is the "
                    "old name of this command, kept for one release.")
    ramp.add_argument("--beta-start", type=float, default=defaults.RAMP_BETA_START,
                      help=f"default {defaults.RAMP_BETA_START:g}")
    ramp.add_argument("--beta-end", type=float, default=defaults.RAMP_BETA_END,
                      help=f"default {defaults.RAMP_BETA_END:g}")
    ramp.add_argument("--dbeta", type=float, default=defaults.RAMP_DBETA,
                      help=f"default {defaults.RAMP_DBETA:g}")
    ramp.add_argument("--t-relax", type=float, default=defaults.RAMP_T_RELAX,
                      help=f"relaxation time after each increment (default {defaults.RAMP_T_RELAX:g})")
    ramp.add_argument("--out", default="activity_ramp.h5")
    add_run_options(ramp, skip=("beta", "steps"))
    ramp.add_argument("--resume", action="store_true", help="continue the ramp stored in --out")
    ramp.add_argument("--overwrite", action="store_true")
    ramp.add_argument("--quiet", action="store_true")
    ramp.set_defaults(handler=cmd_activity_ramp)
    return {name: ramp for name in NAMES}


def cmd_activity_ramp(args) -> int:
    progress = not args.quiet
    if args.resume:
        result = resume_activity_ramp(args.out, progress=progress)
    else:
        result = run_activity_ramp(run_config(args), args.out, args.beta_start, args.beta_end,
                                   args.dbeta, args.t_relax, progress=progress,
                                   overwrite=args.overwrite, log=print)
    obs = result.observables
    print(f"done: beta = {obs['beta']:g} at step {obs['step']}; results written to {result.path}")
    return 0
