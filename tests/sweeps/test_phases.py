"""The phase rules of Fig. 2f on hand-made Datasets, the transitions along beta and the
theoretical beta_1(P0) curve."""

import math

import numpy as np
import pytest
import xarray as xr

from vertexflow import defaults, theory
from vertexflow.errors import ParameterError
from vertexflow.sweeps import PHASES, classify, transitions
from vertexflow.sweeps.phases import beta_1_curve

ISO, ANISO, RHOMB, FLUID = PHASES


def points(rows, with_seeds=False):
    """A Dataset along beta from rows (q, Z, k_T1, G_xy, G_xy_err, psi6)."""
    rows = np.array(rows, dtype=float)
    names = ("q", "Z", "k_T1", "G_xy", "G_xy_err", "psi6")
    beta = np.round(0.1 * np.arange(len(rows)), 12)
    if not with_seeds:
        return xr.Dataset({n: ("beta", rows[:, k]) for k, n in enumerate(names)},
                          coords={"beta": beta})
    data = {f"{n}_mean": ("beta", rows[:, k]) for k, n in enumerate(names)}
    data["G_xy_sem"] = ("beta", np.zeros(len(rows)))
    return xr.Dataset(data, coords={"beta": beta})


def test_each_rule_on_its_side_of_the_thresholds():
    eps = 1e-6
    q, z, k = 0.1 + defaults.ANISOTROPIC_DQ, defaults.RHOMBILE_Z, defaults.FLUID_K_T1
    ds = points([
        (0.1, 3.0, 0.0, 0.05, 0.001, 1.0),            # the reference, smallest beta
        (q - eps, 3.0, 0.0, 0.05, 0.001, 1.0),        # isotropic
        (q + eps, 3.0, 0.0, 0.0, 0.001, 0.5),         # anisotropic: elongated, G_xy = 0
        (0.5, z + eps, k - eps, 0.01, 0.001, 0.2),    # rhombile: many-fold vertices
        (0.5, z - eps, k - eps, 0.0, 0.001, 0.2),     # anisotropic, just below Z
        (0.6, 3.4, k, 0.0, 0.001, 0.0),               # fluid: T1s, no modulus
        (0.6, 3.4, k, 0.01, 0.001, 0.0),              # T1s but a significant modulus: rhombile
        (0.6, 3.0, k, 0.002, 0.001, 0.0),             # G_xy 2 errors: not significant, fluid
        (np.nan, np.nan, np.nan, np.nan, np.nan, np.nan),  # failed point
    ])
    assert list(classify(ds).values) == [ISO, ISO, ANISO, RHOMB, ANISO, FLUID, RHOMB, FLUID, ""]


def test_the_q_reference_is_per_line_of_the_other_parameters():
    q = np.array([[0.0, 0.04, 0.3], [0.19, 0.23, 0.25]])  # hexagonal, voronoi start
    ds = xr.Dataset({"q": (("init", "beta"), q), "Z": (("init", "beta"), np.full((2, 3), 3.0)),
                     "k_T1": (("init", "beta"), np.zeros((2, 3)))},
                    coords={"init": ["hexagonal", "voronoi"], "beta": [0.0, 0.2, 0.25]})
    assert classify(ds).dims == ("init", "beta")
    assert classify(ds).values.tolist() == [[ISO, ISO, ANISO], [ISO, ISO, ANISO]]
    assert classify(ds.transpose("beta", "init")).dims == ("beta", "init")
    flat = ds.isel(beta=2, drop=True)  # no beta: the reference is q = 0
    assert classify(flat).values.tolist() == [ANISO, ANISO]


def test_without_a_modulus_the_t1_rate_decides_and_means_are_used():
    ds = points([(0.1, 3.0, 0.0, 0, 0, 1), (0.6, 3.0, 1e-3, 0, 0, 0)]).drop_vars(["G_xy", "G_xy_err"])
    assert list(classify(ds).values) == [ISO, FLUID]
    seeds = points([(0.1, 3.0, 0.0, 0.05, 0.001, 1), (0.6, 3.3, 1e-3, 0.05, 0.001, 0)],
                   with_seeds=True)
    assert list(classify(seeds).values) == [ISO, RHOMB]
    seeds["G_xy_sem"][:] = 0.03  # the scatter over seeds makes G_xy insignificant
    assert list(classify(seeds).values) == [ISO, FLUID]


def test_transitions_are_the_first_beta_of_each_phase():
    phase = xr.DataArray([ISO, ISO, ANISO, RHOMB, RHOMB, FLUID, FLUID], dims="beta",
                         coords={"beta": [0.0, 0.1, 0.2, 0.24, 0.3, 0.37, 0.4]})
    assert transitions(phase) == {"beta_1": 0.2, "beta_2": 0.24, "beta_3": 0.37}
    skipped = transitions(phase.where(phase != RHOMB, FLUID))
    assert skipped == {"beta_1": 0.2, "beta_2": 0.24, "beta_3": 0.24}
    assert math.isnan(transitions(phase.where(phase == ISO, ISO))["beta_1"])
    with pytest.raises(ParameterError, match="along beta alone"):
        transitions(phase.expand_dims(init=["hexagonal"]))


def test_the_beta_1_curve_is_the_theory_and_0_1987_at_p0_1():
    ds = xr.Dataset(attrs={"sweep": "[run]\ncells = 100\n"})
    curve = beta_1_curve(ds, [0.0, 1.0, 3.0])
    assert round(float(curve[1]), 4) == 0.1987
    assert curve[0] > curve[1] > curve[2]  # beta_1 falls with P0 (Fig. 2)
    assert curve[2] == pytest.approx(theory.beta_1(K_P=0.02, P0=3.0), rel=1e-12)
    stiff = xr.Dataset(attrs={"sweep": "[run]\nK_P = 0.04\n"})
    assert beta_1_curve(stiff, 1.0)[0] == pytest.approx(theory.beta_1(K_P=0.04, P0=1.0))


def test_the_summary_has_each_quantity_once_with_its_error():
    from vertexflow.sweeps import summary

    ds = xr.Dataset({"q": (("beta", "seed"), [[0.0, 0.0], [0.3, 0.5]]),
                     "q_mean": ("beta", [0.0, 0.4]), "q_sem": ("beta", [0.0, 0.1]),
                     "Z_mean": ("beta", [3.0, 3.0]), "Z_sem": ("beta", [0.0, 0.0]),
                     "k_T1_mean": ("beta", [0.0, 0.0]), "k_T1_sem": ("beta", [0.0, 0.0]),
                     "status": (("beta", "seed"), [["done"] * 2] * 2)},
                    coords={"beta": [0.0, 0.3], "seed": [1, 2]})
    s = summary(ds)
    assert sorted(s.data_vars) == ["Z", "Z_err", "k_T1", "k_T1_err", "phase", "q", "q_err"]
    assert s["q"].values.tolist() == [0.0, 0.4] and s["q_err"].values.tolist() == [0.0, 0.1]
    assert s["phase"].values.tolist() == [ISO, ANISO]
    single = summary(ds.isel(seed=0, drop=True)[["q", "Z_mean", "k_T1_mean"]].rename(
        Z_mean="Z", k_T1_mean="k_T1"))
    assert "q_err" not in single and single["q"].values.tolist() == [0.0, 0.3]
