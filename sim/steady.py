"""Steady-state rules of a harmonically driven run: when to stop, from the per-cycle response.

Each cycle k gives the complex drive-frequency component of the response over that cycle,
``z_k = (2/n) Σ x (sin ωt + i cos ωt)`` (m): amplitude ``|z_k|``, phase ``arg z_k``. Two rules:

* ``flat`` (the former default): the per-cycle amplitudes ``|z_k|`` over a window of
  ``window_tau`` decay times all lie within ``rtol`` of their mean. A slow beat cannot pass for steady
  state, but a persistent modulation of the steady response (a bed that settles into a
  quasi-periodic motion: ±1–2 % near the TMPD's first peak) keeps the rule from ever passing until it
  happens to fall below ``rtol``.
* ``phasor``: the mean phasors of the last two blocks of ``B`` cycles, ``z̄_1`` and ``z̄_0``, bound the
  transient that remains. A transient of the linear structure decays in each cycle by ``μ`` with
  ``|μ| <= exp(-1/τ_c)`` (τ_c the slowest decay time in cycles) and turns at any rate (a beat):
  ``z_k = z_ss + c μ^k``. Then ``z̄_1 - z̄_0 = e_1 (1 - μ^-B)`` with ``e_1 = z̄_1 - z_ss``, and
  ``|1 - μ^-B| >= |μ|^-B - 1``, so ``|e_1| <= |z̄_1 - z̄_0| / (exp(B/τ_c) - 1)``. The run is steady when
  that bound is within ``rtol`` of ``|z̄_1|``; the amplitude is ``|z̄_1|``, an average over the block,
  so a modulation faster than the block averages out instead of blocking the verdict. With three
  blocks the ratio of successive differences measures ``r = μ^B`` itself, and the error is exactly
  ``|z̄_1 - z̄_0| |r| / |1 - r|`` for one mode; the smaller of the two factors is used (the measured
  one is also what lets a beating transient, for which the worst case is pessimistic, pass).
  Exact for one decaying mode at any beat frequency; an estimate, not a bound, for several modes or
  where the run-to-run scatter of the DEM dominates the differences.
"""
from __future__ import annotations

import math

import numpy as np

RULES = ("flat", "phasor")


def block_cycles(tau_cycles: float, block_tau: float, min_cycles: int) -> int:
    """Cycles per block: ``block_tau`` decay times (``tau_cycles`` cycles each), at least ``min_cycles``."""
    if not math.isfinite(tau_cycles):
        return int(min_cycles)
    return max(int(min_cycles), int(math.ceil(block_tau * tau_cycles - 1e-9)))


def phasor_bound(z: np.ndarray, B: int, tau_cycles: float) -> float:
    """Estimate of ``|z̄_1 - z_ss|`` from the last blocks of ``B`` cycles of ``z`` (module docstring);
    ``inf`` with fewer than ``2 B`` cycles or an undamped structure."""
    if len(z) < 2 * B or not math.isfinite(tau_cycles):
        return math.inf
    z1 = np.mean(z[-B:])
    z0 = np.mean(z[-2 * B:-B])
    factor = 1.0 / math.expm1(B / tau_cycles)  # the worst case over beat frequencies
    if len(z) >= 3 * B and z0 != np.mean(z[-3 * B:-2 * B]):
        r = (z1 - z0) / (z0 - np.mean(z[-3 * B:-2 * B]))  # = mu^B for one mode
        if abs(r) < 1.0:
            factor = min(factor, abs(r) / abs(1.0 - r))
    return abs(z1 - z0) * factor


def phasor_steady(z: np.ndarray, B: int, tau_cycles: float, rtol: float) -> bool:
    """The ``phasor`` rule: the remaining transient's bound is within ``rtol`` of the last block's amplitude."""
    bound = phasor_bound(z, B, tau_cycles)
    return math.isfinite(bound) and bound <= rtol * abs(np.mean(z[-B:]))


def flat_steady(amps: np.ndarray, window: int, rtol: float) -> bool:
    """The ``flat`` rule: the last ``window`` per-cycle amplitudes all lie within ``rtol`` of their mean."""
    if len(amps) < window:
        return False
    last = np.asarray(amps[-window:])
    return bool(np.all(np.abs(last - last.mean()) <= rtol * last.mean()))
