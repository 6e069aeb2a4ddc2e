"""Whole-cycle analysis of a response sampled under a harmonic drive: the one implementation.

A run is driven at one known frequency ``f`` (the force ``A sin(2 pi f t)`` of Sec. 4 or the base
acceleration ``G sin(2 pi f t)`` of Sec. 3; the rig's drive phase ``theta(t)``, which may sweep).
This module turns a sampled response into the numbers the paper plots and the simulator and the
rig act on: the amplitude and phase of its drive-frequency component and its RMS, both over
**whole drive cycles**, per cycle or over a window of cycles, and the time at which the response
has reached steady state. The controller's tracking filter (:mod:`rig.controller`), the stepped and
swept sine (:mod:`rig.sine_test`), the simulator's per-cycle phasors and its steady-state stop
(:mod:`sim.coupled`) and the analysis of a stored record all call it; the steady-state rules
themselves live in :mod:`sim.steady`.

Conventions
-----------
* Time ``t`` in seconds, frequency ``f`` in Hz, drive phase ``theta`` in rad; ``x`` in any unit
  (m, m/s^2, V, ...), amplitudes and RMS come back in the unit of ``x``.
* The drive-frequency component is written
  :math:`x(t) \\approx c + \\sum_k A_k \\sin(k\\theta + \\varphi_k)`, ``theta = 2 pi f t`` with ``t``
  the absolute time of the record (the drive's own time origin), so ``phase`` is the phase lead of
  the response over the drive ``sin(theta)`` in radians, in :math:`(-\\pi, \\pi]`. From the sine
  part ``s`` and the cosine part ``c`` of a component, ``A = hypot(s, c)`` and
  ``phase = atan2(c, s)`` (:func:`phasor`, the one conversion every fit uses).

Windows (whole cycles)
----------------------
* The window is the last ``n`` whole cycles ending at the last sample: in drive phase, the samples
  with ``theta > theta_end - 2 pi n`` (:func:`last_cycles`, less a slack of 1e-9 rad); in time,
  ``[t_end - n T, t_end]`` with ``T = 1/f`` (:func:`cycle_window`, whose rules also exclude the
  start-up transient: default the first half of the record is discarded, the window is every
  whole cycle of the second half).
* Sampling must be uniform for the time-based functions (relative spread of the steps below
  ``UNIFORM_RTOL``): an unweighted least-squares fit over non-uniform samples weights densely
  sampled parts of the cycle more and is no longer the whole-cycle Fourier coefficient.

Fits
----
* **Least squares** (:func:`demodulate`; :func:`track` over the last whole cycles: the rig's
  tracking filter; :func:`harmonic_fit` ``method="lstsq"``): ``x ~ c + sum_k a_k cos k theta +
  b_k sin k theta`` over the window's samples, exact for a tone of the model's form whether or not
  the cycle ends on a sample, and when the frequency sweeps; the offset ``c`` is optional.
* **Fourier sums over whole cycles**, two quadrature rules of the same coefficient
  ``(2/(nT)) int x sin theta dt``:

  - *samples* (:class:`CycleSums`: the simulator): the samples tile each cycle at the same phases
    every cycle (``n`` per cycle), and the integral is their sum, ``(2/n) sum x sin theta`` (the
    rectangle rule, exact for the DFT bin of a periodic record); the per-cycle complex phasor is
    ``z = (2/n) (sum x sin theta + i sum x cos theta)`` (:func:`cycle_phasor`), a window's is the
    sum of its cycles' sums;
  - *trapezoid* (:func:`harmonic_fit` ``method="quadrature"``, :func:`cycle_amplitudes`): any
    uniform sampling, the integrand linearly interpolated at window edges that fall between
    samples, so a window is exactly ``n`` periods long whatever the ratio of sampling rate to
    drive frequency; error O((2 pi f dt)^2).

RMS (whole cycles)
------------------
The same two rules: *samples*, ``sqrt(sum x^2 / n)`` over the samples of whole cycles
(:func:`rms_from_sums`, :func:`sample_rms`; the rig and the simulator), and *trapezoid*,
``sqrt((1/(nT)) int x^2 dt)`` (:func:`whole_cycle_rms`, the default there).

Steady state
------------
The rules are :mod:`sim.steady`'s: the ``flat`` rule (the last ``n`` per-cycle amplitudes within
``rtol |mean| + atol`` of their mean; a stored record's default 5 cycles at 1 %) and the
``phasor`` rule (the mean phasors of the last two blocks of ``B`` cycles bound the remaining
transient by ``|z1 - z0| / expm1(B / tau_c)``, or by the decay measured over three blocks; steady
when that is within ``steady_rtol`` of ``|z1|`` at ``ceil(B/2)`` consecutive cycles; blocks of
``steady_block_tau = 0.3`` decay times, at least ``steady_cycles = 5`` cycles, ``steady_rtol =
0.01``: ``data/fidelity.toml``). :func:`detect_steady_state` applies the flat rule to a stored
record's per-cycle amplitudes (:func:`cycle_amplitudes`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Sequence

import numpy as np
import pandas as pd

from tmpd.sim.errors import InputError, require_integer
from tmpd.sim.steady import SteadyState, steady_state_start

__all__ = [
    "UNIFORM_RTOL",
    "phasor",
    "cycle_phasor",
    "last_cycles",
    "CycleWindow",
    "cycle_window",
    "TrackingEstimate",
    "demodulate",
    "track",
    "CycleSums",
    "rms_from_sums",
    "sample_rms",
    "HarmonicFit",
    "harmonic_fit",
    "whole_cycle_rms",
    "cycle_amplitudes",
    "detect_steady_state",
]

#: largest accepted relative deviation of a time step from the median step
UNIFORM_RTOL = 1e-4

#: slack, in cycles, when counting the whole cycles that fit in a span
_CYCLE_SLACK = 1e-9

_TRANSIENT_RULES = ("half", "steady", "none")


# --------------------------------------------------------------------------- input checks
def _describe(value: object) -> str:
    if isinstance(value, np.ndarray):
        if value.size <= 6:
            return repr(value.tolist())
        return f"array of shape {value.shape}"
    return repr(value)


def _as_series(t: object, x: object) -> tuple[np.ndarray, np.ndarray]:
    """Validate a time base and one signal; return float64 1-D copies."""
    try:
        tt = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"t = {_describe(t)} is not numeric; valid: a 1-D array of times (s)") from None
    try:
        xx = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"x = {_describe(x)} is not numeric; valid: a 1-D array of samples") from None
    if tt.ndim != 1:
        raise InputError(f"t has shape {tt.shape}; valid: a 1-D array of times (s)")
    if xx.ndim != 1:
        raise InputError(f"x has shape {xx.shape}; valid: a 1-D array of samples")
    if tt.size < 3:
        raise InputError(f"t = {_describe(tt)} has {tt.size} samples; valid: at least 3 samples")
    if xx.size != tt.size:
        raise InputError(f"x has {xx.size} samples but t has {tt.size}; valid: one sample per time")
    for name, arr in (("t", tt), ("x", xx)):
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(
                f"{name} has {int(bad.sum())} non-finite values (first at index {i}: {float(arr[i])!r}); "
                "valid: finite numbers only"
            )
    dt = np.diff(tt)
    if not (dt > 0).all():
        i = int(np.argmax(~(dt > 0)))
        raise InputError(
            f"t is not strictly increasing (t[{i}] = {float(tt[i])!r}, t[{i + 1}] = {float(tt[i + 1])!r}); "
            "valid: strictly increasing times (s)"
        )
    step = float(np.median(dt))
    spread = float(np.max(np.abs(dt - step))) / step
    if spread > UNIFORM_RTOL:
        i = int(np.argmax(np.abs(dt - step)))
        raise InputError(
            f"t is not uniformly sampled (step {float(dt[i])!r} s at index {i}, median {step!r} s, "
            f"relative deviation {spread:.3g}); valid: uniform sampling within {UNIFORM_RTOL:g}"
        )
    return tt, xx


def _as_frequency(frequency: object) -> float:
    try:
        f = float(frequency)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"frequency = {frequency!r} is not a number; valid: a finite number > 0 Hz") from None
    if not (np.isfinite(f) and f > 0.0):
        raise InputError(f"frequency = {frequency!r} Hz; valid: a finite number > 0 Hz")
    return f


# --------------------------------------------------------------------------- integrals
def _integrals_at(t: np.ndarray, y: np.ndarray, points: np.ndarray) -> np.ndarray:
    """:math:`\\int_{t_0}^{p} y\\,dt` at each ``p`` (trapezoid, ``y`` linear between samples).

    ``y`` may be 2-D with samples along axis 0; the result then has one row per point.
    """
    dt = np.diff(t)
    seg = 0.5 * dt.reshape((-1,) + (1,) * (y.ndim - 1)) * (y[1:] + y[:-1])
    cum = np.concatenate([np.zeros((1,) + y.shape[1:]), np.cumsum(seg, axis=0)])
    k = np.clip(np.searchsorted(t, points, side="right") - 1, 0, t.size - 2)
    h = (points - t[k]).reshape((-1,) + (1,) * (y.ndim - 1))
    slope = (y[k + 1] - y[k]) / dt[k].reshape(h.shape)
    y_p = y[k] + slope * h
    return cum[k] + 0.5 * h * (y[k] + y_p)


def _window_means(t: np.ndarray, y: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Mean of ``y`` over each interval ``[edges[j], edges[j+1]]``."""
    cum = _integrals_at(t, y, edges)
    width = np.diff(edges).reshape((-1,) + (1,) * (y.ndim - 1))
    return np.diff(cum, axis=0) / width


# --------------------------------------------------------------------------- phasor convention
def phasor(sin_part: float, cos_part: float, scale: float = 1.0) -> tuple[float, float]:
    """Amplitude and phase of ``x ~ s sin(theta) + c cos(theta)`` from its sine and cosine parts.

    Parameters
    ----------
    sin_part, cos_part : float
        ``s`` and ``c`` (unit of ``x``; or that unit times a sample count, for Fourier sums).
    scale : float, default 1.0
        Factor on the amplitude (1, or 1 per sample): ``2/n`` turns Fourier sums over ``n``
        samples into an amplitude.

    Returns
    -------
    (float, float)
        ``scale * hypot(s, c)`` (unit of ``x``) and ``atan2(c, s)`` (rad, the lead over
        ``sin(theta)``, in (-pi, pi]).
    """
    phase = math.atan2(cos_part, sin_part)
    if phase <= -math.pi:  # atan2(-0.0, s < 0): the same angle as pi
        phase += 2.0 * math.pi
    return scale * math.hypot(sin_part, cos_part), phase


def cycle_phasor(sum_sin: float, sum_cos: float, n: int) -> complex:
    """Complex drive-frequency phasor ``(2/n)(sum x sin theta + i sum x cos theta)`` of ``n`` samples
    (count) of whole cycles, from their Fourier sums (unit of ``x`` times a count): its ``abs`` is
    the amplitude (unit of ``x``) and its angle the phase lead (rad) of :func:`phasor`."""
    return 2.0 / n * complex(sum_sin, sum_cos)


# --------------------------------------------------------------------------- window
def last_cycles(theta: Sequence[float] | np.ndarray, n_cycles: float) -> int:
    """Index of the first sample of the last ``n_cycles`` whole cycles of the drive phase.

    Parameters
    ----------
    theta : array_like, shape (n,)
        Drive phase of each sample (rad), increasing.
    n_cycles : float
        Window length (drive cycles).

    Returns
    -------
    int
        The first index with ``theta >= theta[-1] - 2 pi n_cycles - 1e-9`` (0 if the record is shorter).
    """
    th = np.asarray(theta)
    return int(np.searchsorted(th, th[-1] - 2 * np.pi * n_cycles - 1e-9, side="left"))


@dataclass(frozen=True)
class CycleWindow:
    """A whole number of drive cycles ending at the last sample.

    Attributes
    ----------
    frequency : float
        Drive frequency (Hz).
    n_cycles : int
        Number of whole cycles in the window.
    t_start : float
        Start of the window, ``t_end - n_cycles / frequency`` (s).
    t_end : float
        End of the window, the last sample's time (s).
    start_index : int
        Index of the first sample of the window (:func:`last_cycles` on ``theta = 2 pi f t``).
    rule : str
        How the transient was excluded: ``"half"``, ``"steady"``, ``"none"`` or
        ``"seconds"`` (an explicit duration), and ``"+n_cycles"`` when the count
        was given.
    """

    frequency: float
    n_cycles: int
    t_start: float
    t_end: float
    start_index: int
    rule: str

    @property
    def period(self) -> float:
        """Drive period ``1 / frequency`` (s)."""
        return 1.0 / self.frequency

    @property
    def duration(self) -> float:
        """Window length ``n_cycles / frequency`` (s)."""
        return self.n_cycles / self.frequency


def _whole_cycles(span: float, period: float) -> int:
    return int(np.floor(span / period + _CYCLE_SLACK))


def cycle_window(
    t: Sequence[float] | np.ndarray,
    frequency: float,
    *,
    transient: float | str = "half",
    n_cycles: int | None = None,
    x: Sequence[float] | np.ndarray | None = None,
    steady_rtol: float = 0.01,
    steady_atol: float = 0.0,
    steady_n_consecutive: int = 5,
) -> CycleWindow:
    """Choose the whole-cycle analysis window of a record.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times (s), strictly increasing and uniform.
    frequency : float
        Drive frequency ``f`` (Hz), > 0.
    transient : float or {"half", "steady", "none"}, default "half"
        Rule that excludes the start-up transient:

        * ``"half"``: discard the first half of the record;
        * ``"steady"``: start at the steady-state cycle found by
          :func:`detect_steady_state` on ``x`` with the ``steady_*`` tolerances
          (an :class:`~sim.errors.InputError` if the record never settles);
        * ``"none"``: use the whole record;
        * a number ``>= 0``: discard that many seconds from the first sample.
    n_cycles : int, optional
        Number of whole cycles in the window, >= 1.  Default: every whole cycle
        that fits after the transient.  The window always ends at the last sample.
    x : array_like, shape (n,), optional
        The signal, needed only for ``transient="steady"``.
    steady_rtol, steady_atol, steady_n_consecutive
        ``rtol`` (1), ``atol`` (unit of ``x``) and ``n_consecutive`` (cycles) of
        :func:`detect_steady_state`, used only with ``transient="steady"``.

    Returns
    -------
    CycleWindow
        ``[t_end - n_cycles / f, t_end]``.

    Raises
    ------
    sim.errors.InputError
        Bad ``t``, ``frequency`` or ``transient``; fewer than one whole cycle after
        the transient; ``n_cycles`` more than fit.
    """
    f = _as_frequency(frequency)
    if x is None:
        tt, _ = _as_series(t, np.zeros(np.shape(t)))
    else:
        tt, xx = _as_series(t, x)
    period = 1.0 / f
    t_end = float(tt[-1])
    if isinstance(transient, str):
        if transient not in _TRANSIENT_RULES:
            raise InputError(
                f"transient = {transient!r}; valid: a duration >= 0 s or one of {', '.join(_TRANSIENT_RULES)}"
            )
        rule = transient
        if transient == "half":
            t_from = float(tt[0] + 0.5 * (t_end - tt[0]))
        elif transient == "none":
            t_from = float(tt[0])
        else:
            if x is None:
                raise InputError("transient = 'steady' needs x; valid: pass the signal x, or another rule")
            state = detect_steady_state(tt, xx, f, rtol=steady_rtol, atol=steady_atol,
                                        n_consecutive=steady_n_consecutive)
            if not state.converged:
                raise InputError(
                    f"transient = 'steady' but the record never settles within steady_rtol = {steady_rtol!r}, "
                    f"steady_atol = {steady_atol!r} over {steady_n_consecutive} consecutive cycles; "
                    "valid: a longer record, looser tolerances, or another transient rule"
                )
            t_from = state.t_start
    else:
        if isinstance(transient, (bool, np.bool_)):
            raise InputError(
                f"transient = {transient!r}; valid: a duration >= 0 s or one of {', '.join(_TRANSIENT_RULES)}"
            )
        try:
            skip = float(transient)
        except (TypeError, ValueError):
            raise InputError(
                f"transient = {transient!r}; valid: a duration >= 0 s or one of {', '.join(_TRANSIENT_RULES)}"
            ) from None
        if not (np.isfinite(skip) and skip >= 0.0):
            raise InputError(
                f"transient = {transient!r} s; valid: a duration >= 0 s or one of {', '.join(_TRANSIENT_RULES)}"
            )
        rule = "seconds"
        t_from = float(tt[0] + skip)
    available = _whole_cycles(t_end - t_from, period)
    if available < 1:
        raise InputError(
            f"t spans {float(t_end - tt[0])!r} s and leaves {max(t_end - t_from, 0.0)!r} s after the transient "
            f"(rule {rule!r}), less than one drive period {period!r} s at frequency = {f!r} Hz; "
            "valid: a record with at least one whole cycle after the transient"
        )
    if n_cycles is None:
        n = available
    else:
        n = require_integer("n_cycles", n_cycles, 1)
        if n > available:
            raise InputError(
                f"n_cycles = {n_cycles!r} but only {available} whole cycles of {period!r} s fit after the "
                f"transient (rule {rule!r}); valid: 1 <= n_cycles <= {available}"
            )
        rule += "+n_cycles"
    t_start = t_end - n * period
    if t_start < tt[0]:  # rounding of an exact fit
        t_start = float(tt[0])
    start_index = last_cycles(2.0 * np.pi * f * tt, n)
    return CycleWindow(frequency=f, n_cycles=n, t_start=float(t_start), t_end=t_end,
                       start_index=start_index, rule=rule)


# --------------------------------------------------------------------------- least squares
@dataclass(frozen=True)
class TrackingEstimate:
    """Drive-frequency component of samples, fitted by :func:`demodulate`.

    Attributes
    ----------
    amplitude : float
        :math:`A_1` (unit of the signal).
    phase : float
        :math:`\\varphi_1`, lead over the drive ``sin(theta)`` (rad), in (-pi, pi].
    offset : float
        DC part :math:`c` (unit of the signal); 0 if fitted without offset.
    cycles : float
        Window length ``(theta[-1] - theta[0]) / 2 pi`` (drive cycles).
    n : int
        Samples fitted.
    harmonic_amplitudes, harmonic_phases : tuple of float
        :math:`A_1 .. A_H` (unit of the signal) and :math:`\\varphi_1 .. \\varphi_H` (rad).
    residual_rms : float
        RMS of the samples minus the fitted model (unit of the signal).
    """

    amplitude: float
    phase: float
    offset: float
    cycles: float
    n: int
    harmonic_amplitudes: tuple[float, ...] = field(default=())
    harmonic_phases: tuple[float, ...] = field(default=())
    residual_rms: float = math.nan


def demodulate(y: Sequence[float] | np.ndarray, theta: Sequence[float] | np.ndarray, with_offset: bool = True,
               harmonics: int = 1) -> TrackingEstimate:
    """Least-squares fit of the drive-frequency component (and harmonics) at the drive phase.

    Fits :math:`y_j \\approx c + \\sum_{k=1}^{H} a_k \\cos k\\theta_j + b_k \\sin k\\theta_j` by
    :func:`numpy.linalg.lstsq` (columns in that order, the offset last); the amplitude and phase of
    harmonic ``k`` are :func:`phasor` ``(b_k, a_k)``, so :math:`y \\approx A_k \\sin(k\\theta + \\varphi_k)`.
    Over whole cycles of uniform samples this is the Fourier coefficient (other harmonics and the
    offset are rejected); it stays exact for a pure tone when the cycle does not end on a sample
    and when the frequency sweeps (``theta`` is the drive's own phase).

    Parameters
    ----------
    y : array_like, shape (n,)
        Samples (any unit), n >= 3.
    theta : array_like, shape (n,)
        Drive phase of each sample (rad).
    with_offset : bool, default True
        Fit the constant ``c`` (a static sag, a sensor bias).
    harmonics : int, default 1
        Number ``H`` of harmonics ``k theta`` fitted together (count), >= 1.

    Returns
    -------
    TrackingEstimate
    """
    y = np.asarray(y, dtype=float)
    th = np.asarray(theta, dtype=float)
    if y.shape != th.shape or y.ndim != 1 or y.size < 3:
        raise InputError(f"demodulate: y and theta of shapes {y.shape}, {th.shape}; valid: equal 1-D, >= 3 samples")
    H = require_integer("harmonics", harmonics, 1)
    cols = []
    for k in range(1, H + 1):
        ph = th if k == 1 else k * th
        cols += [np.cos(ph), np.sin(ph)]
    if with_offset:
        cols.append(np.ones_like(th))
    X = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    c = coef[-1] if with_offset else 0.0
    amps, phases = zip(*(phasor(coef[2 * j + 1], coef[2 * j]) for j in range(H)))
    cyc = (th[-1] - th[0]) / (2 * np.pi)
    return TrackingEstimate(float(amps[0]), float(phases[0]), float(c), float(cyc), y.size,
                            tuple(float(a) for a in amps), tuple(float(p) for p in phases),
                            sample_rms(y - X @ coef))


def track(y: Sequence[float] | np.ndarray, theta: Sequence[float] | np.ndarray,
          n_cycles: float) -> TrackingEstimate | None:
    """The tracking filter: :func:`demodulate` over the last ``n_cycles`` whole cycles
    (:func:`last_cycles`) of samples ``y`` (any unit) at drive phases ``theta`` (rad, increasing);
    ``None`` while the record is shorter than ``n_cycles`` (drive cycles)."""
    th = np.asarray(theta)
    if th.size < 3 or th[-1] - th[0] < 2 * np.pi * n_cycles * (1 - 1e-9):
        return None
    i = last_cycles(th, n_cycles)
    return demodulate(np.asarray(y)[i:], th[i:])


# --------------------------------------------------------------------------- Fourier sums, RMS
class CycleSums:
    """Fourier sums of sampled channels over whole drive cycles, one cycle at a time (*samples* rule).

    Every cycle is sampled at the same drive phases ``theta`` (rad; ``n`` samples tiling one cycle,
    e.g. the ends of the simulator's macro steps, ``2 pi f H k`` for k = 1..n), so the sine and
    cosine of the phase are computed once. :meth:`add` keeps, per cycle, ``sum x sin theta`` and
    ``sum x cos theta`` of each phasor channel and ``sum x^2`` of each power channel; a window of
    the last ``k`` cycles adds its cycles' sums (:meth:`totals`), so its phasor (:meth:`phasor`) and
    RMS (:meth:`rms`) are the whole window's.

    Parameters
    ----------
    theta : array_like, shape (n,)
        Drive phases of one cycle's samples (rad).
    """

    def __init__(self, theta: Sequence[float] | np.ndarray):
        th = np.asarray(theta, dtype=float)
        self.sin, self.cos = np.sin(th), np.cos(th)
        self.n = int(th.size)
        self.n_phasor = 0
        self.rows: list[tuple] = []

    def __len__(self) -> int:
        return len(self.rows)

    def add(self, phasor: Sequence[np.ndarray], power: Sequence[np.ndarray] = ()) -> list[complex]:
        """One cycle: ``n`` samples of each phasor channel and each power channel (any units); returns
        the cycle's :func:`cycle_phasor` of each phasor channel (unit of the channel)."""
        row = []
        for x in phasor:
            row += [x @ self.sin, x @ self.cos]
        row += [x @ x for x in power]
        self.n_phasor = len(phasor)
        self.rows.append(tuple(row))
        return [cycle_phasor(row[2 * i], row[2 * i + 1], self.n) for i in range(len(phasor))]

    def totals(self, k: int) -> tuple[np.ndarray, int]:
        """The sums over the last ``k`` cycles (count, at most those added) and their sample count."""
        return np.sum(np.array(self.rows[-k:]), axis=0), k * self.n

    def phasor(self, k: int, channel: int = 0) -> tuple[float, float]:
        """Amplitude (unit of the channel) and phase lead (rad) of phasor channel ``channel`` over the
        last ``k`` cycles (count): :func:`phasor` of the window's sums with scale ``2/n``."""
        tot, n = self.totals(k)
        return phasor(tot[2 * channel], tot[2 * channel + 1], 2.0 / n)

    def rms(self, k: int, channel: int = 0) -> float:
        """RMS (unit of the channel) of power channel ``channel`` over the last ``k`` cycles (count)."""
        tot, n = self.totals(k)
        return rms_from_sums(tot[2 * self.n_phasor + channel], n)


def rms_from_sums(sum_sq: float, n: int) -> float:
    """Whole-cycle RMS by the *samples* rule, ``sqrt(sum_sq / n)``, from the sum of the squared
    samples ``sum_sq`` (unit of ``x`` squared) of ``n`` samples (count) spanning whole cycles
    (unit of ``x``)."""
    return math.sqrt(sum_sq / n)


def sample_rms(y: Sequence[float] | np.ndarray, remove_mean: bool = False) -> float:
    """RMS of the samples ``y`` (any unit) of a whole-cycle window by the *samples* rule
    (:func:`rms_from_sums`; NaN if empty), in the unit of ``y``; ``remove_mean`` subtracts
    their mean first."""
    y = np.asarray(y, dtype=float)
    if not y.size:
        return math.nan
    if not remove_mean:
        return rms_from_sums(np.sum(y**2), y.size)
    return math.sqrt(max(float(np.mean(y**2)) - float(np.mean(y)) ** 2, 0.0))


# --------------------------------------------------------------------------- harmonic fit
@dataclass(frozen=True)
class HarmonicFit:
    """Drive-frequency component of a signal over a whole-cycle window.

    :math:`x(t) \\approx c + \\sum_{k=1}^{H} A_k \\sin(2\\pi k f t + \\varphi_k)`.

    Attributes
    ----------
    frequency : float
        Drive frequency ``f`` (Hz).
    amplitude : float
        :math:`A_1`, amplitude of the drive-frequency component (unit of ``x``).
    phase : float
        :math:`\\varphi_1`, phase lead over ``sin(2 pi f t)`` (rad), in (-pi, pi].
    offset : float
        :math:`c`, mean level (unit of ``x``); 0 if fitted without offset.
    rms : float
        RMS of ``x`` over the same whole cycles (unit of ``x``), offset included.
    residual_rms : float
        RMS of ``x`` minus the fitted model over the window (unit of ``x``).
    amplitude_se : float
        Standard error of ``amplitude`` if the residual were white noise,
        ``residual_rms * sqrt(2 / n_samples)`` (unit of ``x``).  A lower bound
        when the residual is correlated (particle impacts, a leftover transient).
    n_cycles : int
        Whole cycles in the window.
    n_samples : int
        Samples used by the fit.
    t_start, t_end : float
        The window (s).
    method : str
        ``"lstsq"`` or ``"quadrature"``.
    harmonic_amplitudes : tuple of float
        :math:`A_1 .. A_H` (unit of ``x``).
    harmonic_phases : tuple of float
        :math:`\\varphi_1 .. \\varphi_H` (rad).
    """

    frequency: float
    amplitude: float
    phase: float
    offset: float
    rms: float
    residual_rms: float
    amplitude_se: float
    n_cycles: int
    n_samples: int
    t_start: float
    t_end: float
    method: str
    harmonic_amplitudes: tuple[float, ...]
    harmonic_phases: tuple[float, ...]

    @property
    def complex_amplitude(self) -> complex:
        """:math:`A_1 e^{i\\varphi_1}` = sine coefficient + i * cosine coefficient."""
        return complex(self.amplitude * np.cos(self.phase), self.amplitude * np.sin(self.phase))

    def to_row(self) -> dict:
        """The fit as a flat dict (one pandas row); harmonics as ``amplitude_k``/``phase_k``, k >= 2."""
        row = asdict(self)
        amps = row.pop("harmonic_amplitudes")
        phases = row.pop("harmonic_phases")
        for k, (a, p) in enumerate(zip(amps, phases), start=1):
            if k >= 2:
                row[f"amplitude_{k}"] = a
                row[f"phase_{k}"] = p
        return row


_METHODS = ("lstsq", "quadrature")
_RMS_RULES = ("trapezoid", "samples")


def harmonic_fit(
    t: Sequence[float] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    frequency: float,
    *,
    transient: float | str = "half",
    n_cycles: int | None = None,
    harmonics: int = 1,
    offset: bool = True,
    method: str = "lstsq",
    steady_rtol: float = 0.01,
    steady_atol: float = 0.0,
    steady_n_consecutive: int = 5,
) -> HarmonicFit:
    """Amplitude and phase of the drive-frequency component over whole cycles.

    Fits :math:`x(t) = c + \\sum_{k=1}^{H} [a_k \\sin(2\\pi k f t) + b_k \\cos(2\\pi k f t)]`
    over the window of :func:`cycle_window`; :math:`A_k = \\sqrt{a_k^2 + b_k^2}`,
    :math:`\\varphi_k = \\operatorname{atan2}(b_k, a_k)` (:func:`phasor`). ``method="lstsq"`` is
    :func:`demodulate` at ``theta = 2 pi f t``, the controller's tracking filter: on the same
    samples and window, :func:`track` gives the same numbers.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times (s), strictly increasing and uniform.
    x : array_like, shape (n,)
        Signal (any unit).
    frequency : float
        Known drive frequency ``f`` (Hz).
    transient, n_cycles, steady_rtol, steady_atol, steady_n_consecutive
        Window rule (s or a rule name; cycles; 1; unit of ``x``; cycles), see :func:`cycle_window`.
    harmonics : int, default 1
        Number ``H`` of harmonics ``k f`` fitted together (count), >= 1.  Fitting the
        harmonics a nonlinear response carries keeps them out of the residual.
    offset : bool, default True
        Fit the constant ``c`` (a static sag, a sensor bias).
    method : {"lstsq", "quadrature"}, default "lstsq"
        ``"lstsq"``: unweighted least squares on the window's samples
        (:func:`numpy.linalg.lstsq`), exact for a signal of the model's form.
        ``"quadrature"``: Fourier coefficients
        :math:`a_k = \\frac{2}{nT}\\int x \\sin(2\\pi k f t)\\,dt` by the trapezoidal
        rule over exactly ``n`` periods (a tracking filter); error O((2 pi f dt)^2).

    Returns
    -------
    HarmonicFit

    Raises
    ------
    sim.errors.InputError
        Bad arrays, frequency, window (see :func:`cycle_window`), ``harmonics``,
        ``method``; fewer samples in the window than fitted parameters; or
        harmonics at or above the Nyquist frequency.
    """
    tt, xx = _as_series(t, x)
    f = _as_frequency(frequency)
    H = require_integer("harmonics", harmonics, 1)
    if method not in _METHODS:
        raise InputError(f"method = {method!r}; valid: one of {', '.join(_METHODS)}")
    step = float(np.median(np.diff(tt)))
    if H * f >= 0.5 / step:
        raise InputError(
            f"harmonics = {harmonics!r} at frequency = {f!r} Hz reaches {H * f!r} Hz, at or above the Nyquist "
            f"frequency {0.5 / step!r} Hz of the sampling; valid: harmonics * frequency < {0.5 / step!r} Hz"
        )
    win = cycle_window(tt, f, transient=transient, n_cycles=n_cycles, x=xx, steady_rtol=steady_rtol,
                       steady_atol=steady_atol, steady_n_consecutive=steady_n_consecutive)
    tw, xw = tt[win.start_index:], xx[win.start_index:]
    n_par = 2 * H + (1 if offset else 0)
    if tw.size < n_par + 1:
        raise InputError(
            f"the window has {tw.size} samples for {n_par} fitted parameters; "
            f"valid: a sampling rate that puts more than {n_par} samples in {win.duration!r} s"
        )
    omega = 2.0 * np.pi * f
    if method == "lstsq":
        est = demodulate(xw, (omega * tt)[win.start_index:], with_offset=offset, harmonics=H)
        amps, phases, c, residual_rms = est.harmonic_amplitudes, est.harmonic_phases, est.offset, est.residual_rms
    else:
        k = np.arange(1, H + 1)
        edges = np.array([win.t_start, win.t_end])
        ph = omega * np.outer(tt, k)
        parts = [xx[:, None] * np.sin(ph), xx[:, None] * np.cos(ph)]
        if offset:
            parts.append(xx[:, None])
        means = _window_means(tt, np.hstack(parts), edges)[0]
        coef = np.concatenate([2.0 * means[: 2 * H], means[2 * H:]])
        phw = omega * np.outer(tw, k)
        model = np.sin(phw) @ coef[:H] + np.cos(phw) @ coef[H: 2 * H] + (coef[-1] if offset else 0.0)
        amps, phases = zip(*(phasor(coef[j], coef[H + j]) for j in range(H)))
        c = float(coef[-1]) if offset else 0.0
        residual_rms = sample_rms(xw - model)
    rms = float(np.sqrt(_window_means(tt, xx**2, np.array([win.t_start, win.t_end]))[0]))
    return HarmonicFit(
        frequency=f,
        amplitude=float(amps[0]),
        phase=float(phases[0]),
        offset=c,
        rms=rms,
        residual_rms=residual_rms,
        amplitude_se=residual_rms * float(np.sqrt(2.0 / tw.size)),
        n_cycles=win.n_cycles,
        n_samples=int(tw.size),
        t_start=win.t_start,
        t_end=win.t_end,
        method=method,
        harmonic_amplitudes=tuple(float(v) for v in amps),
        harmonic_phases=tuple(float(v) for v in phases),
    )


def whole_cycle_rms(
    t: Sequence[float] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    frequency: float,
    *,
    transient: float | str = "half",
    n_cycles: int | None = None,
    remove_mean: bool = False,
    rule: str = "trapezoid",
    steady_rtol: float = 0.01,
    steady_atol: float = 0.0,
    steady_n_consecutive: int = 5,
) -> float:
    """RMS of a signal over whole drive cycles.

    :math:`x_\\mathrm{rms} = \\sqrt{\\frac{1}{nT}\\int_{t_\\mathrm{end}-nT}^{t_\\mathrm{end}} x^2\\,dt}`
    over the window of :func:`cycle_window`, by the trapezoidal rule (edges interpolated) or by
    the samples in the window (:func:`sample_rms`, the rig's and the simulator's rule).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times (s), strictly increasing and uniform.
    x : array_like, shape (n,)
        Signal (any unit).
    frequency : float
        Drive frequency ``f`` (Hz).
    transient, n_cycles, steady_rtol, steady_atol, steady_n_consecutive
        Window rule (s or a rule name; cycles; 1; unit of ``x``; cycles), see :func:`cycle_window`.
    remove_mean : bool, default False
        Subtract the window mean first (the RMS of the fluctuation; removes a
        static offset such as the sag under the particles' weight).
    rule : {"trapezoid", "samples"}, default "trapezoid"
        Quadrature of the mean square (module docstring).

    Returns
    -------
    float
        RMS in the unit of ``x``.  For ``A sin(2 pi f t + phi)`` it is ``A / sqrt(2)``.
    """
    tt, xx = _as_series(t, x)
    f = _as_frequency(frequency)
    if rule not in _RMS_RULES:
        raise InputError(f"rule = {rule!r}; valid: one of {', '.join(_RMS_RULES)}")
    win = cycle_window(tt, f, transient=transient, n_cycles=n_cycles, x=xx, steady_rtol=steady_rtol,
                       steady_atol=steady_atol, steady_n_consecutive=steady_n_consecutive)
    if rule == "samples":
        return sample_rms(xx[win.start_index:], remove_mean=remove_mean)
    edges = np.array([win.t_start, win.t_end])
    mean_sq = float(_window_means(tt, xx**2, edges)[0])
    if remove_mean:
        mean = float(_window_means(tt, xx, edges)[0])
        mean_sq -= mean**2
    return float(np.sqrt(max(mean_sq, 0.0)))


# --------------------------------------------------------------------------- per cycle
def cycle_amplitudes(
    t: Sequence[float] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    frequency: float,
):
    """Drive-frequency amplitude, phase, mean and RMS of every whole cycle.

    Cycles are counted back from the last sample: cycle ``j`` (0 = oldest) covers
    ``[t_end - (M - j) T, t_end - (M - j - 1) T]``, ``M`` the number of whole cycles
    in the record, so the last cycles are exactly those of a :func:`harmonic_fit`
    window.  Each cycle's coefficients are one-period Fourier integrals
    (trapezoid, edges interpolated), so harmonics and the offset do not leak
    into the amplitude.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times (s), strictly increasing and uniform.
    x : array_like, shape (n,)
        Signal (any unit).
    frequency : float
        Drive frequency ``f`` (Hz).

    Returns
    -------
    pandas.DataFrame
        One row per cycle, columns ``cycle`` (0 = oldest), ``t_start`` (s),
        ``t_end`` (s), ``amplitude`` and ``offset`` (unit of ``x``), ``phase``
        (rad, lead over ``sin(2 pi f t)``), ``rms`` (unit of ``x``).

    Raises
    ------
    sim.errors.InputError
        Bad arrays or frequency; a record shorter than one cycle.
    """

    tt, xx = _as_series(t, x)
    f = _as_frequency(frequency)
    period = 1.0 / f
    t_end = float(tt[-1])
    m = _whole_cycles(t_end - tt[0], period)
    if m < 1:
        raise InputError(
            f"t spans {float(t_end - tt[0])!r} s, less than one drive period {period!r} s at frequency = {f!r} Hz; "
            "valid: a record of at least one whole cycle"
        )
    edges = t_end - period * np.arange(m, -1, -1, dtype=float)
    edges[0] = max(edges[0], float(tt[0]))
    omega = 2.0 * np.pi * f
    y = np.column_stack([xx * np.sin(omega * tt), xx * np.cos(omega * tt), xx, xx**2])
    means = _window_means(tt, y, edges)
    amp, phase = (np.array(v, dtype=float).reshape(m) for v in
                  zip(*(phasor(2.0 * ms, 2.0 * mc) for ms, mc in means[:, :2])))
    return pd.DataFrame(
        {
            "cycle": np.arange(m),
            "t_start": edges[:-1],
            "t_end": edges[1:],
            "amplitude": amp,
            "phase": phase,
            "offset": means[:, 2],
            "rms": np.sqrt(np.maximum(means[:, 3], 0.0)),
        }
    )


# --------------------------------------------------------------------------- steady state
def detect_steady_state(
    t: Sequence[float] | np.ndarray,
    x: Sequence[float] | np.ndarray,
    frequency: float,
    *,
    rtol: float = 0.01,
    atol: float = 0.0,
    n_consecutive: int = 5,
) -> SteadyState:
    """Where a driven response reaches steady state.

    :func:`cycle_amplitudes` followed by the ``flat`` rule, :func:`sim.steady.steady_state_start`; the returned
    ``t_start`` (s) is the start of the first steady cycle, usable as
    ``transient=state.t_start - t[0]`` in :func:`harmonic_fit`.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times (s), strictly increasing and uniform.
    x : array_like, shape (n,)
        Signal (any unit).
    frequency : float
        Drive frequency ``f`` (Hz).
    rtol, atol, n_consecutive
        Tolerances (1; unit of ``x``) and cycles (count) of :func:`sim.steady.steady_state_start`.

    Returns
    -------
    SteadyState
    """
    cycles = cycle_amplitudes(t, x, frequency)
    state = steady_state_start(cycles["amplitude"].to_numpy(), rtol=rtol, atol=atol, n_consecutive=n_consecutive)
    if state.converged:
        t0 = float(cycles["t_start"].iloc[state.start_cycle])
        state = SteadyState(state.converged, state.start_cycle, t0, state.reference, state.tolerance,
                            state.max_deviation, state.n_cycles)
    return state
