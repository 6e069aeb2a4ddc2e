"""The Morris and Sobol' wiring (analysis.sensitivity, SALib) on functions with known indices."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tmpd.analysis.sensitivity import Factor, morris_design, morris_indices, sobol_design, sobol_indices
from tmpd.sim.errors import InputError

PI = math.pi
ISHIGAMI = [Factor(f"x{i}", -PI, PI) for i in (1, 2, 3)]
A, B = 7.0, 0.1
# Ishigami's indices in closed form (Sobol' and Levitan 1999): V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2
V = A ** 2 / 8 + B * PI ** 4 / 5 + B ** 2 * PI ** 8 / 18 + 0.5
V1 = 0.5 * (1 + B * PI ** 4 / 5) ** 2
V2 = A ** 2 / 8
V13 = B ** 2 * PI ** 8 * (1 / 18 - 1 / 50)
S1 = {"x1": V1 / V, "x2": V2 / V, "x3": 0.0}
ST = {"x1": (V1 + V13) / V, "x2": V2 / V, "x3": V13 / V}


def ishigami(df):
    x1, x2, x3 = (df[c].to_numpy() for c in ("x1", "x2", "x3"))
    return np.sin(x1) + A * np.sin(x2) ** 2 + B * x3 ** 4 * np.sin(x1)


def test_sobol_indices_of_the_ishigami_function():
    design, _ = sobol_design(ISHIGAMI, base=4096, seed=1)
    assert len(design) == 4096 * 5
    res = sobol_indices(ISHIGAMI, ishigami(design), seed=1).set_index("factor")
    for f in S1:
        assert abs(res.loc[f, "S1"] - S1[f]) < max(0.02, 2 * res.loc[f, "S1_conf"])
        assert abs(res.loc[f, "ST"] - ST[f]) < max(0.02, 2 * res.loc[f, "ST_conf"])
    assert list(res.index) == ["x1", "x2", "x3"]  # sorted by the total index: 0.558, 0.442, 0.244


def test_morris_effects_of_a_linear_function_and_a_dummy_factor():
    """f = 3 a - 2 b: every elementary effect of a is 3 x its range's step, of b -2 x, of the dummy 0;
    so mu* is |coefficient| x range and sigma is 0."""
    factors = [Factor("a", 0.0, 2.0), Factor("b", 10.0, 11.0), Factor("dummy", -1.0, 1.0)]
    design, unit = morris_design(factors, trajectories=12, seed=4)
    assert len(design) == 12 * 4
    y = 3 * design["a"].to_numpy() - 2 * design["b"].to_numpy()
    res = morris_indices(factors, unit, y, seed=4).set_index("factor")
    assert res.loc["a", "mu_star"] == pytest.approx(6.0) and res.loc["a", "sigma"] == pytest.approx(0.0, abs=1e-9)
    assert res.loc["b", "mu_star"] == pytest.approx(2.0) and res.loc["b", "mu"] == pytest.approx(-2.0)
    assert res.loc["dummy", "mu_star"] == 0.0


def test_morris_screens_ishigamis_x3_as_interacting():
    """x3 acts only through its interaction with x1: its mean effect mu is about 0 while mu* and sigma
    are not; x2 (additive) has sigma well below x3's relative to its mu*."""
    design, unit = morris_design(ISHIGAMI, trajectories=200, levels=4, seed=2)
    res = morris_indices(ISHIGAMI, unit, ishigami(design), seed=2).set_index("factor")
    assert abs(res.loc["x3", "mu"]) < 0.3 * res.loc["x3", "mu_star"]
    assert res.loc["x3", "sigma"] / res.loc["x3", "mu_star"] > res.loc["x2", "sigma"] / res.loc["x2", "mu_star"]


def test_a_discrete_factor_switches_at_equal_bins():
    f = Factor("friction_model", levels=("coulomb", "mindlin"))
    assert [f.value(u) for u in (0.0, 0.49, 0.5, 1.0)] == ["coulomb", "coulomb", "mindlin", "mindlin"]
    design, _ = morris_design([f, Factor("x", 0.0, 1.0)], trajectories=4, seed=0)
    assert set(design["friction_model"]) <= {"coulomb", "mindlin"}


@pytest.mark.parametrize("call, match", [
    (lambda: Factor("x", 1.0, 1.0), "range"), (lambda: Factor("m", levels=("a",)), "levels"),
    (lambda: morris_design([Factor("x", 0, 1)]), "two or more"),
    (lambda: morris_design([Factor("x", 0, 1), Factor("x", 0, 2)]), "distinct"),
    (lambda: morris_design(ISHIGAMI, levels=3), "even"), (lambda: sobol_design(ISHIGAMI, base=100), "power of two"),
    (lambda: sobol_indices(ISHIGAMI, np.ones(7)), "multiple of 5")])
def test_bad_designs_are_refused_naming_the_input(call, match):
    with pytest.raises(InputError, match=match):
        call()
