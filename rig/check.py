"""The acceptance check of ``tmpd check``: every CI bound of ``data/check_bounds.toml``.

:data:`CHECKS` lists the checks in the order printed: the modal ones
(:func:`analysis.bounds.check_modal`) and the rig's stepped sine through the linear
configurations' resonances (:func:`check_sec3_rig`, which simulates).  Each returns
:class:`analysis.bounds.Bound` rows.
"""
from __future__ import annotations

from tmpd.analysis.bounds import Bound, band_bound, check_modal, load_bounds, load_deviations
from tmpd.analysis.ensemble import ensemble_values, headline
from tmpd.analysis.modes_report import compute
from tmpd.analysis.results import calibration_info, fidelity_defaults, load_results_dirs, paper_results
from tmpd.analysis.uncertainty import Interval
from tmpd.rig.sec3 import campaign_controller, modal_peak_frequencies, peak_grid, run_sec3, sec3_peaks
from tmpd.sim.errors import InputError

__all__ = ["CHECKS", "Bound", "check_bands", "check_modal", "check_sec3_rig", "load_bounds", "run_checks"]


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


#: every check, in the order printed
CHECKS = (check_modal, check_sec3_rig)


def run_checks(bounds: dict | None = None) -> tuple[list[Bound], list[dict]]:
    """Every check of :data:`CHECKS`: ``(rows, errors)``; a check that cannot run (bad bounds file,
    a rig stop) is one ``{"check", "error"}`` entry of ``errors`` and the others still run."""
    rows, errors = [], []
    try:
        cfg = load_bounds() if bounds is None else bounds
    except InputError as exc:
        return rows, [{"check": "load_bounds", "error": str(exc)}]
    for check in CHECKS:
        try:
            rows += check(cfg)
        except InputError as exc:
            errors.append({"check": check.__name__, "error": str(exc)})
    return rows, errors
