"""The project's error bounds (``data/check_bounds.toml``) and the checks computed from the model alone.

:func:`load_bounds` reads and validates the bounds file; :class:`Bound` is one checked bound;
:func:`check_modal` computes the modal bounds (analytic against FE, the model against the paper's
frequencies, the PD peak inside its band): a few seconds of modal analysis, no time simulation.
The checks that simulate (the rig's stepped sine) live in :mod:`rig.check`, which holds the full
list that ``tmpd check`` runs.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from tmpd.analysis.modes_report import compute
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import data_dir, load_inputs, load_results, read_toml
from tmpd.sim.structure import build

#: the checks of ``data/check_bounds.toml`` that simulate (:mod:`rig.check`): the report reads their
#: rows from a stored ``check.json`` instead of running them
SIMULATED_CHECKS = ("check_sec3_rig",)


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
    lo = build(inputs, "pd", "glued").beam.modes(1).frequency[0]
    hi = build(inputs, "pd", "absent").beam.modes(1).frequency[0]
    f = res["sec4.pd_peak_frequency"].value
    dist = max(lo - f, f - hi, 0.0) / f
    out.append(Bound("pd_peak_in_band", "sec4.pd_peak_frequency", dist, bounds["pd_peak_in_band"]["limit"],
                     f"paper {f:.2f} Hz vs configuration 2 band {lo:.3f}-{hi:.3f} Hz (distance outside the band)"))
    return out
