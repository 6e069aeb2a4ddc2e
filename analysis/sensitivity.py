"""Global sensitivity of a replica number to its inputs: Morris screening and Sobol' indices (SALib).

Pure functions: a design is a table of input values (one row per model evaluation) built from a
list of :class:`Factor`; the indices are computed from the design and the outputs of its rows, in
the design's order.  The designs and estimators are SALib's (``SALib.sample.morris`` /
``SALib.analyze.morris``: Morris elementary effects with Campolongo's mu*; ``SALib.sample.sobol`` /
``SALib.analyze.sobol``: Saltelli's design with Jansen's and Saltelli's estimators and bootstrap
confidence intervals), not written here.

A factor is continuous (``lo``, ``hi`` in its unit, sampled uniformly) or discrete (``levels``: a
modelling choice such as the friction model; sampled as a uniform number in [0, 1) cut into equal
bins, so that an elementary effect across a bin edge is the effect of switching the choice).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from SALib.analyze import morris as morris_analyze
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import morris as morris_sample
from SALib.sample import sobol as sobol_sample

from tmpd.sim.errors import InputError


@dataclass(frozen=True)
class Factor:
    """One uncertain input.

    Attributes
    ----------
    name : str
        The input's key (e.g. ``particles.density``).
    lo, hi : float
        Range of a continuous factor (the input's unit); ignored for a discrete one.
    levels : tuple
        The choices of a discrete factor (empty for a continuous one).
    """

    name: str
    lo: float = math.nan
    hi: float = math.nan
    levels: tuple = ()

    def __post_init__(self):
        if self.levels:
            if len(self.levels) < 2 or len(set(self.levels)) != len(self.levels):
                raise InputError(f"factor {self.name}: levels = {self.levels!r}; valid: two or more distinct choices")
        elif not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.lo < self.hi):
            raise InputError(f"factor {self.name}: range [{self.lo!r}, {self.hi!r}]; valid: finite lo < hi")

    @property
    def discrete(self) -> bool:
        return bool(self.levels)

    def value(self, u: float):
        """The factor's value at the unit coordinate ``u`` in [0, 1]."""
        if self.discrete:
            return self.levels[min(int(u * len(self.levels)), len(self.levels) - 1)]
        return self.lo + u * (self.hi - self.lo)


def _problem(factors) -> dict:
    names = [f.name for f in factors]
    if len(factors) < 2 or len(set(names)) != len(names):
        raise InputError(f"factors = {names!r}; valid: two or more factors with distinct names")
    return {"num_vars": len(factors), "names": names, "bounds": [[0.0, 1.0]] * len(factors)}


def _table(factors, unit: np.ndarray) -> pd.DataFrame:
    return pd.DataFrame({f.name: [f.value(u) for u in unit[:, k]] for k, f in enumerate(factors)})


def morris_design(factors, trajectories: int = 10, levels: int = 4, seed: int = 0) -> tuple[pd.DataFrame, np.ndarray]:
    """Morris's one-at-a-time trajectories: ``trajectories x (k + 1)`` rows. Returns the design (the
    factors' values) and its unit coordinates (for :func:`morris_indices`)."""
    if trajectories < 2 or levels < 2 or levels % 2:
        raise InputError(f"trajectories = {trajectories}, levels = {levels}; valid: trajectories >= 2, an even "
                         "number of levels >= 2")
    unit = morris_sample.sample(_problem(factors), trajectories, num_levels=levels, seed=seed)
    return _table(factors, unit), unit


def morris_indices(factors, unit: np.ndarray, outputs, levels: int = 4, seed: int = 0) -> pd.DataFrame:
    """Per factor: ``mu_star`` (mean absolute elementary effect, the output's unit per the whole range),
    its 95 % bootstrap half-width ``mu_star_conf``, ``mu`` and ``sigma``; sorted by ``mu_star``."""
    y = np.asarray(outputs, dtype=float)
    if y.shape != (unit.shape[0],) or not np.all(np.isfinite(y)):
        raise InputError(f"outputs: {y.shape[0] if y.ndim else 0} values; valid: one finite value per design row "
                         f"({unit.shape[0]})")
    res = morris_analyze.analyze(_problem(factors), unit, y, num_levels=levels, seed=seed, print_to_console=False)
    df = pd.DataFrame({"factor": res["names"], "mu_star": res["mu_star"], "mu_star_conf": res["mu_star_conf"],
                       "mu": res["mu"], "sigma": res["sigma"]})
    return df.sort_values("mu_star", ascending=False, ignore_index=True)


def sobol_design(factors, base: int = 256, seed: int = 0) -> tuple[pd.DataFrame, np.ndarray]:
    """Saltelli's design for first-order and total indices: ``base x (k + 2)`` rows (``base`` a power
    of two). Returns the design and its unit coordinates."""
    if base < 2 or base & (base - 1):
        raise InputError(f"base = {base}; valid: a power of two >= 2")
    unit = sobol_sample.sample(_problem(factors), base, calc_second_order=False, seed=seed)
    return _table(factors, unit), unit


def sobol_indices(factors, outputs, seed: int = 0) -> pd.DataFrame:
    """Per factor: first-order ``S1`` and total ``ST`` indices with their 95 % bootstrap half-widths
    ``S1_conf``, ``ST_conf``; sorted by ``ST``."""
    y = np.asarray(outputs, dtype=float)
    k = len(factors)
    if y.ndim != 1 or y.size % (k + 2) or not np.all(np.isfinite(y)):
        raise InputError(f"outputs: {y.size} values; valid: finite values, one per row of a Sobol design of "
                         f"{k} factors (a multiple of {k + 2})")
    res = sobol_analyze.analyze(_problem(factors), y, calc_second_order=False, seed=seed, print_to_console=False)
    df = pd.DataFrame({"factor": [f.name for f in factors], "S1": res["S1"], "S1_conf": res["S1_conf"],
                       "ST": res["ST"], "ST_conf": res["ST_conf"]})
    return df.sort_values("ST", ascending=False, ignore_index=True)
