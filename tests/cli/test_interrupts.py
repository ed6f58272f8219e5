"""Ctrl-C on the command line: exit 130 with one line, also when the interrupted code
fails on its way out (numba interrupted while compiling a kernel raises RuntimeError)."""

import pytest

import vertexflow.cli.theory as theory_cli
from conftest import run_cli


def _compile_interrupted(args):
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt:
        raise RuntimeError("no compiled object yet for <Library 'wrap_positions'>")


def test_an_error_raised_while_handling_ctrl_c_is_an_interrupt(monkeypatch, capsys):
    monkeypatch.setattr(theory_cli, "cmd_theory", _compile_interrupted)
    code, out, err = run_cli(capsys, "theory")
    assert code == 130 and err.strip() == "vertexflow: interrupted" and "Traceback" not in err


def test_other_errors_still_propagate(monkeypatch, capsys):
    def broken(args):
        raise RuntimeError("a bug")

    monkeypatch.setattr(theory_cli, "cmd_theory", broken)
    with pytest.raises(RuntimeError, match="a bug"):
        run_cli(capsys, "theory")
