"""Sec. 3's analysis: where the peaks are sought, the peaks with their uncertainty, their shift with
the level, and the paper's Sec. 3.2 claims checked one by one.

Pure functions of a Sec. 3 table (the columns of :data:`tmpd.rig.sec3.COLUMNS`) and of the modal
model (:mod:`sim.structure`): the rig plans its peak searches with :func:`mode_bands` and the
report derives its Sec. 3 pages from :func:`sec3_peaks`, :func:`sec3_shift` and :func:`sec3_claims`.
"""
from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from tmpd.analysis.frf import frequency_shift, peak_scatter_width, peak_table
from tmpd.sim.configs import GLUED, Config
from tmpd.sim.parameters import load_inputs
from tmpd.sim.structure import build

__all__ = ["sec3_inputs", "modal_peak_frequencies", "mode_bands", "sec3_peaks", "sec3_shift", "sec3_claims", "dwell_comparison", "sweep_comparison"]


def sec3_inputs(overrides: Mapping | None):
    inputs = load_inputs()
    if overrides:
        inputs = inputs.replace(note="sec3 point", **{k.replace(".", "__"): v for k, v in dict(overrides).items()})
    return inputs


def modal_peak_frequencies(config: str, inputs: Mapping | None = None, n_modes: int = 2) -> dict:
    """Natural frequencies (Hz) of the modes in 4–12 Hz: ``{mode: (f_fixed, f_free)}``.

    ``f_fixed`` with the particles glued to the floor, ``f_free`` with no particle in contact
    (the same number for configurations without particles).
    """
    inp = sec3_inputs(inputs)
    free = build(inp, config, "detached").beam.modes(n_modes).frequency
    fixed = build(inp, config, GLUED).beam.modes(n_modes).frequency if Config.parse(config).has_particles else free
    return {k + 1: (float(fixed[k]), float(free[k])) for k in range(n_modes) if 4.0 <= free[k] <= 12.0}


def mode_bands(config: str, f: np.ndarray, margin: float, inputs: Mapping | None = None) -> dict:
    """``{mode: (low, high)}``: each mode's particles-fixed-to-free band (Hz) widened by ``margin`` on
    both sides, for the modes whose band meets the range of ``f`` (Hz); clipped to that range."""
    lo_f, hi_f = float(np.min(f)), float(np.max(f))
    out = {}
    for mode, (lo, hi) in modal_peak_frequencies(config, inputs).items():
        a, b = max(min(lo, hi) * (1 - margin), lo_f), min(max(lo, hi) * (1 + margin), hi_f)
        if a < b:
            out[mode] = (a, b)
    return out


def sec3_peaks(table, *, value: str = "rms_accel_abs", margin: float = 0.03,
               keys: Sequence[str] = ("config", "level", "base"), inputs: Mapping | None = None,
               rtol: float = 0.005):
    """Resonance peaks of every curve of a Sec. 3 table, with their uncertainty.

    A curve measured by an adaptive plan carries its peak searches (rows of stage ``peak<mode>``):
    the peak is the search's (``method = "search"``), its ``resolution`` the final bracket's half
    width. A curve on a fixed grid is refined between grid points (:func:`analysis.frf.peak_table`,
    ``method = "sdof"``) inside each mode's particles-fixed-to-free band widened by ``margin`` (a
    mode whose band holds no grid point is not sought). ``scatter`` (Hz) is the half width of the
    frequencies whose response lies within ``rtol`` (the steady dwell's tolerance) of the peak's
    (:func:`analysis.frf.peak_scatter_width` on the curve's points in the band), and
    ``uncertainty`` = sqrt(resolution^2 + scatter^2). Rows not measured are left out. Returns
    ``keys``, ``mode``, ``frequency``, ``amplitude``, ``method``, ``resolution``, ``scatter``,
    ``uncertainty``, ``at_edge``, ``n_runs``, ``f_fixed``, ``f_free`` (Hz) and the other columns
    of :func:`analysis.frf.peak_table` where it was used.
    """

    t = table[table["measured"].astype(bool)] if "measured" in table.columns else table
    has_stage = "stage" in t.columns
    cols = list(keys) + ["frequency", value] + (["stage", "peak_frequency", "peak_resolution", "peak_at_edge"]
                                                 if has_stage else [])
    t = t[cols].rename(columns={value: "_value"})
    t = t[np.isfinite(t["_value"].to_numpy(float))]
    refs = {c: modal_peak_frequencies(c, inputs) for c in t["config"].unique()}
    rows, grids = [], []
    for ident, curve in t.groupby(list(keys), sort=True):
        ident = dict(zip(keys, ident if isinstance(ident, tuple) else (ident,)))
        ref = refs[ident["config"]]
        searched = curve[curve["stage"].astype(str).str.startswith("peak")] if has_stage else curve.iloc[:0]
        if searched.empty:
            grids.append(curve)
            continue
        for stage, s_rows in searched.groupby("stage", sort=True):
            mode = int(str(stage)[4:])
            lo, hi = ref[mode]
            band = (min(lo, hi) * (1 - margin), max(lo, hi) * (1 + margin))
            near = curve[(curve["frequency"] >= band[0]) & (curve["frequency"] <= band[1])]
            res = float(s_rows["peak_resolution"].iloc[0])
            scat = peak_scatter_width(near["frequency"], near["_value"], rtol)
            rows.append(dict(ident, mode=mode, frequency=float(s_rows["peak_frequency"].iloc[0]),
                             amplitude=float(s_rows["_value"].max()), method="search", resolution=res,
                             scatter=scat, uncertainty=math.hypot(res, scat),
                             at_edge=bool(s_rows["peak_at_edge"].iloc[0]), n_runs=int(len(s_rows)),
                             band_low=band[0], band_high=band[1]))
    parts = [pd.DataFrame(rows)] if rows else []
    for curve in grids:
        curve = curve.groupby(list(keys) + ["frequency"], as_index=False)["_value"].mean()
        f = curve["frequency"].to_numpy(float)
        bands = {m: (min(lo, hi) * (1 - margin), max(lo, hi) * (1 + margin))
                 for m, (lo, hi) in refs[curve["config"].iloc[0]].items()}
        bands = {m: b for m, b in bands.items() if np.any((f >= b[0]) & (f <= b[1]))}   # modes the grid covers
        if bands:
            pk = peak_table(curve, bands, keys=keys, value="_value")
            pk["scatter"] = [peak_scatter_width(curve["frequency"][(curve["frequency"] >= b0) &
                                                                   (curve["frequency"] <= b1)],
                                                curve["_value"][(curve["frequency"] >= b0) & (curve["frequency"] <= b1)],
                                                rtol, n_points=3) if np.sum((f >= b0) & (f <= b1)) >= 3 else math.inf
                             for b0, b1 in zip(pk["band_low"], pk["band_high"])]
            pk["uncertainty"] = np.hypot(pk["resolution"].to_numpy(float), pk["scatter"].to_numpy(float))
            pk["n_runs"] = pk["n_grid"]
            parts.append(pk)
    out_cols = list(keys) + ["mode", "frequency", "amplitude", "method", "resolution", "scatter", "uncertainty",
                             "at_edge", "n_runs"]
    out = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=out_cols)
    out = out.sort_values(list(keys) + ["mode"], kind="mergesort").reset_index(drop=True)
    out["f_fixed"] = [refs[c][m][0] for c, m in zip(out["config"], out["mode"])]
    out["f_free"] = [refs[c][m][1] for c, m in zip(out["config"], out["mode"])]
    return out


def sec3_shift(peaks):
    """Peak frequency against level per (config, base, mode) (:func:`analysis.frf.frequency_shift`,
    the shift from the lowest level's peak) with ``position`` = (f − f_fixed)/(f_free − f_fixed) for
    the configurations with particles (0: bed locked to the floor, 1: no particle in contact), NaN
    for the others. With the peaks' ``uncertainty`` (Hz): ``shift_uncertainty`` (the two peaks'
    uncertainties in quadrature; 0 at the lowest level), ``toward_free`` (the shift has the sign of
    f_free − f_fixed, Sec. 3.2's observation; None for the configurations without particles and at
    the lowest level) and ``significant`` (|shift| > shift_uncertainty)."""

    parts = []
    for (cfg, base), p in peaks.groupby(["config", "base"], sort=True):
        lim = {int(m): (float(a), float(b)) for m, a, b in zip(p["mode"], p["f_fixed"], p["f_free"]) if a != b}
        s = frequency_shift(p, keys=("config", "base", "mode"), limits=lim if lim else None)
        if "position" not in s.columns:
            s["position"] = math.nan
        if "uncertainty" in p.columns:
            u = {(int(m), round(float(lv), 9)): float(x) for m, lv, x in zip(p["mode"], p["level"], p["uncertainty"])}
            s["uncertainty"] = [u[(int(m), round(float(lv), 9))] for m, lv in zip(s["mode"], s["level"])]
            lowest = s.groupby("mode")["level"].transform("min")
            u0 = s.groupby("mode")["uncertainty"].transform("first")
            first = np.isclose(s["level"], lowest)
            s["shift_uncertainty"] = np.where(first, 0.0, np.hypot(s["uncertainty"], u0))
            s["significant"] = ~first & (np.abs(s["shift"]) > s["shift_uncertainty"])
            toward = []
            for m, sh, f0 in zip(s["mode"], s["shift"], first):
                a_b = lim.get(int(m))
                toward.append(None if (a_b is None or f0) else bool(np.sign(sh) == np.sign(a_b[1] - a_b[0])
                                                                    and sh != 0))
            s["toward_free"] = toward
        parts.append(s)
    return pd.concat(parts, ignore_index=True)


def _fmt_shift(r) -> str:
    return f"{r['level']:g}: {1e3 * r['shift']:+.1f} +/- {1e3 * r['shift_uncertainty']:.1f} mHz"


def sec3_claims(table, peaks, shift, resonance_errors: Mapping[int, float] | None = None) -> pd.DataFrame:
    """The paper's Sec. 3.2 observations checked one by one on a Sec. 3 table, per base.

    ``table`` the campaign table, ``peaks`` = :func:`sec3_peaks` (with uncertainty), ``shift`` =
    :func:`sec3_shift` of them, ``resonance_errors`` the paper's ``{mode: %}`` (its simulation
    against its test for "the undamped baseline", read as configuration 3: data/paper_results.toml), as
    fractions (0.0126 for 1.26 %).
    Returns rows ``claim``, ``base``, ``holds`` (True, False, or None where the table cannot tell),
    ``detail`` (the numbers behind the verdict).
    """
    t = table[table["measured"].astype(bool)] if "measured" in table.columns else table
    peak_rms = t.groupby(["config", "level", "base"])["rms_accel_abs"].max()
    rows = []
    bases = [b for b in ("rig", "ideal") if b in set(t["base"])]
    for base in bases:
        for cfg, mode, name in (("pd", 1, "PD"), ("tmpd", 1, "TMPD mode 1"), ("tmpd", 2, "TMPD mode 2")):
            s = shift[(shift["config"] == cfg) & (shift["base"] == base) & (shift["mode"] == mode)] \
                if "toward_free" in shift.columns else shift.iloc[:0]
            moved = s[~np.isclose(s["level"], s["level"].min())] if len(s) else s
            claim = f"{name}: peak shifts toward the particles-free frequency as G rises"
            if len(s) < 2:
                rows.append(dict(claim=claim, base=base, holds=None, detail="fewer than two levels with a peak"))
                continue
            toward = [bool(v) for v in moved["toward_free"]]
            sig = [bool(v) for v in moved["significant"]]
            mono = bool(np.all(np.diff(s.sort_values("level")["frequency"].to_numpy()) *
                               np.sign(float(s["f_free"].iloc[0] - s["f_fixed"].iloc[0])) > 0)) \
                if "f_free" in s.columns else None
            verdict = all(toward) and all(sig)
            detail = (f"from G = {s['level'].min():g}: " + "; ".join(_fmt_shift(r) for _, r in moved.iterrows())
                      + f"; toward free: {sum(toward)}/{len(toward)}, larger than the uncertainty: {sum(sig)}/{len(sig)}"
                      + ("" if mono is None else f", monotonic: {'yes' if mono else 'no'}"))
            rows.append(dict(claim=claim, base=base, holds=verdict, detail=detail))
        levels = sorted(t.loc[t["base"] == base, "level"].unique())
        if levels:
            lo = levels[0]
            a, p = peak_rms.get(("absorber", lo, base)), peak_rms.get(("pd", lo, base))
            claim = f"G = {lo:g} m/s^2: the undamped absorber suppresses better than the PD"
            if a is None or p is None:
                rows.append(dict(claim=claim, base=base, holds=None, detail="absorber or PD missing at that level"))
            else:
                rows.append(dict(claim=claim, base=base, holds=bool(a < p),
                                 detail=f"largest RMS tip acceleration over the band: absorber {a:.3g}, PD {p:.3g} m/s^2"))
        per, best = [], []
        for lv in levels:
            vals = {c: peak_rms.get((c, lv, base)) for c in ("baseline", "pd", "absorber", "tmpd")}
            if any(v is None for v in vals.values()):
                continue
            best.append(min(vals, key=vals.get) == "tmpd")
            per.append(f"G = {lv:g}: " + ", ".join(f"{c} {v:.3g}" for c, v in vals.items()))
        ok = all(best) if best else None
        rows.append(dict(claim="The TMPD suppresses most (lowest peak RMS at every level)",
                         base=base, holds=ok if per else None, detail="; ".join(per) or "configurations missing"))
        if resonance_errors:
            pk = peaks[(peaks["config"] == "absorber") & (peaks["base"] == base)]
            ref = modal_peak_frequencies("absorber")
            for mode, paper in sorted(resonance_errors.items()):
                q = pk[pk["mode"] == mode]
                claim = f"Configuration 3, resonance {mode}: rig vs modal analysis"
                if q.empty:
                    rows.append(dict(claim=claim, base=base, holds=None, detail="no peak"))
                    continue
                f_n = ref[mode][1]
                err = 100 * (q["frequency"].to_numpy(float) / f_n - 1)
                rows.append(dict(claim=claim, base=base, holds=bool(np.all(np.abs(err) <= 100 * abs(paper))),
                                 detail=(f"{', '.join(f'{e:+.2f}' for e in err)} % at G = "
                                         f"{', '.join(f'{v:g}' for v in q['level'])} (f_n = {f_n:.3f} Hz); within the "
                                         f"paper's simulation-vs-test error {100 * paper:g} %?")))
    return pd.DataFrame(rows, columns=["claim", "base", "holds", "detail"])


def dwell_comparison(table) -> pd.DataFrame:
    """The Sec. 3 plan's dwell against the 20-s-dwell-from-rest reference (``bench_sec3_dwell``).

    ``table`` holds rows with ``point_name`` "reference" (one run per frequency from rest, a fixed
    20 s dwell) and "plan" (the plan's steady-state dwell, each point running on from the previous
    one's state; or the glued model where the plan would use it). Returns one row per reference
    point: ``config``, ``level``, ``frequency``, ``particles`` (the plan's), ``reference_rms``,
    ``plan_rms`` (m/s^2), ``error`` (plan / reference - 1), ``plan_dwell_s`` (the plan point's
    dwell, s), ``dwell_stop``.
    """
    t = table[table["measured"].astype(bool)]
    ref = t[t["point_name"] == "reference"]
    plan = t[t["point_name"] == "plan"]
    rows = []
    for r in ref.itertuples():
        m = plan[(plan["config"] == r.config) & np.isclose(plan["level"], r.level) &
                 np.isclose(plan["frequency"], r.frequency)]
        if m.empty:
            continue
        q = m.iloc[-1]
        rows.append(dict(config=r.config, level=float(r.level), frequency=float(r.frequency),
                         particles=str(q["particles"]), reference_rms=float(r.rms_accel_abs),
                         plan_rms=float(q["rms_accel_abs"]), error=float(q["rms_accel_abs"] / r.rms_accel_abs - 1),
                         plan_dwell_s=float(q["t_end"] - q["t_start"]), dwell_stop=str(q["dwell_stop"])))
    return pd.DataFrame(rows, columns=["config", "level", "frequency", "particles", "reference_rms", "plan_rms",
                                       "error", "plan_dwell_s", "dwell_stop"])


def sweep_comparison(sweep, stepped, margin: float = 0.08) -> pd.DataFrame:
    """Swept-sine peaks against the stepped sine's at the same configuration, level and base.

    ``sweep`` holds the rows of the swept runs (``sine = "swept"``, one per loop update, with
    ``sweep_rate`` in oct/min), ``stepped`` a stepped table (the Sec. 3 campaign). In each mode's band
    widened by ``margin`` (a sweep drags a lightly damped peak beyond the band), the sweep's peak is
    its largest logged RMS and the frequency it was logged at (the window's centre); the stepped peak
    is :func:`sec3_peaks`'. Returns ``config``, ``level``, ``base``, ``mode``, ``sweep_rate``,
    ``f_sweep``, ``f_stepped`` (Hz), ``frequency_error`` (f_sweep / f_stepped - 1), ``rms_sweep``,
    ``rms_stepped`` (m/s^2), ``rms_ratio``, ``complete`` (the sweep passed the whole band; a sweep that
    a limit or the abort band stopped before it has NaN values and the stop in ``stopped``).
    """
    sw = sweep[sweep["measured"].astype(bool)] if "measured" in sweep.columns else sweep
    st_peaks = sec3_peaks(stepped)
    rows = []
    for (cfg, lv, base, rate), g in sw.groupby(["config", "level", "base", "sweep_rate"], sort=True):
        for mode, (lo, hi) in modal_peak_frequencies(cfg).items():
            a, b = min(lo, hi) * (1 - margin), max(lo, hi) * (1 + margin)
            band = g[(g["frequency"] >= a) & (g["frequency"] <= b)]
            if band.empty:
                continue
            stop = str(g["failure"].iloc[0]) if "failure" in g.columns else ""
            if stop and float(g["frequency"].max()) < b:   # a limit or the abort band ended it inside the band
                rows.append(dict(config=cfg, level=float(lv), base=base, mode=int(mode), sweep_rate=float(rate),
                                 f_sweep=math.nan, f_stepped=math.nan, frequency_error=math.nan, rms_sweep=math.nan,
                                 rms_stepped=math.nan, rms_ratio=math.nan, complete=False,
                                 stopped=f"stopped at {float(g['frequency'].max()):.2f} Hz" + (f": {stop}" if stop else "")))
                continue
            j = band["rms_accel_abs"].idxmax()
            ref = st_peaks[(st_peaks["config"] == cfg) & np.isclose(st_peaks["level"], lv) &
                           (st_peaks["base"] == base) & (st_peaks["mode"] == mode)]
            f_st = float(ref["frequency"].iloc[0]) if len(ref) else math.nan
            a_st = float(ref["amplitude"].iloc[0]) if len(ref) else math.nan
            f_sw, a_sw = float(band.loc[j, "frequency"]), float(band.loc[j, "rms_accel_abs"])
            rows.append(dict(config=cfg, level=float(lv), base=base, mode=int(mode), sweep_rate=float(rate),
                             f_sweep=f_sw, f_stepped=f_st, frequency_error=f_sw / f_st - 1, rms_sweep=a_sw,
                             rms_stepped=a_st, rms_ratio=a_sw / a_st, complete=True, stopped=""))
    return pd.DataFrame(rows, columns=["config", "level", "base", "mode", "sweep_rate", "f_sweep", "f_stepped",
                                       "frequency_error", "rms_sweep", "rms_stepped", "rms_ratio", "complete",
                                       "stopped"])
