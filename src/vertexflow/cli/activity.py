"""``vertexflow activity-ramp``: beta raised step by step in one trajectory (Movie S1 for a
sheet, Movies S4-S5 for the small systems).

``vertexflow ramp`` is the old name, kept as an alias for one release.
"""

from __future__ import annotations

from .. import defaults
from ..runner import resume_activity_ramp, run_activity_ramp
from ..tissues import builder
from .common import (add_protocol_options, add_run_options, config_values,
                     protocol_values, run_config)

def _both(key: str) -> str:
    """The two defaults of a ramp option, for its help."""
    sheet = defaults.activity_ramp_defaults(False)[key]
    small = defaults.activity_ramp_defaults(True)[key]
    return f"{sheet:g} for a sheet, {small:g} for --init single, four, four-periodic"


#: The options of the ramp: (flag, default as the help gives it, help); what is not given
#: comes from vertexflow.defaults.activity_ramp_defaults (Movie S1 or Movies S4-S5).
OPTIONS = (
    ("--beta-start", _both("beta_start"), "first beta, in K_A A0"),
    ("--beta-end", _both("beta_end"), "last beta"),
    ("--dbeta", _both("dbeta"), "beta increment"),
    ("--t-relax", _both("t_relax"), "relaxation time after each increment, gamma/(K_A A0)"),
    ("--kick", _both("kick"), "Gaussian vertex kick at the start of every plateau, sqrt(A0)"),
)

#: Names of the command; the second is deprecated and goes in the next release.
NAMES = ("activity-ramp", "ramp")


def add_parsers(sub) -> dict:
    ramp = sub.add_parser(
        NAMES[0], aliases=[NAMES[1]],
        help="activity ramp: beta raised step by step (Movies S1, S4-S5); "
             f"'{NAMES[1]}' is an alias kept for one release",
        description="Raise beta by --dbeta from --beta-start to --beta-end, relaxing "
                    "--t-relax after each step, in one trajectory.  'vertexflow ramp' is the "
                    "old name of this command, kept for one release.")
    add_protocol_options(ramp, OPTIONS)
    ramp.add_argument("--out", default="activity_ramp.h5",
                      help="trajectory file (default activity_ramp.h5)")
    add_run_options(ramp, skip=("beta", "steps"))
    ramp.add_argument("--resume", action="store_true", help="continue the ramp stored in --out")
    ramp.add_argument("--overwrite", action="store_true",
                      help="replace an existing --out trajectory")
    ramp.add_argument("--quiet", action="store_true", help="no progress bar")
    ramp.set_defaults(handler=cmd_activity_ramp)
    return {name: ramp for name in NAMES}


def cmd_activity_ramp(args) -> int:
    progress = not args.quiet
    if args.resume:
        result = resume_activity_ramp(args.out, progress=progress,
                                      protocol=protocol_values(args, OPTIONS, given_only=True),
                                      overrides=config_values(args))
    else:
        config = run_config(args)
        given = config_values(args)
        sparse = (builder(config.init).small_system and "record_every" not in given
                  and "frame_every" not in given)
        result = run_activity_ramp(config, args.out, progress=progress,
                                   overwrite=args.overwrite, log=print, sparse_records=sparse,
                                   **protocol_values(args, OPTIONS, given_only=True))
    obs = result.observables
    print(f"done: beta = {obs['beta']:g} at step {obs['step']}; results written to {result.path}")
    return 0
