r"""Replica values derived from the stored tables, the comparison with the paper, and what each page draws.

Nothing here reads a file or a results directory: the tables come from :mod:`analysis.results`
(loaded by :mod:`analysis.report`), the paper's numbers are handed in (``data/paper_results.toml``
through :func:`analysis.results.paper_results`).  The modal checks of the CI bounds and the mode
shapes of the modal page are a few seconds of modal analysis (:mod:`sim.structure`).

Replica values derived here (SI; the comparison table converts to the paper's units):

* Fig. 10 peaks: :func:`analysis.frf.find_peak` over each configuration's whole grid (the
  global maximum, refined between grid points); reductions ``1 - peak / baseline peak``.
* Fig. 11: :func:`analysis.frf.suppression_ratio` of the peak-search amplitudes with
  ``baseline_mode=1`` (the baseline has one resonance in the swept band; both TMPD peaks are
  compared with it); optimum levels are the levels of the largest ratio; "times more response
  reduction" is the largest TMPD-mode-2 ratio over the PD ratio at the same level; the
  absorber-beats-PD levels are the sign changes of their ratio difference, linearly
  interpolated between levels.
* Table 3: the last cycle of each run from rest (the paper's window: 10 s; ``--quick``: shorter),
  WE = ``work_external``, RE = ``energy_primary`` through :func:`analysis.energy.table3`.
* Table 4: :func:`analysis.energy.table4` of the table4 campaign's runs (the paper's window from
  rest at each peak at the level of ``fig14.force``, as Table 3; the paper does not say which
  level or window: that is the one its Sec. 4.2 text quotes) or, without that campaign, of the
  Fig. 14 peak runs at the level nearest it (steady-state runs of differing lengths: a ranking,
  not the paper's numbers).
* "Particles dissipate noticeably after / before": the cycle from which the particles'
  per-cycle dissipation stays above :data:`NOTICEABLE` of the structural damping's to the end
  of the run (the report's definition; the paper does not quantify "noticeably").
* Fig. 15 critical filling ratio: the largest ratio up to which every peak amplitude stays
  within :data:`CRITICAL_RISE` of the smallest one so far (the end of the flat part).

:class:`Context` is what the pages are handed: the loaded tables, the modal results, the
paper's numbers, the replica's values and the comparison, and each page's derived values
(computed when the page first asks, so that a page whose derivation fails is the only page lost).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from tmpd.analysis.accuracy import choose, compare
from tmpd.analysis.bounds import SIMULATED_CHECKS, check_modal
from tmpd.analysis.energy import table3, table4
from tmpd.analysis.frf import find_peak, frequency_shift, shift_trend, suppression_ratio
from tmpd.analysis.uncertainty import ROUNDING, agrees
from tmpd.analysis.sec3 import sec3_claims, sec3_peaks, sec3_shift, sweep_comparison
from tmpd.analysis.results import BENCHMARKS, CAMPAIGNS, OPTIONAL, BenchFiles, CampaignTable, ResultSet, StoredCheck, campaign_command
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import UNITS
from tmpd.sim.structure import build

#: "noticeable" particle dissipation: per-cycle fraction of the structural damping's dissipation
NOTICEABLE = 0.10
#: Fig. 15: a peak amplitude this much above the smallest so far ends the flat part
CRITICAL_RISE = 0.10
#: a refined Fig. 10 peak whose estimated amplitude error is above this fraction is replaced by the grid maximum
REFINE_LIMIT = 0.10
#: force amplitude (N) of the paper's Fig. 10, Figs. 12-13 and the Sec. 4.1 peak frequencies; not a key of
#: data/paper_results.toml (its schema, sim.parameters.RESULT_SCHEMA, has none for it)
FIG10_LEVEL = 0.11
#: columns a speed-vs-error summary needs (analysis.accuracy.compare)
BENCH_COLUMNS = {"setting", "time", "worst_err", "amplitude_err", "dissipated_err", "work_err", "speedup"}


# ----------------------------------------------------------------------------------------- fidelity
def fidelity_note(t: CampaignTable | None, defaults: dict) -> str:
    """What about a campaign's runs differs from full fidelity, in words ('' if nothing)."""
    if t is None:
        return ""
    parts = []
    if t.quick:
        parts.append("--quick campaign")
    for k, vals in t.fidelity().items():
        d = defaults.get(k)
        if any(d is None or not _same(v, d) for v in vals):
            shown = ", ".join(_num(v) for v in vals)
            parts.append(f"{k} = {shown} (default {_num(d)})")
    dem = t.dem_runs()
    if len(dem) and "steady" in dem.columns:
        ns = int((~dem["steady"].astype(bool)).sum())
        if ns and not ("steady_stop" in (t.spec or {}).get("scene", {})):
            parts.append(f"{ns} of {len(dem)} DEM runs not steady at the duration cap")
    r = t.runs
    if "sim_time" in r.columns and len(dem):
        st = dem["sim_time"]
        parts.append(f"DEM runs {st.min():.3g}-{st.max():.3g} s simulated")
    return "; ".join(parts)


def _num(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def _same(a, b) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9)
    except (TypeError, ValueError):
        return a == b


# ----------------------------------------------------------------------------------------- derivations
def fig10_curves(t: CampaignTable) -> dict:
    """``config -> (frequency Hz, amplitude m)``, averaged over replicates."""
    df = t.runs
    out = {}
    for cfg, g in df.groupby("config", sort=False):
        g = g.groupby("frequency", as_index=False)["amplitude"].mean().sort_values("frequency")
        out[cfg] = (g["frequency"].to_numpy(float), g["amplitude"].to_numpy(float))
    return out


def fig10_peaks(curves: dict) -> dict:
    """``config -> analysis.frf.Peak``: the largest response over the whole grid, refined."""
    out = {}
    for cfg, (f, a) in curves.items():
        if len(f) == 0:
            continue
        out[cfg] = find_peak(f, a, None, mode=1)
    return out


def peak_value(p) -> tuple[float, float, str]:
    """The Fig. 10 peak the report uses: ``(amplitude, frequency, how)``.

    The refined peak when its estimated amplitude error is within :data:`REFINE_LIMIT`,
    else the grid maximum (a lower bound of the true peak; the SDOF fit is not trusted on
    a coarse grid around a nonlinear response).
    """
    if p.method != "grid" and math.isfinite(p.amplitude_error) and p.amplitude_error <= REFINE_LIMIT:
        return p.amplitude, p.frequency, f"refined ({p.method}, +/-{100 * p.amplitude_error:.1f} %)"
    why = ("not bracketed" if p.at_edge else
           f"refined {1e3 * p.amplitude:.3g} mm +/-{100 * p.amplitude_error:.0f} % too uncertain")
    return p.grid_amplitude, p.grid_frequency, f"grid maximum ({why}; a lower bound)"


def peak_rows(t: CampaignTable):
    """One row per (config, level, mode[, gamma, fill_ratio]) of a peak-search campaign, replicates averaged."""
    df = t.runs.copy()
    keys = [k for k in ("config", "level", "mode", "gamma", "fill_ratio") if k in df.columns]
    agg = {"peak_amplitude": "mean", "peak_frequency": "mean"}
    for c in ("peak_resolution", "work_external", "energy_primary", "sim_time"):
        if c in df.columns:
            agg[c] = "mean"
    if "peak_at_edge" in df.columns:
        df["peak_at_edge"] = df["peak_at_edge"].astype(bool)
        agg["peak_at_edge"] = "max"
    if "steady" in df.columns:
        df["steady"] = df["steady"].astype(bool)
        agg["steady"] = "min"
    return df.groupby(keys, as_index=False, sort=True).agg(agg)


def fig11_ratios(t: CampaignTable):
    """Suppression ratios per config, level and mode (:func:`analysis.frf.suppression_ratio`)."""
    p = peak_rows(t).rename(columns={"peak_amplitude": "amplitude"})
    r = suppression_ratio(p, baseline_mode=1)
    return r.merge(p[["config", "level", "mode", "peak_frequency"] +
                     [c for c in ("peak_at_edge", "peak_resolution") if c in p.columns]],
                   on=["config", "level", "mode"], how="left")


def _series(r, config, mode):
    s = r[(r["config"] == config) & (r["mode"] == mode)].sort_values("level")
    return s["level"].to_numpy(float), s["ratio"].to_numpy(float)


def crossings(levels, diff) -> list[tuple[float, int]]:
    """Levels where ``diff`` changes sign (linear interpolation); each with the sign after (+1/-1)."""
    out = []
    for i in range(len(levels) - 1):
        a, b = diff[i], diff[i + 1]
        if a == 0 or a * b < 0:
            x = levels[i] if a == 0 else levels[i] + (levels[i + 1] - levels[i]) * a / (a - b)
            out.append((float(x), 1 if b > 0 else -1))
    return out


def critical_fill(ratios, amplitudes, rise: float = CRITICAL_RISE) -> float | None:
    """End of the flat part of a peak-amplitude-vs-filling-ratio curve (see the module docstring)."""
    order = sorted(range(len(ratios)), key=lambda i: ratios[i])
    best, last = math.inf, None
    for i in order:
        a = amplitudes[i]
        if math.isfinite(best) and a > best * (1 + rise):
            return last
        best = min(best, a)
        last = float(ratios[i])
    return None  # never rises: no critical ratio inside the grid


def histories(t: CampaignTable) -> dict:
    """``(config, mode, level) -> per-cycle DataFrame`` of a history table (Figs. 12–13)."""
    df = t.frame
    if "cycle" not in df.columns:
        return {}
    out = {}
    for (cfg, mode, lvl), g in df.groupby(["config", "mode", "level"], sort=True):
        out[(cfg, int(mode), float(lvl))] = g.sort_values("cycle").reset_index(drop=True)
    return out


def dissipation_onset(h, fraction: float = NOTICEABLE) -> float | None:
    """Start (s, end of that cycle) of the run's last stretch in which the particles' per-cycle
    dissipation stays above ``fraction`` of the structural damping's until the end of the run;
    None if the last cycle is below.  Sustained, so the bed's settling in the first cycles does
    not count."""
    if "cum_dissipation_particles" not in h.columns or len(h) == 0:
        return None
    dp = np.diff(np.concatenate([[0.0], h["cum_dissipation_particles"].to_numpy(float)]))
    ds = np.diff(np.concatenate([[0.0], h["cum_dissipation_structural"].to_numpy(float)]))
    above = dp > fraction * np.maximum(ds, 0.0)
    if not above[-1]:
        return None
    below = np.flatnonzero(~above)
    first = int(below[-1]) + 1 if below.size else 0
    return float(h["cycle_time"].iloc[first])


def table3_frame(t: CampaignTable, levels=None):
    """The replica's Table 3 (:func:`analysis.energy.table3`, RE = ``energy_primary``)."""
    r = t.runs
    groups = {}
    for cm, lab in ((("pd", 1), "PD"), (("tmpd", 1), "TMPD (mode 1)"), (("tmpd", 2), "TMPD (mode 2)")):
        if ((r["config"] == cm[0]) & (r["mode"] == cm[1])).any():
            groups[cm] = lab
    cols = ["config", "mode", "level", "work_external", "energy_primary"]
    runs = r[cols].groupby(["config", "mode", "level"], as_index=False).mean()
    return table3(runs, groups=groups, levels=levels, remaining="energy_primary")


def table4_frame(t: CampaignTable, level: float):
    """The replica's Table 4 at ``level`` (N) (:func:`analysis.energy.table4`); None for closed-form runs."""
    r = t.runs
    cols = ["config", "mode", "gamma", "level", "work_external", "energy_primary"]
    if any(c not in r.columns for c in cols) or r["work_external"].isna().all():
        return None  # closed-form runs carry per-cycle energies, not a run ledger
    r = r.dropna(subset=["work_external", "energy_primary"])
    runs = r[cols].groupby(["config", "mode", "gamma", "level"], as_index=False).mean()
    return table4(runs, level=level, config="tmpd", quantities=("WE (J)", "RE (J)", "RE/WE"),
                  remaining="energy_primary")


def table4_source(rs: ResultSet, level: float):
    """Where Table 4 comes from: (table, level N, how) of the table4 campaign (runs from rest over a
    fixed window at each peak, as Table 3) or, without it, of the Fig. 14 peak runs at the level
    nearest ``level`` (N; run to steady state from the last run's state: WE and RE/WE then
    depend on each run's length); (None, None, "") without either."""
    for name in ("table4", "fig14"):
        t = rs.get(name)
        if t is None:
            continue
        lv = closest_level(peak_rows(t)["level"], level)
        if lv is None:
            continue
        if name == "table4":
            spec = t.spec or {}
            window = ((spec.get("quick") or {}).get("scene") or {}).get("duration") if t.quick else None
            window = window or (spec.get("scene") or {}).get("duration")
            if window is None and "sim_time" in t.runs.columns:
                window = float(t.runs["sim_time"].max())
            span = f"the first {window:.3g} s" if window is not None else "a fixed window"
            return t, lv, f"table4 runs at {lv:g} N: {span} from rest at each peak, as Table 3"
        why = "the stored table4 table is unusable" if "table4" in rs.failed else "no table4 campaign stored"
        return t, lv, (f"Fig. 14 peak runs at {lv:g} N, run to steady state from the last run's state, not over a "
                       f"fixed window ({why})")
    return None, None, ""


def closure_summary(rs: ResultSet) -> list[dict]:
    """Per campaign: how well the energy ledgers of its time-marched runs close."""
    out = []
    for name, t in rs.tables.items():
        r = t.runs
        if "closure_relative" not in r.columns:
            continue
        c = r.dropna(subset=["closure_relative"])
        if c.empty:
            continue
        i = int(c["closure_relative"].to_numpy(float).argmax())
        worst = c.iloc[i]
        label = ", ".join(f"{k}={_fmt_label(worst[k])}" for k in ("config", "level", "frequency", "mode", "gamma",
                                                                   "fill_ratio") if k in c.columns
                          and not _isnan(worst[k]))
        out.append({"campaign": name, "runs": int(len(c)), "median": float(c["closure_relative"].median()),
                    "max": float(c["closure_relative"].max()), "worst": label,
                    "max_abs_residual_j": float(c["closure_residual"].abs().max()) if "closure_residual" in c else
                    float("nan"), "values": c["closure_relative"].to_numpy(float)})
    return out


def _isnan(v) -> bool:
    try:
        return bool(isinstance(v, float) and math.isnan(v))
    except TypeError:
        return False


def _fmt_label(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


# ----------------------------------------------------------------------------------------- replica values
@dataclass
class Value:
    """The replica's value for one paper key: SI (a number, a list with None gaps, or None) and how."""

    value: Any
    note: str
    why: list | None = None  # per element of a list value: why it is None (None where it has a value)


def replica_values(rs: ResultSet, modal: dict, defaults: dict, paper: dict,
                   cal: dict) -> tuple[dict[str, Value], dict[str, str]]:
    """Every paper key the replica has a number for (see the module docstring for definitions), and the
    campaigns whose derivation failed.

    ``modal`` is :func:`analysis.modes_report.compute`'s result, ``defaults`` the full-fidelity
    settings, ``paper`` the paper's numbers (SI) and ``cal`` the ``[calibration]`` table of
    ``data/calibrated.toml``.  Each campaign is derived on its own (:data:`REPLICA_PARTS`): one whose
    table does not derive is returned as ``{campaign: "<error>"}`` and gives no value, the others go on.
    """
    out: dict[str, Value] = {}
    cal_note = (f"calibration residual: reading {cal.get('chosen', '?')}, rms {100 * cal.get('rms_error', float('nan')):.2f} %"
                if cal else "calibrated model")
    by_key = {m["paper_key"]: m for row in modal["configurations"] for m in row["modes"] if m["paper_key"]}
    for key, m in by_key.items():
        fitted = key.startswith("modal.tmpd_")
        out[key] = Value(m["analytic_hz"], cal_note + (" (fitted to this value)" if fitted else
                                                       " (not fitted: the absorber's frequencies)"))
    absorber = next(r for r in modal["configurations"] if r["config"] == "absorber")
    for i in (1, 2):
        out[f"modal.absorber_fe_f{i}"] = Value(absorber["modes"][i - 1]["fe_hz"],
                                               "replica's own FE (Hermite, agrees with its analytic model); "
                                               "the paper's FE is an independent model it does not describe")
    failed: dict[str, str] = {}
    for name, part in REPLICA_PARTS:
        if name in failed:
            continue
        try:
            out.update(part(rs, defaults, paper, out))
        except Exception as exc:  # noqa: BLE001 - one campaign's table must not lose the others' values
            failed[name] = f"{type(exc).__name__}: {exc}"
    return out, failed


def _fig10_values(rs: ResultSet, defaults: dict, paper: dict, done: dict) -> dict[str, Value]:
    """Fig. 10 peaks and reductions (``done``: the values derived so far)."""
    out: dict[str, Value] = {}
    t10 = rs.get("fig10")
    if t10 is not None:
        note = fidelity_note(t10, defaults)
        pk = fig10_peaks(fig10_curves(t10))
        names = {"baseline": "sec4.fig10_baseline_peak", "pd": "sec4.fig10_pd_peak", "tmpd": "sec4.fig10_tmpd_peak"}
        for cfg, key in names.items():
            if cfg in pk:
                amp, f, how = peak_value(pk[cfg])
                how = f"Fig. 10 peak at {f:.3f} Hz, {how}"
                if cfg == "baseline":
                    how += "; zeta is calibrated to this number"
                elif note:
                    how += "; " + note
                out[key] = Value(amp, how)
            else:
                out[key] = Value(None, f"configuration {cfg} not in the stored fig10 table (its points failed or were "
                                       f"not run; rerun {campaign_command('fig10', t10.quick)} to resume)")
        if "baseline" in pk:
            b = peak_value(pk["baseline"])[0]
            for cfg, key in (("pd", "sec4.fig10_pd_reduction"), ("tmpd", "sec4.fig10_tmpd_reduction")):
                if cfg in pk:
                    out[key] = Value(1 - peak_value(pk[cfg])[0] / b, "1 - peak / baseline peak (Fig. 10, peaks as above)")
                else:
                    out[key] = Value(None, f"configuration {cfg} not in the stored fig10 table")
    return out


def _fig11_values(rs: ResultSet, defaults: dict, paper: dict, done: dict) -> dict[str, Value]:
    """Fig. 11: optimum levels, ratios, crossings, peak frequencies at 0.11 N (``done``: the values derived so far)."""
    out: dict[str, Value] = {}
    t11 = rs.get("fig11")
    if t11 is not None:
        note = fidelity_note(t11, defaults)
        r = fig11_ratios(t11)
        levels_run = sorted(r["level"].unique())
        grid = f"levels run: {', '.join(f'{v:g}' for v in levels_run)} N"
        for cfg, mode, key in (("pd", 1, "sec4.pd_optimum_force"), ("tmpd", 1, "sec4.tmpd_optimum_force_mode1"),
                               ("tmpd", 2, "sec4.tmpd_optimum_force_mode2")):
            lv, ra = _series(r, cfg, mode)
            if len(lv) >= 3:
                out[key] = Value(float(lv[int(np.argmax(ra))]), f"level of the largest ratio; {grid}")
            else:
                out[key] = Value(None, f"fewer than 3 levels with a {cfg} mode-{mode} peak; {grid}")
        lp, rp = _series(r, "pd", 1)
        l2, r2 = _series(r, "tmpd", 2)
        common = sorted(set(np.round(lp, 10)) & set(np.round(l2, 10)))
        if common:
            rr = [dict(zip(np.round(l2, 10), r2))[c] / dict(zip(np.round(lp, 10), rp))[c] for c in common]
            j = int(np.argmax(rr))
            out["sec4.tmpd_vs_pd_max_ratio"] = Value(float(rr[j]), f"largest TMPD-mode-2 ratio / PD ratio at one "
                                                     f"level (at {common[j]:g} N); {grid}")
        la, ra_ = _series(r, "absorber", 1)
        common = sorted(set(np.round(lp, 10)) & set(np.round(la, 10)))
        if len(common) >= 2:
            da = dict(zip(np.round(la, 10), ra_))
            dp = dict(zip(np.round(lp, 10), rp))
            diff = np.array([da[c] - dp[c] for c in common])
            cr = crossings(np.array(common), diff)
            down = [x for x, s in cr if s < 0]
            up = [x for x, s in cr if s > 0]
            side = "above" if diff[0] > 0 else "below"
            none = f"absorber and PD mode-1 ratios do not cross over the levels run (absorber {side} PD throughout); {grid}"
            out["sec4.absorber_beats_pd_mode1_below"] = Value(down[0] if down else None,
                                                              f"absorber ratio - PD ratio turns negative; {grid}" if down else none)
            out["sec4.absorber_beats_pd_mode1_above"] = Value(up[-1] if up else None,
                                                              f"absorber ratio - PD ratio turns positive; {grid}" if up else none)
        pk = r[np.isclose(r["level"].astype(float), FIG10_LEVEL)]
        for cfg, mode, key in (("pd", 1, "sec4.pd_peak_frequency"), ("tmpd", 1, "sec4.tmpd_peak_frequency_mode1"),
                               ("tmpd", 2, "sec4.tmpd_peak_frequency_mode2")):
            row = pk[(pk["config"] == cfg) & (pk["mode"] == mode)]
            if len(row):
                res = row["peak_resolution"].iloc[0] if "peak_resolution" in row else float("nan")
                out[key] = Value(float(row["peak_frequency"].iloc[0]),
                                 f"Fig. 11 peak search at {FIG10_LEVEL:g} N (resolution {res:.3g} Hz)" + (f"; {note}" if note else ""))
    return out


def _pd_frequency_from_fig10(rs: ResultSet, defaults: dict, paper: dict, done: dict) -> dict[str, Value]:
    """the PD peak frequency from the Fig. 10 grid when Fig. 11 gave none (``done``: the values derived so far)."""
    out: dict[str, Value] = {}
    t10 = rs.get("fig10")
    if "sec4.pd_peak_frequency" not in done and t10 is not None:
        pk = fig10_peaks(fig10_curves(t10))
        if "pd" in pk:
            amp, f, how = peak_value(pk["pd"])
            out["sec4.pd_peak_frequency"] = Value(f, f"Fig. 10 grid, {how} (no Fig. 11 table)")
    return out


def _table3_values(rs: ResultSet, defaults: dict, paper: dict, done: dict) -> dict[str, Value]:
    """Table 3 and the Figs. 12-13 onsets (``done``: the values derived so far)."""
    out: dict[str, Value] = {}
    t3 = rs.get("table3")
    if t3 is not None:
        note = fidelity_note(t3, defaults)
        res = paper
        levels = list(res["table3.force"].value)
        tab = table3_frame(t3, levels=levels)
        dur = t3.runs["sim_time"].max() if "sim_time" in t3.runs else float("nan")
        how = f"final cycle of a {dur:.3g}-s run from rest (paper: 10 s)" + (f"; {note}" if note else "")
        for grp, pre in (("PD", "pd"), ("TMPD (mode 1)", "tmpd1"), ("TMPD (mode 2)", "tmpd2")):
            if (grp, "WE (J)") not in tab.columns:
                continue
            for q, suf in (("WE (J)", "we"), ("RE (J)", "re"), ("RE/WE", "re_we")):
                vals = [None if _isnan(v) else float(v) for v in tab[(grp, q)].to_numpy(float)]
                why = [None if v is not None else f"no {grp} run at {A:g} N in the stored table3 (levels run: "
                       f"{', '.join(f'{x:g}' for x in sorted(t3.runs['level'].unique()))} N)"
                       for v, A in zip(vals, levels)]
                if any(v is not None for v in vals):
                    out[f"table3.{pre}_{suf}"] = Value(vals, how, why)
        for (cfg, mode, lvl), h in histories(t3).items():
            if not math.isclose(lvl, FIG10_LEVEL):
                continue
            onset = dissipation_onset(h)
            tend = float(h["cycle_time"].iloc[-1])
            key = "sec4.pd_dissipation_starts_after" if cfg == "pd" else (
                "sec4.tmpd_dissipation_starts_before" if mode == 1 else None)
            if key is None:
                continue
            if onset is not None:
                out[key] = Value(onset, f"from this cycle on, particle dissipation > {NOTICEABLE:.0%} of the "
                                        f"structural per cycle (report's definition); run of {tend:.3g} s")
            elif "cum_dissipation_particles" in h.columns:
                out[key] = Value(None, f"particle dissipation is not above {NOTICEABLE:.0%} of the structural per "
                                       f"cycle at the end of the {tend:.3g}-s run" + (f"; {note}" if note else ""))
            else:
                out[key] = Value(None, "the stored run has no particle ledger (particles glued or no DEM)")
    return out


def _table4_values(rs: ResultSet, defaults: dict, paper: dict, done: dict) -> dict[str, Value]:
    """Table 4 RE/WE (the table4 campaign, else the Fig. 14 runs) (``done``: the values derived so far)."""
    out: dict[str, Value] = {}
    t4, lv4, how4 = table4_source(rs, paper["fig14.force"].value)
    tab = table4_frame(t4, lv4) if t4 is not None else None
    if tab is not None:
        note = fidelity_note(t4, defaults)
        res = paper
        for mode in (1, 2):
            gam = res[f"table4.gamma_mode{mode}"].value
            vals = []
            for g in gam:
                col = (f"Mode {mode}", float(g))
                vals.append(float(tab.loc["RE/WE", col]) if col in tab.columns else None)
            why = [None if v is not None else f"gamma = {g:g} not run at {lv4:g} N, mode {mode}"
                   for v, g in zip(vals, gam)]
            if any(v is not None for v in vals):
                out[f"table4.re_we_mode{mode}"] = Value(vals, how4 + " (paper: level and window not stated)"
                                                        + (f"; {note}" if note else ""), why)
    return out


#: the coupled resonances tmpd check holds (rig.check.check_coupled_peaks), by name: (config, level (N),
#: mode, gamma or None for the default enclosure) of the search, and the paper's key (and index in it)
COUPLED_PEAKS = {
    "sec4.pd_peak_frequency": ("pd", 0.11, 1, None, "sec4.pd_peak_frequency", None),
    "sec4.tmpd_peak_frequency_mode1": ("tmpd", 0.11, 1, None, "sec4.tmpd_peak_frequency_mode1", None),
    "sec4.tmpd_peak_frequency_mode2": ("tmpd", 0.11, 2, None, "sec4.tmpd_peak_frequency_mode2", None),
    "fig14.peak_frequency_mode1 gamma=1": ("tmpd", 0.24, 1, 1.0, "fig14.peak_frequency_mode1", 0),
    "fig14.peak_frequency_mode1 gamma=2": ("tmpd", 0.24, 1, 2.0, "fig14.peak_frequency_mode1", 1),
}
# Not gamma = 3: at 0.24 N its runs do not reach a steady state within the 20 s cap (the bed is thrown in
# the tall enclosure) and the amplitude is flat within 7 % over 5.56-5.63 Hz, so a steady peak search does
# not resolve its frequency (measured 2026-12-21: data/campaigns/check_peaks_fig14.toml with gamma = 3
# ended at 5.5945 Hz, every run at the cap)


def coupled_peak_paper(paper: dict) -> dict[str, float]:
    """The paper's frequency (Hz) of every :data:`COUPLED_PEAKS` name."""
    out = {}
    for name, (_, _, _, _, key, i) in COUPLED_PEAKS.items():
        v = paper[key].value
        out[name] = float(v if i is None else v[i])
    return out


def coupled_peak_search_values(t: CampaignTable) -> dict[str, tuple[float, float]]:
    """``name -> (peak frequency, resolution)`` (Hz) of the :data:`COUPLED_PEAKS` found in a table of peak
    searches (the check_peaks campaign's), one search each, replicates averaged."""
    p = t.runs  # not peak_rows: its groups would drop the rows without a gamma
    out = {}
    for name, (cfg, level, mode, gamma, _, _) in COUPLED_PEAKS.items():
        sel = (p["config"] == cfg) & np.isclose(p["level"].astype(float), level) & (p["mode"] == mode)
        if "gamma" in p.columns:
            g = p["gamma"].astype(float)
            sel &= g.isna() if gamma is None else np.isclose(g, gamma)
        elif gamma is not None:
            continue
        row = p[sel]
        if len(row):
            res = float(row["peak_resolution"].mean()) if "peak_resolution" in row else float("nan")
            out[name] = (float(row["peak_frequency"].mean()), res)
    return out


def coupled_peak_replica_values(replica: dict[str, Value]) -> dict[str, float]:
    """The :data:`COUPLED_PEAKS` among the replica's derived values (:func:`replica_values`: Fig. 11's
    searches at 0.11 N, Fig. 14's at 0.24 N), by name (Hz)."""
    out = {}
    for name, (_, _, _, _, key, i) in COUPLED_PEAKS.items():
        v = replica.get(key)
        if v is None:
            continue
        x = v.value if i is None else (v.value[i] if isinstance(v.value, list) and i < len(v.value) else None)
        if x is not None and not (isinstance(x, float) and math.isnan(x)):
            out[name] = float(x)
    return out


def _fig14_values(rs: ResultSet, defaults: dict, paper: dict, done: dict) -> dict[str, Value]:
    """Fig. 14 mode-1 peak frequencies (``done``: the values derived so far)."""
    out: dict[str, Value] = {}
    t14 = rs.get("fig14")
    if t14 is not None:
        note = fidelity_note(t14, defaults)
        p = peak_rows(t14)
        lv = closest_level(p["level"], paper["fig14.force"].value)
        if lv is not None:
            res = paper
            sel = p[(np.isclose(p["level"], lv)) & (p["mode"] == 1)]
            gmap = dict(zip(np.round(sel["gamma"].astype(float), 10), sel["peak_frequency"]))
            vals = [gmap.get(round(float(g), 10)) for g in res["fig14.gamma"].value]
            why = [None if v is not None else f"gamma = {g:g} not run at {lv:g} N, mode 1"
                   for v, g in zip(vals, res["fig14.gamma"].value)]
            if any(v is not None for v in vals):
                out["fig14.peak_frequency_mode1"] = Value([None if v is None else float(v) for v in vals],
                                                          f"Fig. 14 peak search, mode 1, {lv:g} N" + (f"; {note}" if note else ""),
                                                          why)
            out["fig14.force"] = Value(lv, "level of the Fig. 14 peak frequencies")
    return out


def _fig15_values(rs: ResultSet, defaults: dict, paper: dict, done: dict) -> dict[str, Value]:
    """Fig. 15 critical filling ratios (``done``: the values derived so far)."""
    out: dict[str, Value] = {}
    t15 = rs.get("fig15")
    if t15 is not None:
        note = fidelity_note(t15, defaults)
        p = peak_rows(t15)
        res = paper
        vals, why = [], []
        grid = ", ".join(f"{v:g}" for v in sorted(p["fill_ratio"].unique()))
        for lvl in res["fig15.force"].value:
            sel = p[np.isclose(p["level"], lvl) & (p["mode"] == 2)]
            c = critical_fill(sel["fill_ratio"].to_list(), sel["peak_amplitude"].to_list()) if len(sel) >= 2 else None
            vals.append(c)
            why.append(None if c is not None else
                       (f"the mode-2 peak never rises {CRITICAL_RISE:.0%} above its minimum over the grid {grid}: "
                        "no critical ratio inside it" if len(sel) >= 2 else f"{lvl:g} N not run (mode 2)"))
        out["fig15.critical_fill_mode2"] = Value(vals, f"end of the flat part (+{CRITICAL_RISE:.0%} rise), mode 2; "
                                                       f"grid {grid}" + (f"; {note}" if note else ""), why)
    return out


#: the replica values' derivation, one step per campaign, in order: (campaign, step)
REPLICA_PARTS = (("fig10", _fig10_values), ("fig11", _fig11_values), ("fig10", _pd_frequency_from_fig10),
                 ("table3", _table3_values), ("table4", _table4_values), ("fig14", _fig14_values),
                 ("fig15", _fig15_values))


def closest_level(levels, target: float):
    """The level of ``levels`` equal to ``target`` (N), else the smallest; None if there is none."""
    vals = sorted({float(v) for v in levels})
    if not vals:
        return None
    for v in vals:
        if math.isclose(v, target, rel_tol=1e-9):
            return v
    return vals[0]


#: paper keys that are coordinates of the study (levels, ratios), not results
COORDINATES = {"table3.force": "table3", "table4.gamma_mode1": "table4", "table4.gamma_mode2": "table4",
               "fig14.gamma": "fig14", "fig15.force": "fig15"}
#: paper keys the replica cannot compute, and why
NOT_COMPUTED = {
    "sec3.resonance_error_mode1": "the paper's simulation vs its physical test; the replica has no physical test",
    "sec3.resonance_error_mode2": "the paper's simulation vs its physical test; the replica has no physical test",
    "sec4.pd_ineffective_below": "qualitative ('little damping effect'); see the PD ratio near 1 in Fig. 11",
    "sec4.tmpd_noticeable_from": "qualitative ('noticeable suppression'); see the TMPD ratios in Fig. 11",
}


#: the checks the report runs itself (modal analysis, seconds); the others (:data:`analysis.bounds.SIMULATED_CHECKS`)
#: simulate, so the report takes their rows from a stored ``check.json`` (``tmpd replicate`` writes it)
REPORT_CHECKS = {"check_modal": check_modal}


def ci_bounds(cfg: dict | None, problems: list[str], stored: StoredCheck | None) -> tuple[list[dict], str, list[str]]:
    """Every CI bound row (:class:`analysis.bounds.Bound`), where they come from, and the checks left out.

    The modal checks (:data:`REPORT_CHECKS`) are computed now from the bounds ``cfg`` (None when the
    bounds file does not load: ``problems`` says why); the rows of every other check come from the
    stored ``check.json`` (``tmpd check --json`` output, or the one ``tmpd replicate`` writes), else
    that check is listed as not run.
    """
    rows, skipped, problems = [], list(SIMULATED_CHECKS), list(problems)
    for name, c in REPORT_CHECKS.items():
        if cfg is not None:
            try:
                rows += [b.row() for b in c(cfg)]
            except InputError as exc:
                problems.append(f"{name} failed: {exc}")
    fresh = {r["check"] for r in rows}
    source = f"{', '.join(REPORT_CHECKS)} recomputed now" + "".join(f"; {p}" for p in problems)
    if stored is not None:
        p, doc = stored.path, stored.doc
        try:
            if doc is None:
                raise ValueError("unreadable")
            kept = [r for r in doc["bounds"] if r["check"] not in fresh]
        except (ValueError, KeyError, TypeError):
            return rows, source + f"; {p} unreadable", skipped
        when = doc.get("date") or stored.mtime
        commit = (doc.get("code_version") or {}).get("git_commit")
        rows += kept
        source += f"; the others from {p} ({when}{', commit ' + commit[:10] if commit else ''})"
        skipped = []
    return rows, source, skipped


def comparison_rows(rs: ResultSet, replica: dict[str, Value], paper: dict, units: dict,
                    failed: dict[str, str] | None = None, intervals: dict | None = None) -> list[dict]:
    """Every number of ``paper_results.toml`` (``paper``, SI; ``units``: key -> the paper's unit) beside the
    replica's, in the paper's units.

    ``failed`` is :func:`replica_values`' campaigns whose derivation failed: their rows say so.  Each
    row's ``flags`` are the red flags (:func:`analysis.results.table_flags`) of the table its number
    comes from (empty for the modal keys and for tables without any).

    ``intervals`` (:func:`analysis.ensemble.ensemble_values`: key -> Interval, or a list per element)
    adds ``lo``, ``hi`` (the interval of the mean over the packings, the paper's units), ``sd`` (one
    packing's spread), ``n`` and ``inside`` (the paper's number within [lo, hi]) to the rows it covers;
    the other rows have them None."""
    failed = failed or {}
    intervals = intervals or {}
    res = paper
    rows = []
    for key, entry in res.items():
        unit = units.get(key, entry.unit)
        factor = UNITS.get(unit, (unit, 1.0))[1]
        vals = entry.value if isinstance(entry.value, tuple) else (entry.value,)
        rep = replica.get(key)
        coords = _coordinates(key, res)
        for i, pv in enumerate(vals):
            label = key if len(vals) == 1 else f"{key}[{coords[i] if coords else i}]"
            row = {"key": key, "label": label, "index": None if len(vals) == 1 else i, "unit": unit,
                   "paper": pv / factor, "replica": None, "abs_diff": None, "rel_diff": None,
                   "status": "not computed", "note": "", "source": entry.note, "flags": _row_flags(key, rs)}
            if key in COORDINATES:
                t = rs.get(COORDINATES[key])
                row["status"] = "coordinate"
                if t is None:
                    row["note"] = rs.absent(COORDINATES[key])
                else:
                    col = "gamma" if "gamma" in key else "level"
                    have = {round(float(v), 10) for v in t.runs[col]} if col in t.runs else set()
                    row["note"] = ("in the replica's grid" if round(pv, 10) in have
                                   else "not in the replica's grid (--quick or a coarser sweep)")
                rows.append(row)
                continue
            v = None
            if rep is not None:
                v = rep.value[i] if isinstance(rep.value, (list, tuple)) else rep.value
            if v is None:
                elem = rep.why[i] if rep is not None and rep.why is not None and i < len(rep.why) else None
                row["note"] = elem or _why_missing(key, rs, rep, failed)
            else:
                rv = float(v) / factor
                row.update(replica=rv, abs_diff=rv - pv / factor,
                           rel_diff=(rv / (pv / factor) - 1.0) if pv else None, status="computed", note=rep.note)
            iv = intervals.get(key)
            if isinstance(iv, list):
                iv = iv[i] if i < len(iv) else None
            row.update(lo=None, hi=None, sd=None, n=None, inside=None)
            if iv is not None and iv.n > 1:
                row.update(lo=iv.lo / factor, hi=iv.hi / factor, sd=iv.sd / factor, n=iv.n,
                           inside=agrees(iv, pv, ROUNDING))
            rows.append(row)
    return rows


def _coordinates(key: str, res: dict) -> list | None:
    """Labels of the elements of a list-valued key (the study coordinate they belong to)."""
    if key.startswith("table3."):
        return [f"A={v:g} N" for v in res["table3.force"].value]
    if key.startswith("table4.") and key.endswith(("mode1", "mode2")):
        m = key[-1]
        return [f"gamma={v:g}" for v in res[f"table4.gamma_mode{m}"].value]
    if key.startswith("fig14."):
        return [f"gamma={v:g}" for v in res["fig14.gamma"].value]
    if key.startswith("fig15."):
        return [f"A={v:g} N" for v in res["fig15.force"].value]
    return None


#: which campaign a key's replica value comes from
_SOURCE = (("sec4.fig10", "fig10"), ("sec4.pd_peak", "fig11"), ("sec4.tmpd_peak", "fig11"),
           ("sec4.pd_diss", "table3"), ("sec4.tmpd_diss", "table3"), ("sec4.", "fig11"),
           ("table3.", "table3"), ("table4.", "table4"), ("fig14.", "fig14"), ("fig15.", "fig15"))


def source_campaign(key: str) -> str | None:
    """The campaign whose derivation step (:data:`REPLICA_PARTS`) gives ``key`` (None: the modal keys)."""
    return next((name for pre, name in _SOURCE if key.startswith(pre)), None)


def _row_flags(key: str, rs: ResultSet) -> list[str]:
    """The red flags of the table ``key``'s number comes from (Table 4: the table4 campaign, else Fig. 14)."""
    name = source_campaign(key)
    if name == "table4" and rs.get("table4") is None:
        name = "fig14"
    t = rs.get(name) if name else None
    return [f"{name}: {f.text}" for f in t.flags if f.level == "bad"] if t is not None else []


def _why_missing(key: str, rs: ResultSet, rep: Value | None, failed: dict[str, str]) -> str:
    if key in NOT_COMPUTED:
        return NOT_COMPUTED[key]
    name = source_campaign(key)
    if name is not None:
        if name in failed:
            return f"the {name} values could not be derived ({failed[name]}); the {name} page says more"
        if rs.get(name) is None:
            return rs.absent(name)
        if rep is not None:
            return rep.note if rep.value is None else "this element not in the replica's grid; " + rep.note
        return f"not in the stored {name} table (level or point not run, or too few levels)"
    return "no replica value"




# ----------------------------------------------------------------------------------------- what the pages draw
@dataclass
class ModeShapes:
    """The absorber's first two analytic mode shapes (configuration 3, no particles)."""

    x: Any  # m, positions along the beam
    shapes: Any  # (2, len(x)) mode shapes w(x), unnormalised
    frequency: list  # Hz, of each mode
    primary_tip: float  # m, x = L1 (the block)
    segment_start: float  # m, where the second beam segment starts


def mode_shapes(inputs, points: int = 600) -> ModeShapes:
    """The first two mode shapes of the absorber on ``points`` positions along the beam."""
    s = build(inputs, "absorber", "absent")
    modes = s.beam.modes(2)
    x = np.linspace(0.0, float(s.beam.node_x[-1]), points)
    return ModeShapes(x, modes.shape(x), [float(f) for f in modes.frequency], float(s.primary_tip),
                      float(s.beam.segment_start[1]))


@dataclass
class Fig10:
    """Fig. 10: curves ``config -> (Hz, m)``, their peaks (:class:`analysis.frf.Peak`) and the peak
    each uses, ``config -> (amplitude m, frequency Hz, how)`` (:func:`peak_value`)."""

    curves: dict
    peaks: dict
    used: dict
    refine_limit: float = REFINE_LIMIT


@dataclass
class Fig11:
    """Fig. 11: suppression ratios (:func:`fig11_ratios`) and the PD and TMPD peak-frequency shift with
    level (:func:`analysis.frf.frequency_shift`, :func:`analysis.frf.shift_trend`; None without rows)."""

    ratios: Any
    shift: Any = None
    trend: Any = None


@dataclass
class Histories:
    """Figs. 12-13: per-cycle histories ``(config, mode, level N) -> DataFrame`` at ``level`` (N; None
    without histories) and each one's onset of noticeable particle dissipation (s, or None)."""

    runs: dict
    level: float | None
    onsets: dict
    noticeable: float = NOTICEABLE
    nominal: float = FIG10_LEVEL  # N, the paper's level of Figs. 12-13


@dataclass
class Table3:
    """Table 3: the replica's frame at the paper's levels (N) and the runs' length (s)."""

    frame: Any
    levels: list
    duration_s: float


@dataclass
class Fig14:
    """Fig. 14 and Table 4: peak rows, the level (N) nearest the paper's, and Table 4's source."""

    peaks: Any
    level: float | None
    table4_name: str | None
    table4_level: float | None
    table4_how: str


@dataclass
class Fig15:
    """Fig. 15: peak rows and ``(level N, mode, critical ratio or None)`` per curve."""

    peaks: Any
    critical: list
    rise: float = CRITICAL_RISE


@dataclass
class Sec3:
    """The Sec. 3 table's peaks (with uncertainty), their shift with level and the claims table
    (:mod:`analysis.sec3`); empty frames where the table cannot give them."""

    peaks: Any
    shift: Any
    claims: Any


@dataclass
class Bench:
    """The speed-vs-error benchmark: source file, per-setting summary, per-point table, the setting
    :func:`analysis.accuracy.choose` picks (None when the summary lacks :data:`BENCH_COLUMNS`), the
    command that produces it and the columns the page needs."""

    source: Any
    summary: Any
    per: Any
    chosen: str | None
    command: str
    need: set = field(default_factory=lambda: set(BENCH_COLUMNS))


def bench_summary(files: BenchFiles) -> Bench:
    """The benchmark's summary: the stored ``accuracy_summary.csv``, or the first stored campaign table
    :func:`analysis.accuracy.compare` analyses."""
    f, summary, per = files.first, None, None
    if files.summary_csv is not None:
        f, summary, per = files.summary_csv, files.summary, files.per
    else:
        for path, table in files.tables:
            try:
                per, summary = compare(table)
            except Exception:  # noqa: BLE001 - an unreadable table is reported on the page
                continue
            f = path
            break
    cmd = next((c for n, c in BENCHMARKS.items() if f is not None and n in str(f)), BENCHMARKS["bench_accuracy"])
    chosen = choose(summary) if summary is not None and BENCH_COLUMNS <= set(summary.columns) else None
    return Bench(f, summary, per, chosen, cmd)


@dataclass
class Context:
    """Everything the pages draw from (built once by :func:`analysis.report.build_report`).

    The per-page values (``fig10``, ``fig11``, ...) are derived when a page first asks for them.
    ``bench_files`` is what :func:`analysis.results.load_bench` read, or the exception it raised.
    """

    rs: ResultSet
    modal: dict
    calibration: dict
    inputs: Any
    paper: dict
    defaults: dict
    replica: dict
    comparison: list
    bounds: list
    code_version: dict
    date: str
    prefer_quick: bool
    bounds_source: str = ""
    bounds_skipped: list = field(default_factory=list)
    bench_files: Any = None
    intervals: dict = field(default_factory=dict)  # key -> Interval over the packings (analysis.ensemble)
    bands: dict = field(default_factory=dict)  # figure -> range over the packings (analysis.ensemble.bands)
    studies: list = field(default_factory=list)  # stored sensitivity studies (analysis.results.load_studies)
    headline: Any = None  # (per packing, summary) of the ensemble_fig10 campaign (analysis.ensemble.headline)
    attributions: list = field(default_factory=list)  # [(StoredStudy, analysis.attribution.attribution or error)]
    campaigns: dict = field(default_factory=lambda: {**CAMPAIGNS, **OPTIONAL})
    benchmarks: dict = field(default_factory=lambda: dict(BENCHMARKS))

    def note(self, name: str) -> str:
        """What about campaign ``name``'s runs differs from full fidelity ('' if nothing or not stored)."""
        return fidelity_note(self.rs.get(name), self.defaults)

    def command(self, name: str, quick: bool = True) -> str:
        """The command that produces campaign ``name``'s table (in a shipped reference: the full campaign,
        then ``tmpd reference``)."""
        return self.rs.command(name) if quick else campaign_command(name, quick)

    @cached_property
    def mode_shapes(self) -> ModeShapes:
        return mode_shapes(self.inputs)

    @cached_property
    def fig10(self) -> Fig10:
        curves = fig10_curves(self.rs.get("fig10"))
        peaks = fig10_peaks(curves)
        return Fig10(curves, peaks, {cfg: peak_value(p) for cfg, p in peaks.items()})

    @cached_property
    def sec3(self) -> Sec3:
        t = self.rs.get("sec3").frame
        peaks = sec3_peaks(t)
        shift = sec3_shift(peaks) if not peaks.empty else peaks.iloc[:0]
        errors = {m: float(self.paper[f"sec3.resonance_error_mode{m}"].value) for m in (1, 2)
                  if f"sec3.resonance_error_mode{m}" in self.paper}
        return Sec3(peaks, shift, sec3_claims(t, peaks, shift, errors))

    @cached_property
    def sec3_sweep(self):
        """:func:`analysis.sec3.sweep_comparison` of the sweep table against the stepped Sec. 3 table
        (None without the latter)."""
        st = self.rs.get("sec3")
        if st is None:
            return None
        return sweep_comparison(self.rs.get("sec3_sweep").frame, st.frame)

    @cached_property
    def fig11(self) -> Fig11:
        t = self.rs.get("fig11")
        out = Fig11(fig11_ratios(t))
        p = peak_rows(t)
        p = p[p["config"].isin(["pd", "tmpd"])]
        if not p.empty:
            out.shift = frequency_shift(p.rename(columns={"peak_frequency": "frequency", "peak_resolution": "resolution"}),
                                        keys=("config", "mode"))
            out.trend = shift_trend(out.shift, keys=("config", "mode"))
        return out

    @cached_property
    def histories(self) -> Histories:
        hs = histories(self.rs.get("table3"))
        if not hs:
            return Histories(hs, None, {})
        lv = FIG10_LEVEL if any(math.isclose(k[2], FIG10_LEVEL) for k in hs) else sorted({k[2] for k in hs})[0]
        return Histories(hs, lv, {k: dissipation_onset(h) for k, h in hs.items()})

    @cached_property
    def table3(self) -> Table3:
        t = self.rs.get("table3")
        levels = list(self.paper["table3.force"].value)
        runs = t.runs
        return Table3(table3_frame(t, levels=levels), levels,
                      float(runs["sim_time"].max()) if "sim_time" in runs else float("nan"))

    @cached_property
    def fig14(self) -> Fig14:
        p = peak_rows(self.rs.get("fig14"))
        level = self.paper["fig14.force"].value
        t4, lv4, how4 = table4_source(self.rs, level)
        return Fig14(p, closest_level(p["level"], level), None if t4 is None else t4.name, lv4, how4)

    @cached_property
    def fig15(self) -> Fig15:
        p = peak_rows(self.rs.get("fig15"))
        found = [(lvl, mode, critical_fill(g["fill_ratio"].to_list(), g["peak_amplitude"].to_list()))
                 for (lvl, mode), g in p.groupby(["level", "mode"])]
        return Fig15(p, found)

    @cached_property
    def closure(self) -> list[dict]:
        return closure_summary(self.rs)

    @cached_property
    def bench(self) -> Bench:
        if isinstance(self.bench_files, BaseException):
            raise self.bench_files
        return bench_summary(self.bench_files)
