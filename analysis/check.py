"""``tmpd check``: the project's error bounds for CI, from ``data/check_bounds.toml``.

Each check returns :class:`Bound` rows; the command prints them all and exits
1 naming every broken bound.  Later issues add their checks to :data:`CHECKS`.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from sim.errors import InputError


@dataclass(frozen=True)
class Bound:
    """One bound: ``value`` must not exceed ``limit`` (both relative errors)."""

    check: str
    name: str
    value: float
    limit: float
    detail: str

    @property
    def passed(self) -> bool:
        return self.value <= self.limit

    def row(self) -> dict:
        return {**asdict(self), "passed": self.passed}


_KNOWN = {"analytic_vs_fe": {"limit", "modes", "elements_per_segment", "reason"},
          "paper_frequency": {"limit", "keys", "reason"},
          "pd_peak_in_band": {"limit", "reason"},
          "sec3_rig_peaks": {"limit", "level", "step_hz", "half_points", "min_dwell_s", "configs", "reason"},
          "sec3_rig_control": {"limit", "reason"}}


def load_bounds(path: Path | None = None) -> dict:
    from sim.parameters import data_dir, read_toml

    path = path or data_dir() / "check_bounds.toml"
    doc = read_toml(path, "bounds file")
    for name, tab in doc.items():
        if name not in _KNOWN:
            raise InputError(f"{path.name}: unknown check {name!r}; valid: {', '.join(_KNOWN)}")
        if set(tab) != _KNOWN[name]:
            raise InputError(f"{path.name}: [{name}] has keys {sorted(tab)}; valid: {sorted(_KNOWN[name])}")
        if not 0 < tab["limit"] < 1:
            raise InputError(f"{path.name}: {name}.limit = {tab['limit']!r}; valid: a relative error in (0, 1)")
    missing = set(_KNOWN) - set(doc)
    if missing:
        raise InputError(f"{path.name}: missing checks: {', '.join(sorted(missing))}")
    return doc


def check_modal(bounds: dict) -> list[Bound]:
    """Analytic vs FE on every configuration, and the model vs the paper's frequencies."""
    from analysis.modes_report import compute
    from sim.parameters import load_inputs, load_results
    from sim.structure import build

    b = bounds["analytic_vs_fe"]
    rep = compute(b["modes"], b["elements_per_segment"])
    out = []
    for row in rep["configurations"]:
        worst = max(row["modes"], key=lambda m: abs(m["fe_rel_diff"]))
        out.append(Bound("analytic_vs_fe", f"{row['config']} (particles {row['particles']})",
                         abs(worst["fe_rel_diff"]), b["limit"],
                         f"worst of modes 1-{b['modes']}: mode {worst['mode']}, "
                         f"{worst['analytic_hz']:.5f} vs {worst['fe_hz']:.5f} Hz"))
    p = bounds["paper_frequency"]
    model = {m["paper_key"]: m for row in rep["configurations"] for m in row["modes"] if m["paper_key"]}
    for key in p["keys"]:
        if key not in model:
            raise InputError(f"check_bounds.toml: paper_frequency.keys has {key!r}; valid: {', '.join(sorted(model))}")
        m = model[key]
        out.append(Bound("paper_frequency", key, abs(m["rel_error"]), p["limit"],
                         f"model {m['analytic_hz']:.4f} Hz vs paper {m['paper_hz']:.2f} Hz"))
    inputs, res = load_inputs(), load_results()
    lo = build(inputs, "pd", "fixed").beam.modes(1).frequency[0]
    hi = build(inputs, "pd", "absent").beam.modes(1).frequency[0]
    f = res["sec4.pd_peak_frequency"].value
    dist = max(lo - f, f - hi, 0.0) / f
    out.append(Bound("pd_peak_in_band", "sec4.pd_peak_frequency", dist, bounds["pd_peak_in_band"]["limit"],
                     f"paper {f:.2f} Hz vs configuration 2 band {lo:.3f}-{hi:.3f} Hz (distance outside the band)"))
    return out


def check_sec3_rig(bounds: dict) -> list[Bound]:
    """Sec. 3 on the virtual rig (issue 6): the peak frequencies of the linear configurations from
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
    from rig.sec3 import campaign_controller, modal_peak_frequencies, peak_grid, run_sec3, sec3_peaks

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


#: every check, in the order printed
CHECKS = (check_modal, check_sec3_rig)


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON: every bound with value, limit, passed")


def run(args) -> int:
    from analysis.jsonio import dumps

    bounds = load_bounds()
    rows = [b for check in CHECKS for b in check(bounds)]
    failed = [b for b in rows if not b.passed]
    if args.json:
        print(dumps({"passed": not failed, "bounds": [b.row() for b in rows]}))
    else:
        print(f"{'check':16s} {'name':34s} {'value':>9s} {'limit':>9s}  result  detail")
        for b in rows:
            print(f"{b.check:16s} {b.name:34s} {100 * b.value:8.4f}% {100 * b.limit:8.4f}%  "
                  f"{'pass' if b.passed else 'FAIL':6s}  {b.detail}")
        print(f"{len(rows) - len(failed)} of {len(rows)} bounds hold")
    for b in failed:
        print(f"tmpd check: broken bound: {b.check} {b.name}: {100 * b.value:.4f} % > {100 * b.limit:.4f} % ({b.detail})",
              file=__import__("sys").stderr)
    return 1 if failed else 0
