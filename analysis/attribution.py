"""Which inputs could close a gap between the replica and the paper: a surrogate of a study's design, and an
inverse fit of chosen inputs to the paper's numbers within their plausible ranges.

Pure functions over a study's stored tables (``tmpd sensitivity``: ``design.csv`` and ``metrics.csv``):

* :func:`surrogate` fits each metric by least squares as linear in the factors (each continuous factor
  scaled to [0, 1] over its range; a discrete factor as one 0/1 column per choice but its first) and
  says how well (``r2``, the residual's standard deviation).  A Morris design of r trajectories over k
  factors holds r (k + 1) points: enough for the k + 1 coefficients when r >= 2, and the residual says
  what the linear model misses (interactions, curvature).
* :func:`reach` gives, per metric and factor, the largest change the factor can make over its range
  (the surrogate's coefficient; a discrete factor: its largest switch), beside a gap: can it alone
  close it?
* :func:`inverse_fit` chooses values of the ``free`` factors (the others at the values of ``at``) so
  that the surrogate's metrics come closest to the ``targets`` in the least-squares sense, each target
  weighted by ``1 / scale``: a bounded linear least-squares problem (``scipy.optimize.lsq_linear``),
  solved exactly within the factors' ranges.  It returns the fitted values, the residuals and which
  factors end at a bound of their range (a fit that needs more than the plausible range).

The surrogate carries the fidelity of the study it was fitted to; transferring its effects to another
fidelity's values (adding them to the full-fidelity ensemble's means) is an assumption that a run at the
fitted values checks (docs/results.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import lsq_linear

from tmpd.sim.errors import InputError


@dataclass(frozen=True)
class FactorRange:
    """A factor as the surrogate scales it: ``lo``/``hi`` (continuous, the design's values) or ``levels``."""

    name: str
    lo: float = math.nan
    hi: float = math.nan
    levels: tuple = ()

    def columns(self) -> list[str]:
        return [f"{self.name}={v}" for v in self.levels[1:]] if self.levels else [self.name]

    def encode(self, values) -> np.ndarray:
        v = pd.Series(values)
        if self.levels:
            return np.column_stack([(v.astype(str) == str(c)).to_numpy(float) for c in self.levels[1:]])
        return ((v.astype(float) - self.lo) / (self.hi - self.lo)).to_numpy(float)[:, None]


@dataclass
class Surrogate:
    """Per metric: an intercept and one coefficient per design column (the metric's unit per the whole
    range of a continuous factor, or per the switch from a discrete factor's first choice)."""

    factors: list[FactorRange]
    coef: pd.DataFrame  # index: "intercept" + the columns; one column per metric
    r2: dict = field(default_factory=dict)
    resid_sd: dict = field(default_factory=dict)
    n: int = 0

    def matrix(self, design: pd.DataFrame) -> np.ndarray:
        return np.column_stack([np.ones(len(design))] + [f.encode(design[f.name]) for f in self.factors])

    def predict(self, design: pd.DataFrame) -> pd.DataFrame:
        return pd.DataFrame(self.matrix(design) @ self.coef.to_numpy(), columns=self.coef.columns)


def factor_ranges(factors: list[dict]) -> list[FactorRange]:
    """The factors of a study's ``study.json`` (``factors[]``: ``name``, ``lo``, ``hi``, ``levels``)."""
    out = []
    for f in factors:
        if f.get("levels"):
            out.append(FactorRange(f["name"], levels=tuple(f["levels"])))
        else:
            out.append(FactorRange(f["name"], float(f["lo"]), float(f["hi"])))
    return out


def surrogate(factors: list[FactorRange], design: pd.DataFrame, metrics: pd.DataFrame,
              names: list[str] | None = None, sampled: pd.DataFrame | None = None) -> Surrogate:
    """Least-squares linear fit of each metric (``metrics`` columns, or ``names``) on the factors.

    ``design`` holds the factors' override values per row; ``sampled`` (optional) the sampled values
    when they differ (an inverse-scaled factor: the design's lo/hi are of the sampled quantity)."""
    names = names or [c for c in metrics.columns if c != "row"]
    src = sampled if sampled is not None else design
    sur = Surrogate(factors, pd.DataFrame(), n=len(design))
    X = sur.matrix(src)
    if X.shape[0] <= X.shape[1]:
        raise InputError(f"design: {X.shape[0]} rows for {X.shape[1]} coefficients; valid: more rows than "
                         "coefficients (a Morris design of two or more trajectories)")
    cols = ["intercept"] + [c for f in factors for c in f.columns()]
    coef = {}
    for m in names:
        y = metrics[m].to_numpy(float)
        ok = np.isfinite(y)
        if ok.sum() <= X.shape[1]:
            continue
        b, *_ = np.linalg.lstsq(X[ok], y[ok], rcond=None)
        r = y[ok] - X[ok] @ b
        sur.r2[m] = float(1 - r.var() / y[ok].var()) if y[ok].var() > 0 else 1.0
        sur.resid_sd[m] = float(r.std(ddof=X.shape[1]))
        coef[m] = b
    sur.coef = pd.DataFrame(coef, index=cols)
    return sur


def reach(sur: Surrogate, metric: str, gap: float) -> pd.DataFrame:
    """Per factor: the largest change of ``metric`` over the factor's range (``effect``, signed, the
    metric's unit; a discrete factor: the switch from its first choice, the model's, to the other choice
    that moves the metric most towards the gap), and whether that alone can close ``gap`` (paper minus replica: same sign, at
    least as large); sorted by ``|effect|``."""
    c = sur.coef[metric]
    rows = []
    for f in sur.factors:
        if f.levels:
            # from the first choice (the model's) to the other choice that moves the metric most towards the gap
            vals = [float(c[k]) for k in f.columns()]
            eff = max(vals, key=lambda d: d * math.copysign(1, gap)) if gap else max(vals, key=abs)
        else:
            eff = float(c[f.name])
        closes = bool(gap and eff * gap > 0 and abs(eff) >= abs(gap)) or (gap == 0)
        rows.append({"factor": f.name, "effect": eff, "share_of_gap": eff / gap if gap else math.nan,
                     "closes_alone": closes})
    df = pd.DataFrame(rows)
    return df.reindex(df["effect"].abs().sort_values(ascending=False).index).reset_index(drop=True)


@dataclass
class Fit:
    """An inverse fit: the free factors' values, the metrics the surrogate gives there, the residuals."""

    values: dict  # factor -> fitted value (a continuous factor's own unit, in its sampled quantity)
    predicted: dict  # metric -> surrogate value at the fit
    residual: dict  # metric -> predicted - target
    at_bound: list  # free factors at a bound of their range
    cost: float  # the weighted sum of squared residuals / 2


def inverse_fit(sur: Surrogate, targets: dict, free: list[str], at: dict, scale: dict | None = None,
                offset: dict | None = None) -> Fit:
    """The ``free`` continuous factors' values within their ranges that bring the surrogate's metrics
    closest to ``targets`` (metric -> value), the other factors at ``at`` (factor -> value; a discrete
    factor's choice). ``scale`` (metric -> a scale, default 1) weights each residual by 1 / scale;
    ``offset`` (metric -> added to the surrogate's prediction) moves the surrogate's level to another
    fidelity's (the effects transferred, an assumption the caller states)."""
    scale, offset = scale or {}, offset or {}
    by = {f.name: f for f in sur.factors}
    bad = [n for n in free if n not in by or by[n].levels]
    if bad:
        raise InputError(f"free = {bad!r}; valid: continuous factors of the surrogate ({', '.join(by)})")
    missing = [f.name for f in sur.factors if f.name not in free and f.name not in at]
    if missing:
        raise InputError(f"at: no value for {', '.join(missing)}; valid: a value for every factor not fitted")
    ms = [m for m in targets if m in sur.coef.columns]
    if not ms:
        raise InputError(f"targets = {sorted(targets)}; valid: metrics of the surrogate ({', '.join(sur.coef.columns)})")
    fixed = pd.DataFrame({n: [at[n]] for n in at if n in by})
    for n in free:
        fixed[n] = [by[n].lo]
    x0 = sur.matrix(fixed)[0]
    cols = ["intercept"] + [c for f in sur.factors for c in f.columns()]
    j = [cols.index(n) for n in free]
    base = np.delete(x0, j)
    A, b = [], []
    for m in ms:
        c = sur.coef[m].to_numpy()
        w = 1.0 / float(scale.get(m, 1.0))
        A.append(w * c[j])
        b.append(w * (targets[m] - offset.get(m, 0.0) - base @ np.delete(c, j)))
    res = lsq_linear(np.array(A), np.array(b), bounds=(0.0, 1.0))
    u = res.x
    values = {n: by[n].lo + ui * (by[n].hi - by[n].lo) for n, ui in zip(free, u)}
    x = x0.copy()
    x[j] = u
    pred = {m: float(x @ sur.coef[m].to_numpy()) + offset.get(m, 0.0) for m in ms}
    return Fit(values, pred, {m: pred[m] - targets[m] for m in ms},
               [n for n, ui in zip(free, u) if ui <= 1e-9 or ui >= 1 - 1e-9], float(res.cost))


#: the particle-side inputs an inverse fit to Fig. 10's reductions may move (the structure is calibrated)
PARTICLE_SIDE = ("particles.density", "particles.restitution", "particles.friction", "particles.diameter",
                 "particles.count", "particles.poisson_ratio", "enclosure.inner_size")
#: Fig. 10 metric -> paper key (as analysis.ensemble.PAPER_KEYS)
GAP_KEYS = {"pd_reduction": "sec4.fig10_pd_reduction", "tmpd_reduction": "sec4.fig10_tmpd_reduction",
            "pd_peak": "sec4.fig10_pd_peak", "tmpd_peak": "sec4.fig10_tmpd_peak"}


def study_surrogate(doc: dict, design: pd.DataFrame, metrics: pd.DataFrame) -> Surrogate:
    """The surrogate of a stored study (``study.json``'s document, ``design.csv``, ``metrics.csv``): an
    inverse-scaled factor is fitted in its sampled quantity (1 / the override)."""
    ranges = factor_ranges(doc["factors"])
    sampled = design.copy()
    for f in doc["factors"]:
        if f.get("scale") == "inverse":
            v = sampled[f["name"]].astype(float)
            sampled[f["name"]] = np.where(np.isinf(v), 0.0, 1.0 / v)
    return surrogate(ranges, design, metrics, sampled=sampled)


def morris_surrogate(doc: dict, indices: pd.DataFrame, levels: int = 4) -> Surrogate:
    """The first-order additive surrogate of a Morris study: each factor's coefficient its mean elementary
    effect ``mu`` (the metric's change per the factor's whole range; a discrete factor's switch from its
    first to each other choice: ``mu`` times the design's step, 2/3 at 4 levels). No intercept: the
    level is the caller's ``offset``. Where ``sigma`` is comparable with ``mu*`` the factor's effect
    depends on where the others are (an interaction or a curvature) and the additive model is rough;
    :func:`attribution` reports ``sigma / mu*`` beside each effect."""
    ranges = factor_ranges(doc["factors"])
    step = levels / (2.0 * (levels - 1))
    cols = ["intercept"] + [c for f in ranges for c in f.columns()]
    coef = {}
    for m, g in indices.groupby("metric", sort=False):
        mu = dict(zip(g["factor"], g["mu"]))
        v = [0.0]
        for f in ranges:
            v += [step * float(mu.get(f.name, 0.0))] * len(f.levels[1:]) if f.levels else [float(mu.get(f.name, 0.0))]
        coef[m] = v
    return Surrogate(ranges, pd.DataFrame(coef, index=cols), n=0)


def attribution(doc: dict, design: pd.DataFrame, metrics: pd.DataFrame, replica: dict, paper: dict,
                nominal: dict, indices: pd.DataFrame | None = None) -> dict:
    """Fig. 10's gaps attributed over a stored fig10 study.

    ``replica``: metric -> the replica's value the gap is measured from (the full-fidelity ensemble's
    mean, SI); ``paper``: metric -> the paper's; ``nominal``: factor -> the model's value (SI; discrete:
    its choice). Returns ``surrogate`` (the fit), ``reach`` (metric -> :func:`reach` table for the gap
    paper - replica) and ``fits`` (one row per modelling choice: the particle-side inputs fitted to both
    reductions, with the surrogate's level moved to the replica's (the effects transferred).

    With a Morris study's ``indices`` the surrogate is :func:`morris_surrogate` (its mean elementary
    effects: the screening's own estimate of each factor's effect, robust to the other factors'
    nonlinearity, which a least-squares fit over the trajectories is not), and each reach row gains
    ``mu_star`` and ``sigma_ratio`` (sigma / mu*); otherwise the least-squares :func:`study_surrogate`."""
    morris = indices is not None and doc.get("method") == "morris" and len(indices)
    sur = morris_surrogate(doc, indices, int(doc.get("levels", 4))) if morris else study_surrogate(doc, design, metrics)
    out = {"surrogate": sur, "reach": {}, "fits": [], "kind": "morris" if morris else "least squares"}
    for m in GAP_KEYS:
        if m in sur.coef.columns and m in replica and m in paper:
            r = reach(sur, m, paper[m] - replica[m])
            if morris:
                g = indices[indices["metric"] == m].set_index("factor")
                r["mu_star"] = [float(g.at[f, "mu_star"]) if f in g.index else math.nan for f in r["factor"]]
                r["sigma_ratio"] = [float(g.at[f, "sigma"] / g.at[f, "mu_star"]) if f in g.index and g.at[f, "mu_star"]
                                    else math.nan for f in r["factor"]]
            out["reach"][m] = r
    at0 = {f.name: nominal.get(f.name) for f in sur.factors}
    for f in sur.factors:
        if at0[f.name] is None:
            at0[f.name] = f.levels[0] if f.levels else 0.5 * (f.lo + f.hi)
    for f in doc["factors"]:
        if f.get("scale") == "inverse" and isinstance(at0.get(f["name"]), float):
            v = at0[f["name"]]
            at0[f["name"]] = 0.0 if math.isinf(v) else 1.0 / v
    nom = sur.predict(pd.DataFrame({k: [v] for k, v in at0.items()})).iloc[0]
    targets = {m: paper[m] for m in ("pd_reduction", "tmpd_reduction") if m in paper and m in sur.coef.columns}
    offset = {m: replica[m] - float(nom[m]) for m in targets if m in replica}
    free = [n for n in PARTICLE_SIDE if n in {f.name for f in sur.factors if not f.levels}]
    choices = [{}]
    for name in ("fidelity.friction_model", "fidelity.enclosure_rotation"):
        f = next((f for f in sur.factors if f.name == name), None)
        if f is not None:
            choices = [{**c, name: lv} for c in choices for lv in f.levels]
    for c in choices:
        at = {k: v for k, v in {**at0, **c}.items() if k not in free}
        fit = inverse_fit(sur, targets, free, at, offset=offset)
        out["fits"].append({"choices": c, "fit": fit})
    return out
