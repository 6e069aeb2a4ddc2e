"""The replica-interval code on synthetic data with a known distribution (analysis.uncertainty)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tmpd.analysis.uncertainty import agrees, interval
from tmpd.sim.errors import InputError


def _coverage(draw, n: int, trials: int, method: str, rng) -> float:
    mu = 0.0
    hits = 0
    for _ in range(trials):
        iv = interval(draw(rng, n), method=method)
        hits += iv.lo <= mu <= iv.hi
    return hits / trials


def test_t_interval_covers_the_mean_of_a_normal_population_95_percent_of_the_time():
    """n = 8 replicas (issue 21's ensemble size): over 4000 samples the t interval holds the true mean
    in 95 % of them (binomial standard error 0.34 %: bound 3.5 sigma)."""
    rng = np.random.default_rng(21)
    cov = _coverage(lambda r, n: r.normal(0.0, 2.5, n), 8, 4000, "t", rng)
    assert abs(cov - 0.95) < 0.012


def test_t_interval_is_close_to_its_level_for_a_skewed_spread_at_n_8():
    """A lognormal spread (skewed; a stand-in for an energy ratio): coverage within 3 % of 95 %."""
    rng = np.random.default_rng(7)
    cov = _coverage(lambda r, n: r.lognormal(0.0, 0.25, n) - math.exp(0.25 ** 2 / 2), 8, 3000, "t", rng)
    assert 0.92 < cov < 0.97


def test_bootstrap_interval_converges_to_its_level_with_the_replica_count():
    """BCa under-covers at small n and approaches 95 % as n grows (n = 30: within 2.5 %)."""
    rng = np.random.default_rng(3)
    cov8 = _coverage(lambda r, n: r.normal(0.0, 1.0, n), 8, 400, "bootstrap", rng)
    cov30 = _coverage(lambda r, n: r.normal(0.0, 1.0, n), 30, 400, "bootstrap", rng)
    assert cov8 < cov30 and abs(cov30 - 0.95) < 0.035


def test_interval_of_known_values_and_its_limits():
    iv = interval([1.0, 2.0, 3.0])
    assert iv.mean == 2.0 and iv.sd == 1.0 and iv.n == 3
    assert iv.half_width == pytest.approx(4.302652729911275 / math.sqrt(3))  # t_{0.975, 2}
    one = interval([5.0])
    assert (one.lo, one.hi, one.method) == (5.0, 5.0, "none") and math.isnan(one.sd)
    assert interval([2.0, 2.0]).half_width == 0.0
    assert interval([1.0, 2.0, 4.0], method="bootstrap").as_dict() == interval([1.0, 2.0, 4.0],
                                                                                method="bootstrap").as_dict()


def test_agrees_widens_the_interval_by_the_tolerance():
    iv = interval([1.0, 1.1, 0.9, 1.05])
    assert agrees(iv, 1.0)
    assert not agrees(iv, 1.3) and agrees(iv, 1.3, tolerance=0.15)


@pytest.mark.parametrize("bad, match", [(dict(values=[]), "values"), (dict(values=[1.0, math.nan]), "values"),
                                        (dict(values=[1.0, 2.0], level=1.0), "level"),
                                        (dict(values=[1.0, 2.0], method="z"), "method")])
def test_bad_input_is_refused_naming_it(bad, match):
    with pytest.raises(InputError, match=match):
        interval(**bad)
