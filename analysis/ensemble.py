"""Every replica number over an ensemble of initial packings: one derivation per replicate, then an interval.

A campaign with ``replicates = N`` stores each point N times, each with its own seed (column
``replicate``, 0 to N-1).  :func:`replicate_sets` splits a :class:`~analysis.results.ResultSet` into
one per replicate (each table cut to that replicate's rows; a table without it is left out), so that
the same derivation the report uses (:func:`analysis.derived.replica_values`) gives each replicate's
numbers; :func:`ensemble` collects them per paper key and gives each its
:class:`~analysis.uncertainty.Interval` (for a list value, element by element).  A key that only one
replicate has (a campaign run once) gets the single-value interval of method ``"none"``: no spread is
claimed where none was measured.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd

from tmpd.analysis.derived import fig11_ratios, peak_rows, replica_values, source_campaign
from tmpd.analysis.results import ResultSet
from tmpd.analysis.sensitivity import METRIC_SETS, row_metrics
from tmpd.analysis.uncertainty import ROUNDING, Interval, agrees, interval


def replicate_count(rs: ResultSet) -> dict[str, int]:
    """Campaign name -> its number of replicates (distinct ``replicate`` values; 1 without the column)."""
    return {name: int(t.frame["replicate"].nunique()) if "replicate" in t.frame.columns else 1
            for name, t in rs.tables.items()}


def ensemble_values(rs: ResultSet, modal: dict, defaults: dict, paper: dict, cal: dict,
                    level: float = 0.95, method: str = "t") -> dict[str, Interval | list]:
    """Each paper key's interval over the replicates of the campaign it comes from: the report's own
    derivation (:func:`analysis.derived.replica_values`) of each replicate's tables, then
    :func:`ensemble`. Only keys of campaigns with more than one replicate (``{}`` when none has):
    the modal keys and the one-replicate campaigns have no spread to state."""
    counts = replicate_count(rs)
    if max(counts.values(), default=1) < 2:
        return {}
    per = [replica_values(r, modal, defaults, paper, cal)[0] for r in replicate_sets(rs)]
    out = ensemble([{k: v for k, v in d.items() if counts.get(source_campaign(k) or "", 1) > 1} for d in per], level, method)
    return out


def replicate_sets(rs: ResultSet) -> list[ResultSet]:
    """One ResultSet per replicate number found in any table, in replicate order."""
    reps = sorted({int(r) for t in rs.tables.values() if "replicate" in t.frame.columns
                   for r in t.frame["replicate"].unique()})
    out = []
    for r in reps or [0]:
        tables = {}
        for name, t in rs.tables.items():
            f = t.frame
            sub = f[f["replicate"] == r] if "replicate" in f.columns else (f if r == 0 else f.iloc[:0])
            if len(sub):
                tables[name] = replace(t, frame=sub.reset_index(drop=True))
        out.append(replace(rs, tables=tables))
    return out


def _numbers(v) -> list | float | None:
    if isinstance(v, bool) or v is None:
        return None
    if isinstance(v, (int, float)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, (list, tuple)):
        return [_numbers(x) if not isinstance(x, (list, tuple)) else None for x in v]
    return None


def ensemble(per_replicate: list[dict], level: float = 0.95, method: str = "t") -> dict[str, Interval | list]:
    """``key -> Interval`` (a number) or ``[Interval | None]`` (a list, element by element) over the
    replicates' values; ``per_replicate`` is one ``{key: value}`` per replicate (the ``.value`` of
    :class:`analysis.derived.Value`, or plain numbers). Non-numbers and missing values are skipped."""
    keys = sorted({k for d in per_replicate for k in d})
    out: dict = {}
    for k in keys:
        vals = [_numbers(getattr(d[k], "value", d[k])) for d in per_replicate if k in d]
        scal = [v for v in vals if isinstance(v, float)]
        lists = [v for v in vals if isinstance(v, list)]
        if scal and not lists:
            out[k] = interval(scal, level, method)
        elif lists and not scal:
            width = max(len(v) for v in lists)
            cols = [[v[i] for v in lists if i < len(v) and v[i] is not None] for i in range(width)]
            out[k] = [interval(c, level, method) if c else None for c in cols]
    return out


def _range(frames: list, keys: list[str], col: str):
    df = pd.concat(frames, ignore_index=True)
    g = df.groupby(keys, as_index=False, sort=True)[col]
    return g.agg(lo="min", hi="max", n="count")


def bands(rs: ResultSet) -> dict:
    """The range over the packings of what Figs. 10, 11, 14 and 15 draw, for campaigns with more than one
    replicate: ``name -> DataFrame`` with the figure's keys and ``lo``, ``hi`` (the smallest and largest
    replicate's value: where one packing's result falls) and ``n``. Fig. 10: each grid point's amplitude
    (m); Fig. 11: the suppression ratio per level; Figs. 14-15: the peak amplitude (m)."""
    counts = replicate_count(rs)
    out = {}
    sets = None
    for name, keys, col in (("fig10", ["config", "frequency"], "amplitude"),
                            ("fig11", ["config", "mode", "level"], "ratio"),
                            ("fig14", ["config", "level", "mode", "gamma"], "peak_amplitude"),
                            ("fig15", ["config", "level", "mode", "fill_ratio"], "peak_amplitude")):
        if counts.get(name, 1) < 2:
            continue
        sets = sets if sets is not None else replicate_sets(rs)
        frames = []
        for r in sets:
            t = r.get(name)
            if t is None:
                continue
            frames.append(t.runs if name == "fig10" else fig11_ratios(t) if name == "fig11" else peak_rows(t))
        if frames:
            out[name] = _range(frames, keys, col)
    return out


#: Fig. 10 metric (analysis.sensitivity METRIC_SETS "fig10") -> the paper's key
PAPER_KEYS = {"baseline_peak": "sec4.fig10_baseline_peak", "pd_peak": "sec4.fig10_pd_peak",
              "tmpd_peak": "sec4.fig10_tmpd_peak", "pd_reduction": "sec4.fig10_pd_reduction",
              "tmpd_reduction": "sec4.fig10_tmpd_reduction", "pd_frequency": "sec4.pd_peak_frequency",
              "tmpd_f1": "sec4.tmpd_peak_frequency_mode1", "tmpd_f2": "sec4.tmpd_peak_frequency_mode2"}


def headline(t, paper: dict, level: float = 0.95, method: str = "t"):
    """The ensemble_fig10 campaign's numbers over its packings: ``(per packing, summary)``. Per packing:
    the Fig. 10 metrics of each replicate (:func:`analysis.sensitivity.row_metrics`, SI). Summary: one
    row per metric with ``unit``, ``paper_key``, ``paper``, ``mean``, ``lo``, ``hi`` (the interval of
    the mean), ``sd`` (one packing's spread), ``min``, ``max``, ``n`` (packings with a value) and
    ``inside`` (the paper's number within [lo, hi]); SI."""
    f = t.frame
    n = int(f["replicate"].max()) + 1 if "replicate" in f.columns and len(f) else 0
    per = row_metrics(f, "fig10", n, by="replicate").rename(columns={"row": "replicate"})
    rows = []
    for m, unit in METRIC_SETS["fig10"][1].items():
        v = per[m].to_numpy(float)
        v = v[np.isfinite(v)]
        key = PAPER_KEYS.get(m)
        pv = float(paper[key].value) if key in paper else math.nan
        if not len(v):
            rows.append({"metric": m, "unit": unit, "paper_key": key, "paper": pv, "n": 0})
            continue
        iv = interval(v, level, method)
        rows.append({"metric": m, "unit": unit, "paper_key": key, "paper": pv, "mean": iv.mean, "lo": iv.lo,
                     "hi": iv.hi, "sd": iv.sd, "min": float(v.min()), "max": float(v.max()), "n": iv.n,
                     "method": iv.method, "inside": agrees(iv, pv, ROUNDING) if math.isfinite(pv) else None})
    return per, pd.DataFrame(rows)
