"""Global sensitivity of a replica number to its inputs: Morris screening and Sobol' indices (SALib).

Pure functions: a design is a table of input values (one row per model evaluation) built from a
list of :class:`Factor`; the indices are computed from the design and the outputs of its rows, in
the design's order.  The designs and estimators are SALib's (``SALib.sample.morris`` /
``SALib.analyze.morris``: Morris elementary effects with Campolongo's mu*; ``SALib.sample.sobol`` /
``SALib.analyze.sobol``: Saltelli's design with Jansen's and Saltelli's estimators and bootstrap
confidence intervals), not written here.

A study's metrics come from a table of peak searches (one ``row`` bundle per design row times the
cases of a metric set, :data:`METRIC_SETS`; the campaign ``rig.sensitivity`` writes):
:func:`row_metrics` gives one value per design row and metric, NaN where a search failed or its
peak is not bracketed.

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

#: a study's derived factor: an offset (m) on the enclosure's three inner dimensions (rig.sensitivity)
SIZE = "enclosure.inner_size"
_M1, _M2 = {"mode": 1, "margin": 0.02}, {"mode": 2, "margin": 0.02}
#: metric set -> (the peak searches per design row, the metrics and their units). ``fig10``: the steady
#: peaks at the scene's level (Fig. 10 at 0.11 N): the baseline's, the PD's, the TMPD's two, the
#: reductions ``1 - peak / baseline peak`` (the TMPD's larger peak) and the peak frequencies.
#: ``table3``: RE/WE (``energy_primary / work_external`` at the end of each run: the scene's window
#: from rest) at the PD's and the TMPD's first-mode peaks.
METRIC_SETS: dict[str, tuple[list[dict], dict[str, str]]] = {
    "fig10": ([{"config": "baseline", "band": _M1}, {"config": "pd", "band": _M1},
               {"config": "tmpd", "band": _M1}, {"config": "tmpd", "band": _M2}],
              {"baseline_peak": "m", "pd_peak": "m", "tmpd_peak": "m", "pd_reduction": "1", "tmpd_reduction": "1",
               "pd_frequency": "Hz", "tmpd_f1": "Hz", "tmpd_f2": "Hz"}),
    "table3": ([{"config": "pd", "band": _M1}, {"config": "tmpd", "band": _M1}],
               {"pd_re_we": "1", "tmpd_re_we": "1"}),
}


def metric_cases(name: str) -> list[dict]:
    """The peak searches of metric set ``name`` (scene_peak bundles: config and band)."""
    return [dict(c) for c in METRIC_SETS[name][0]]


def row_metrics(table: pd.DataFrame, name: str, n_rows: int, by: str = "row", keep_edge: bool = False) -> pd.DataFrame:
    """One row per design row (``row`` 0 .. n_rows - 1) with the metrics of set ``name`` (SI; NaN
    where the row's search is absent or failed, and where its peak is at the band's edge unless
    ``keep_edge``: then the search's best run, a lower bound of the peak, counted in the column
    ``edge_searches``). ``table`` is the study campaign's table (columns ``row`` and ``case``: the
    bundles' positions); ``by = "replicate"`` takes the rows of an ensemble campaign of the set's
    cases (one per packing)."""
    cases, units = METRIC_SETS[name]
    out = pd.DataFrame({"row": np.arange(n_rows)})
    for m in units:
        out[m] = np.nan
    out["edge_searches"] = 0
    if not len(table) or not {by, "case", "peak_amplitude"} <= set(table.columns):
        return out
    t = table.drop_duplicates([by, "case"]).set_index([by, "case"])
    if "peak_at_edge" in t.columns:
        edges = t["peak_at_edge"].astype(bool).groupby(level=0).sum()
        out["edge_searches"] = [int(edges.get(r, 0)) for r in range(n_rows)]

    def get(r, c, col):
        try:
            v = t.at[(r, c), col]
        except KeyError:
            return math.nan
        edge = "peak_at_edge" in t.columns and bool(t.at[(r, c), "peak_at_edge"])
        return math.nan if edge and not keep_edge else float(v)

    for r in range(n_rows):
        if name == "fig10":
            base, pd_, t1, t2 = (get(r, c, "peak_amplitude") for c in range(4))
            tm = max(t1, t2) if math.isfinite(t1) and math.isfinite(t2) else math.nan
            vals = {"baseline_peak": base, "pd_peak": pd_, "tmpd_peak": tm, "pd_reduction": 1 - pd_ / base,
                    "tmpd_reduction": 1 - tm / base, "pd_frequency": get(r, 1, "peak_frequency"),
                    "tmpd_f1": get(r, 2, "peak_frequency"), "tmpd_f2": get(r, 3, "peak_frequency")}
        else:
            vals = {f"{cfg}_re_we": get(r, c, "energy_primary") / get(r, c, "work_external")
                    for c, cfg in enumerate(("pd", "tmpd"))}
        for m, v in vals.items():
            out.loc[r, m] = v
    return out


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
