"""Steady-state rules of a harmonically driven run: when to stop, from the per-cycle response.

The one place for the rules. The per-cycle phasors and amplitudes they read come from
:mod:`sim.signal` (``CycleSums`` in the simulator, ``cycle_amplitudes`` for a stored record,
``detect_steady_state`` for both steps at once).

Each cycle k gives the complex drive-frequency component of the response over that cycle,
``z_k = (2/n) Σ x (sin ωt + i cos ωt)`` (m): amplitude ``|z_k|``, phase ``arg z_k``. Two rules:

* ``flat`` (the former default): the per-cycle amplitudes ``|z_k|`` of the last ``n`` cycles all lie
  within ``rtol |Ā| + atol`` of their mean ``Ā`` (:func:`steady_state_start`, which also gives the
  first cycle from which every later one does; :func:`flat_steady` is its online verdict with
  ``atol = 0``). The simulator's window is ``steady_window_tau`` decay times (:func:`flat_window`);
  a stored record's default is 5 cycles at ``rtol = 0.01``. A slow beat cannot pass for steady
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
  :class:`PhasorRule` asks for: ``ceil(B / 2)`` consecutive passing cycles. Blocks are
  ``B = max(steady_cycles, ceil(steady_block_tau τ_c))`` cycles (:func:`block_cycles`; defaults in
  ``data/fidelity.toml``: ``steady_block_tau = 0.3``, ``steady_cycles = 5``, ``steady_rtol = 0.01``,
  no verdict before ``min_cycles = 10``).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from tmpd.sim.errors import InputError, require_integer

__all__ = ["RULES", "SteadyState", "steady_state_start", "flat_steady", "flat_window", "block_cycles",
           "phasor_bound", "PhasorRule", "replay"]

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
    """Estimate of ``|z̄_1 - z_ss|`` (unit of ``z``) from the last blocks of ``B`` cycles (count) of the
    per-cycle phasors ``z`` (complex, any unit, e.g. m), the slowest decay time being ``tau_cycles``
    drive cycles (module docstring); ``inf`` with fewer than ``2 B`` cycles or an undamped structure."""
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
    modulation decays, half a block keeps every amplitude within 0.22 % (docs/benchmarks.md, ``tmpd bench
    steady``). The same persistence guards ``stop_below``, the peak search's pruning.

    Parameters: ``block`` ``B`` (cycles), ``tau_cycles`` the slowest decay time (drive cycles),
    ``rtol`` (relative, 1), ``min_cycles`` no verdict before this many cycles (count).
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
        """Add one cycle's phasor ``z`` (complex, e.g. m); ``"steady"``, ``"below"`` (surely stays below
        ``stop_below``, an amplitude in the unit of ``z``) or None."""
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
    """The phasor rule over a whole record of per-cycle phasors ``z`` (complex, e.g. m), parameters as
    :class:`PhasorRule`: (cycles to the verdict or the record's length, steady, amplitude it reports
    in the unit of ``z``)."""
    rule = PhasorRule(block, tau_cycles, rtol, min_cycles)
    for n, zk in enumerate(z, 1):
        if rule.add(zk) == "steady":
            return n, True, rule.amplitude
    return len(z), False, rule.amplitude


def flat_steady(amps: Sequence[float] | np.ndarray, window: int, rtol: float) -> bool:
    """The ``flat`` rule online (the simulator's verdict): the last ``window`` per-cycle amplitudes
    (any unit, >= 0) all lie within ``rtol`` (relative, 1) of their mean; :func:`steady_state_start`
    with ``atol = 0``, without its input checks (``window`` may be 1)."""
    return _flat(np.asarray(amps, dtype=float), int(window), float(rtol), 0.0).converged


@dataclass(frozen=True)
class SteadyState:
    """Result of the ``flat`` rule on per-cycle amplitudes.

    Attributes
    ----------
    converged : bool
        The last ``n_consecutive`` cycles all lie within the tolerance of their mean.
    start_cycle : int or None
        First cycle (0 = oldest) from which *every* later cycle lies within the
        tolerance of the reference; None if not converged.
    t_start : float
        Start of ``start_cycle`` (s); NaN if not converged or if times were not given.
    reference : float
        Mean amplitude of the last ``n_consecutive`` cycles (unit of the signal).
    tolerance : float
        ``rtol * reference + atol`` (unit of the signal).
    max_deviation : float
        Largest ``|A_j - reference|`` over the last ``n_consecutive`` cycles (unit of the signal).
    n_cycles : int
        Cycles examined.
    """

    converged: bool
    start_cycle: int | None
    t_start: float
    reference: float
    tolerance: float
    max_deviation: float
    n_cycles: int

    def to_row(self) -> dict:
        """As a flat dict (one pandas row)."""
        return asdict(self)


def _as_tolerance(name: str, value: object) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} is not a number; valid: a finite number >= 0") from None
    if not (np.isfinite(v) and v >= 0.0):
        raise InputError(f"{name} = {value!r}; valid: a finite number >= 0")
    return v


def _flat(amp: np.ndarray, n: int, rtol: float, atol: float) -> SteadyState:
    """The ``flat`` rule itself (module docstring) on checked amplitudes."""
    if amp.size < n:
        return SteadyState(False, None, float("nan"), float("nan"), float("nan"), float("nan"), int(amp.size))
    ref = float(np.mean(amp[-n:]))
    tol = rtol * abs(ref) + atol
    dev = np.abs(amp - ref)
    max_dev = float(np.max(dev[-n:]))
    if max_dev > tol:
        return SteadyState(False, None, float("nan"), ref, tol, max_dev, int(amp.size))
    outside = np.flatnonzero(dev > tol)
    start = int(outside[-1] + 1) if outside.size else 0
    return SteadyState(True, start, float("nan"), ref, tol, max_dev, int(amp.size))


def steady_state_start(
    amplitudes: Sequence[float] | np.ndarray,
    *,
    rtol: float = 0.01,
    atol: float = 0.0,
    n_consecutive: int = 5,
) -> SteadyState:
    """The ``flat`` rule on a sequence of per-cycle amplitudes, and where steady state starts.

    Rule: with :math:`\\bar A` the mean of the last ``n_consecutive`` amplitudes and
    :math:`\\epsilon = r_\\mathrm{tol}|\\bar A| + a_\\mathrm{tol}`, the record is
    *converged* if those ``n_consecutive`` amplitudes all satisfy
    :math:`|A_j - \\bar A| \\le \\epsilon`; steady state *starts* at the earliest
    cycle ``k`` with :math:`|A_j - \\bar A| \\le \\epsilon` for every ``j >= k``.
    Usable online (a simulator stops when ``converged``: :func:`flat_steady`) and offline (the start
    cycle bounds the transient of a stored record).

    Parameters
    ----------
    amplitudes : array_like, shape (m,)
        Per-cycle amplitudes (any unit, e.g. m), oldest first
        (e.g. ``sim.signal.cycle_amplitudes(...)["amplitude"]``).
    rtol : float, default 0.01
        Relative tolerance (1, i.e. a fraction of the reference), >= 0.
    atol : float, default 0.0
        Absolute tolerance (unit of the amplitudes), >= 0; needed when the
        amplitude may be near zero.
    n_consecutive : int, default 5
        Number of consecutive cycles (count) that must agree, >= 2.

    Returns
    -------
    SteadyState
        ``t_start`` is NaN here; :func:`sim.signal.detect_steady_state` fills it in.

    Raises
    ------
    sim.errors.InputError
        Empty or non-finite amplitudes, negative tolerances, ``n_consecutive < 2``,
        or both tolerances zero.
    """
    try:
        amp = np.asarray(amplitudes, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"amplitudes = {amplitudes!r} is not numeric; valid: a 1-D array of amplitudes") from None
    if amp.ndim != 1 or amp.size == 0:
        raise InputError(f"amplitudes has shape {amp.shape}; valid: a non-empty 1-D array")
    if not np.isfinite(amp).all():
        i = int(np.argmax(~np.isfinite(amp)))
        raise InputError(f"amplitudes[{i}] = {float(amp[i])!r}; valid: finite numbers only")
    r = _as_tolerance("rtol", rtol)
    a = _as_tolerance("atol", atol)
    if r == 0.0 and a == 0.0:
        raise InputError("rtol = 0 and atol = 0; valid: at least one tolerance > 0")
    n = require_integer("n_consecutive", n_consecutive, 2)
    return _flat(amp, n, r, a)
