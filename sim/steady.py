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
  where the run-to-run scatter of the DEM dominates the differences, hence the persistence
  :class:`PhasorRule` asks for.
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


def flat_window(tau_cycles: float, window_tau: float, min_cycles: int) -> int:
    """The flat rule's window: ``window_tau`` decay times (``tau_cycles`` cycles each, capped at 1e6
    cycles for an undamped mode), at least ``min_cycles``."""
    return max(int(min_cycles), int(math.ceil(min(window_tau * tau_cycles, 1e6))))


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


class PhasorRule:
    """The ``phasor`` rule, fed one cycle's phasor at a time (:meth:`add`).

    A verdict needs the test to hold at ``persist`` consecutive cycles (half a block): a modulation
    of the steady response can make two block means agree by chance for a cycle or two. On the worst
    record tried (from rest, a 24-cycle decay time, a ±1.5 % modulation of period 6.5 cycles that
    never decays; blocks of 0.3 decay times, 8 cycles) a single passing check stops 3.0 % low, half a
    block of them 1.2 % low, a whole block 0.1 %; with a beat of 0.05-0.09 rad per cycle, within
    0.8 % for half a block (``tests/test_steady.py``). On the benchmark's real records, where the
    modulation decays, half a block keeps every amplitude within 0.22 % (README, ``tmpd bench
    steady``). The same persistence guards ``stop_below``, the peak search's pruning.
    """

    def __init__(self, block: int, tau_cycles: float, rtol: float, min_cycles: int = 1):
        self.block, self.tau_cycles, self.rtol, self.min_cycles = int(block), float(tau_cycles), float(rtol), int(min_cycles)
        self.persist = max(1, int(math.ceil(self.block / 2)))
        self.z: list[complex] = []
        self._ok = self._below = 0

    @property
    def amplitude(self) -> float:
        """The last block's mean amplitude (m)."""
        return abs(np.mean(self.z[-self.block:])) if self.z else math.nan

    def add(self, z: complex, stop_below: float | None = None) -> str | None:
        """Add one cycle's phasor; ``"steady"``, ``"below"`` (surely stays below ``stop_below``) or None."""
        self.z.append(complex(z))
        if len(self.z) < self.min_cycles:
            return None
        bound = phasor_bound(np.asarray(self.z), self.block, self.tau_cycles)
        a = self.amplitude
        ok = bound <= self.rtol * a
        below = not ok and stop_below is not None and a + bound < stop_below
        self._ok = self._ok + 1 if ok else 0
        self._below = self._below + 1 if below else 0
        if self._ok >= self.persist:
            return "steady"
        if self._below >= self.persist:
            return "below"
        return None


def replay(z, block: int, tau_cycles: float, rtol: float, min_cycles: int = 1) -> tuple[int, bool, float]:
    """The phasor rule over a whole record: (cycles to the verdict or the record's length, steady,
    amplitude it reports)."""
    rule = PhasorRule(block, tau_cycles, rtol, min_cycles)
    for n, zk in enumerate(z, 1):
        if rule.add(zk) == "steady":
            return n, True, rule.amplitude
    return len(z), False, rule.amplitude


def flat_steady(amps: np.ndarray, window: int, rtol: float) -> bool:
    """The ``flat`` rule: the last ``window`` per-cycle amplitudes all lie within ``rtol`` of their mean."""
    if len(amps) < window:
        return False
    last = np.asarray(amps[-window:])
    return bool(np.all(np.abs(last - last.mean()) <= rtol * last.mean()))
