"""Sine controller: tracking filter, amplitude loop with compression, tolerance bands.

Tracking filter
---------------
The amplitude and phase of the drive-frequency component of a channel are found by
quadrature demodulation over the last ``n`` **whole cycles** of the drive phase
:math:`\\theta(t)` (:func:`sim.signal.track`, re-exported here with :func:`~sim.signal.demodulate`,
:func:`~sim.signal.last_cycles` and :class:`~sim.signal.TrackingEstimate`; the same fit as the
analysis's :func:`sim.signal.harmonic_fit`): the least-squares fit

.. math::  y_k \\approx a\\cos\\theta_k + b\\sin\\theta_k + c

over the samples with :math:`\\theta_k > \\theta_{end} - 2\\pi n`.  With uniform samples over
whole cycles this is the Fourier coefficient at the drive frequency (harmonics and a DC
offset are rejected); the least-squares form stays exact for a pure tone when the cycle
does not end on a sample and when the frequency sweeps.  Amplitude
:math:`A = \\sqrt{a^2+b^2}`, phase :math:`\\varphi = \\operatorname{atan2}(a, b)` such that
:math:`y \\approx A\\sin(\\theta + \\varphi)` (the convention of :mod:`sim.signal`: phase
lead over the drive).  The window is a rectangular one of length :math:`T_w = n/f`, so
the filter's noise bandwidth is :math:`1/T_w = f/n` Hz and a tone :math:`\\Delta f`
away is rejected by :math:`|\\operatorname{sinc}(\\Delta f\\,T_w)|`.

Amplitude loop and compression
------------------------------
After each update (once per drive cycle) the control error in decibels,
:math:`e = 20\\log_{10}(A_{target}/A_{meas})`, sets the rate at which the drive level
(in dB) ramps until the next update:

.. math::  \\frac{d\\,U_{dB}}{dt} = \\operatorname{clip}\\big(e/\\tau,\\; -r,\\; +r\\big)

* **compression** :math:`r` (dB/s) is the largest rate of change of the drive level, in
  dB/s, the unit in which sine controllers commonly state compression (a loop speed, not
  a loop time constant; the time constant follows below);
* inside the proportional band :math:`|e| < r\\tau` the loop is linear in dB with the
  **loop time constant** :math:`\\tau = \\max(\\text{band}/r,\\; k_w T_w)`: the band
  (default 1 dB) makes a slow compression slow for small errors too, and the floor of
  :math:`k_w` (default 2) tracking windows keeps the loop slower than its own measurement
  (the window delays the estimate by about :math:`T_w/2`, and an integrating loop with
  delay :math:`d` overshoots unless :math:`\\tau \\gtrsim e\\,d`).

* **anticipation** (:math:`H` cycles, default 16): near a lightly damped resonance the
  control amplitude keeps building up for several decay times after the drive stopped
  rising, and an integrating loop that does not wait overshoots.  When the last two
  estimates show the amplitude already moving toward the target at :math:`\\rho` dB/s, the
  part of the error that this motion covers within :math:`H/f` seconds is not corrected
  again: :math:`e \\to \\operatorname{sign}(e)\\max(0, |e| - |\\rho| H/f)`.  The rule only
  ever lowers the loop's gain.  It suits couplings whose slowest mode near the drive
  frequency decays within about :math:`H` cycles (modal damping
  :math:`\\zeta \\gtrsim 1/(2\\pi H)`, 1 % for the default); lighter damping needs a longer
  horizon or a slower loop (the tests show the overshoot that appears otherwise).

The drive level changes continuously (exponential ramps between updates), never in
steps: a step in drive excites the specimen's free response.

Tolerance bands
---------------
As commercial controllers define them, symmetric bands in dB about the target of the
control channel: **alarm** (default :math:`\\pm 3` dB: logged, the test goes on) and
**abort** (default :math:`\\pm 6` dB: the test stops with :class:`ControlAbort`).  They are
checked once the loop has locked (first time within the settle tolerance), never during
the start-up; in a stepped sine only over each point's measurement (a new step starts off
target by design, and a point that cannot settle within ``max_settle_s`` while outside the
abort band aborts too); in a sweep at every update after the lock.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tmpd.rig.shaker import RigStop
from tmpd.sim.errors import InputError
from tmpd.sim.signal import TrackingEstimate, demodulate, last_cycles, track  # the tracking filter

__all__ = [
    "COMPRESSION_SETTINGS",
    "OVERSHOOT_BOUND",
    "ControlAbort",
    "TrackingEstimate",
    "demodulate",
    "last_cycles",
    "track",
    "ControllerSettings",
    "AmplitudeLoop",
    "db",
]

#: compression settings offered (dB/s); each is tested at the hardest point for overshoot
COMPRESSION_SETTINGS: tuple[float, ...] = (1.0, 3.0, 10.0, 30.0)

#: stated bound on the overshoot of the control amplitude over the target during
#: convergence (relative), for every setting in COMPRESSION_SETTINGS, at the resonance of a
#: specimen whose coupled mode has >= 1 % damping (tests/rig/test_controller.py)
OVERSHOOT_BOUND = 0.01


def db(ratio: float) -> float:
    """:math:`20\\log_{10}` of an amplitude ratio."""
    return 20.0 * math.log10(ratio)


class ControlAbort(RigStop):
    """The control amplitude left the abort band (a :class:`RuntimeError`)."""


@dataclass(frozen=True)
class ControllerSettings:
    """Settings of the sine controller (every test driver takes one).

    Parameters
    ----------
    compression : float  Largest drive slew :math:`r` (dB/s); see the module docstring.
    proportional_band : float  Band (dB) setting :math:`\\tau \\ge` band / r.
    tracking_cycles : int  Whole cycles in the tracking filter's window for control updates.
    loop_windows : float  Floor of the loop time constant in tracking windows :math:`k_w`.
    alarm_db, abort_db : float  Tolerance bands (dB, symmetric about the target).
    settle_tolerance : float  Relative control error within which a point has converged.
    settle_confirm : int  Consecutive updates within the settle tolerance to confirm.
    max_settle_s : float  Longest settling per point (s); then the point is logged unconverged.
    startup_db : float  Start-up drive relative to the pre-test estimate of the target drive (dB, <= 0).
    pretest_drive : float  Pre-test drive amplitude (V at the amplifier input).
    pretest_cycles : int  Cycles of the pre-test measurement (after two ramp-in cycles).
    preflight_margin : float  A pre-test prediction above this fraction of a limit stops the test.
    anticipation_cycles : float  Horizon :math:`H` (drive cycles) of the anticipation rule; 0 = off.
    """

    compression: float = 10.0
    proportional_band: float = 1.0
    tracking_cycles: int = 2
    loop_windows: float = 2.0
    alarm_db: float = 3.0
    abort_db: float = 6.0
    settle_tolerance: float = 0.005
    settle_confirm: int = 6
    max_settle_s: float = 60.0
    startup_db: float = -10.0
    pretest_drive: float = 0.02
    pretest_cycles: int = 4
    preflight_margin: float = 0.95
    anticipation_cycles: float = 16.0

    def __post_init__(self) -> None:
        def pos(name: str, unit: str = "") -> None:
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"{name} = {v!r}; valid: a finite number > 0 {unit}".rstrip())

        def number(v) -> bool:
            return isinstance(v, (int, float)) and not isinstance(v, bool)

        for n in ("anticipation_cycles", "startup_db"):
            if not (number(getattr(self, n)) and math.isfinite(getattr(self, n))):
                raise InputError(f"{n} = {getattr(self, n)!r}; valid: a finite number")
        if not (math.isfinite(self.anticipation_cycles) and self.anticipation_cycles >= 0):
            raise InputError(f"anticipation_cycles = {self.anticipation_cycles!r}; valid: >= 0 cycles")
        for n, u in (("compression", "dB/s"), ("proportional_band", "dB"), ("loop_windows", ""),
                     ("alarm_db", "dB"), ("abort_db", "dB"), ("settle_tolerance", ""),
                     ("max_settle_s", "s"), ("pretest_drive", "V"), ("preflight_margin", "")):
            pos(n, u)
        for n in ("tracking_cycles", "settle_confirm", "pretest_cycles"):
            v = getattr(self, n)
            if not number(v) or not math.isfinite(v) or int(v) != v or v < 1:
                raise InputError(f"{n} = {v!r}; valid: an integer >= 1")
        if self.abort_db < self.alarm_db:
            raise InputError(f"abort_db = {self.abort_db!r} dB; valid: >= alarm_db = {self.alarm_db!r} dB")
        if self.settle_tolerance >= 10 ** (self.alarm_db / 20) - 1:
            raise InputError(f"settle_tolerance = {self.settle_tolerance!r}; valid: inside the alarm band "
                             f"(< {10 ** (self.alarm_db / 20) - 1:.3f})")
        if not (-60.0 <= self.startup_db <= 0.0):
            raise InputError(f"startup_db = {self.startup_db!r} dB; valid: -60 to 0 dB")
        if self.preflight_margin > 1:
            raise InputError(f"preflight_margin = {self.preflight_margin!r}; valid: (0, 1]")

    def loop_time_constant(self, frequency_hz: float) -> float:
        """:math:`\\tau = \\max(\\text{band}/r, k_w\\,n/f)` (s)."""
        return max(self.proportional_band / self.compression,
                   self.loop_windows * self.tracking_cycles / frequency_hz)


class AmplitudeLoop:
    """Drive level (dB re 1 V) and its slew; one :meth:`update` per tracking estimate.

    The drive amplitude at time ``t`` after the last update is
    ``10 ** ((level_db + slew * (t - t_update)) / 20)`` volts.
    """

    def __init__(self, settings: ControllerSettings, drive: float, time_s: float = 0.0):
        if not (math.isfinite(drive) and drive > 0):
            raise InputError(f"initial drive = {drive!r} V; valid: > 0 V")
        self.settings = settings
        self.level_db = db(drive)
        self.slew = 0.0
        self.t_update = float(time_s)
        self.locked = False
        self.last_error = math.nan
        self.ramp_to_db: float | None = None
        self._prev: tuple[float, float] | None = None

    def drive(self, t: np.ndarray | float) -> np.ndarray | float:
        """Drive amplitude (V) at time(s) ``t`` (s), continuing the current ramp."""
        return 10.0 ** ((self.level_db + self.slew * (np.asarray(t) - self.t_update)) / 20.0)

    def update(self, measured: float, target: float, time_s: float, frequency_hz: float,
               check_bands: bool = True) -> float:
        """Take a new estimate of the control amplitude; return the relative control error.

        Sets the slew until the next update.  With ``check_bands`` and once locked, raises
        :class:`ControlAbort` outside the abort band.
        """
        s = self.settings
        # close the running ramp at the update time
        self.level_db += self.slew * (time_s - self.t_update)
        self.t_update = float(time_s)
        rel = measured / target - 1.0
        self.last_error = rel
        e_db = db(target / measured) if measured > 0 else s.abort_db * 10
        if abs(rel) <= s.settle_tolerance:
            self.locked = True
        if check_bands and self.locked and abs(e_db) > s.abort_db:
            raise ControlAbort("abort band", abs(e_db), s.abort_db, "dB", frequency_hz, time_s,
                               detail=f"control amplitude {measured:.4g} m/s^2 vs target {target:.4g} m/s^2")
        tau = s.loop_time_constant(frequency_hz)
        a_db = db(measured) if measured > 0 else -300.0
        e_eff = e_db
        if s.anticipation_cycles > 0 and self._prev is not None and time_s > self._prev[0]:
            rate = (a_db - self._prev[1]) / (time_s - self._prev[0])   # dB/s of the measurement
            horizon = s.anticipation_cycles / frequency_hz
            if rate * e_db > 0:   # already moving toward the target: count what is on its way
                e_eff = math.copysign(max(0.0, abs(e_db) - abs(rate) * horizon), e_db)
        self._prev = (float(time_s), a_db)
        self.slew = float(np.clip(e_eff / tau, -s.compression, s.compression))
        return rel

    def alarm(self, rel_error: float) -> bool:
        """Is the relative error outside the alarm band?"""
        return abs(db(1.0 + rel_error)) > self.settings.alarm_db if rel_error > -1 else True

    def start_ramp(self, to_drive: float, rate: float, time_s: float) -> None:
        """Start-up: ramp the level at ``rate`` (dB/s) to ``to_drive`` (V) before closing the loop."""
        self.hold(time_s)
        self.ramp_to_db = db(to_drive)
        self.slew = float(rate) if self.ramp_to_db > self.level_db else 0.0
        if self.slew == 0.0:
            self.ramp_to_db = None

    def ramping(self, time_s: float) -> bool:
        """Is the start-up ramp still running at ``time_s``?  Ends it (holds the level) once done."""
        if self.ramp_to_db is None:
            return False
        if self.level_db + self.slew * (time_s - self.t_update) < self.ramp_to_db:
            return True
        self.hold(time_s)
        self.ramp_to_db = None
        return False

    def hold(self, time_s: float) -> None:
        """Freeze the level at ``time_s`` (slew 0)."""
        self.level_db += self.slew * (time_s - self.t_update)
        self.t_update = float(time_s)
        self.slew = 0.0
