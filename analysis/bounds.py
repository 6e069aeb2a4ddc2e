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
SIMULATED_CHECKS = ("check_sec3_rig", "check_coupled_peaks")


@dataclass(frozen=True)
class Bound:
    """One bound: ``value`` must not exceed ``limit`` (both relative errors), unless ``excused``: a
    deviation listed with its attribution in ``data/deviations.toml`` (its text)."""

    check: str
    name: str
    value: float
    limit: float
    detail: str
    excused: str = ""

    @property
    def passed(self) -> bool:
        return self.value <= self.limit or bool(self.excused)

    @property
    def verdict(self) -> str:
        """``pass``, ``pass (listed deviation)`` or ``FAIL``."""
        if self.value <= self.limit:
            return "pass"
        return "pass (listed deviation)" if self.excused else "FAIL"

    def row(self) -> dict:
        return {**asdict(self), "passed": self.passed, "verdict": self.verdict}


_KNOWN = {"analytic_vs_fe": {"limit", "modes", "elements_per_segment", "reason"},
          "paper_frequency": {"limit", "keys", "reason"},
          "pd_peak_in_band": {"limit", "reason"},
          "sec3_rig_peaks": {"limit", "level", "step_hz", "half_points", "min_dwell_s", "configs", "reason"},
          "sec3_rig_control": {"limit", "reason"},
          "ensemble_bands": {"limit", "keys", "reason"},
          "coupled_peaks": {"limit", "limit_mode2", "reason"},
          "reference_peaks": {"limit", "limit_mode2", "reason"},
          "peak_regression": {"limit", "reason"}}


def load_bounds(path: Path | None = None) -> dict:
    path = path or data_dir() / "check_bounds.toml"
    doc = read_toml(path, "bounds file")
    for name, tab in doc.items():
        if name not in _KNOWN:
            raise InputError(f"{path.name}: unknown check {name!r}; valid: {', '.join(_KNOWN)}")
        if set(tab) != _KNOWN[name]:
            raise InputError(f"{path.name}: [{name}] has keys {sorted(tab)}; valid: {sorted(_KNOWN[name])}")
        for k in ("limit", "limit_mode2"):
            if k in tab and not (isinstance(tab[k], (int, float)) and not isinstance(tab[k], bool) and 0 < tab[k] < 1):
                raise InputError(f"{path.name}: {name}.{k} = {tab[k]!r}; valid: a relative error in (0, 1)")
    missing = set(_KNOWN) - set(doc)
    if missing:
        raise InputError(f"{path.name}: missing checks: {', '.join(sorted(missing))}")
    return doc


def load_deviations(path: Path | None = None) -> dict[str, dict]:
    """``data/deviations.toml``: paper key -> ``{"attribution", "evidence"}``, the gaps between the
    replica and the paper that are known and attributed (a band check on them passes as a listed deviation)."""
    path = path or data_dir() / "deviations.toml"
    if not path.exists():
        return {}
    doc = read_toml(path, "deviations file")
    known = set(load_results())
    out = {}
    for section, tab in doc.items():
        for key, e in (tab.items() if isinstance(tab, dict) else ()):
            full = f"{section}.{key}"
            if full not in known:
                raise InputError(f"{path.name}: [{full}]: not a key of data/paper_results.toml")
            if not isinstance(e, dict) or set(e) != {"attribution", "evidence"}:
                raise InputError(f"{path.name}: [{full}] has keys {sorted(e) if isinstance(e, dict) else e!r}; "
                                 "valid: attribution, evidence")
            out[full] = e
    return out


def band_bound(key: str, iv, paper_value: float, limit: float, deviations: dict) -> Bound:
    """The ensemble-band bound of one paper key: the relative distance of the paper's number from the
    replica's interval over the packings (0 inside it), against ``limit``; excused if listed."""
    p = float(paper_value)
    dist = max(iv.lo - p, p - iv.hi, 0.0) / abs(p) if p else max(iv.lo - p, p - iv.hi, 0.0)
    dev = deviations.get(key)
    return Bound("ensemble_bands", key, dist, limit,
                 f"paper {p:.5g} vs interval {iv.lo:.5g}..{iv.hi:.5g} (mean {iv.mean:.5g}, sd {iv.sd:.3g}, "
                 f"{iv.n} packings; SI)" + (f"; listed deviation: {dev['attribution']}" if dev and dist > limit else ""),
                 dev["attribution"] if dev else "")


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
