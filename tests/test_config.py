"""Run parameters: the paper's symbols, the defaults in one place, legacy keys, and no
silently ignored input."""

import pytest

import vertexflow as vf
from vertexflow import defaults
from vertexflow.config import LEGACY_KEYS, RunConfig, load_toml
from vertexflow.runner import model_from_config


def test_keys_are_the_papers_symbols_with_the_papers_defaults():
    config = RunConfig()
    for key in ("K_A", "A0", "K_P", "P0", "beta", "gamma", "dt"):
        assert key in RunConfig.keys()
    model = model_from_config(config)
    assert model == vf.VertexModel()  # one set of defaults for the model and the config
    assert (config.K_P, config.P0, config.beta, config.dt) == (defaults.K_P, defaults.P0,
                                                               defaults.BETA, defaults.DT)
    assert config.t1_rule == defaults.DEFAULT_T1_RULE


def test_legacy_keys_are_read_as_the_new_ones(tmp_path):
    old = RunConfig.from_dict({"ka": 2.0, "kp": 0.03, "a0": 1.5, "p0": 3.7})
    assert (old.K_A, old.K_P, old.A0, old.P0) == (2.0, 0.03, 1.5, 3.7)
    toml = tmp_path / "old.toml"
    toml.write_text("p0 = 3.5\nK_P = 0.01\n")
    assert load_toml(toml) == {"P0": 3.5, "K_P": 0.01}
    assert set(LEGACY_KEYS.values()) <= set(RunConfig.keys())
    with pytest.raises(vf.ParameterError, match="given twice"):
        RunConfig.from_dict({"p0": 3.5, "P0": 3.6})


def test_frame_interval_defaults_to_a_multiple_of_the_record_interval():
    assert RunConfig().frame_every == 1000
    assert RunConfig(record_every=5000).frame_every == 5000
    assert RunConfig(record_every=300).frame_every == 1200
    assert RunConfig(record_every=300, frame_every=600).frame_every == 600


def test_a_conflicting_pair_of_intervals_is_an_error():
    with pytest.raises(vf.ParameterError, match="multiple of record_every"):
        RunConfig(record_every=300, frame_every=1000)


def test_a_small_system_fixes_its_number_of_cells():
    assert RunConfig(init="single").cells == 1
    with pytest.raises(vf.ParameterError, match="--cells 1"):
        RunConfig(init="single", cells=10)
    with pytest.raises(vf.ParameterError, match="valid ones are hexagonal, voronoi, rhombile, single"):
        RunConfig(init="triangular")
