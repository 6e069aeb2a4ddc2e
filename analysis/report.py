r"""``tmpd report``: the PDF that sets the replica beside the paper, figure by figure, number by number.

:func:`build_report` reads stored campaign tables only (it never simulates; the natural
frequencies come from :func:`analysis.modes_report.compute`, the CI bounds from
:mod:`analysis.bounds`, both a few seconds of modal analysis) and writes a multi-page PDF
with matplotlib.  Pages, in order:

1.  title and provenance (version, commit, date, campaigns, seeds, fidelity, compute time)
2.  inputs: every input, stated / assumed / calibrated (one or more pages)
3.  modal results vs the paper, with the calibration readings and their residuals, Fig. 2
4.  Sec. 3 frequency responses (Figs. 7–9) and the control loop, or the missing-campaign page
5.  Fig. 10, Fig. 11, Figs. 12–13, Table 3 (figure and table), Fig. 14 / Table 4, Fig. 15
6.  energy-ledger closure, speed vs error, the CI bounds, every reported number vs the replica

A campaign is found in any of the result directories as ``DIR/<name>/<name>.parquet`` (or
``<name>-quick.parquet``), or ``DIR/<name>.parquet`` when ``DIR`` is the campaign's own folder.
A campaign that is not there gets a page naming it and the command that produces it.

Replica values derived here (SI; the comparison table converts to the paper's units):

* Fig. 10 peaks: :func:`analysis.frf.find_peak` over each configuration's whole grid (the
  global maximum, refined between grid points); reductions ``1 - peak / baseline peak``.
* Fig. 11: :func:`analysis.frf.suppression_ratio` of the peak-search amplitudes with
  ``baseline_mode=1`` (the baseline has one resonance in 4–12 Hz; both TMPD peaks are compared
  with it); optimum levels are the levels of the largest ratio; "times more response
  reduction" is the largest TMPD-mode-2 ratio over the PD ratio at the same level; the
  absorber-beats-PD levels are the sign changes of their ratio difference, linearly
  interpolated between levels.
* Table 3: the last cycle of each 10-s (``--quick``: 2-s) run, WE = ``work_external``, RE =
  ``energy_primary`` through :func:`analysis.energy.table3`.
* Table 4: :func:`analysis.energy.table4` of the table4 campaign's runs (the first 10 s from rest
  at each peak at 0.24 N, as Table 3; the paper does not say which level or window: 0.24 N is the
  one its Sec. 4.2 text quotes) or, without that campaign, of the Fig. 14 peak runs at the level
  nearest 0.24 N (steady-state runs of differing lengths: a ranking, not the paper's numbers).
* "Particles dissipate noticeably after / before": the cycle from which the particles'
  per-cycle dissipation stays above :data:`NOTICEABLE` of the structural damping's to the end
  of the run (the report's definition; the paper does not quantify "noticeably").
* Fig. 15 critical filling ratio: the largest ratio up to which every peak amplitude stays
  within :data:`CRITICAL_RISE` of the smallest one so far (the end of the flat part).
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import re
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from analysis.bounds import SIMULATED_CHECKS, check_modal, load_bounds

#: campaign name -> what it replicates; the order of the report
CAMPAIGNS: dict[str, str] = {
    "sec3": "Sec. 3 rig campaign (Figs. 7-9): shaker, sine controller, base excitation",
    "fig10": "Fig. 10: frequency responses of the four configurations, A = 0.11 N",
    "fig11": "Fig. 11: suppression ratio per force level, modes 1 and 2",
    "table3": "Table 3, Figs. 12-13: energies over the first 10 s at the response peaks",
    "fig14": "Fig. 14, Table 4: enclosure aspect ratio at constant volume and width",
    "table4": "Table 4: energies over the first 10 s at the TMPD's peaks per aspect ratio, 0.24 N",
    "fig15": "Fig. 15: volumetric filling ratio through the enclosure height",
}
#: "noticeable" particle dissipation: per-cycle fraction of the structural damping's dissipation
NOTICEABLE = 0.10
#: Fig. 15: a peak amplitude this much above the smallest so far ends the flat part
CRITICAL_RISE = 0.10
#: a refined Fig. 10 peak whose estimated amplitude error exceeds this is replaced by the grid maximum
REFINE_LIMIT = 0.10
#: level (N) of Table 4 and of the Fig. 14 peak frequencies (Sec. 4.2 quotes 0.24 N)
TABLE4_LEVEL = 0.24


def _project_root() -> Path:
    return Path(__file__).resolve().parent.parent


def campaign_file(name: str) -> Path:
    """``data/campaigns/<name>.toml`` of the project."""
    return _project_root() / "data" / "campaigns" / f"{name}.toml"


def campaign_command(name: str, quick: bool = True) -> str:
    """The command that produces a campaign's table."""
    return f"tmpd campaign data/campaigns/{name}.toml{' --quick' if quick else ''}"


# ----------------------------------------------------------------------------------------- loading
@dataclass
class CampaignTable:
    """One stored campaign table and what the report needs to know about it."""

    name: str
    path: Path
    quick: bool
    frame: Any  # pandas.DataFrame, every row of the table
    spec: dict | None = None  # the campaign TOML, if the project has it
    commits: list = field(default_factory=list)  # code versions that produced the points
    span_s: float = math.nan  # s, first point's start to last point's finish (the manifests)

    @property
    def runs(self):
        """One row per point: the last cycle of a history table, else the rows themselves."""
        df = self.frame
        if "cycle" in df.columns and "key" in df.columns:
            df = df.sort_values(["key", "cycle"], kind="mergesort").groupby("key", sort=False).tail(1)
            df = df.sort_values("point" if "point" in df.columns else "key", kind="mergesort")
        return df.reset_index(drop=True)

    @property
    def n_points(self) -> int:
        return int(self.frame["key"].nunique()) if "key" in self.frame.columns else len(self.frame)

    @property
    def compute_s(self) -> float:
        """Summed wall time of every stored point (s): the peak search's (``wall_time_search``) or the
        Sec. 3 run's (``run_wall_s``) whole time where there is one, else the run's ``wall_time``."""
        df = self.frame
        col = next((c for c in ("wall_time_search", "run_wall_s", "wall_time") if c in df.columns), None)
        if col is None:
            return float("nan")
        if "key" in df.columns:  # one value per point, whatever its number of rows
            return float(df.groupby("key", sort=False)[col].first().fillna(0.0).sum())
        return float(df[col].fillna(0.0).sum())

    @property
    def seed(self):
        return (self.spec or {}).get("campaign", {}).get("seed")

    def fidelity(self) -> dict:
        """``{setting: sorted distinct values}`` from the ``fidelity_*`` columns."""
        out = {}
        for c in self.frame.columns:
            if c.startswith("fidelity_"):
                vals = sorted({_plain(v) for v in self.frame[c].dropna()})
                out[c[len("fidelity_"):]] = vals
        return out

    def dem_runs(self):
        r = self.runs
        if "method" in r.columns:
            return r[r["method"] == "coupled_dem"]
        return r.iloc[0:0]


def _plain(v):
    return v.item() if hasattr(v, "item") else v


def find_table(dirs: Sequence[Path], name: str, prefer_quick: bool = False) -> tuple[Path | None, list[str]]:
    """The stored table of campaign ``name`` in ``dirs``; also where point files were seen."""
    stems = [f"{name}-quick", name] if prefer_quick else [name, f"{name}-quick"]
    seen = []
    for stem in stems:
        for d in dirs:
            for p in (d / name / f"{stem}.parquet", d / f"{stem}.parquet"):
                if p.is_file():
                    return p, seen
    for d in dirs:
        for pts in (d / name / "points", d / "points" if d.name == name else None):
            if pts is not None and pts.is_dir():
                n = len(list(pts.glob("*.parquet")))
                if n:
                    seen.append(f"{n} point files in {pts}")
    return None, seen


def _manifests(path: Path, keys) -> tuple[list, float]:
    """From the point manifests (``points/<key>.json``): the distinct code versions that produced the
    points, and the span (s) from the first point's start (its finish less its wall time) to the
    last one's finish, the campaign's elapsed time if it ran in one go (a resumed one's includes
    its pauses); nan without manifests."""
    out, starts, ends = {}, [], []
    pts = path.parent / "points"
    for k in dict.fromkeys(keys):
        try:
            doc = json.loads((pts / f"{k}.json").read_text())
        except (OSError, ValueError):
            continue
        cv = doc.get("code_version") or {}
        tag = (cv.get("git_commit") or "unknown")[:10] + ("+dirty" if cv.get("git_dirty") else "")
        out[tag] = out.get(tag, 0) + 1
        try:
            end = _dt.datetime.fromisoformat(doc["finished_utc"]).timestamp()
            starts.append(end - float(doc.get("wall_s") or 0.0))
            ends.append(end)
        except (KeyError, TypeError, ValueError):
            pass
    span = max(ends) - min(starts) if ends else math.nan
    return [{"commit": k, "points": v} for k, v in out.items()], span


def load_campaign_table(path: Path, name: str):
    import pandas as pd

    frame = pd.read_parquet(path)
    spec = None
    f = campaign_file(name)
    if f.is_file():
        try:
            spec = tomllib.loads(f.read_text())
        except tomllib.TOMLDecodeError:
            spec = None
    quick = path.stem.endswith("-quick")
    commits, span = _manifests(path, frame["key"]) if "key" in frame.columns else ([], math.nan)
    t = CampaignTable(name, path, quick, frame, spec, commits, span)
    if "band" in frame.columns or "band_low" in frame.columns:
        t.frame = frame.assign(mode=mode_column(frame))
    return t


def mode_column(df) -> list:
    """The mode a peak-search row sits on: its band's ``mode``, else from the band's centre.

    The campaign table keeps the swept ``band`` (a dict, or its text where kinds were mixed);
    a band without a mode (explicit ``low``/``high``) is mode 1 below 8 Hz, else mode 2 (the
    integrated system's first two modes lie near 5.7–7.2 Hz and 10 Hz).
    """
    out = []
    for i in range(len(df)):
        m = None
        if "band" in df.columns:
            b = df["band"].iloc[i]
            if isinstance(b, dict) and b.get("mode") is not None:
                m = int(b["mode"])
            elif isinstance(b, str):
                hit = re.search(r"mode\W+(\d+)", b)
                m = int(hit.group(1)) if hit else None
        if m is None and "band_low" in df.columns:
            mid = 0.5 * (float(df["band_low"].iloc[i]) + float(df["band_high"].iloc[i]))
            m = 1 if mid < 8.0 else 2
        out.append(m if m is not None else 1)
    return out


@dataclass
class ResultSet:
    """The campaign tables found in the result directories, and what is missing."""

    dirs: list[Path]
    tables: dict[str, CampaignTable]
    missing: dict[str, str]  # name -> why (what was seen instead)
    bench: list[Path]  # the BENCHMARKS' files or folders (results/bench_accuracy*, ...)

    def get(self, name: str) -> CampaignTable | None:
        return self.tables.get(name)


#: the speed-vs-error benchmarks the report's bench page reads, by result-folder name, with the command
#: that produces each: the general one, and the adaptive-step one the default DEM step was chosen by
#: (data/fidelity.toml); the first stored wins, in this order
BENCHMARKS = {"bench_accuracy": "tmpd bench accuracy --quick",
              "bench_adaptive": "tmpd bench accuracy --campaign data/campaigns/bench_adaptive.toml --quick"}


def load_results_dirs(dirs: Sequence[str | Path], prefer_quick: bool = False) -> ResultSet:
    """Find every replica campaign's table in ``dirs`` (the first directory that has it wins)."""
    from sim.errors import InputError

    paths = [Path(d) for d in dirs]
    bad = [str(p) for p in paths if not p.is_dir()]
    if bad:
        raise InputError(f"results directory {bad[0]!r} does not exist; valid: a folder holding "
                         f"campaign results (tmpd campaign ... --out DIR, or results/)")
    tables, missing = {}, {}
    for name in CAMPAIGNS:
        p, seen = find_table(paths, name, prefer_quick)
        if p is None:
            why = "no table " + " or ".join(f"{name}{s}.parquet" for s in ("", "-quick"))
            if seen:
                why += "; " + "; ".join(seen) + " (campaign unfinished or still running)"
            if not campaign_file(name).is_file():
                why += f"; data/campaigns/{name}.toml does not exist yet"
            missing[name] = why
        else:
            t = load_campaign_table(p, name)
            if len(t.frame) == 0 or "config" not in t.frame.columns:
                missing[name] = (f"{p} holds no result rows (every point failed: see the manifests in "
                                 f"{p.parent / 'points'}); rerun the campaign")
            else:
                tables[name] = t
    bench = list(dict.fromkeys(q for name in BENCHMARKS for d in paths for q in sorted(d.glob(f"{name}*"))))
    return ResultSet(paths, tables, missing, bench)


# ----------------------------------------------------------------------------------------- fidelity
def fidelity_defaults() -> dict:
    from sim.coupled import Fidelity

    return Fidelity.load().as_dict()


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
    from analysis.frf import find_peak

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
    from analysis.frf import suppression_ratio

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
    import numpy as np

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
    from analysis.energy import table3

    r = t.runs
    groups = {}
    for cm, lab in ((("pd", 1), "PD"), (("tmpd", 1), "TMPD (mode 1)"), (("tmpd", 2), "TMPD (mode 2)")):
        if ((r["config"] == cm[0]) & (r["mode"] == cm[1])).any():
            groups[cm] = lab
    cols = ["config", "mode", "level", "work_external", "energy_primary"]
    runs = r[cols].groupby(["config", "mode", "level"], as_index=False).mean()
    return table3(runs, groups=groups, levels=levels, remaining="energy_primary")


def table4_frame(t: CampaignTable, level: float):
    from analysis.energy import table4

    r = t.runs
    cols = ["config", "mode", "gamma", "level", "work_external", "energy_primary"]
    if any(c not in r.columns for c in cols) or r["work_external"].isna().all():
        return None  # closed-form runs carry per-cycle energies, not a run ledger
    r = r.dropna(subset=["work_external", "energy_primary"])
    runs = r[cols].groupby(["config", "mode", "gamma", "level"], as_index=False).mean()
    return table4(runs, level=level, config="tmpd", quantities=("WE (J)", "RE (J)", "RE/WE"),
                  remaining="energy_primary")


def table4_source(rs: "ResultSet"):
    """Where Table 4 comes from: (table, level N, how) of the table4 campaign (runs from rest over a
    fixed window at each peak, as Table 3) or, without it, of the Fig. 14 peak runs at the level
    nearest :data:`TABLE4_LEVEL` (run to steady state from the last run's state: WE and RE/WE then
    depend on each run's length); (None, None, "") without either."""
    for name in ("table4", "fig14"):
        t = rs.get(name)
        if t is None:
            continue
        lv = _closest_level(peak_rows(t)["level"], TABLE4_LEVEL)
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
        return t, lv, (f"Fig. 14 peak runs at {lv:g} N, run to steady state from the last run's state, not over a "
                       "fixed window (no table4 campaign stored)")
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


def replica_values(rs: ResultSet, modal: dict, defaults: dict) -> dict[str, Value]:
    """Every paper key the replica has a number for (see the module docstring for definitions)."""
    import numpy as np

    out: dict[str, Value] = {}
    cal = calibration_info()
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
    # Fig. 10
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
    # Fig. 11 (peak search): optimum levels, ratios, crossings, peak frequencies at 0.11 N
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
        pk = r[np.isclose(r["level"].astype(float), 0.11)]
        for cfg, mode, key in (("pd", 1, "sec4.pd_peak_frequency"), ("tmpd", 1, "sec4.tmpd_peak_frequency_mode1"),
                               ("tmpd", 2, "sec4.tmpd_peak_frequency_mode2")):
            row = pk[(pk["config"] == cfg) & (pk["mode"] == mode)]
            if len(row):
                res = row["peak_resolution"].iloc[0] if "peak_resolution" in row else float("nan")
                out[key] = Value(float(row["peak_frequency"].iloc[0]),
                                 f"Fig. 11 peak search at 0.11 N (resolution {res:.3g} Hz)" + (f"; {note}" if note else ""))
    if "sec4.pd_peak_frequency" not in out and t10 is not None:
        pk = fig10_peaks(fig10_curves(t10))
        if "pd" in pk:
            amp, f, how = peak_value(pk["pd"])
            out["sec4.pd_peak_frequency"] = Value(f, f"Fig. 10 grid, {how} (no Fig. 11 table)")
    # Table 3 and Figs. 12-13
    t3 = rs.get("table3")
    if t3 is not None:
        note = fidelity_note(t3, defaults)
        res = _paper()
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
            if not math.isclose(lvl, 0.11):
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
    # Table 4
    t4, lv4, how4 = table4_source(rs)
    tab = table4_frame(t4, lv4) if t4 is not None else None
    if tab is not None:
        note = fidelity_note(t4, defaults)
        res = _paper()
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
    # Fig. 14
    t14 = rs.get("fig14")
    if t14 is not None:
        note = fidelity_note(t14, defaults)
        p = peak_rows(t14)
        lv = _closest_level(p["level"], TABLE4_LEVEL)
        if lv is not None:
            res = _paper()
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
    # Fig. 15
    t15 = rs.get("fig15")
    if t15 is not None:
        note = fidelity_note(t15, defaults)
        p = peak_rows(t15)
        res = _paper()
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


def _closest_level(levels, target: float):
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


def _paper() -> dict:
    from sim.parameters import load_results

    return load_results()


def _paper_units() -> dict:
    from sim.parameters import data_dir

    raw = tomllib.loads((data_dir() / "paper_results.toml").read_text())
    out = {}

    def walk(d, pre=""):
        for k, v in d.items():
            if isinstance(v, dict) and "value" in v:
                out[pre + k] = v["unit"]
            elif isinstance(v, dict):
                walk(v, pre + k + ".")

    walk(raw)
    return out


def calibration_info() -> dict:
    """The ``[calibration]`` table of ``data/calibrated.toml`` (empty if there is none)."""
    from sim.parameters import data_dir

    p = data_dir() / "calibrated.toml"
    if not p.is_file():
        return {}
    return tomllib.loads(p.read_text()).get("calibration", {})


#: the checks the report runs itself (modal analysis, seconds); the others (:data:`analysis.bounds.SIMULATED_CHECKS`)
#: simulate, so the report takes their rows from a stored ``check.json`` (``tmpd replicate`` writes it)
REPORT_CHECKS = {"check_modal": check_modal}


def ci_bounds(dirs: Sequence[Path]) -> tuple[list[dict], str, list[str]]:
    """Every CI bound row (:class:`analysis.bounds.Bound`), where they come from, and the checks left out.

    The modal checks (:data:`REPORT_CHECKS`) are recomputed now; the rows of every other check
    come from the first ``check.json`` in ``dirs`` (``tmpd check --json`` output, or the one
    ``tmpd replicate`` writes), else that check is listed as not run.
    """
    from sim.errors import InputError

    rows, skipped, problems = [], list(SIMULATED_CHECKS), []
    try:
        cfg = load_bounds()
    except InputError as exc:  # a malformed bounds file: the page says so, the report goes on
        cfg, problems = None, [f"the bounds file does not load: {exc}"]
    for name, c in REPORT_CHECKS.items():
        if cfg is not None:
            try:
                rows += [b.row() for b in c(cfg)]
            except InputError as exc:
                problems.append(f"{name} failed: {exc}")
    fresh = {r["check"] for r in rows}
    source = f"{', '.join(REPORT_CHECKS)} recomputed now" + "".join(f"; {p}" for p in problems)
    for d in dirs:
        p = Path(d) / "check.json"
        if not p.is_file():
            continue
        try:
            doc = json.loads(p.read_text())
            stored = [r for r in doc["bounds"] if r["check"] not in fresh]
        except (OSError, ValueError, KeyError, TypeError):
            source += f"; {p} unreadable"
            break
        when = doc.get("date") or _dt.datetime.fromtimestamp(p.stat().st_mtime, _dt.timezone.utc).strftime(
            "%Y-%m-%d %H:%M UTC")
        commit = (doc.get("code_version") or {}).get("git_commit")
        rows += stored
        source += f"; the others from {p} ({when}{', commit ' + commit[:10] if commit else ''})"
        skipped = []
        break
    return rows, source, skipped


def comparison_rows(rs: ResultSet, replica: dict[str, Value]) -> list[dict]:
    """Every number of ``paper_results.toml`` beside the replica's, in the paper's units."""
    from sim.parameters import UNITS

    res = _paper()
    units = _paper_units()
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
                   "status": "not computed", "note": "", "source": entry.note}
            if key in COORDINATES:
                t = rs.get(COORDINATES[key])
                row["status"] = "coordinate"
                if t is None:
                    row["note"] = f"campaign {COORDINATES[key]} missing"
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
                row["note"] = elem or _why_missing(key, rs, rep)
            else:
                rv = float(v) / factor
                row.update(replica=rv, abs_diff=rv - pv / factor,
                           rel_diff=(rv / (pv / factor) - 1.0) if pv else None, status="computed", note=rep.note)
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


def _why_missing(key: str, rs: ResultSet, rep: Value | None) -> str:
    if key in NOT_COMPUTED:
        return NOT_COMPUTED[key]
    for pre, name in _SOURCE:
        if key.startswith(pre):
            if rs.get(name) is None:
                return f"campaign {name} missing: {campaign_command(name)}"
            if rep is not None:
                return rep.note if rep.value is None else "this element not in the replica's grid; " + rep.note
            return f"not in the stored {name} table (level or point not run, or too few levels)"
    return "no replica value"


# ----------------------------------------------------------------------------------------- the report
@dataclass
class Report:
    """What :func:`build_report` wrote: the PDF, its pages, and the numbers on them."""

    pdf: Path
    pages: list  # PageInfo
    campaigns: dict
    missing: dict
    comparison: list
    bounds: list
    code_version: dict
    wall_s: float

    @property
    def titles(self) -> list[str]:
        return [p.title for p in self.pages]

    @property
    def figure_titles(self) -> list[str]:
        return [f for p in self.pages for f in p.figures]

    def to_dict(self) -> dict:
        return {"pdf": str(self.pdf), "page_count": len(self.pages), "pages": [p.to_dict() for p in self.pages],
                "campaigns": self.campaigns, "missing": self.missing, "comparison": self.comparison,
                "bounds": self.bounds, "code_version": self.code_version, "wall_s": self.wall_s}


@dataclass
class Context:
    """Everything the pages draw from (built once by :func:`build_report`)."""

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

    def note(self, name: str) -> str:
        return fidelity_note(self.rs.get(name), self.defaults)


def build_report(results_dirs: Sequence[str | Path] | str | Path, out_pdf: str | Path, *,
                 prefer_quick: bool = False, n_modes: int = 4) -> Report:
    """Write the comparison PDF from the stored results in ``results_dirs``.

    Parameters
    ----------
    results_dirs : path or sequence of paths
        Folders holding campaign results (``DIR/<campaign>/<campaign>[-quick].parquet``); the
        first that holds a campaign's table wins.
    out_pdf : path
        The PDF to write (its folder is created).
    prefer_quick : bool
        Take a campaign's ``-quick`` table when both it and the full table are stored
        (default: the full one).
    n_modes : int
        Modes per configuration on the modal page.

    Returns
    -------
    Report
        The PDF path, every page's title, kind and axes titles, the campaigns used and
        missing, the comparison rows and the CI bounds.
    """
    from analysis.figures import pages
    from analysis.figures.layout import Book, error_page
    from analysis.modes_report import compute
    from sim.provenance import code_version
    from sim.parameters import load_inputs

    t0 = time.monotonic()
    if isinstance(results_dirs, (str, Path)):
        results_dirs = [results_dirs]
    rs = load_results_dirs(results_dirs, prefer_quick)
    modal = compute(n_modes)
    defaults = fidelity_defaults()
    replica = replica_values(rs, modal, defaults)
    comparison = comparison_rows(rs, replica)
    bounds, bounds_source, bounds_skipped = ci_bounds(rs.dirs)
    cv = code_version()
    date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    ctx = Context(rs, modal, calibration_info(), load_inputs(), _paper(), defaults, replica, comparison,
                  bounds, cv, date, prefer_quick, bounds_source, bounds_skipped)
    commit = (cv.get("git_commit") or "unknown")[:10] + ("+dirty" if cv.get("git_dirty") else "")
    footer = f"tmpd {cv.get('package') or '?'} · commit {commit} · {date}"
    meta = {"Title": "tmpd replica vs paper: On Vibration Suppression and Energy Dissipation Using TMPD",
            "Subject": "comparison report", "Keywords": "tmpd replica report"}
    with Book(out_pdf, footer, meta) as book:
        for draw in pages.PAGES:
            try:
                draw(book, ctx)
            except Exception as exc:  # noqa: BLE001 - one page's failure must not lose the others
                error_page(book, f"Page not drawn: {draw.__name__}", exc)
    campaigns = {name: {"table": str(t.path), "quick": t.quick, "points": t.n_points, "rows": int(len(t.frame)),
                        "compute_s": t.compute_s, "span_s": t.span_s, "seed": t.seed, "fidelity": t.fidelity(), "commits": t.commits}
                 for name, t in rs.tables.items()}
    missing = {name: {"why": why, "command": campaign_command(name)} for name, why in rs.missing.items()}
    return Report(Path(out_pdf), book.pages, campaigns, missing, comparison, bounds, cv, time.monotonic() - t0)
