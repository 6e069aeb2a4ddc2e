"""Lumped electrodynamic shaker: amplifier, coil, force factor, armature on its suspension.

Model
-----
A voltage amplifier (gain :math:`g`, output resistance :math:`R_o`) drives the moving coil
(:math:`R`, :math:`L`) whose current :math:`i` pushes the armature with the force
:math:`Bl\\,i`; the armature (table) of mass :math:`m` rides on a suspension
(:math:`k`, :math:`c`) and is loaded by the force :math:`F` the specimen exerts on it.
With the drive :math:`u` (V, at the amplifier input) and :math:`R_t = R + R_o`:

.. math::

    L\\,\\dot i &= g\\,u - R_t\\,i - Bl\\,v \\\\
    \\dot z &= v \\\\
    m\\,\\dot v &= Bl\\,i - k\\,z - c\\,v + F

State ``[i, z, v]`` (A, m, m/s); inputs ``[u, F]`` (V, N); outputs table acceleration,
velocity, displacement and coil current.  ``F`` is the force *on the table*, so a specimen of
rigid mass :math:`M` gives :math:`F = -M a`.  ``z`` is measured from the static
equilibrium; on a vertical shaker the payload's weight sags the flexures by
:math:`M_p g / k`, which the stroke check adds.

Energy (the ledger of :class:`DiscreteShaker`):

.. math::

    \\frac{d}{dt}\\Big(\\tfrac12 L i^2 + \\tfrac12 m v^2 + \\tfrac12 k z^2\\Big)
      = g\\,u\\,i - R_t\\,i^2 - c\\,v^2 + F\\,v

(amplifier source power = coil and amplifier heat + suspension loss + power into the table
from the load, plus the stored-energy rate).

Bare-shaker asymptotes of :math:`a/u` (drive to table acceleration), used by the tests:
far below the suspension resonance :math:`a/u \\to g\\,Bl\\,s^2/(R_t k)`; between the
suspension resonance and the electrical corner :math:`R_t/(2\\pi L)` it is flat,
:math:`g\\,Bl/(R_t m)`; above the corner :math:`g\\,Bl/(L m s)`.  The velocity response
:math:`v/u` with :math:`L \\to 0` is in phase with the drive exactly at
:math:`\\omega = \\sqrt{k/m}`.

Parameters come from ``data/shaker.toml`` (a Bruel & Kjaer Type 4809 on a Type 2718
amplifier; each value's source and basis is in that file).

Limits: the amplifier's output voltage :math:`|g u|` and current :math:`|i|` (peak) and the
stroke (peak-to-peak; the table may not leave :math:`\\pm` half the stroke around the centre,
static sag included).  Exceeding one raises :class:`ShakerLimitError`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import control
import numpy as np
from scipy.linalg import expm

from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs, read_toml

__all__ = [
    "RigStop",
    "ShakerLimitError",
    "Exciter",
    "Amplifier",
    "Shaker",
    "DiscreteShaker",
    "DriveFilter",
    "ShakerLedger",
    "load_hardware",
    "default_hardware_path",
]

def model_gravity() -> float:
    """The model's gravity (m/s^2): the input ``gravity`` of :func:`sim.parameters.load_inputs`."""
    return float(load_inputs()["gravity"])


class RigStop(RuntimeError):
    """The rig stopped a run: a hardware limit or the controller's abort band.

    Attributes
    ----------
    limit : str  What stopped the run (``"amplifier voltage"``, ``"amplifier current"``,
        ``"stroke"``, ``"abort band"``).
    frequency_hz : float  Drive frequency when it happened (Hz; NaN if unknown).
    value : float  The value that crossed the limit (in ``unit``).
    limit_value : float  The limit (in ``unit``).
    unit : str
    time_s : float  Test time (s; NaN if before the run, e.g. a pre-flight check).
    predicted : bool  True if found by a pre-flight check, before the run reached it.
    """

    def __init__(self, limit: str, value: float, limit_value: float, unit: str,
                 frequency_hz: float = math.nan, time_s: float = math.nan,
                 predicted: bool = False, detail: str = ""):
        self.limit = limit
        self.value = float(value)
        self.limit_value = float(limit_value)
        self.unit = unit
        self.frequency_hz = float(frequency_hz)
        self.time_s = float(time_s)
        self.predicted = bool(predicted)
        self.detail = detail
        super().__init__(self._message())

    def _message(self) -> str:
        when = "predicted before the run" if self.predicted else (
            f"at t = {self.time_s:.3f} s" if math.isfinite(self.time_s) else "")
        at = f" at {self.frequency_hz:.2f} Hz" if math.isfinite(self.frequency_hz) else ""
        msg = (f"{self.limit} limit exceeded{at}: {self.value:.4g} {self.unit} > "
               f"{self.limit_value:.4g} {self.unit}")
        if when:
            msg += f" ({when})"
        if self.detail:
            msg += f"; {self.detail}"
        return msg

    def at(self, frequency_hz: float | None = None, time_s: float | None = None) -> "RigStop":
        """Fill in the frequency and time (the stepper does not know them) and refresh the message."""
        if frequency_hz is not None and not math.isfinite(self.frequency_hz):
            self.frequency_hz = float(frequency_hz)
        if time_s is not None and not math.isfinite(self.time_s):
            self.time_s = float(time_s)
        self.args = (self._message(),)
        return self

    def as_dict(self) -> dict[str, Any]:
        return dict(limit=self.limit, frequency_hz=self.frequency_hz, value=self.value,
                    limit_value=self.limit_value, unit=self.unit, time_s=self.time_s,
                    predicted=self.predicted, message=str(self))


class ShakerLimitError(RigStop):
    """Amplifier voltage, amplifier current or stroke limit exceeded (a :class:`RuntimeError`)."""


# --------------------------------------------------------------------------- parameters

_UNITS: dict[str, tuple[str, float]] = {
    "g": ("kg", 1e-3), "kg": ("kg", 1.0),
    "N/mm": ("N/m", 1e3), "N/m": ("N/m", 1.0),
    "N*s/m": ("N*s/m", 1.0),
    "N/A": ("N/A", 1.0),
    "ohm": ("ohm", 1.0),
    "mH": ("H", 1e-3), "H": ("H", 1.0),
    "mm": ("m", 1e-3), "m": ("m", 1.0),
    "N": ("N", 1.0), "m/s": ("m/s", 1.0),
    "V/V": ("V/V", 1.0), "V": ("V", 1.0), "A": ("A", 1.0),
    "mV/(m/s^2)": ("V/(m/s^2)", 1e-3), "V/(m/s^2)": ("V/(m/s^2)", 1.0),
    "(m/s^2)/sqrt(Hz)": ("(m/s^2)/sqrt(Hz)", 1.0),
    "Hz": ("Hz", 1.0), "1": ("1", 1.0), "text": ("text", 1.0),
}

#: section -> key -> SI unit of every entry of data/shaker.toml (all required, no others)
HARDWARE_SCHEMA: dict[str, dict[str, str]] = {
    "exciter": {
        "name": "text", "moving_mass": "kg", "suspension_stiffness": "N/m",
        "suspension_damping": "N*s/m", "force_factor": "N/A", "coil_resistance": "ohm",
        "coil_inductance": "H", "stroke_pp": "m", "rated_force": "N", "velocity_rating": "m/s",
    },
    "amplifier": {
        "name": "text", "gain": "V/V", "output_resistance": "ohm", "voltage_limit": "V",
        "current_limit": "A",
    },
    "accelerometer": {"sensitivity": "V/(m/s^2)", "noise_density": "(m/s^2)/sqrt(Hz)"},
    "acquisition": {"sample_rate": "Hz", "antialias_order": "1", "antialias_cutoff": "1"},
}
_ENTRY_KEYS = {"value", "unit", "source", "basis", "min", "max", "reason"}
_BASES = {"datasheet, second-hand", "literature model", "derived", "estimate", "setting"}


def default_hardware_path() -> Path:
    """``data/shaker.toml`` beside the package."""
    return Path(__file__).resolve().parent.parent / "data" / "shaker.toml"


def load_hardware(path: str | Path | None = None) -> dict[str, dict[str, Any]]:
    """Read ``data/shaker.toml``: ``{section: {key: value in SI}}``.

    Unknown or missing sections and keys, entries without ``value``/``unit``/``source``/
    ``basis``, units of the wrong dimension and estimates outside their own ``min``/``max``
    are :class:`~sim.errors.InputError` naming the file, key, value and what is valid.
    """
    p = Path(path) if path is not None else default_hardware_path()
    raw = read_toml(p, "hardware file (valid: a TOML file like data/shaker.toml)")
    unknown = set(raw) - set(HARDWARE_SCHEMA)
    if unknown:
        raise InputError(f"{p}: unknown section(s) {sorted(unknown)}; valid: {sorted(HARDWARE_SCHEMA)}")
    out: dict[str, dict[str, Any]] = {}
    for sec, keys in HARDWARE_SCHEMA.items():
        entries = raw.get(sec)
        if not isinstance(entries, dict):
            raise InputError(f"{p}: missing section [{sec}]; valid keys {sorted(keys)}")
        bad = set(entries) - set(keys)
        if bad:
            raise InputError(f"{p}: unknown key(s) {sorted(bad)} in [{sec}]; valid: {sorted(keys)}")
        out[sec] = {}
        for key, si in keys.items():
            name = f"{sec}.{key}"
            e = entries.get(key)
            if not isinstance(e, dict):
                raise InputError(f"{p}: missing entry [{name}]; valid: a table with value, unit, source, basis")
            extra = set(e) - _ENTRY_KEYS
            if extra:
                raise InputError(f"{p}: [{name}] has unknown field(s) {sorted(extra)}; valid: {sorted(_ENTRY_KEYS)}")
            for req in ("value", "unit", "source", "basis"):
                if req not in e:
                    raise InputError(f"{p}: [{name}] lacks '{req}'")
            if e["basis"] not in _BASES:
                raise InputError(f"{p}: [{name}].basis = {e['basis']!r}; valid: one of {sorted(_BASES)}")
            unit = e["unit"]
            if unit not in _UNITS or _UNITS[unit][0] != si:
                ok = sorted(u for u, (s, _) in _UNITS.items() if s == si)
                raise InputError(f"{p}: [{name}].unit = {unit!r}; valid: one of {ok}")
            if si == "text":
                if not isinstance(e["value"], str):
                    raise InputError(f"{p}: [{name}].value = {e['value']!r}; valid: a string")
                out[sec][key] = e["value"]
                continue
            v = e["value"]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"{p}: [{name}].value = {v!r}; valid: a finite number in {unit}")
            lo, hi = e.get("min", -math.inf), e.get("max", math.inf)
            if not (lo <= v <= hi):
                raise InputError(f"{p}: [{name}].value = {v!r} {unit}; valid: {lo} to {hi} {unit} (its stated range)")
            out[sec][key] = float(v) * _UNITS[unit][1]
    return out


def _pos(field_: str, v: float, unit: str, allow_zero: bool = False) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{field_} = {v!r}; valid: a finite number {'>=' if allow_zero else '>'} 0 {unit}") from None
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise InputError(f"{field_} = {v!r} {unit}; valid: a finite number {'>=' if allow_zero else '>'} 0 {unit}")
    return x


@dataclass(frozen=True)
class Exciter:
    """Electro-mechanical parameters of the exciter (SI units).

    Parameters
    ----------
    moving_mass : float  Armature + table + coil mass :math:`m` (kg).
    suspension_stiffness : float  Flexure stiffness :math:`k` (N/m).
    suspension_damping : float  Mechanical suspension damping :math:`c` (N s/m).
    force_factor : float  :math:`Bl` (N/A = V s/m): force per ampere and back-EMF per m/s.
    coil_resistance : float  :math:`R` (ohm).
    coil_inductance : float  :math:`L` (H), > 0.
    stroke_pp : float  Allowed peak-to-peak table displacement (m).
    rated_force : float  Sine-peak force rating (N); information, not enforced.
    velocity_rating : float  Peak velocity rating (m/s); information, not enforced.
    name : str
    """

    moving_mass: float
    suspension_stiffness: float
    suspension_damping: float
    force_factor: float
    coil_resistance: float
    coil_inductance: float
    stroke_pp: float
    rated_force: float = math.inf
    velocity_rating: float = math.inf
    name: str = "exciter"

    def __post_init__(self) -> None:
        _pos("exciter.moving_mass", self.moving_mass, "kg")
        _pos("exciter.suspension_stiffness", self.suspension_stiffness, "N/m")
        _pos("exciter.suspension_damping", self.suspension_damping, "N*s/m", allow_zero=True)
        _pos("exciter.force_factor", self.force_factor, "N/A")
        _pos("exciter.coil_resistance", self.coil_resistance, "ohm")
        _pos("exciter.coil_inductance", self.coil_inductance, "H")
        _pos("exciter.stroke_pp", self.stroke_pp, "m")


@dataclass(frozen=True)
class Amplifier:
    """Voltage amplifier: open-circuit output :math:`g u` behind :math:`R_o`.

    Parameters
    ----------
    gain : float  Voltage gain :math:`g` (V/V).
    output_resistance : float  :math:`R_o` (ohm), >= 0.
    voltage_limit : float  Largest output voltage, peak (V).
    current_limit : float  Largest output current, peak (A).
    name : str
    """

    gain: float
    output_resistance: float
    voltage_limit: float
    current_limit: float
    name: str = "amplifier"

    def __post_init__(self) -> None:
        _pos("amplifier.gain", self.gain, "V/V")
        _pos("amplifier.output_resistance", self.output_resistance, "ohm", allow_zero=True)
        _pos("amplifier.voltage_limit", self.voltage_limit, "V")
        _pos("amplifier.current_limit", self.current_limit, "A")

    @property
    def drive_limit(self) -> float:
        """Largest drive (V peak, amplifier input) before the output voltage limit."""
        return self.voltage_limit / self.gain


#: the Shaker fields :meth:`Shaker.from_toml` takes as overrides besides the exciter's and amplifier's
_TOP = ("added_mass", "vertical", "payload_mass", "gravity")

_STATES = ["i", "z", "v"]
_INPUTS = ["u", "F_load"]
_OUTPUTS = ["accel", "vel", "disp", "current"]


@dataclass(frozen=True)
class Shaker:
    """An exciter on its amplifier, with an optional mass rigidly added to the table.

    Parameters
    ----------
    exciter : Exciter
    amplifier : Amplifier
    added_mass : float  Mass rigidly fixed to the table and moved with it (kg): a fixture,
        or a specimen's instantaneous mass (see :mod:`rig.specimen`).  Default 0.
    vertical : bool  Table axis vertical (gravity sags the flexures under the payload).
    payload_mass : float  Mass whose weight rests on the table (kg), for the static sag
        :math:`M_p g / k` in the stroke check only; the dynamics are about equilibrium.
    gravity : float  g of the static sag (m/s^2); default the model's (:func:`model_gravity`, the
        input ``gravity``), so the rig and the specimen share one gravity.

    Use :meth:`from_toml` for the data-file shaker.
    """

    exciter: Exciter
    amplifier: Amplifier
    added_mass: float = 0.0
    vertical: bool = True
    payload_mass: float = 0.0
    gravity: float = field(default_factory=model_gravity)

    def __post_init__(self) -> None:
        _pos("added_mass", self.added_mass, "kg", allow_zero=True)
        _pos("payload_mass", self.payload_mass, "kg", allow_zero=True)
        _pos("gravity", self.gravity, "m/s^2")

    # ---- construction
    @classmethod
    def from_toml(cls, path: str | Path | None = None, **overrides: Any) -> "Shaker":
        """The shaker of ``data/shaker.toml``.

        ``overrides`` replace single parameters by name, e.g. ``voltage_limit=5.0`` or
        ``suspension_damping=10.0`` (exciter and amplifier fields, ``added_mass``,
        ``vertical``, ``payload_mass``, ``gravity``: m/s^2, default the model's); an unknown name
        is an :class:`InputError`.
        """
        hw = load_hardware(path)
        ex = dict(hw["exciter"])
        am = dict(hw["amplifier"])
        top: dict[str, Any] = {}
        ex_fields = set(Exciter.__dataclass_fields__)
        am_fields = set(Amplifier.__dataclass_fields__) - {"name"}
        for k, v in overrides.items():
            if k in _TOP:
                top[k] = v
            elif k in am_fields:
                am[k] = v
            elif k in ex_fields:
                ex[k] = v
            else:
                valid = sorted(ex_fields | am_fields | set(_TOP))
                raise InputError(f"Shaker.from_toml: unknown override {k!r}; valid: {valid}")
        return cls(Exciter(**ex), Amplifier(**am), **top)

    def with_load(self, added_mass: float = 0.0, payload_mass: float | None = None) -> "Shaker":
        """A copy with ``added_mass`` on the table (and ``payload_mass``, default the same)."""
        return replace(self, added_mass=added_mass,
                       payload_mass=added_mass if payload_mass is None else payload_mass)

    # ---- derived numbers
    @property
    def mass(self) -> float:
        """Moving mass of the model :math:`m` = armature + ``added_mass`` (kg)."""
        return self.exciter.moving_mass + self.added_mass

    @property
    def loop_resistance(self) -> float:
        """:math:`R_t = R + R_o` (ohm)."""
        return self.exciter.coil_resistance + self.amplifier.output_resistance

    @property
    def suspension_frequency_hz(self) -> float:
        """:math:`\\sqrt{k/m}/2\\pi` with the model's moving mass (Hz)."""
        return math.sqrt(self.exciter.suspension_stiffness / self.mass) / (2 * math.pi)

    @property
    def static_sag(self) -> float:
        """Static table offset from the stroke centre under the payload (m, <= 0: downwards)."""
        if not self.vertical:
            return 0.0
        return -self.payload_mass * self.gravity / self.exciter.suspension_stiffness

    # ---- python-control objects
    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``A, B, C, D`` of the continuous model (states i, z, v; inputs u, F; outputs a, v, z, i)."""
        e, g = self.exciter, self.amplifier.gain
        L, Rt, Bl, k, c, m = (e.coil_inductance, self.loop_resistance, e.force_factor,
                              e.suspension_stiffness, e.suspension_damping, self.mass)
        A = np.array([[-Rt / L, 0.0, -Bl / L],
                      [0.0, 0.0, 1.0],
                      [Bl / m, -k / m, -c / m]])
        B = np.array([[g / L, 0.0],
                      [0.0, 0.0],
                      [0.0, 1.0 / m]])
        C = np.array([[Bl / m, -k / m, -c / m],
                      [0.0, 0.0, 1.0],
                      [0.0, 1.0, 0.0],
                      [1.0, 0.0, 0.0]])
        D = np.array([[0.0, 1.0 / m],
                      [0.0, 0.0],
                      [0.0, 0.0],
                      [0.0, 0.0]])
        return A, B, C, D

    def state_space(self) -> control.StateSpace:
        """Continuous state-space model.

        Inputs ``u`` (drive, V at the amplifier input) and ``F_load`` (force on the table, N);
        outputs ``accel`` (m/s^2), ``vel`` (m/s), ``disp`` (m), ``current`` (A);
        states ``i``, ``z``, ``v``.
        """
        A, B, C, D = self.matrices()
        return control.ss(A, B, C, D, inputs=_INPUTS, outputs=_OUTPUTS, states=_STATES,
                          name="shaker")

    def coupled_state_space(self, specimen: Any) -> control.StateSpace:
        """Shaker with a linear specimen on the table, as one state-space model.

        ``specimen`` must offer ``state_space()`` (input base acceleration; outputs
        ``reaction`` and ``response``) and ``instantaneous_mass`` (kg), like
        :class:`rig.specimen.LinearSpecimen`.  The instantaneous mass is lumped into the
        table (so the interconnection has no algebraic loop) and the rest of the reaction
        closes the loop through :func:`control.interconnect`.

        Inputs ``u`` (V); outputs ``accel``, ``vel``, ``disp``, ``current`` (table, coil),
        ``response`` (m/s^2, the specimen's response channel) and ``reaction``
        (N, force of the specimen on the table).
        """
        if not hasattr(specimen, "state_space") or not hasattr(specimen, "instantaneous_mass"):
            raise InputError(f"specimen = {type(specimen).__name__}: valid: a linear specimen with "
                             "state_space() and instantaneous_mass (rig.specimen.LinearSpecimen)")
        m0 = float(specimen.instantaneous_mass)
        sh = replace(self, added_mass=self.added_mass + m0).state_space()
        sp = specimen.state_space()
        # F_rest = reaction + m0 * a: the part without feedthrough from a
        n = sp.nstates
        Dsp = np.asarray(sp.D, dtype=float)
        rest = control.ss(sp.A, sp.B, np.asarray(sp.C)[[0], :], Dsp[[0], :] + m0,
                          inputs=["a_base"], outputs=["F_rest"],
                          states=[f"q{j}" for j in range(n)], name="specimen")
        resp = control.ss(sp.A, sp.B, np.asarray(sp.C), Dsp, inputs=["a_base"],
                          outputs=["reaction", "response"],
                          states=[f"q{j}" for j in range(n)], name="specimen_out")
        if abs(float(rest.D[0, 0])) > 1e-12 * max(1.0, m0):
            raise InputError("specimen reaction feedthrough is not -instantaneous_mass; "
                             f"got D = {float(Dsp[0, 0])!r}, instantaneous_mass = {m0!r}")
        sys = control.interconnect(
            [sh, rest],
            connections=[["shaker.F_load", "specimen.F_rest"], ["specimen.a_base", "shaker.accel"]],
            inplist=["shaker.u"], inputs=["u"],
            outlist=["shaker.accel", "shaker.vel", "shaker.disp", "shaker.current"],
            outputs=["accel", "vel", "disp", "current"], name="rig")
        # response and reaction outputs: functions of the specimen states and the table accel
        A, B, C, D = (np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))
        ca, da = C[[0], :], D[[0], :]
        # the interconnect orders states shaker first, then specimen
        Cq = np.zeros((2, A.shape[0]))
        Cq[:, 3:] = np.asarray(resp.C)
        C2 = (Cq + np.asarray(resp.D) @ ca)[::-1]     # rows: response, reaction
        D2 = (np.asarray(resp.D) @ da)[::-1]
        return control.ss(A, B, np.vstack([C, C2]), np.vstack([D, D2]), inputs=["u"],
                          outputs=_OUTPUTS + ["response", "reaction"],
                          states=_STATES + [f"q{j}" for j in range(n)], name="rig")

    def tf_voltage_to_accel(self, specimen: Any = None) -> control.TransferFunction:
        """Transfer function drive ``u`` (V, amplifier input) -> table acceleration (m/s^2).

        Bare (``specimen=None``): the closed form
        :math:`g\\,Bl\\,s^2 / ((Ls + R_t)(ms^2 + cs + k) + Bl^2 s)`.  With a linear specimen
        attached: ``control.ss2tf`` of :meth:`coupled_state_space` (inspect it; for numbers
        prefer the state-space model, the polynomial form loses digits at high order).
        """
        if specimen is None:
            e, g = self.exciter, self.amplifier.gain
            L, Rt, Bl = e.coil_inductance, self.loop_resistance, e.force_factor
            m, c, k = self.mass, e.suspension_damping, e.suspension_stiffness
            # g Bl s^2 / ((L s + Rt)(m s^2 + c s + k) + Bl^2 s)
            den = np.polyadd(np.polymul([L, Rt], [m, c, k]), [Bl * Bl, 0.0])
            return control.tf([g * Bl, 0.0, 0.0], den, inputs=["u"], outputs=["accel"], name="shaker")
        return control.ss2tf(self.coupled_state_space(specimen)[0, 0])

    def frequency_response(self, frequency_hz: Any, specimen: Any = None,
                           output: str = "accel") -> np.ndarray:
        """Complex response per volt of drive at ``frequency_hz`` for one output."""
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        sys = self.state_space() if specimen is None else self.coupled_state_space(specimen)
        names = list(sys.output_labels)
        if output not in names:
            raise InputError(f"output = {output!r}; valid: one of {names}")
        j = names.index(output)
        resp = sys[j, 0](2j * np.pi * f)
        return np.asarray(resp).reshape(-1)

    def discretise(self, dt: float, n_sub: int = 1, drive_filter: "DriveFilter | None" = None,
                   ledger: bool = True) -> "DiscreteShaker":
        """Exact zero-order-hold discretisation (``control.c2d``) for the co-simulation.

        ``drive_filter``: the DAC's reconstruction filter ahead of the amplifier (see
        :class:`DriveFilter`; the test drivers use one, bare ``discretise`` does not).
        """
        return DiscreteShaker(self, dt, n_sub, ledger=ledger, drive_filter=drive_filter)


@dataclass
class ShakerLedger:
    """Energy integrals of the shaker since the last reset (J), exact for held inputs.

    ``source``: work of the amplifier's voltage source :math:`\\int g u i\\,dt`;
    ``heat``: :math:`\\int R_t i^2 dt` (coil + amplifier output resistance);
    ``suspension``: :math:`\\int c v^2 dt`; ``load``: work of the load force on the table
    :math:`\\int F v\\,dt` (negative when the table works on the specimen);
    ``stored0``: stored energy at the reset.
    """

    source: float = 0.0
    heat: float = 0.0
    suspension: float = 0.0
    load: float = 0.0
    stored0: float = 0.0

    def residual(self, stored_now: float) -> float:
        """source + load - heat - suspension - (stored_now - stored0): zero if the ledger closes."""
        return self.source + self.load - self.heat - self.suspension - (stored_now - self.stored0)


@dataclass(frozen=True)
class DriveFilter:
    """Reconstruction (smoothing) filter between the controller's DAC and the amplifier.

    A Butterworth low-pass of order ``order`` at ``cutoff_fraction`` x the DAC rate (the
    co-simulation rate ``1/dt``), analog (``scipy.signal.butter(analog=True)``), unity DC gain.

    Why it is modelled: the DAC holds each drive sample for one step.  Below its suspension
    resonance the shaker is stiffness-controlled (:math:`a/u \\propto \\omega^2`), but the
    steps of the staircase reach the table through the mass line
    (:math:`a/u \\to g\\,Bl/(R_t m)`), so an unfiltered staircase puts a ripple at the
    sample rate into the table acceleration that is as large as the signal itself at
    8 Hz and 2 kHz sampling (ratio about :math:`k\\,\\Delta t/(m\\,\\omega)`).  The default
    (order 4 at 0.1 x the rate) attenuates the staircase by about 80 dB at the sample rate
    and delays a 12 Hz drive by about 0.15 rad; the loop controls amplitude, not phase.
    """

    order: int = 4
    cutoff_fraction: float = 0.1

    def __post_init__(self) -> None:
        if isinstance(self.order, bool) or int(self.order) != self.order or not (1 <= self.order <= 8):
            raise InputError(f"drive filter order = {self.order!r}; valid: an integer 1 to 8")
        if not (0.0 < self.cutoff_fraction < 0.5):
            raise InputError(f"drive filter cutoff_fraction = {self.cutoff_fraction!r}; valid: between 0 and 0.5 "
                             "(a fraction of the DAC rate)")

    def state_space(self, rate: float) -> control.StateSpace:
        """Continuous model, input ``u_dac`` (V), output ``u`` (V), for a DAC at ``rate`` (Hz).

        A cascade of normalised second-order sections (states :math:`y` and
        :math:`\\dot y/\\omega_c`), so the states stay of the order of the drive: the
        controllable canonical form of ``scipy.signal`` carries :math:`\\omega_c^n` and spoils
        the energy integrals.
        """
        n = int(self.order)
        wc = 2 * np.pi * self.cutoff_fraction * rate
        blocks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        for k in range(n // 2):
            zeta = -math.cos(math.pi * (2 * k + n + 1) / (2 * n))   # Butterworth pole pair damping
            blocks.append((wc * np.array([[0.0, 1.0], [-1.0, -2.0 * zeta]]),
                           np.array([0.0, wc]), np.array([1.0, 0.0])))
        if n % 2:
            blocks.append((np.array([[-wc]]), np.array([wc]), np.array([1.0])))
        N = sum(b[0].shape[0] for b in blocks)
        A = np.zeros((N, N))
        B = np.zeros((N, 1))
        j = 0
        prev_out: tuple[int, np.ndarray] | None = None
        for Ak, Bk, Ck in blocks:
            m = Ak.shape[0]
            A[j:j + m, j:j + m] = Ak
            if prev_out is None:
                B[j:j + m, 0] = Bk
            else:
                i0, c = prev_out
                A[j:j + m, i0:i0 + c.size] += np.outer(Bk, c)
            prev_out = (j, Ck)
            j += m
        C = np.zeros((1, N))
        i0, c = prev_out
        C[0, i0:i0 + c.size] = c
        return control.ss(A, B, C, np.zeros((1, 1)), inputs=["u_dac"], outputs=["u"], name="drive_filter")


class DiscreteShaker:
    """The shaker discretised with an exact zero-order hold, stepped one control step at a time.

    Inputs are held over each substep of length ``dt / n_sub``: the drive sample as the DAC
    outputs it (into the optional :class:`DriveFilter`, whose states are then part of the
    model) and the load force as the co-simulation passes it.  The discretisation is
    ``control.c2d(..., method="zoh")`` of the continuous (filter +) shaker, exact for held
    inputs.  :meth:`step` advances one control step, checks the limits and returns the
    table's mean acceleration over each substep (``(v_end - v_start) / h``, which keeps
    velocity increments exact for the specimen).

    The energy ledger is exact for the held inputs: each integral of a quadratic form of
    ``[x; u; F]`` over a substep is ``w^T W w`` with ``W`` from Van Loan's block matrix
    exponential (C. F. Van Loan, IEEE TAC 23 (1978) 395-404).

    Attributes
    ----------
    x : ndarray (3,)  Shaker state ``[i, z, v]`` (the filter's states are in ``x_full``).
    frequency_hz : float  Set by the caller for limit messages.
    time_s : float  Advanced by :meth:`step`.
    """

    def __init__(self, shaker: Shaker, dt: float, n_sub: int = 1, ledger: bool = True,
                 drive_filter: DriveFilter | None = None):
        self.shaker = shaker
        self.dt = _pos("dt", dt, "s")
        if isinstance(n_sub, bool) or int(n_sub) != n_sub or n_sub < 1:
            raise InputError(f"n_sub = {n_sub!r}; valid: an integer >= 1")
        self.n_sub = int(n_sub)
        self.h = self.dt / self.n_sub
        self.drive_filter = drive_filter
        sh_c = shaker.state_space()
        if drive_filter is None:
            sysc = sh_c
            nf = 0
            cf = np.zeros((1, 0))
        else:
            filt = drive_filter.state_space(1.0 / self.dt)
            nf = filt.nstates
            Af, Bf, Cf = (np.asarray(filt.A), np.asarray(filt.B), np.asarray(filt.C))
            A0, B0, C0, D0 = (np.asarray(m) for m in (sh_c.A, sh_c.B, sh_c.C, sh_c.D))
            A = np.block([[Af, np.zeros((nf, 3))], [B0[:, [0]] @ Cf, A0]])
            B = np.block([[Bf, np.zeros((nf, 1))], [np.zeros((3, 1)), B0[:, [1]]]])
            C = np.hstack([D0[:, [0]] @ Cf, C0])
            D = np.hstack([np.zeros((4, 1)), D0[:, [1]]])
            sysc = control.ss(A, B, C, D, inputs=["u_dac", "F_load"], outputs=_OUTPUTS,
                              states=[f"f{j}" for j in range(nf)] + _STATES, name="shaker")
            cf = Cf
        self.nf = nf
        self._cf = np.asarray(cf, dtype=float).reshape(-1)
        self.sysc = sysc
        sysd = control.c2d(sysc, self.h, method="zoh")
        self.Ad = np.asarray(sysd.A, dtype=float)
        self.Bd = np.asarray(sysd.B, dtype=float)
        self.C = np.asarray(sysc.C, dtype=float)
        self.D = np.asarray(sysc.D, dtype=float)
        self.sys = sysd
        e, a = shaker.exciter, shaker.amplifier
        self._g = a.gain
        self._vmax = a.voltage_limit
        self._imax = a.current_limit
        self._half = 0.5 * e.stroke_pp
        self._sag = shaker.static_sag
        self._L, self._m, self._k = e.coil_inductance, shaker.mass, e.suspension_stiffness
        self.ledger_on = bool(ledger)
        if self.ledger_on:
            self._W = self._ledger_matrices()
        self.x_full = np.zeros(nf + 3)
        self.time_s = 0.0
        self.frequency_hz = math.nan
        self.ledger = ShakerLedger()
        self.x_min = math.inf
        self.x_max = -math.inf
        self.i_peak = 0.0

    @property
    def x(self) -> np.ndarray:
        """Shaker state ``[i, z, v]`` (A, m, m/s)."""
        return self.x_full[self.nf:]

    def amplifier_input(self, u_dac: float = 0.0) -> float:
        """Drive at the amplifier input now (V): the filter output, or ``u_dac`` without a filter."""
        return float(self._cf @ self.x_full[:self.nf]) if self.nf else float(u_dac)

    def _ledger_matrices(self) -> dict[str, np.ndarray]:
        A = np.asarray(self.sysc.A, dtype=float)
        B = np.asarray(self.sysc.B, dtype=float)
        nx = A.shape[0]
        nf = self.nf
        n = nx + 2
        Abar = np.zeros((n, n))
        Abar[:nx, :nx], Abar[:nx, nx:] = A, B
        sh = self.shaker
        ii, iv, iu, iF = nf, nf + 2, nx, nx + 1
        Q = {k: np.zeros((n, n)) for k in ("source", "heat", "suspension", "load")}
        g = sh.amplifier.gain
        if nf:   # source power g * (Cf xf) * i
            Q["source"][ii, :nf] += 0.5 * g * self._cf
            Q["source"][:nf, ii] += 0.5 * g * self._cf
        else:
            Q["source"][ii, iu] = Q["source"][iu, ii] = 0.5 * g
        Q["heat"][ii, ii] = sh.loop_resistance
        Q["suspension"][iv, iv] = sh.exciter.suspension_damping
        Q["load"][iv, iF] = Q["load"][iF, iv] = 0.5
        W = {}
        for k, q in Q.items():
            M = np.zeros((2 * n, 2 * n))
            M[:n, :n] = -Abar.T
            M[:n, n:] = q
            M[n:, n:] = Abar
            E = expm(M * self.h)
            Wk = E[n:, n:].T @ E[:n, n:]
            W[k] = 0.5 * (Wk + Wk.T)
        return W

    # ---- state
    def reset(self, x: np.ndarray | None = None) -> None:
        """Zero (or set, shaker part ``[i, z, v]``) the state; zero time, ledger and trackers."""
        self.x_full = np.zeros(self.nf + 3)
        if x is not None:
            self.x_full[self.nf:] = np.asarray(x, dtype=float)
        self.time_s = 0.0
        self.ledger = ShakerLedger(stored0=self.stored_energy())
        self.reset_peaks()

    def reset_peaks(self) -> None:
        """Restart the displacement range and peak current trackers."""
        self.x_min, self.x_max, self.i_peak = math.inf, -math.inf, 0.0

    def stored_energy(self) -> float:
        """:math:`\tfrac12 L i^2 + \tfrac12 m v^2 + \tfrac12 k z^2` (J)."""
        i, z, v = self.x
        return 0.5 * (self._L * i * i + self._m * v * v + self._k * z * z)

    def outputs(self, u_dac: float = 0.0, f_load: float = 0.0) -> np.ndarray:
        """``[accel, vel, disp, current]`` now, for inputs ``u_dac`` (V) and ``f_load`` (N)."""
        return self.C @ self.x_full + self.D @ np.array([u_dac, f_load])

    def accel(self, f_load: float = 0.0) -> float:
        """Table acceleration now (m/s^2) for the load force ``f_load`` (N)."""
        return float(self.C[0] @ self.x_full + self.D[0, 1] * f_load)

    # ---- stepping
    def step(self, u: float, f_load: float = 0.0) -> np.ndarray:
        """Advance one control step with drive sample ``u`` (V) and load force ``f_load`` (N) held.

        Returns the mean table acceleration over each substep, shape ``(n_sub,)`` (m/s^2).
        Raises :class:`ShakerLimitError` if the amplifier voltage (gain x amplifier input),
        the coil current or the table excursion (static sag included) leave their limits.
        """
        w = np.array([u, f_load])
        a = np.empty(self.n_sub)
        x = self.x_full
        nf = self.nf
        Ad, Bu = self.Ad, self.Bd @ w
        iv = nf + 2
        for j in range(self.n_sub):
            if self.ledger_on:
                z = np.concatenate([x, w])
                L = self.ledger
                L.source += z @ self._W["source"] @ z
                L.heat += z @ self._W["heat"] @ z
                L.suspension += z @ self._W["suspension"] @ z
                L.load += z @ self._W["load"] @ z
            xn = Ad @ x + Bu
            a[j] = (xn[iv] - x[iv]) / self.h
            x = xn
        self.x_full = x
        self.time_s += self.dt
        uin = float(self._cf @ x[:nf]) if nf else float(u)
        vout = self._g * uin
        if abs(vout) > self._vmax:
            raise ShakerLimitError("amplifier voltage", abs(vout), self._vmax, "V",
                                   self.frequency_hz, self.time_s,
                                   detail=f"drive {abs(uin):.4g} V x gain {self._g:g}")
        i, z = abs(x[nf]), x[nf + 1] + self._sag
        if i > self.i_peak:
            self.i_peak = i
        if z < self.x_min:
            self.x_min = z
        if z > self.x_max:
            self.x_max = z
        if i > self._imax:
            raise ShakerLimitError("amplifier current", i, self._imax, "A",
                                   self.frequency_hz, self.time_s)
        if abs(z) > self._half:
            raise ShakerLimitError("stroke", 2.0 * abs(z) * 1e3, 2.0 * self._half * 1e3, "mm",
                                   self.frequency_hz, self.time_s,
                                   detail=(f"table {z * 1e3:+.3f} mm from the stroke centre, static sag "
                                           f"{self._sag * 1e3:+.3f} mm; value and limit as peak-to-peak "
                                           "equivalents"))
        return a
