"""The acceptance check of ``tmpd check``: every CI bound of ``data/check_bounds.toml``.

:data:`CHECKS` lists the checks in the order printed: the modal ones
(:func:`analysis.bounds.check_modal`), the rig's stepped sine through the linear
configurations' resonances (:func:`check_sec3_rig`, which simulates) and the coupled resonances
by seeded peak searches, against the paper and the shipped reference (:func:`check_coupled_peaks`,
which simulates).  Each returns :class:`analysis.bounds.Bound` rows.
"""
from __future__ import annotations

import io
import math
from pathlib import Path

from tmpd.analysis.bounds import Bound, band_bound, check_modal, load_bounds, load_deviations
from tmpd.analysis.derived import (COUPLED_PEAKS, coupled_peak_paper, coupled_peak_replica_values,
                                   coupled_peak_search_values, replica_values)
from tmpd.analysis.ensemble import ensemble_values, headline
from tmpd.analysis.modes_report import compute
from tmpd.analysis.results import (calibration_info, campaign_file, fidelity_defaults, find_table,
                                   load_campaign_table, load_results_dirs, paper_results, reference_dir, table_flags)
from tmpd.rig.campaign.runner import CampaignRun, run_campaigns
from tmpd.analysis.uncertainty import Interval
from tmpd.rig.sec3 import campaign_controller, modal_peak_frequencies, peak_grid, run_sec3, sec3_peaks
from tmpd.sim.coupled import cache_dir
from tmpd.sim.errors import InputError
from tmpd.sim.provenance import model_digest

#: the campaigns of the coupled-peak check (data/campaigns/check_peaks*.toml); the reference holds their tables
CHECK_CAMPAIGNS = ("check_peaks", "check_peaks_fig14")

__all__ = ["CHECKS", "Bound", "check_bands", "check_coupled_peaks", "check_modal", "check_sec3_rig", "load_bounds",
           "run_checks"]


def check_sec3_rig(bounds: dict) -> list[Bound]:
    """Sec. 3 on the virtual rig: the peak frequencies of the linear configurations from
    the rig's stepped sine against the modal analysis, and the loop's control error there.

    For each configuration of ``sec3_rig_peaks.configs`` (the ones without particles: no DEM),
    a stepped sine through the shaker at ``level`` on a grid of multiples of ``step_hz``, the
    ``half_points`` grid points either side of each natural frequency in 4–12 Hz, with
    ``min_dwell_s`` at each point.  Each peak of the RMS absolute tip acceleration is refined by
    the SDOF fit (:func:`analysis.frf.find_peak`) and compared with the mode's natural frequency
    (value: relative difference).  ``sec3_rig_control``: the largest |control error| over the
    same points.  The controller settings are the Sec. 3 campaign's (``data/campaigns/sec3.toml``,
    its rig case of the configuration).
    """
    b = bounds["sec3_rig_peaks"]
    step, n = float(b["step_hz"]), int(b["half_points"])
    out, errors = [], []
    for config in b["configs"]:
        modes = modal_peak_frequencies(config)
        grid = peak_grid(config, step, n)
        table = run_sec3(config, float(b["level"]), grid, "rig", min_dwell_s=float(b["min_dwell_s"]), seed=0,
                         controller=campaign_controller(config))
        if table["failure"].iloc[0]:
            raise InputError(f"check_bounds.toml: sec3_rig_peaks: the rig run of {config} stopped: "
                             f"{table['failure'].iloc[0]}")
        errors.append((config, table))
        peaks = sec3_peaks(table, keys=("config",))
        for _, p in peaks.iterrows():
            f_modal = modes[int(p["mode"])][1]
            out.append(Bound("sec3_rig_peaks", f"{config} mode {int(p['mode'])}",
                             abs(p["frequency"] / f_modal - 1.0), b["limit"],
                             f"rig {p['frequency']:.4f} Hz (grid {p['grid_frequency']:.2f} Hz, step {step:g} Hz, "
                             f"sub-grid resolution {p['resolution']:.4f} Hz) vs modal {f_modal:.4f} Hz"))
    worst = max(((c, t.loc[t["control_error"].abs().idxmax()]) for c, t in errors),
                key=lambda ct: abs(ct[1]["control_error"]))
    n_pts = sum(len(t) for _, t in errors)
    out.append(Bound("sec3_rig_control", "loop through the resonances", abs(float(worst[1]["control_error"])),
                     bounds["sec3_rig_control"]["limit"],
                     f"largest |control error| of {n_pts} points at G = {float(b['level']):g} m/s^2: "
                     f"{worst[0]} at {worst[1]['frequency']:.2f} Hz"))
    return out


def stored_intervals(results) -> dict:
    """Paper key -> Interval over the packings, from the stored tables in the folders ``results``: the
    ensemble_fig10 campaign's headline numbers (:func:`analysis.ensemble.headline`) and every replicated
    report campaign's numbers (:func:`analysis.ensemble.ensemble_values`)."""
    rs = load_results_dirs(results)
    paper = paper_results()
    out = ensemble_values(rs, compute(), fidelity_defaults(), paper, calibration_info())
    t = rs.get("ensemble_fig10")
    if t is not None:
        _, summ = headline(t, paper)
        for _, r in summ.iterrows():
            if r.get("n", 0) and r["paper_key"]:
                out[r["paper_key"]] = Interval(r["mean"], r["lo"], r["hi"], r["sd"], int(r["n"]), 0.95, r["method"])
    return out


def check_bands(bounds: dict, results) -> list[Bound]:
    """``ensemble_bands``: each key's paper number against the replica's interval over the packings
    stored in ``results`` (folders), widened by the limit, or a listed deviation
    (:func:`analysis.bounds.band_bound`). A key without a stored interval raises (naming the key and
    the campaign to run)."""
    b = bounds["ensemble_bands"]
    ivs = stored_intervals(results)
    paper, dev = paper_results(), load_deviations()
    out = []
    for key in b["keys"]:
        iv = ivs.get(key)
        if isinstance(iv, list) or iv is None or iv.n < 2:
            raise InputError(f"ensemble_bands: {key} has no interval over packings in {', '.join(map(str, results))}; "
                             "valid: a folder holding ensemble_fig10 (tmpd campaign data/campaigns/ensemble_fig10.toml) "
                             "or a replicated campaign (tmpd replicate --replicates N)")
        out.append(band_bound(key, iv, paper[key].value, b["limit"], dev))
    return out


def _peak_bound(check: str, name: str, value: float, against: float, b: dict, detail: str,
                deviations: dict) -> Bound:
    """One coupled peak against the paper: ``limit`` at a first resonance, ``limit_mode2`` at a second;
    excused when its paper key is listed in ``data/deviations.toml``."""
    mode2 = COUPLED_PEAKS[name][2] == 2
    limit = b["limit_mode2"] if mode2 and "limit_mode2" in b else b["limit"]
    dist = abs(value / against - 1.0)
    dev = deviations.get(COUPLED_PEAKS[name][4])
    return Bound(check, name, dist, limit, detail + (f"; listed deviation: {dev['attribution']}" if dev and dist > limit
                                                     else ""), dev["attribution"] if dev else "")


def _stale_note(rs, names=("fig11", "fig14")) -> str:
    stale = [n for n in names if (t := rs.get(n)) is not None and any(f.kind == "stale" for f in t.flags)]
    return f"; REFERENCE STALE: {', '.join(stale)} computed by another model" if stale else ""


def check_coupled_peaks(bounds: dict, *, campaigns=None, reference: Path | None = None,
                        out: Path | None = None, workers: int | None = None) -> list[Bound]:
    """The coupled resonances (:data:`analysis.derived.COUPLED_PEAKS`), three bounds:

    ``coupled_peaks``
        Seeded peak searches at full fidelity (``campaigns``, default :data:`CHECK_CAMPAIGNS`'
        files in ``data/campaigns/``, run on one executor into ``out/<name>/``, ``out`` default the
        cache folder, so a second check with the same model reuses the stored points and a changed
        model recomputes them) against the paper's frequencies: ``limit`` at a first resonance,
        ``limit_mode2`` at the TMPD's second.
    ``reference_peaks``
        The same peaks in the shipped reference (``reference``, default ``data/reference/``: Fig. 11's
        searches at 0.11 N, Fig. 14's at 0.24 N) against the paper, within the same limits.
    ``peak_regression``
        The searches against the reference's own tables of the same campaigns (run by the full
        replica, same inputs and seeds).

    Without a shipped reference the last two are one row saying so (not a failure: nothing to hold
    against). A stale reference (another model's) is named in every row that reads it.
    """
    files = [Path(c) for c in campaigns] if campaigns is not None else [campaign_file(n) for n in CHECK_CAMPAIGNS]
    out = Path(out) if out is not None else cache_dir()
    reference = Path(reference) if reference is not None else reference_dir()
    runs = [CampaignRun(f, out=out / f.stem) for f in files]
    summaries = run_campaigns(runs, workers=workers, stream=io.StringIO())
    for s in summaries:
        if not s.ok:
            raise InputError(f"{s.campaign}: {s.failed} search(es) failed: {s.failures[0]['error']}")
    found = {}
    for s in summaries:
        found.update(coupled_peak_search_values(load_campaign_table(Path(s.table), s.campaign)))
    results = paper_results()
    paper = coupled_peak_paper(results)
    b = bounds["coupled_peaks"]
    dev = load_deviations()
    rows = [_peak_bound("coupled_peaks", n, f, paper[n], b, f"search {f:.4f} Hz (resolution {res:.3g} Hz) vs paper "
                        f"{paper[n]:.2f} Hz", dev) for n, (f, res) in found.items()]
    if not reference.is_dir():
        return rows + [Bound("reference_peaks", "shipped reference", 0.0, bounds["reference_peaks"]["limit"],
                             f"none at {reference}: the reference bounds are not checked (tmpd reference RESULTS "
                             "writes one)")]
    rs = load_results_dirs([reference])
    replica, _ = replica_values(rs, compute(), fidelity_defaults(), results, calibration_info())
    ref_vals = coupled_peak_replica_values(replica)
    note = _stale_note(rs)
    b = bounds["reference_peaks"]
    for n in COUPLED_PEAKS:
        if n in ref_vals:
            rows.append(_peak_bound("reference_peaks", n, ref_vals[n], paper[n], b,
                                    f"reference {ref_vals[n]:.4f} Hz vs paper {paper[n]:.2f} Hz" + note, dev))
        else:
            rows.append(Bound("reference_peaks", n, math.inf, b["limit"], f"no value in the reference at {reference}: "
                              "it needs a full replica's fig11 and fig14 tables (tmpd reference RESULTS)"))
    b = bounds["peak_regression"]
    model = model_digest()
    ref_found, stale = {}, []
    for s in summaries:
        p_ref, _ = find_table([reference], s.campaign)
        if p_ref is None:
            rows.append(Bound("peak_regression", s.campaign, math.inf, b["limit"],
                              f"the reference at {reference} has no {s.campaign} table: a full replica's "
                              "(tmpd replicate runs it; tmpd reference RESULTS)"))
            continue
        t_ref = load_campaign_table(p_ref, s.campaign)
        ref_found.update(coupled_peak_search_values(t_ref))
        stale += [f"{s.campaign}: {f.text}" for f in table_flags(t_ref, model) if f.kind == "stale"]
    for n, (f, _) in found.items():
        if n in ref_found:
            rows.append(Bound("peak_regression", n, abs(f / ref_found[n][0] - 1.0), b["limit"],
                              f"search {f:.4f} Hz vs reference {ref_found[n][0]:.4f} Hz"
                              + ("; REFERENCE STALE (" + stale[0] + ")" if stale else "")))
    return rows


#: every check, in the order printed
CHECKS = (check_modal, check_sec3_rig, check_coupled_peaks)


def run_checks(bounds: dict | None = None, peaks_out: Path | None = None,
               workers: int | None = None) -> tuple[list[Bound], list[dict]]:
    """Every check of :data:`CHECKS`: ``(rows, errors)``; a check that cannot run (bad bounds file,
    a rig stop) is one ``{"check", "error"}`` entry of ``errors`` and the others still run.
    ``peaks_out`` and ``workers`` go to :func:`check_coupled_peaks`."""
    rows, errors = [], []
    try:
        cfg = load_bounds() if bounds is None else bounds
    except InputError as exc:
        return rows, [{"check": "load_bounds", "error": str(exc)}]
    for check in CHECKS:
        try:
            rows += (check(cfg, out=peaks_out, workers=workers) if check is check_coupled_peaks else check(cfg))
        except InputError as exc:
            errors.append({"check": check.__name__, "error": str(exc)})
    return rows, errors
