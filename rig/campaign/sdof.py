"""Closed-form reference tasks: a damped linear oscillator under a harmonic force.

These exercise the campaign runner before the coupled simulator exists, and
serve as the 1-DOF reference values of the test suite.  For

.. math::  m\\ddot x + c\\dot x + k x = F\\cos(\\omega t),\\qquad c = 2\\zeta\\sqrt{k m},

the steady state is :math:`x = X\\cos(\\omega t - \\varphi)` with

.. math::  X = \\frac{F}{\\sqrt{(k - m\\omega^2)^2 + (c\\omega)^2}},\\qquad
           \\varphi = \\operatorname{atan2}(c\\omega,\\; k - m\\omega^2) \\in [0, \\pi].

Task kinds registered here (import ``rig.campaign.sdof`` or name
``task = "rig.campaign.sdof:sdof_frf"``):

``sdof_frf``
    One frequency point: amplitude, phase and acceleration amplitude.
``sdof_peak``
    Peak search in a band ``[f_lo_hz, f_hi_hz]``: the resonant peak frequency
    and amplitude (closed form :math:`\\omega_r = \\omega_n\\sqrt{1 - 2\\zeta^2}`,
    :math:`X_r = F / (2 k \\zeta \\sqrt{1 - \\zeta^2})` for :math:`\\zeta < 1/\\sqrt2`).

Both accept ``sleep_s`` (s, default 0): a pause before returning, used only
by the runner's kill-and-resume test to keep points in flight.
"""
from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import minimize_scalar

from tmpd.sim.errors import InputError, require_positive

from .tasks import check_keys, register_task

_COMMON = ("mass_kg", "stiffness_n_per_m", "damping_ratio", "force_n")
FRF_INPUTS = _COMMON + ("frequency_hz", "noise_rel", "sleep_s")
PEAK_INPUTS = _COMMON + ("f_lo_hz", "f_hi_hz", "xtol_hz", "sleep_s")


def amplitude_phase(mass_kg: float, stiffness_n_per_m: float, damping_ratio: float,
                    force_n: float, frequency_hz: float) -> tuple[float, float]:
    """Steady-state displacement amplitude and phase lag of a damped oscillator.

    Parameters
    ----------
    mass_kg : float  Mass (kg).
    stiffness_n_per_m : float  Stiffness (N/m).
    damping_ratio : float  Viscous damping ratio :math:`\\zeta` (-).
    force_n : float  Force amplitude (N).
    frequency_hz : float  Forcing frequency (Hz).

    Returns
    -------
    (float, float)
        Amplitude :math:`X` (m) and phase lag :math:`\\varphi` (rad, in [0, pi]).
    """
    w = 2.0 * math.pi * frequency_hz
    c = 2.0 * damping_ratio * math.sqrt(stiffness_n_per_m * mass_kg)
    re = stiffness_n_per_m - mass_kg * w * w
    im = c * w
    return force_n / math.hypot(re, im), math.atan2(im, re)


def _nonnegative(field: str, value, unit: str = "", upper: float = math.inf) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{field} = {value!r}: valid: a number >= 0 {unit}".rstrip()) from None
    if isinstance(value, bool) or not (0.0 <= v <= upper):
        rng = f">= 0 {unit}".rstrip() if upper == math.inf else f"0 to {upper:g} {unit}".rstrip()
        raise InputError(f"{field} = {value!r}: valid: {rng}")
    return v


def _check_common(point: dict, allowed: tuple[str, ...], required: tuple[str, ...]) -> None:
    inputs = {k: v for k, v in point.items() if k != "fidelity"}
    check_keys("", inputs, allowed, required=required)
    check_keys("fidelity", point.get("fidelity", {}), ())
    require_positive("mass_kg", point["mass_kg"], "kg")
    require_positive("stiffness_n_per_m", point["stiffness_n_per_m"], "N/m")
    require_positive("force_n", point["force_n"], "N")
    _nonnegative("damping_ratio", point["damping_ratio"])
    _nonnegative("sleep_s", point.get("sleep_s", 0.0), "s", upper=3600.0)


def validate_frf(point: dict) -> None:
    """Validate an ``sdof_frf`` point; :class:`InputError` names the key."""
    _check_common(point, FRF_INPUTS, _COMMON + ("frequency_hz",))
    require_positive("frequency_hz", point["frequency_hz"], "Hz")
    _nonnegative("noise_rel", point.get("noise_rel", 0.0), upper=1.0)


def validate_peak(point: dict) -> None:
    """Validate an ``sdof_peak`` point; :class:`InputError` names the key."""
    _check_common(point, PEAK_INPUTS, _COMMON + ("f_lo_hz", "f_hi_hz"))
    lo = require_positive("f_lo_hz", point["f_lo_hz"], "Hz")
    hi = require_positive("f_hi_hz", point["f_hi_hz"], "Hz")
    if hi <= lo:
        raise InputError(f"f_hi_hz = {point['f_hi_hz']!r} Hz: valid: > f_lo_hz = {point['f_lo_hz']!r} Hz")
    require_positive("xtol_hz", point.get("xtol_hz", 1e-6), "Hz")


@register_task("sdof_frf", validate=validate_frf)
def sdof_frf(point: dict, seed: int) -> dict:
    """One FRF point of a damped oscillator.

    Inputs (``point``): ``mass_kg`` (kg), ``stiffness_n_per_m`` (N/m),
    ``damping_ratio`` (-), ``force_n`` (N), ``frequency_hz`` (Hz), optional
    ``noise_rel`` (-, std of a relative Gaussian error on the amplitude drawn
    from ``seed``, default 0) and ``sleep_s`` (s).

    Returns
    -------
    dict
        ``frequency_hz`` (Hz), ``amplitude_m`` (m), ``phase_rad`` (rad),
        ``acceleration_m_s2`` (m/s^2, :math:`\\omega^2 X`).
    """
    x, phi = amplitude_phase(point["mass_kg"], point["stiffness_n_per_m"], point["damping_ratio"],
                             point["force_n"], point["frequency_hz"])
    noise = float(point.get("noise_rel", 0.0))
    if noise > 0.0:
        x *= 1.0 + noise * float(np.random.default_rng(seed).standard_normal())
    sleep = float(point.get("sleep_s", 0.0))
    if sleep > 0.0:
        time.sleep(sleep)
    w = 2.0 * math.pi * float(point["frequency_hz"])
    return {"frequency_hz": float(point["frequency_hz"]), "amplitude_m": x, "phase_rad": phi,
            "acceleration_m_s2": w * w * x}


@register_task("sdof_peak", validate=validate_peak)
def sdof_peak(point: dict, seed: int) -> dict:
    """Search the resonant peak of a damped oscillator within ``[f_lo_hz, f_hi_hz]``.

    Bounded scalar minimisation of :math:`-X(f)` (scipy, tolerance ``xtol_hz``,
    default 1e-6 Hz).  Deterministic: ``seed`` is unused.

    Returns
    -------
    dict
        ``peak_frequency_hz`` (Hz), ``peak_amplitude_m`` (m), ``evaluations``.
    """

    args = (point["mass_kg"], point["stiffness_n_per_m"], point["damping_ratio"], point["force_n"])
    res = minimize_scalar(lambda f: -amplitude_phase(*args, f)[0], method="bounded",
                          bounds=(float(point["f_lo_hz"]), float(point["f_hi_hz"])),
                          options={"xatol": float(point.get("xtol_hz", 1e-6))})
    sleep = float(point.get("sleep_s", 0.0))
    if sleep > 0.0:
        time.sleep(sleep)
    return {"peak_frequency_hz": float(res.x), "peak_amplitude_m": float(-res.fun),
            "evaluations": int(res.nfev)}
