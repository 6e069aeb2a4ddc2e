"""The paper's inputs and reported results, loaded from ``data/`` and validated.

Three input files are merged, each entry a TOML table with ``value`` and
``unit`` (the paper's own units; converted to SI here, once):

``inputs.toml``
    what the paper states (``source`` names the table, equation or sentence);
``assumed.toml``
    what it does not state (``reason``, and the plausible range ``min``/``max``);
``calibrated.toml``
    written by ``tmpd calibrate``: fitted values of assumed keys, which
    override ``assumed.toml``.  A stated input can never be overridden.

``paper_results.toml`` holds what the paper reports (``source`` each).

Every key is declared in :data:`INPUT_SCHEMA` or :data:`RESULT_SCHEMA` with
its SI unit and valid range. Unknown or missing keys, units of the wrong
dimension and values outside the range are :class:`~sim.errors.InputError`
naming the file, the key, the value and what would be valid.

The data directory is ``$TMPD_DATA_DIR`` if set, else ``data/`` beside this
package.
"""
from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Mapping

from tmpd.sim.errors import InputError

#: unit as written in a data file -> (SI unit, factor to SI)
UNITS: dict[str, tuple[str, float]] = {
    "m": ("m", 1.0),
    "mm": ("m", 1e-3),
    "kg": ("kg", 1.0),
    "g": ("kg", 1e-3),
    "Pa": ("Pa", 1.0),
    "GPa": ("Pa", 1e9),
    "kg/m^3": ("kg/m^3", 1.0),
    "1": ("1", 1.0),
    "%": ("1", 1e-2),
    "N/m^2": ("N/m^2", 1.0),
    "m/s^2": ("m/s^2", 1.0),
    "Hz": ("Hz", 1.0),
    "s": ("s", 1.0),
    "N": ("N", 1.0),
    "J": ("J", 1.0),
    "kg*m^2": ("kg*m^2", 1.0),
    "g*mm^2": ("kg*m^2", 1e-9),
    "N*m/rad": ("N*m/rad", 1.0),
    "choice": ("choice", 1.0),
}


@dataclass(frozen=True)
class Spec:
    """Declared unit and valid range of one key (SI, inclusive unless ``open_lo``)."""

    unit: str
    lo: float = 0.0
    hi: float = math.inf
    open_lo: bool = True  # value must be > lo (else >= lo)
    integer: bool = False
    length: int | None = None  # a list of this many numbers (None: a scalar; 0: any length >= 1)
    choices: tuple[str, ...] = ()

    def describe(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        lo = f"> {self.lo:g}" if self.open_lo else f">= {self.lo:g}"
        rng = lo if self.hi == math.inf else f"{lo} and <= {self.hi:g}"
        kind = "an integer" if self.integer else "a number"
        if self.length is not None:
            n = "one or more" if self.length == 0 else f"{self.length}"
            return f"a list of {n} numbers each {rng} {self.unit}"
        return f"{kind} {rng} {self.unit}"


_POS = Spec
_LEN, _MASS, _E, _RHO = Spec("m"), Spec("kg"), Spec("Pa"), Spec("kg/m^3")
_NU = Spec("1", 0.0, 0.5)

INPUT_SCHEMA: dict[str, Spec] = {
    **{f"{b}.{k}": s for b in ("host_beam", "tmpd_beam") for k, s in {
        "length": _LEN, "width": _LEN, "thickness": _LEN,
        "density": _RHO, "youngs_modulus": _E, "poisson_ratio": _NU}.items()},
    "tip_block.mass": _MASS,
    "tip_block.rotary_inertia": Spec("kg*m^2", open_lo=False),
    "tip_block.com_offset": Spec("m", -math.inf, math.inf),
    "tip_block.tmpd_root_offset": Spec("m", open_lo=False),
    "enclosure.mass": _MASS,
    "enclosure.inner_length": _LEN,
    "enclosure.inner_width": _LEN,
    "enclosure.inner_height": _LEN,
    "enclosure.density": _RHO,
    "enclosure.youngs_modulus": _E,
    "enclosure.poisson_ratio": _NU,
    "enclosure.rotary_inertia": Spec("kg*m^2", open_lo=False),
    "enclosure.com_offset": Spec("m", -math.inf, math.inf),
    "particles.count": Spec("1", integer=True),
    "particles.diameter": _LEN,
    "particles.density": _RHO,
    "particles.poisson_ratio": _NU,
    "particles.youngs_modulus": _E,
    "particles.packing_fraction": Spec("1", 0.0, 0.74),
    "particles.kn_pp_coeff": Spec("N/m^2"),
    "particles.kn_pw_coeff": Spec("N/m^2"),
    "particles.restitution": Spec("1", 0.0, 1.0),
    "particles.friction": Spec("1", 0.0, 10.0, open_lo=False),
    "accelerometer.mass": Spec("kg", open_lo=False),
    "clamp.rotational_stiffness": Spec("N*m/rad"),
    "beam.damping_ratio": Spec("1", 0.0, 1.0),
    "gravity": Spec("m/s^2"),
    "masses.reading": Spec("choice", choices=(
        "separate", "block_includes_accelerometer", "enclosure_includes_particles")),
    "sec3.base_accel_levels": Spec("m/s^2", length=0),
    "sec3.sweep_start": Spec("Hz"),
    "sec3.sweep_stop": Spec("Hz"),
    "sec3.sim_duration": Spec("s"),
    "sec4.force_levels": Spec("N", length=0),
    "sec4.fig10_force": Spec("N"),
    "sec4.energy_window": Spec("s"),
    "sec4.table3_forces": Spec("N", length=0),
    "sec4.parametric_forces": Spec("N", length=0),
    "sec4.mode1_band": Spec("Hz", length=2),
    "sec4.mode2_band": Spec("Hz", length=2),
}

_R = {"Hz": Spec("Hz"), "1": Spec("1"), "N": Spec("N"), "J": Spec("J"), "m": Spec("m"), "s": Spec("s")}
_RL = {u: Spec(u, length=0) for u in ("1", "N", "J", "Hz")}
RESULT_SCHEMA: dict[str, Spec] = {
    **{f"modal.{c}_f{i}": _R["Hz"] for c in ("absorber_analytic", "absorber_fe", "tmpd_free", "tmpd_fixed")
       for i in (1, 2)},
    "sec3.resonance_error_mode1": _R["1"], "sec3.resonance_error_mode2": _R["1"],
    "sec4.fig10_baseline_peak": _R["m"], "sec4.fig10_pd_peak": _R["m"], "sec4.fig10_tmpd_peak": _R["m"],
    "sec4.fig10_pd_reduction": _R["1"], "sec4.fig10_tmpd_reduction": _R["1"],
    "sec4.pd_peak_frequency": _R["Hz"], "sec4.tmpd_peak_frequency_mode1": _R["Hz"],
    "sec4.tmpd_peak_frequency_mode2": _R["Hz"],
    "sec4.pd_ineffective_below": _R["N"], "sec4.pd_optimum_force": _R["N"],
    "sec4.tmpd_noticeable_from": _R["N"], "sec4.tmpd_optimum_force_mode1": _R["N"],
    "sec4.tmpd_optimum_force_mode2": _R["N"], "sec4.tmpd_vs_pd_max_ratio": _R["1"],
    "sec4.absorber_beats_pd_mode1_below": _R["N"], "sec4.absorber_beats_pd_mode1_above": _R["N"],
    "sec4.pd_dissipation_starts_after": _R["s"], "sec4.tmpd_dissipation_starts_before": _R["s"],
    "table3.force": _RL["N"],
    **{f"table3.{c}_{q}": (_RL["1"] if q == "re_we" else _RL["J"])
       for c in ("pd", "tmpd1", "tmpd2") for q in ("we", "re", "re_we")},
    "table4.gamma_mode1": _RL["1"], "table4.re_we_mode1": _RL["1"],
    "table4.gamma_mode2": _RL["1"], "table4.re_we_mode2": _RL["1"],
    "fig14.gamma": _RL["1"], "fig14.peak_frequency_mode1": _RL["Hz"], "fig14.force": _R["N"],
    "fig15.force": _RL["N"], "fig15.critical_fill_mode2": _RL["1"],
}


@dataclass(frozen=True)
class Entry:
    """One validated data entry, value in SI."""

    key: str
    value: float | tuple[float, ...] | str
    unit: str  # SI unit
    kind: str  # "stated", "assumed", "calibrated" or "result"
    note: str  # source (stated, result) or reason (assumed, calibrated)
    file: str
    bounds: tuple[float, float] | None = None  # plausible range (SI), assumed keys only


def data_dir() -> Path:
    """The data directory: ``$TMPD_DATA_DIR`` or ``data/`` at the project root."""
    env = os.environ.get("TMPD_DATA_DIR")
    return Path(env) if env else Path(__file__).resolve().parent.parent / "data"


def _flatten(table: Mapping, prefix: str = "") -> Iterator[tuple[str, dict]]:
    """Yield (dotted key, entry table) for every table that holds a ``value``."""
    for k, v in table.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and "value" in v:
            yield key, dict(v)
        elif isinstance(v, Mapping):
            yield from _flatten(v, key + ".")
        else:
            raise InputError(f"{key}: expected a table with 'value' and 'unit', got {v!r}")


def read_toml(path: str | Path, what: str = "data file") -> dict:
    """Parse a TOML file; a missing, malformed or non-UTF-8 (binary) file, or a number that overflows
    a float, is an :class:`InputError` naming it."""
    path = Path(path)

    def _finite_float(text: str) -> float:  # a finite literal that overflows (1e999) would read as inf
        x = float(text)
        if math.isinf(x) and text.lstrip("+-") != "inf":
            raise OverflowError(text)
        return x

    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh, parse_float=_finite_float)
    except FileNotFoundError:
        raise InputError(f"{path}: {what} not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: {what} is a directory; valid: a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: {what} is not UTF-8 text (byte {exc.start}: {exc.reason}); "
                         "valid: a TOML text file") from None
    except OverflowError as exc:
        raise InputError(f"{path}: the number {exc} overflows a float (it would read as inf); "
                         "valid: a finite number, |x| < 1.8e308") from None


def convert(value, unit: str, spec: Spec, where: str):
    """Check ``value`` (in ``unit``) against ``spec`` and return it in SI.

    Raises :class:`InputError` naming ``where`` (file and key) on a unit of the
    wrong dimension or a value outside the valid range.
    """
    if not isinstance(unit, str) or unit not in UNITS:
        raise InputError(f"{where}: unknown unit {unit!r}; valid: a unit of dimension {spec.unit!r}")
    si, factor = UNITS[unit]
    if si != spec.unit:
        raise InputError(f"{where}: unit {unit!r} has the wrong dimension; valid: a unit of {spec.unit!r}")
    if spec.choices:
        if value not in spec.choices:
            raise InputError(f"{where} = {value!r}; valid: {spec.describe()}")
        return value
    if spec.length is not None:
        if not isinstance(value, list) or not value or (spec.length and len(value) != spec.length):
            raise InputError(f"{where} = {value!r}; valid: {spec.describe()}")
        return tuple(_scalar(v, factor, spec, where) for v in value)
    return _scalar(value, factor, spec, where)


def _scalar(v, factor: float, spec: Spec, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(f"{where} = {v!r} is not a number; valid: {spec.describe()}")
    if spec.integer and (not float(v).is_integer()):
        raise InputError(f"{where} = {v!r}; valid: {spec.describe()}")
    x = float(v) * factor
    ok_lo = x > spec.lo if spec.open_lo else x >= spec.lo
    if math.isnan(x) or not ok_lo or x > spec.hi:
        raise InputError(f"{where} = {v!r}; valid: {spec.describe()}")
    return int(x) if spec.integer else x


_ENTRY_KEYS = {
    "stated": ({"value", "unit", "source"}, set()),
    "assumed": ({"value", "unit", "reason", "min", "max"}, set()),  # a choice has no min/max
    "calibrated": ({"value", "unit", "reason"}, set()),
    "result": ({"value", "unit", "source"}, set()),
}


def _read_entries(path: Path, kind: str, schema: Mapping[str, Spec], skip: tuple[str, ...] = ()) -> dict[str, Entry]:
    required, optional = _ENTRY_KEYS[kind]
    out: dict[str, Entry] = {}
    doc = {k: v for k, v in read_toml(path).items() if k not in skip}
    for key, tab in _flatten(doc):
        where = f"{path.name}: {key}"
        if key not in schema:
            raise InputError(f"{where}: unknown key; valid keys: {', '.join(sorted(schema))}")
        fields = set(tab)
        spec = schema[key]
        req = required - {"min", "max"} if spec.choices else required
        if not req <= fields or not fields <= req | optional:
            raise InputError(f"{where}: entry fields {sorted(fields)}; valid: {sorted(req)}"
                             + (f" (optional {sorted(optional)})" if optional else ""))
        value = convert(tab["value"], tab["unit"], spec, where)
        bounds = None
        if kind == "assumed" and not spec.choices:
            lo = convert(tab["min"], tab["unit"], Spec(spec.unit, -math.inf, math.inf), where + ".min")
            hi = convert(tab["max"], tab["unit"], Spec(spec.unit, -math.inf, math.inf), where + ".max")
            if not lo <= value <= hi:
                raise InputError(f"{where} = {tab['value']!r} {tab['unit']}; valid: within its own range "
                                 f"[{tab['min']}, {tab['max']}] {tab['unit']}")
            bounds = (lo, hi)
        note = tab.get("source", tab.get("reason", ""))
        out[key] = Entry(key, value, spec.unit, kind, note, path.name, bounds)
    return out


class Inputs(Mapping):
    """Validated model inputs in SI: ``inputs["host_beam.length"] -> 0.3``.

    ``inputs.entry(key)`` gives the provenance (stated / assumed / calibrated,
    with source or reason).  Immutable; :meth:`replace` returns a validated copy.
    """

    def __init__(self, entries: Mapping[str, Entry]):
        missing = sorted(set(INPUT_SCHEMA) - set(entries))
        if missing:
            raise InputError(f"missing input keys (in none of the data files): {', '.join(missing)}")
        self._entries = dict(entries)

    def __getitem__(self, key: str):
        try:
            return self._entries[key].value
        except KeyError:
            raise KeyError(f"{key!r} is not an input key; valid: {', '.join(sorted(self._entries))}") from None

    def __iter__(self):
        return iter(self._entries)

    def __len__(self):
        return len(self._entries)

    def entry(self, key: str) -> Entry:
        return self._entries[key]

    def entries(self) -> list[Entry]:
        return [self._entries[k] for k in sorted(self._entries)]

    def replace(self, note: str = "override", **si_values) -> "Inputs":
        """A copy with some values replaced (SI units; keys with ``.`` as ``__``).

        Values are validated against :data:`INPUT_SCHEMA`.
        """
        new = dict(self._entries)
        for k, v in si_values.items():
            key = k.replace("__", ".")
            if key not in INPUT_SCHEMA:
                raise InputError(f"{key}: unknown input key; valid keys: {', '.join(sorted(INPUT_SCHEMA))}")
            spec = INPUT_SCHEMA[key]
            unit = spec.unit if spec.unit in UNITS else "1"
            raw = list(v) if isinstance(v, (tuple, list)) else v
            value = convert(raw, unit, spec, key)
            old = new[key]
            new[key] = Entry(key, value, spec.unit, "override" if old.kind == "stated" else old.kind,
                             note, "(override)", old.bounds)
        return Inputs(new)

    def as_dict(self) -> dict:
        """Plain ``{key: value}`` in SI (tuples as lists), for JSON."""
        return {k: (list(e.value) if isinstance(e.value, tuple) else e.value) for k, e in sorted(self._entries.items())}


def load_inputs(directory: str | Path | None = None, calibrated: bool = True) -> Inputs:
    """Load stated, assumed and (unless ``calibrated=False``) calibrated inputs, in SI."""
    d = Path(directory) if directory is not None else data_dir()
    stated = _read_entries(d / "inputs.toml", "stated", INPUT_SCHEMA)
    assumed = _read_entries(d / "assumed.toml", "assumed", INPUT_SCHEMA)
    both = sorted(set(stated) & set(assumed))
    if both:
        raise InputError(f"assumed.toml: {both[0]} is stated in inputs.toml; an assumed key must not repeat a stated one")
    entries = {**stated, **assumed}
    cal_path = d / "calibrated.toml"
    if calibrated and cal_path.exists():
        for key, e in _read_entries(cal_path, "calibrated", INPUT_SCHEMA, skip=("calibration",)).items():
            if key not in assumed:
                raise InputError(f"calibrated.toml: {key} is not an assumed key; only assumed inputs can be calibrated")
            lo, hi = assumed[key].bounds or (-math.inf, math.inf)
            if isinstance(e.value, float) and not lo <= e.value <= hi:
                raise InputError(f"calibrated.toml: {key} = {e.value:g} {e.unit}; valid: within the assumed "
                                 f"plausible range [{lo:g}, {hi:g}] {e.unit}")
            entries[key] = Entry(key, e.value, e.unit, "calibrated", e.note, e.file, assumed[key].bounds)
    return Inputs(entries)


def load_results(directory: str | Path | None = None) -> dict[str, Entry]:
    """Load the paper's reported results (``paper_results.toml``), values in SI."""
    d = Path(directory) if directory is not None else data_dir()
    res = _read_entries(d / "paper_results.toml", "result", RESULT_SCHEMA)
    missing = sorted(set(RESULT_SCHEMA) - set(res))
    if missing:
        raise InputError(f"paper_results.toml: missing keys: {', '.join(missing)}")
    return res
