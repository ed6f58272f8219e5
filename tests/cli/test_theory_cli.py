"""`vertexflow theory`: the table and its JSON equal vertexflow.theory's values."""

import json

import pytest

from vertexflow import theory

from conftest import run_cli


def test_theory_prints_the_docs_model_numbers(capsys):
    code, out, err = run_cli(capsys, "theory")
    assert code == 0 and not err
    for text in ("0.588782", "0.900659", "3.532690", "0.198681", "0.276889", "0.215173",
                 "0.482918"):
        assert text in out


def test_theory_json_follows_the_options(capsys):
    code, out, _ = run_cli(capsys, "theory", "--p0", "2", "--kp", "0.03", "--betas", "0.1",
                           "--json")
    data = json.loads(out)
    assert code == 0 and data["params"]["P0"] == 2 and data["params"]["K_P"] == 0.03
    assert data["beta_1"] == pytest.approx(theory.beta_1(K_P=0.03, P0=2.0))
    assert [r["beta"] for r in data["betas"]] == [0.1]


def test_theory_refuses_bad_parameters_in_one_line(capsys):
    code, out, err = run_cli(capsys, "theory", "--kp", "-1")
    assert code == 2
    assert err.strip() == "vertexflow: error: --kp = -1.0; expected a finite number > 0"
