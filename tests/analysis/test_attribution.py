"""The attribution's surrogate and inverse fit (analysis.attribution) on a function with a known answer.

A metric exactly linear in two continuous factors and a discrete one, sampled on a real Morris design
(analysis.sensitivity, SALib): the surrogate recovers the coefficients (r2 = 1); the inverse fit of
the continuous factors to targets the function reaches inside the ranges returns the values that made
them, and a target beyond the ranges ends at a bound with the residual the bound leaves."""
from __future__ import annotations

import pandas as pd
import pytest

from tmpd.analysis.attribution import FactorRange, inverse_fit, morris_surrogate, reach, surrogate
from tmpd.analysis.sensitivity import Factor, morris_design, morris_indices
from tmpd.sim.errors import InputError

FACTORS = [Factor("a", 1.0, 3.0), Factor("b", -2.0, 2.0), Factor("law", levels=("coulomb", "mindlin"))]
RANGES = [FactorRange("a", 1.0, 3.0), FactorRange("b", -2.0, 2.0), FactorRange("law", levels=("coulomb", "mindlin"))]


def truth(d):
    sw = (d["law"] == "mindlin").to_numpy(float)
    y1 = 0.3 + 0.2 * d["a"].to_numpy(float) - 0.05 * d["b"].to_numpy(float) + 0.1 * sw
    y2 = 5.0 - 1.0 * d["a"].to_numpy(float) + 0.5 * d["b"].to_numpy(float) - 0.4 * sw
    return pd.DataFrame({"y1": y1, "y2": y2})


@pytest.fixture(scope="module")
def fitted():
    design, _ = morris_design(FACTORS, trajectories=4, seed=5)
    return design, surrogate(RANGES, design, truth(design))


def test_surrogate_recovers_the_coefficients(fitted):
    _, sur = fitted
    assert sur.r2["y1"] == pytest.approx(1.0) and sur.r2["y2"] == pytest.approx(1.0)
    # per the whole range: 0.2 x 2 for a, -0.05 x 4 for b, 0.1 for the switch
    assert sur.coef.loc["a", "y1"] == pytest.approx(0.4) and sur.coef.loc["b", "y1"] == pytest.approx(-0.2)
    assert sur.coef.loc["law=mindlin", "y1"] == pytest.approx(0.1)
    r = reach(sur, "y1", gap=0.3).set_index("factor")
    assert r.at["a", "closes_alone"] and not r.at["b", "closes_alone"] and not r.at["law", "closes_alone"]
    assert r.at["b", "effect"] == pytest.approx(-0.2)


def test_inverse_fit_returns_the_values_that_made_the_targets(fitted):
    _, sur = fitted
    point = pd.DataFrame({"a": [2.2], "b": [0.7], "law": ["mindlin"]})
    t = truth(point).iloc[0].to_dict()
    fit = inverse_fit(sur, t, free=["a", "b"], at={"law": "mindlin"})
    assert fit.values["a"] == pytest.approx(2.2, abs=1e-9) and fit.values["b"] == pytest.approx(0.7, abs=1e-9)
    assert max(abs(v) for v in fit.residual.values()) < 1e-9 and fit.at_bound == []
    far = inverse_fit(sur, {"y1": 5.0}, free=["a"], at={"b": 0.0, "law": "coulomb"})
    assert far.at_bound == ["a"] and far.values["a"] == pytest.approx(3.0)
    assert far.residual["y1"] == pytest.approx(0.3 + 0.6 - 5.0)
    shifted = inverse_fit(sur, {"y1": 1.0}, free=["a"], at={"b": 0.0, "law": "coulomb"}, offset={"y1": 0.1})
    assert shifted.values["a"] == pytest.approx((1.0 - 0.1 - 0.3) / 0.2)


def test_inverse_fit_refuses_what_it_cannot_fit(fitted):
    _, sur = fitted
    with pytest.raises(InputError, match="continuous factors"):
        inverse_fit(sur, {"y1": 1.0}, free=["law"], at={"a": 1.0, "b": 0.0})
    with pytest.raises(InputError, match="no value for b"):
        inverse_fit(sur, {"y1": 1.0}, free=["a"], at={"law": "coulomb"})


def test_a_choice_reaches_from_the_models_choice_only():
    three = [FactorRange("a", 0.0, 1.0), FactorRange("law", levels=("x", "y", "z"))]
    design = pd.DataFrame({"a": [0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.5], "law": ["x", "x", "y", "y", "z", "z", "x"]})
    y = pd.DataFrame({"m": 1.0 * design["a"] + design["law"].map({"x": 0.0, "y": -0.3, "z": 0.2})})
    sur = surrogate(three, design, y)
    # towards a negative gap the switch x -> y (-0.3), towards a positive one x -> z (+0.2): never y -> z
    assert reach(sur, "m", gap=-1.0).set_index("factor").at["law", "effect"] == pytest.approx(-0.3)
    assert reach(sur, "m", gap=+1.0).set_index("factor").at["law", "effect"] == pytest.approx(0.2)


def test_the_morris_surrogate_is_the_mean_effects_of_a_linear_function(fitted):
    design, _ = fitted
    unit = morris_design(FACTORS, trajectories=4, seed=5)[1]
    rows = []
    for m in ("y1", "y2"):
        g = morris_indices(FACTORS, unit, truth(design)[m].to_numpy())
        g.insert(0, "metric", m)
        rows.append(g)
    doc = {"factors": [{"name": "a", "lo": 1.0, "hi": 3.0}, {"name": "b", "lo": -2.0, "hi": 2.0},
                       {"name": "law", "levels": ["coulomb", "mindlin"]}]}
    sur = morris_surrogate(doc, pd.concat(rows))
    assert sur.coef.loc["a", "y1"] == pytest.approx(0.4) and sur.coef.loc["b", "y2"] == pytest.approx(2.0)
    assert sur.coef.loc["law=mindlin", "y1"] == pytest.approx(0.1) and sur.coef.loc["law=mindlin", "y2"] == pytest.approx(-0.4)
