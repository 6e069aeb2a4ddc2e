"""Energy-ledger tables in the layout of the paper's Tables 3 and 4.

Table 3 compares, at each force amplitude A (N), the work done by the external
force (WE, J), the remaining energy of the primary structure (RE, J) and their
ratio RE/WE for the PD and for the TMPD at its first and second peak.  Table 4
gives RE/WE of the TMPD for each enclosure aspect ratio gamma (height/length)
and mode.  "Remaining energy" is the mechanical energy of the primary structure
at the end of the run; the static offset from the particles' weight is not
part of it (the ledger producer removes it).

Input: per-run ledgers
----------------------
One row per run (a dict, a pandas Series, or a DataFrame row) with these
columns (other columns are carried along and ignored):

``config``
    Configuration label (``"pd"``, ``"tmpd"``, ...).
``mode``
    The peak the run sits on (1, 2; the PD's single peak is mode 1).
``level``
    Force amplitude A (N) (Sec. 4).
``gamma``
    Enclosure height / length (-); Table 4 only.
``work_external``
    WE, work done by the external force over the run (J), > 0.
``remaining_primary``
    RE, remaining energy of the primary structure at the end of the run (J), >= 0.

Other names can be mapped with the ``work=`` and ``remaining=`` arguments.
"""
from __future__ import annotations

from typing import Any, Hashable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from tmpd.sim.errors import InputError

__all__ = [
    "WORK",
    "REMAINING",
    "QUANTITY_LABELS",
    "ledger_table",
    "table3",
    "table4",
]

#: canonical column of the external work WE (J)
WORK = "work_external"
#: canonical column of the remaining energy of the primary structure RE (J)
REMAINING = "remaining_primary"
#: long-table column -> the paper's column heading
QUANTITY_LABELS = {WORK: "WE (J)", REMAINING: "RE (J)", "re_we": "RE/WE"}
_BY_LABEL = {v: k for k, v in QUANTITY_LABELS.items()}


def _py(v: object) -> object:
    return v.item() if isinstance(v, np.generic) else v


def _frame(ledgers: object) -> pd.DataFrame:
    if isinstance(ledgers, pd.DataFrame):
        df = ledgers.copy()
    elif isinstance(ledgers, pd.Series):
        df = ledgers.to_frame().T
    elif isinstance(ledgers, Mapping):
        df = pd.DataFrame([ledgers])
    else:
        try:
            df = pd.DataFrame(list(ledgers))  # type: ignore[call-overload]
        except TypeError:
            raise InputError(
                f"ledgers = {ledgers!r}; valid: a DataFrame, a dict, or an iterable of dicts / Series"
            ) from None
    if df.empty:
        raise InputError("ledgers is empty; valid: at least one run's ledger")
    return df.reset_index(drop=True)


def _numeric(df: pd.DataFrame, column: str, what: str, ok) -> np.ndarray:
    try:
        v = pd.to_numeric(df[column], errors="raise").to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"ledgers column {column!r} is not numeric; valid: {what}") from None
    bad = ~(np.isfinite(v) & ok(v))
    if bad.any():
        i = int(np.argmax(bad))
        ident = ", ".join(f"{c} = {_py(df[c].iloc[i])!r}" for c in ("config", "mode", "level", "gamma") if c in df)
        raise InputError(
            f"ledgers column {column!r} = {float(v[i])!r} in row {i} ({ident}); valid: {what}"
        )
    return v


def _level_key(v: float) -> float:
    return float(f"{float(v):.10g}")


def ledger_table(
    ledgers: pd.DataFrame | Iterable[Mapping[str, Any]] | Mapping[str, Any],
    *,
    keys: Sequence[str] = ("config", "mode", "level"),
    work: str = WORK,
    remaining: str = REMAINING,
) -> pd.DataFrame:
    """Long table of WE, RE and RE/WE, one row per run.

    Parameters
    ----------
    ledgers : DataFrame, dict, or iterable of dicts / Series
        Per-run ledgers with the columns of the module docstring.
    keys : sequence of str, default ("config", "mode", "level")
        Columns that identify a run; each combination must occur once (average
        repeated seeds first, or add ``"seed"`` to the keys).
    work, remaining : str
        Source columns of WE (J) and RE (J).

    Returns
    -------
    pandas.DataFrame
        Columns ``[*keys, "work_external", "remaining_primary", "re_we"]``
        (J, J, -), sorted by the keys.

    Raises
    ------
    sim.errors.InputError
        No rows; a missing column; WE not > 0; RE < 0 or non-finite; a
        non-numeric level or gamma; a repeated run.
    """
    df = _frame(ledgers)
    keys = list(keys)
    missing = [c for c in [*keys, work, remaining] if c not in df.columns]
    if missing:
        raise InputError(
            f"ledgers lacks column(s) {', '.join(map(repr, missing))}; valid: per-run ledgers with "
            f"{', '.join(map(repr, [*keys, work, remaining]))} (it has {', '.join(map(repr, df.columns))})"
        )
    we = _numeric(df, work, "finite work > 0 J", lambda v: v > 0)
    re = _numeric(df, remaining, "finite energy >= 0 J", lambda v: v >= 0)
    out = df[keys].copy()
    for k in ("level", "gamma"):
        if k in keys:
            out[k] = _numeric(df, k, "finite numbers", lambda v: np.ones(v.shape, bool))
    out[WORK] = we
    out[REMAINING] = re
    out["re_we"] = re / we
    dup = out.assign(**{k: out[k].map(_level_key) for k in ("level", "gamma") if k in keys}).duplicated(
        subset=keys, keep=False)
    if dup.any():
        i = int(np.argmax(dup.to_numpy()))
        ident = ", ".join(f"{k} = {_py(out[k].iloc[i])!r}" for k in keys)
        raise InputError(
            f"ledgers has {int(dup.sum())} runs with the same keys (first: {ident}); "
            "valid: one run per key (average repeated seeds first, or add 'seed' to keys)"
        )
    return out.sort_values(keys, kind="mergesort").reset_index(drop=True)


def _default_label(config: Hashable, mode: Hashable, n_modes: int) -> str:
    name = str(config).upper()
    return name if n_modes == 1 else f"{name} (mode {mode})"


def table3(
    ledgers: pd.DataFrame | Iterable[Mapping[str, Any]],
    *,
    groups: Mapping[tuple[Hashable, Hashable], str] | None = None,
    levels: Sequence[float] | None = None,
    work: str = WORK,
    remaining: str = REMAINING,
) -> pd.DataFrame:
    """The paper's Table 3: WE, RE and RE/WE per force amplitude, configuration and mode.

    Parameters
    ----------
    ledgers : DataFrame or iterable of dicts
        Per-run ledgers with ``config``, ``mode``, ``level`` (A, N), WE and RE.
    groups : mapping (config, mode) -> label, optional
        Column groups and their order.  Default: every (config, mode) present,
        sorted, labelled ``"PD"`` for a configuration with one mode and
        ``"TMPD (mode 1)"`` ... otherwise (the paper's headings).
    levels : sequence of float, optional
        Rows to show (N), in order; default every level present.  A level
        without a run shows NaN.
    work, remaining : str
        Source columns of WE and RE.

    Returns
    -------
    pandas.DataFrame
        Index ``"A (N)"`` (the levels); columns a two-level MultiIndex
        ``(group label, quantity)`` with quantities ``"WE (J)"``, ``"RE (J)"``,
        ``"RE/WE"``; NaN where a run is missing.
    """
    long = ledger_table(ledgers, keys=("config", "mode", "level"), work=work, remaining=remaining)
    present = list(dict.fromkeys(zip(map(_py, long["config"]), map(_py, long["mode"]))))
    if groups is None:
        n_modes = long.groupby("config")["mode"].nunique().to_dict()
        order = sorted(present, key=lambda cm: (str(cm[0]), str(cm[1])))
        labels = {cm: _default_label(cm[0], cm[1], int(n_modes[cm[0]])) for cm in order}
    else:
        if not isinstance(groups, Mapping) or not groups:
            raise InputError(f"groups = {groups!r}; valid: a non-empty mapping (config, mode) -> label")
        unknown = [cm for cm in groups if cm not in present]
        if unknown:
            raise InputError(
                f"groups names (config, mode) {unknown[0]!r} with no run; valid: one of {present!r}"
            )
        labels = dict(groups)
    if levels is None:
        rows = sorted({_level_key(v) for v in long["level"]})
    else:
        try:
            rows = [_level_key(float(v)) for v in levels]
        except (TypeError, ValueError):
            raise InputError(f"levels = {levels!r}; valid: a sequence of force amplitudes (N)") from None
    long = long.assign(_lvl=long["level"].map(_level_key))
    columns = pd.MultiIndex.from_tuples(
        [(lab, q) for lab in labels.values() for q in QUANTITY_LABELS.values()], names=["configuration", "quantity"]
    )
    table = pd.DataFrame(np.nan, index=pd.Index(rows, name="A (N)"), columns=columns)
    for (config, mode), lab in labels.items():
        sel = long[(long["config"] == config) & (long["mode"] == mode)]
        for _, r in sel.iterrows():
            if r["_lvl"] in table.index:
                for col, q in QUANTITY_LABELS.items():
                    table.loc[r["_lvl"], (lab, q)] = r[col]
    return table


def table4(
    ledgers: pd.DataFrame | Iterable[Mapping[str, Any]],
    *,
    level: float | None = None,
    config: Hashable | None = None,
    quantities: Sequence[str] = ("RE/WE",),
    work: str = WORK,
    remaining: str = REMAINING,
) -> pd.DataFrame:
    """The paper's Table 4: RE/WE of the TMPD per enclosure aspect ratio gamma and mode.

    Parameters
    ----------
    ledgers : DataFrame or iterable of dicts
        Per-run ledgers with ``config``, ``mode``, ``level``, ``gamma``, WE and RE.
    level : float, optional
        Force amplitude to tabulate (N); required when the ledgers hold more than
        one (the paper does not say which level Table 4 is at).
    config : hashable, optional
        Configuration to tabulate; required when the ledgers hold more than one.
    quantities : sequence of {"WE (J)", "RE (J)", "RE/WE"}, default ("RE/WE",)
        Rows of the table, in order (the paper shows RE/WE only).
    work, remaining : str
        Source columns of WE and RE.

    Returns
    -------
    pandas.DataFrame
        Index ``quantity``; columns a two-level MultiIndex ``("Mode k", gamma)``,
        modes ascending, gammas ascending within each mode.

    Raises
    ------
    sim.errors.InputError
        As :func:`ledger_table`; an ambiguous or absent level or configuration;
        an unknown quantity.
    """
    long = ledger_table(ledgers, keys=("config", "mode", "gamma", "level"), work=work, remaining=remaining)
    bad = [q for q in quantities if q not in _BY_LABEL]
    if bad or not len(quantities):
        raise InputError(f"quantities = {tuple(quantities)!r}; valid: a non-empty selection of {tuple(_BY_LABEL)!r}")
    configs = list(dict.fromkeys(map(_py, long["config"])))
    if config is None:
        if len(configs) > 1:
            raise InputError(f"config = None but the ledgers hold {configs!r}; valid: one of them")
    else:
        if config not in configs:
            raise InputError(f"config = {config!r} has no run; valid: one of {configs!r}")
        long = long[long["config"] == config]
    lv = sorted({_level_key(v) for v in long["level"]})
    if level is None:
        if len(lv) > 1:
            raise InputError(f"level = None but the ledgers hold levels {lv!r} N; valid: one of them")
    else:
        try:
            key = _level_key(float(level))
        except (TypeError, ValueError):
            raise InputError(f"level = {level!r}; valid: one of {lv!r} N") from None
        if key not in lv:
            raise InputError(f"level = {level!r} N has no run; valid: one of {lv!r} N")
        long = long[long["level"].map(_level_key) == key]
    long = long.sort_values(["mode", "gamma"])
    columns = pd.MultiIndex.from_tuples(
        [(f"Mode {_py(m)}", float(g)) for m, g in zip(long["mode"], long["gamma"])], names=["mode", "gamma"]
    )
    data = [[float(v) for v in long[_BY_LABEL[q]]] for q in quantities]
    return pd.DataFrame(data, index=pd.Index(list(quantities), name="quantity"), columns=columns)
