"""A parameter fuzzer over every option of every command (issue 9, "How we will know").

For random commands with random, often absurd, option values: the exit code is 0 or 2,
an error is one line (never a traceback), no call takes longer than a bound, and no input
file (a trajectory, a config file) changes.  The options are read from the parser
itself, so a new option is fuzzed without editing this file.
"""

import argparse
import hashlib
import math
import os
import signal
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vertexflow.cli import build_parser, main
from vertexflow.config import RunConfig
from vertexflow.runner import start_run

#: Seconds any one call may take (a small tissue: every accepted call is quick).
BOUND = 60
INTS = [-1, 0, 1, 2, 7, 150, 2**63, 2**70]
FLOATS = [-1.0, 0.0, 1e-12, 0.003, 0.3, 2.5, 1e20, 1e300, math.nan, math.inf, -math.inf]
WORDS = ["x", "", "1e3", "-"]


class Timeout(BaseException):
    pass


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    traj = folder / "in.h5"
    start_run(RunConfig(cells=16, steps=200, seed=1, frame_every=100), traj)
    config = folder / "in.toml"
    config.write_text("cells = 16\nsteps = 200\n")
    return folder, traj, config


def digests(paths):
    return {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in paths}


def option_table():
    """{command words: [(flag, action)]} of every command."""
    parser = build_parser()
    table = {}
    for name, sub in parser.subcommands.items():
        if name == "ramp":  # the alias of activity-ramp
            continue
        table[tuple(name.split())] = [a for a in sub._actions
                                      if not isinstance(a, argparse._HelpAction)]
    return table


TABLE = option_table()


def values_for(action, folder, traj, config, command=()):
    """A strategy of the argument words for ``action`` of ``command``.  The input
    trajectory is offered as --out only where it is an input (shear), since replacing an
    output with --overwrite is allowed."""
    paths = [str(folder / "new.h5"), str(folder), "/dev/null", str(folder / "no" / "x.h5"),
             str(folder / "img.png"), str(folder / "x.xyz"), str(folder / "in")]
    if action.dest != "out" or command[:1] == ("shear",):
        paths.append(str(traj))
    if action.nargs == 0:
        return st.just([])
    if action.dest == "config":
        pool = [str(config), str(traj), str(folder / "missing.toml")]
    elif action.choices:
        pool = list(action.choices) + ["bogus"]
    elif action.type is int:
        pool = INTS + WORDS
    elif action.type is float:
        pool = FLOATS + WORDS
    else:
        pool = paths
    one = st.sampled_from(pool).map(str)
    if action.nargs in ("+", "*"):
        return st.lists(one, min_size=1, max_size=3)
    return one.map(lambda v: [v])


@st.composite
def command_lines(draw, folder, traj, config):
    command = draw(st.sampled_from(sorted(TABLE)))
    actions = TABLE[command]
    positional = [a for a in actions if not a.option_strings]
    optional = [a for a in actions if a.option_strings]
    argv = list(command)
    for action in positional:
        if action.nargs != "?" or draw(st.booleans()):
            argv += [str(traj)] if draw(st.integers(0, 4)) else draw(values_for(action, folder, traj, config))
    chosen = draw(st.lists(st.sampled_from(optional), max_size=4, unique_by=lambda a: a.dest))
    for action in chosen:
        argv += [action.option_strings[-1],
                 *draw(values_for(action, folder, traj, config, command))]
    given_dests = {a.dest for a in chosen}
    flags = {o for a in optional for o in a.option_strings}
    # keep accepted calls small and quick unless the fuzzer chose these itself
    for flag, dest, value in (("--cells", "cells", "16"), ("--steps", "steps", "200"),
                              ("--t-relax", "t_relax", "1"), ("--beta-end", "beta_end", "0.18"),
                              ("--max-strain", "max_strain", "0.03"), ("--relax", "relax", "1"),
                              ("--window", "window", "2")):
        if flag in flags and dest not in given_dests:
            argv += [flag, value]
    if "--quiet" in flags:
        argv.append("--quiet")
    if "--out" in flags and "out" not in given_dests:
        argv += ["--out", str(folder / "out.h5"), "--overwrite"] if "--overwrite" in flags \
            and "overwrite" not in given_dests else ["--out", str(folder / "out.h5")]
    return argv


@pytest.mark.slow
def test_every_option_exits_0_or_with_one_line_and_changes_no_input(inputs, capsys, monkeypatch):
    folder, traj, config = inputs
    monkeypatch.chdir(folder)  # outputs with relative default names land in the test folder
    before = digests([traj, config])

    def on_alarm(signum, frame):
        raise Timeout()

    @settings(max_examples=int(os.environ.get("FUZZ_EXAMPLES", 150)), deadline=None,
              derandomize=not os.environ.get("FUZZ_RANDOM"), database=None,
              suppress_health_check=list(HealthCheck))
    @given(command_lines(folder, traj, config))
    def check(argv):
        old = signal.signal(signal.SIGALRM, on_alarm)
        signal.alarm(BOUND)
        start = time.monotonic()
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code
        except Timeout:
            pytest.fail(f"vertexflow {' '.join(argv)} took more than {BOUND} s")
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, old)
        _, err = capsys.readouterr()
        assert time.monotonic() - start < BOUND
        assert code in (0, 2), (argv, code, err)
        assert "Traceback" not in err, (argv, err)
        if code == 2:
            errors = [line for line in err.splitlines() if "error:" in line]
            assert len(errors) == 1, (argv, err)
        assert digests([traj, config]) == before, f"vertexflow {' '.join(argv)} changed an input"

    check()
