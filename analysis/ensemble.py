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

from tmpd.analysis.results import ResultSet
from tmpd.analysis.uncertainty import Interval, interval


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
