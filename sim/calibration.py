"""Calibration: which reading of the paper's inputs reproduces its reported frequencies.

The paper reports four natural frequencies of the integrated system
(Sec. 4.1): 5.93 / 10.31 Hz with the particles free and 5.66 / 9.94 Hz with
them fixed to the enclosure floor.  Several inputs they depend on are not
stated (``data/assumed.toml``).  Each :class:`Reading` is one physically
motivated hypothesis about those inputs, with its free parameters bounded to
plausible values; each is fitted by bounded least squares on the relative
frequency errors (multi-start), and judged:

* its residuals (rms and max relative error over the four frequencies);
* whether a fitted value sits on a bound of its plausible range (the data
  want something the reading cannot give physically);
* for the geometric readings, whether the implied block shape is plausible.

The kept reading is the plausible one with the lowest max error (fewer free
parameters wins within 0.05 percentage points).  A second, independent stage
pins the modal damping ratio ζ by the Fig. 10 baseline peak (11.25 mm at
A = 0.11 N, force and response at x = L1).  Both are written with their
residuals and the data used to ``data/calibrated.toml``; ``tmpd calibrate``
runs it.  The baseline's natural frequency is *not* fitted: it is checked
against the PD's reported peak (7.15 Hz), which must sit at the particles-fixed
to particles-free frequencies of configuration 2.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
from scipy.optimize import brentq, least_squares, minimize_scalar

from tmpd.sim.parameters import Inputs, data_dir, load_inputs, load_results
from tmpd.sim.provenance import code_version
from tmpd.sim.structure import build, empty_enclosure_mass, enclosure_geometry

#: the reported results the frequency fit uses, in order
FIT_DATA = ("modal.tmpd_free_f1", "modal.tmpd_free_f2", "modal.tmpd_fixed_f1", "modal.tmpd_fixed_f2")
#: densities of the candidate block materials (kg/m³)
BLOCK_MATERIALS = {"aluminium": 2700.0, "steel": 7850.0}


def integrated_frequencies(inputs: Inputs) -> np.ndarray:
    """(f1, f2) with the particles detached (the paper's "particles free"), then glued (its "particles
    fixed"), of configuration 4 (Hz)."""
    free = build(inputs, "tmpd", "detached").beam.modes(2).frequency
    fixed = build(inputs, "tmpd", "glued").beam.modes(2).frequency
    return np.r_[free, fixed]


@dataclass(frozen=True)
class FreeParameter:
    """A fitted quantity with its plausible range (SI) and display unit."""

    name: str
    lo: float
    hi: float
    unit: str
    scale: float = 1.0  # SI -> display unit factor

    def fmt(self, v: float) -> str:
        return f"{v * self.scale:.4g} {self.unit}"


def _enclosure_on_beam_inertia(inputs: Inputs) -> float:
    """Pitch inertia of the empty enclosure about the TMPD beam axis below its centre (kg·m²).

    Hollow-box inertia from its geometry plus ``m z²``, the box sitting on the
    beam with its centre ``z`` = half beam thickness + half outer height above the axis.
    """
    geo = enclosure_geometry(inputs)

    z = 0.5 * inputs["tmpd_beam.thickness"] + 0.5 * geo.outer_height
    return geo.inertia_com + empty_enclosure_mass(inputs) * z**2


def block_geometry(inputs: Inputs, length: float, density: float) -> dict[str, float]:
    """A rectangular tip block of axial ``length`` (m), the host beam's width, and ``density`` (kg/m³).

    Its height follows from the mass: ``c = M / (ρ b a)``. The host beam ends at
    its near face (x = L1), the TMPD beam is clamped at its far face
    (``tmpd_root_offset = a``), its centre is at ``a/2`` and its inertia about
    the centre is ``M (a² + c²) / 12``.
    """
    M, b = inputs["tip_block.mass"], inputs["host_beam.width"]
    c = M / (density * b * length)
    return {"tip_block.rotary_inertia": M * (length**2 + c**2) / 12.0, "tip_block.com_offset": 0.5 * length,
            "tip_block.tmpd_root_offset": length, "height": c}


@dataclass(frozen=True)
class Reading:
    """One hypothesis about the unstated inputs.

    ``overrides(inputs, x)`` maps the free parameters ``x`` (SI, in the order of
    ``params``) to input overrides (SI); ``problems(inputs, x)`` lists reasons
    the fitted values are physically implausible beyond sitting on a bound.
    """

    name: str
    description: str
    params: tuple[FreeParameter, ...]
    overrides: Callable[[Inputs, np.ndarray], dict]
    problems: Callable[[Inputs, np.ndarray], list[str]] = field(default=lambda inputs, x: [])


def _eq5(extra: dict | None = None):
    def f(inputs, x):
        d = {"tip_block.rotary_inertia": x[0], "enclosure.rotary_inertia": x[1], "tip_block.com_offset": 0.0,
             "enclosure.com_offset": 0.0, "tip_block.tmpd_root_offset": 0.0, "accelerometer.mass": 0.0,
             "masses.reading": "separate", "clamp.rotational_stiffness": math.inf}
        d.update(extra or {})
        return d
    return f


def _geometric(material: str):
    rho = BLOCK_MATERIALS[material]

    def over(inputs, x):
        d = {k: v for k, v in block_geometry(inputs, x[0], rho).items() if k != "height"}
        d.update({"enclosure.com_offset": x[1], "accelerometer.mass": 0.0, "masses.reading": "separate",
                  "clamp.rotational_stiffness": math.inf})
        d["enclosure.rotary_inertia"] = _enclosure_on_beam_inertia(inputs.replace(**_dunder(d)))
        return d

    def problems(inputs, x):
        c = block_geometry(inputs, x[0], rho)["height"]
        dims = (x[0], inputs["host_beam.width"], c)
        if max(dims) > 2.0 * min(dims):
            return [f"a {x[0] * 1e3:.1f} x {dims[1] * 1e3:.1f} x {c * 1e3:.1f} mm block (length x width x height) "
                    "is not compact: its largest dimension exceeds twice its smallest"]
        return []

    return over, problems


def _dunder(d: dict) -> dict:
    return {k.replace(".", "__"): v for k, v in d.items()}


def readings() -> tuple[Reading, ...]:
    """The readings tested, from the paper's Eq. 5 as printed to a geometric tip block."""
    mm, g = 1e3, 1e3
    J1 = FreeParameter("tip_block.rotary_inertia", 1e-5, 6e-4, "kg m^2")
    J2 = FreeParameter("enclosure.rotary_inertia", 1e-6, 2e-5, "kg m^2")
    al_over, al_prob = _geometric("aluminium")
    st_over, st_prob = _geometric("steel")
    geo_params = (FreeParameter("tip_block.length", 10e-3, 110e-3, "mm", mm),
                  FreeParameter("enclosure.com_offset", -20e-3, 20e-3, "mm", mm))
    return (
        Reading("eq5_inertias", "Eq. 5 as printed: masses of Table 1 separate, fit the two rotary inertias only",
                (J1, J2), _eq5()),
        Reading("eq5_inertias_accelerometer", "Eq. 5 with an accelerometer of fitted mass on the block",
                (J1, J2, FreeParameter("accelerometer.mass", 0.0, 15e-3, "g", g)),
                lambda i, x: {**_eq5()(i, x), "accelerometer.mass": x[2]}),
        Reading("eq5_enclosure_includes_particles", "Eq. 5 with M_t2 = 23.240 g holding the particles",
                (J1, J2), _eq5({"masses.reading": "enclosure_includes_particles"})),
        Reading("eq5_clamp_compliance", "Eq. 5 with a rotational spring at the clamp",
                (J1, J2, FreeParameter("clamp.rotational_stiffness", 200.0, 1e6, "N m/rad")),
                lambda i, x: {**_eq5()(i, x), "clamp.rotational_stiffness": x[2]}),
        Reading("block_geometry_aluminium", "an aluminium tip block of fitted length (TMPD beam clamped at its far "
                "face, centre at half length); enclosure inertia from its walls; fit block length and enclosure offset",
                geo_params, al_over, al_prob),
        Reading("block_geometry_steel", "the same with a steel block (7850 kg/m^3)", geo_params, st_over, st_prob),
    )


@dataclass
class FitResult:
    """Fitted values and residuals of one reading."""

    reading: Reading
    x: np.ndarray
    frequencies: np.ndarray  # model, Hz, in FIT_DATA order
    targets: np.ndarray
    overrides: dict
    at_bound: list[str]
    problems: list[str]

    @property
    def rel_errors(self) -> np.ndarray:
        return self.frequencies / self.targets - 1.0

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.rel_errors**2)))

    @property
    def max_abs(self) -> float:
        return float(np.max(np.abs(self.rel_errors)))

    @property
    def plausible(self) -> bool:
        return not self.at_bound and not self.problems

    def row(self) -> dict:
        return {"reading": self.reading.name, "description": self.reading.description,
                "parameters": {p.name: float(v) for p, v in zip(self.reading.params, self.x)},
                "model_hz": [float(f) for f in self.frequencies], "rms_error": self.rms,
                "max_error": self.max_abs, "at_bound": self.at_bound, "problems": self.problems,
                "plausible": self.plausible}


def fit_reading(reading: Reading, inputs: Inputs, targets: np.ndarray) -> FitResult:
    """Bounded least squares of the relative frequency errors (three starts; the best kept)."""

    lo = np.array([p.lo for p in reading.params])
    hi = np.array([p.hi for p in reading.params])

    def model(z):
        x = lo + (hi - lo) * z
        return integrated_frequencies(inputs.replace(note=f"calibration {reading.name}",
                                                     **_dunder(reading.overrides(inputs, x))))

    best = None
    for z0 in (0.25, 0.5, 0.75):
        r = least_squares(lambda z: model(z) / targets - 1.0, np.full(lo.size, z0), bounds=(0.0, 1.0),
                          diff_step=1e-5, xtol=1e-12, ftol=1e-12)
        if best is None or r.cost < best.cost:
            best = r
    x = lo + (hi - lo) * best.x
    at_bound = [p.name for p, z in zip(reading.params, best.x) if z < 1e-3 or z > 1 - 1e-3]
    return FitResult(reading, x, model(best.x), targets, reading.overrides(inputs, x), at_bound,
                     reading.problems(inputs, x))


def choose(results: list[FitResult]) -> FitResult:
    """The plausible reading with the lowest max error; fewer free parameters within 0.05 points."""
    ok = [r for r in results if r.plausible] or results
    best = min(r.max_abs for r in ok)
    near = [r for r in ok if r.max_abs <= best + 5e-4]
    return min(near, key=lambda r: (len(r.reading.params), r.max_abs))


def fit_damping(inputs: Inputs, peak: float, force: float) -> tuple[float, float, float]:
    """Modal damping ratio ζ (all modes) that gives the baseline's peak displacement ``peak`` (m)
    at x = L1 under a point force of amplitude ``force`` (N) at x = L1 (Fig. 10).

    Returns (ζ, the peak frequency in Hz, the modelled peak in m).
    """

    s = build(inputs, "baseline", "absent")
    modes = s.beam.modes(6)
    f1 = modes.frequency[0]

    def peak_of(z):
        res = minimize_scalar(lambda f: -abs(modes.frf_force(s.primary_tip, s.primary_tip, [f], z)[0]),
                              bounds=(0.8 * f1, 1.2 * f1), method="bounded", options={"xatol": 1e-7})
        return -res.fun * force, res.x

    zeta = brentq(lambda z: peak_of(z)[0] - peak, 1e-4, 0.5, xtol=1e-12)
    amp, fpk = peak_of(zeta)
    return zeta, float(fpk), float(amp)


def calibrate(directory: Path | None = None) -> dict:
    """Fit every reading, choose one, pin ζ; return the report (nothing written)."""
    directory = Path(directory) if directory else data_dir()
    inputs = load_inputs(directory, calibrated=False)
    res = load_results(directory)
    targets = np.array([res[k].value for k in FIT_DATA])
    results = [fit_reading(r, inputs, targets) for r in readings()]
    chosen = choose(results)
    cal = inputs.replace(note=f"calibrated ({chosen.reading.name})", **_dunder(chosen.overrides))
    zeta, f_pk, amp = fit_damping(cal, res["sec4.fig10_baseline_peak"].value, cal["sec4.fig10_force"])
    cal = cal.replace(beam__damping_ratio=zeta)
    pd_free = build(cal, "pd", "absent").beam.modes(1).frequency[0]
    pd_fixed = build(cal, "pd", "glued").beam.modes(1).frequency[0]
    return {
        "data": {k: res[k].value for k in FIT_DATA},
        "readings": [r.row() for r in results],
        "chosen": chosen.reading.name,
        "values": {k: v for k, v in chosen.overrides.items()},
        "block_height": (block_geometry(inputs, chosen.x[0], BLOCK_MATERIALS[chosen.reading.name.rsplit("_", 1)[1]])
                         ["height"] if chosen.reading.name.startswith("block_geometry") else None),
        "damping": {"zeta": zeta, "peak_frequency_hz": f_pk, "model_peak_m": amp,
                    "data": {"sec4.fig10_baseline_peak": res["sec4.fig10_baseline_peak"].value,
                             "sec4.fig10_force": cal["sec4.fig10_force"]}},
        "validation": {"pd_free_f1_hz": pd_free, "pd_fixed_f1_hz": pd_fixed,
                       "sec4.pd_peak_frequency_hz": res["sec4.pd_peak_frequency"].value},
    }


def _toml_value(v) -> str:
    if hasattr(v, "item") and not isinstance(v, (str, list, tuple)):
        v = v.item()  # numpy scalar
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "inf" if v == math.inf else repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


#: how each calibrated key is written (file unit, SI -> file factor)
_WRITE_UNITS = {"tip_block.rotary_inertia": ("kg*m^2", 1.0), "enclosure.rotary_inertia": ("kg*m^2", 1.0),
                "tip_block.com_offset": ("mm", 1e3), "enclosure.com_offset": ("mm", 1e3),
                "tip_block.tmpd_root_offset": ("mm", 1e3), "accelerometer.mass": ("g", 1e3),
                "clamp.rotational_stiffness": ("N*m/rad", 1.0), "masses.reading": ("choice", None),
                "beam.damping_ratio": ("1", 1.0)}


def write_calibrated(report: dict, directory: Path | None = None) -> Path:
    """Write ``calibrated.toml`` atomically (temp file + rename)."""
    directory = Path(directory) if directory else data_dir()
    chosen = next(r for r in report["readings"] if r["reading"] == report["chosen"])
    lines = ["# Written by `tmpd calibrate`; do not edit by hand, rerun the command.",
             f"# {_dt.date.today().isoformat()}, commit {(code_version()['git_commit'] or 'unknown')[:7]}.", ""]
    lines += ["[calibration]", f"chosen = {_toml_value(report['chosen'])}",
              f"data = {_toml_value(list(report['data']))}",
              f"data_hz = {_toml_value(list(report['data'].values()))}",
              f"model_hz = {_toml_value(chosen['model_hz'])}",
              f"rms_error = {_toml_value(chosen['rms_error'])}", f"max_error = {_toml_value(chosen['max_error'])}"]
    if report["block_height"] is not None:
        lines.append(f"block_height_m = {_toml_value(report['block_height'])}")
    d = report["damping"]
    lines += ["", "[calibration.damping]", f"zeta = {_toml_value(d['zeta'])}",
              f"peak_frequency_hz = {_toml_value(d['peak_frequency_hz'])}", f"model_peak_m = {_toml_value(d['model_peak_m'])}",
              f"data = {_toml_value(list(d['data']))}"]
    v = report["validation"]
    lines += ["", "[calibration.validation]"] + [f"{k.replace('.', '_')} = {_toml_value(x)}" for k, x in v.items()]
    for r in report["readings"]:
        lines += ["", f"[calibration.readings.{r['reading']}]", f"description = {_toml_value(r['description'])}",
                  f"rms_error = {_toml_value(r['rms_error'])}", f"max_error = {_toml_value(r['max_error'])}",
                  f"model_hz = {_toml_value(r['model_hz'])}", f"plausible = {_toml_value(r['plausible'])}",
                  f"at_bound = {_toml_value(r['at_bound'])}", f"problems = {_toml_value(r['problems'])}",
                  "parameters = {" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in r["parameters"].items()) + "}"]
    values = dict(report["values"])
    values["beam.damping_ratio"] = d["zeta"]
    for key, val in values.items():
        unit, factor = _WRITE_UNITS[key]
        why = (f"tmpd calibrate, reading {report['chosen']}" if key != "beam.damping_ratio" else
               "tmpd calibrate: the baseline's Fig. 10 peak (11.25 mm at A = 0.11 N)")
        out = val if factor is None or val == math.inf else val * factor
        section = key.split(".")
        lines += ["", f"[{'.'.join(section)}]", f"value = {_toml_value(out)}", f"unit = {json.dumps(unit)}",
                  f"reason = {json.dumps(why)}"]
    path = directory / "calibrated.toml"
    text = "\n".join(lines) + "\n"
    tomllib.loads(text)  # never replace a good file with one that does not parse
    tmp = path.with_suffix(".toml.tmp")
    tmp.write_text(text)
    tmp.replace(path)
    load_inputs(directory)  # and what was written must validate
    return path
