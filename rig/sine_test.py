"""Stepped and swept sine tests: shaker + specimen + sensors + controller, co-simulated.

Loop order of one control step ``[t_k, t_k + dt)`` (the co-simulation step; the
acquisition samples every ``q``-th step end, see :mod:`rig.sensors`)::

    drive       u_k = U(t_k) sin(theta(t_k))               held over the step (a DAC)
    load        F_k' = F_k + (F_k - F_{k-1}) / 2            F_rest extrapolated to mid-step
    shaker      x_{k+1} = Ad x_k + Bd [u_k, F_k']          exact ZOH of DAC filter + shaker;
                                                           limits checked
                a_j = mean table acceleration of substep j (j = 1..n_sub)
    specimen    step(a_1..a_nsub, dt) -> reaction R_{k+1}, mean response over the step
    coupling    F_{k+1} = R_{k+1} + m0 a_nsub              m0 = specimen.instantaneous_mass,
                                                           lumped into the shaker's table
    sample      table acceleration averaged over the step (what the specimen was given:
                velocity change / dt) and the response averaged over the same step, both
                stamped t_{k+1}
                -> accelerometer, anti-alias filter, decimation
    controller  once per drive cycle: tracking filter over the last whole cycles of the
                control channel -> AmplitudeLoop.update -> drive ramp until the next update

The instantaneous mass moves with the table inside the exact shaker step (implicit), the
state-dependent rest of the reaction is passed one step behind with linear extrapolation
(second-order in ``dt``); for a linear specimen the tests check the co-simulation against
the monolithic model :meth:`rig.shaker.Shaker.coupled_state_space`.

Stepped sine, per point: change the frequency (phase-continuous; the drive level carries
over), **settle** (loop active until the control error is within the settle tolerance for
``settle_confirm`` consecutive updates and at least ``min_dwell_s`` has passed), **verify**
(the confirming updates), then **measure** over ``measure_cycles`` whole cycles with the
loop still active.  Before the first point: a **pre-flight** stroke check of the whole
profile (kinematics: a peak excursion :math:`A/\\omega^2` plus the static sag) and a
low-level **pre-test** at the first frequency, whose linear extrapolation to the target
predicts the drive, amplifier voltage and current; a prediction beyond a limit stops the
test before the first point.  The pre-test lasts a few cycles, so at a lightly damped
resonance it sees the table before the specimen's response has built up and can
under-predict; the limit then trips during the first point's start-up (still reported at
the first point, with no point logged).

Swept sine: linear (Hz/s) or logarithmic (oct/min) sweep, phase-continuous, with the loop
correcting once per cycle; a row is logged every ``log_every_cycles`` cycles.

A hardware limit (:class:`rig.shaker.ShakerLimitError`) or the abort band
(:class:`rig.controller.ControlAbort`) ends a test: the driver returns the points measured
so far and the failure (limit, frequency, value) in :attr:`SineTestResult.failure`; it
never raises for them.  A specimen may raise :class:`rig.shaker.RigStop` itself to end a
test the same way; any other exception propagates.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
import pandas as pd

from tmpd.rig.controller import AmplitudeLoop, ControlAbort, ControllerSettings, db
from tmpd.rig.sensors import SensorSet
from tmpd.rig.shaker import DiscreteShaker, DriveFilter, RigStop, Shaker, ShakerLimitError
from tmpd.rig.specimen import Specimen
from tmpd.sim.errors import InputError
from tmpd.sim.peaks import peak_search
from tmpd.sim.signal import demodulate, last_cycles, sample_rms, track
from tmpd.sim.steady import PhasorRule, block_cycles

__all__ = [
    "AdaptivePlan",
    "PrescribedBase",
    "PointLog",
    "SteadyDwell",
    "SineTestResult",
    "run_stepped_sine",
    "run_swept_sine",
    "sweep_phase",
]


# --------------------------------------------------------------------------- actuators

class PrescribedBase:
    """An ideal actuator: table acceleration = ``gain`` x drive, no dynamics, no limits.

    Stands in for the shaker to run the same test (sensors, tracking filter, controller)
    with the ideal prescribed base acceleration of the simulation.
    """

    name = "prescribed base"

    def __init__(self, gain: float = 1.0):
        if not (math.isfinite(gain) and gain > 0):
            raise InputError(f"PrescribedBase gain = {gain!r} (m/s^2)/V; valid: > 0")
        self.gain = float(gain)

    def discretise(self, dt: float, n_sub: int = 1, added_mass: float = 0.0,
                   payload_mass: float = 0.0) -> "_PrescribedStepper":
        return _PrescribedStepper(self.gain, dt, n_sub)


class _PrescribedStepper:
    def __init__(self, gain: float, dt: float, n_sub: int):
        self.g, self.dt, self.n_sub = gain, dt, n_sub
        self.a = 0.0
        self.time_s = 0.0
        self.frequency_hz = math.nan
        self.x = np.zeros(3)
        self.i_peak = math.nan          # no coil, no stroke: logged as NaN
        self.x_min = self.x_max = math.nan

    def step(self, u: float, f_load: float = 0.0) -> np.ndarray:
        self.a = self.g * u
        self.time_s += self.dt
        return np.full(self.n_sub, self.a)

    def accel(self, f_load: float = 0.0) -> float:
        return self.a

    def reset_peaks(self) -> None:
        pass


def _stepper(actuator: Any, specimen: Specimen, dt: float, n_sub: int,
             drive_filter: DriveFilter | None) -> Any:
    if isinstance(actuator, PrescribedBase):
        return actuator.discretise(dt, n_sub)
    if not isinstance(actuator, Shaker):
        raise InputError(f"shaker = {type(actuator).__name__}; valid: a rig.shaker.Shaker or a PrescribedBase")
    sh = actuator.with_load(actuator.added_mass + specimen.instantaneous_mass,
                            payload_mass=actuator.payload_mass + specimen.static_mass)
    return DiscreteShaker(sh, dt, n_sub, ledger=False, drive_filter=drive_filter)


# --------------------------------------------------------------------------- results

@dataclass
class PointLog:
    """One logged point (SI units; amplitudes are peak values of the drive-frequency part).

    frequency_hz : drive frequency (window centre for a sweep).
    target : target control amplitude (m/s^2).
    control_amplitude : achieved control amplitude (m/s^2), tracking filter over the window.
    control_error : relative deviation ``control_amplitude / target - 1``.
    control_phase : phase of the control channel re the drive (rad).
    drive_voltage : drive amplitude at the amplifier input (V).
    amplifier_voltage : amplifier output (open-circuit) amplitude, gain x drive (V).
    current_peak : largest |coil current| in the window (A; model value; NaN for PrescribedBase).
    displacement_pp : table displacement peak-to-peak in the window (m; model value; NaN for
        PrescribedBase).  Measured since the last reset of the trackers: for a sweep row, since
        the previous row.
    response_amplitude, response_phase : response channel, amplitude (m/s^2) and phase
        re the control channel (rad).
    response_rms : RMS of the response channel over the window's whole cycles (m/s^2).
    control_rms : RMS of the control channel over the window (m/s^2).
    time_to_converge : from the start of the point to the last entry into the settle
        tolerance (s); NaN if it did not converge (or in a sweep / open loop).
    converged : settled within the tolerance before measuring.
    alarm : control error outside the alarm band.
    overshoot : largest relative excursion of the control amplitude past the target, on
        the far side from where the point started (>= 0; NaN in open loop or a sweep).
    t_start, t_end : test time at the start of the point (a sweep row: of its window) and at
        the end of the window (s).
    cycles : whole cycles in the measurement window.
    stage : the plan's stage: ``grid`` (a given grid), ``coarse`` or ``peak<k>`` (an adaptive plan's
        coarse grid, or its peak search in band k), ``sweep``.
    dwell_stop : what ended the dwell: ``fixed`` (settled and ``min_dwell_s``), ``steady`` (the
        steady-state rule) or ``cap`` (the steady dwell's cap, not steady).
    """

    frequency_hz: float
    target: float
    control_amplitude: float
    control_error: float
    control_phase: float
    drive_voltage: float
    amplifier_voltage: float
    current_peak: float
    displacement_pp: float
    response_amplitude: float
    response_phase: float
    response_rms: float
    control_rms: float
    time_to_converge: float
    converged: bool
    alarm: bool
    overshoot: float
    t_start: float
    t_end: float
    cycles: float
    stage: str = "grid"
    dwell_stop: str = "fixed"


@dataclass
class SineTestResult:
    """Outcome of a sine test: logged points, the failure if one stopped it, and metadata.

    ``trace`` holds one row per controller update: time (s), frequency (Hz), measured
    control amplitude (m/s^2), drive (V), relative control error.
    """

    mode: str
    points: list[PointLog]
    failure: dict[str, Any] | None
    settings: dict[str, Any]
    trace: dict[str, np.ndarray]
    seed: int
    wall_time_s: float
    shaker: str
    specimen: str
    peaks: list[dict] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.failure is None

    def column(self, name: str) -> np.ndarray:
        """One field of every point as an array."""
        return np.array([getattr(p, name) for p in self.points], dtype=float)

    def to_frame(self):
        """The points as a pandas DataFrame (one row each; metadata in ``.attrs``)."""

        cols = list(PointLog.__dataclass_fields__)
        df = pd.DataFrame([asdict(p) for p in self.points], columns=cols)
        df.attrs.update(mode=self.mode, failure=self.failure, seed=self.seed,
                        shaker=self.shaker, specimen=self.specimen, settings=self.settings,
                        wall_time_s=self.wall_time_s)
        return df


# --------------------------------------------------------------------------- sweep law

def sweep_phase(t: np.ndarray, f_start: float, rate: float, law: str) -> tuple[np.ndarray, np.ndarray]:
    """Instantaneous frequency (Hz) and phase (rad) of a sweep at time ``t`` after its start.

    ``law = "linear"``: :math:`f = f_0 + \\rho t` (``rate`` :math:`\\rho` in Hz/s),
    :math:`\\theta = 2\\pi(f_0 t + \\rho t^2/2)`.  ``law = "log"``:
    :math:`f = f_0 2^{R t/60}` (``rate`` R in oct/min),
    :math:`\\theta = 2\\pi f_0 (2^{Rt/60} - 1)/(R\\ln 2/60)`.
    A negative rate sweeps down.
    """
    t = np.asarray(t, dtype=float)
    if law == "linear":
        return f_start + rate * t, 2 * np.pi * (f_start * t + 0.5 * rate * t * t)
    if law == "log":
        b = rate * math.log(2.0) / 60.0
        if b == 0:
            return np.full_like(t, f_start), 2 * np.pi * f_start * t
        e = np.exp(b * t)
        return f_start * e, 2 * np.pi * f_start * np.expm1(b * t) / b
    raise InputError(f"law = {law!r}; valid: 'linear' (rate in Hz/s) or 'log' (rate in oct/min)")


# --------------------------------------------------------------------------- co-simulation

class _Buffers:
    """Samples of the current point (or sweep window): time, phase, channels, drive."""

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        self._t: list[np.ndarray] = []
        self._th: list[np.ndarray] = []
        self._c: list[np.ndarray] = []
        self._r: list[np.ndarray] = []
        self._u: list[np.ndarray] = []
        self._f: list[np.ndarray] = []
        self.n = 0

    def add(self, t, th, c, r, u, f) -> None:
        for lst, v in ((self._t, t), (self._th, th), (self._c, c), (self._r, r), (self._u, u), (self._f, f)):
            lst.append(v)
        self.n += t.size

    def arrays(self, keep_last: int | None = None) -> tuple[np.ndarray, ...]:
        out = tuple(np.concatenate(x) if x else np.zeros(0)
                    for x in (self._t, self._th, self._c, self._r, self._u, self._f))
        if keep_last is not None and out[0].size > keep_last:
            out = tuple(a[-keep_last:] for a in out)
            self.clear()
            self.add(*out)
        return out


class _CoSim:
    """Shaker stepper, specimen and channels advanced together (see the module docstring)."""

    def __init__(self, stepper: Any, specimen: Specimen, sensors: SensorSet, dt: float,
                 n_sub: int, seed: int):
        self.st = stepper
        self.sp = specimen
        self.dt = dt
        self.n_sub = n_sub
        self.m0 = float(specimen.instantaneous_mass)
        rate = 1.0 / dt
        self.rc = sensors.control.recorder(rate, seed)
        self.rr = sensors.response.recorder(rate, seed)
        self.c_to = sensors.control.to_accel
        self.r_to = sensors.response.to_accel
        self.t = 0.0
        self.k = 0
        self.F = 0.0
        self.F_prev = 0.0

    def run(self, n: int, phase: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
            amplitude: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, ...]:
        """Advance ``n`` steps; ``phase(t) -> (f, theta)``, ``amplitude(t) -> U`` at step starts.

        Returns the acquired samples ``(t, theta, control, response, drive, f)`` (SI).
        """
        dt = self.dt
        ks = self.k + np.arange(n + 1)
        tk = ks * dt
        f_all, th_all = phase(tk)
        U = amplitude(tk[:-1])
        u = U * np.sin(th_all[:-1])
        a_tab = np.empty(n)
        a_rsp = np.empty(n)
        st, sp, m0, single = self.st, self.sp, self.m0, self.n_sub == 1
        F, Fp = self.F, self.F_prev
        try:
            for j in range(n):
                st.time_s = tk[j]
                st.frequency_hz = f_all[j]
                a_sub = st.step(u[j], 1.5 * F - 0.5 * Fp)
                res = sp.step(float(a_sub[0]) if single else a_sub, dt)
                Fp, F = F, res.reaction_force + m0 * a_sub[-1]
                a_tab[j] = a_sub[0] if single else a_sub.mean()
                a_rsp[j] = res.response_accel
        except RigStop as err:
            raise err.at(float(f_all[j]), float(tk[j])) from None
        finally:
            self.F, self.F_prev = F, Fp
        self.k += n
        self.t = self.k * dt
        ic, vc = self.rc.feed(a_tab)
        ir, vr = self.rr.feed(a_rsp)
        # both channels share the sample rate, so ic == ir
        idx = ic
        return (tk[1:][idx], th_all[1:][idx], self.c_to(vc), self.r_to(vr), u[idx], f_all[1:][idx])


def _measure(buf: _Buffers, n_cycles: float, target: float, stepper: Any, gain: float,
             t_start: float | None, ttc: float, converged: bool, alarm_db: float,
             overshoot: float = math.nan) -> PointLog:
    t, th, c, r, u, f = buf.arrays()
    i = last_cycles(th, n_cycles)
    t, th, c, r, u, f = (a[i:] for a in (t, th, c, r, u, f))
    if t_start is None:
        t_start = float(t[0])
    ec = demodulate(c, th)
    er = demodulate(r, th)
    eu = demodulate(u, th, with_offset=False)
    rel = ec.amplitude / target - 1.0
    alarm = abs(20 * math.log10(max(ec.amplitude, 1e-300) / target)) > alarm_db
    dpp = stepper.x_max - stepper.x_min if math.isfinite(stepper.x_max - stepper.x_min) else math.nan
    return PointLog(
        frequency_hz=float(np.mean(f)), target=float(target), control_amplitude=ec.amplitude,
        control_error=rel, control_phase=ec.phase, drive_voltage=eu.amplitude,
        amplifier_voltage=gain * eu.amplitude, current_peak=float(stepper.i_peak),
        displacement_pp=float(dpp), response_amplitude=er.amplitude,
        response_phase=float(np.angle(np.exp(1j * (er.phase - ec.phase)))),
        response_rms=sample_rms(r), control_rms=sample_rms(c),
        time_to_converge=ttc, converged=converged, alarm=alarm, overshoot=float(overshoot),
        t_start=t_start, t_end=float(t[-1]), cycles=ec.cycles)


def _target_fn(target: float | Callable[[float], float]) -> Callable[[float], float]:
    if callable(target):
        return target
    v = float(target)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"target = {target!r} m/s^2; valid: a control amplitude > 0 m/s^2, or a function of frequency")
    return lambda f: v


def _preflight_stroke(actuator: Any, specimen: Specimen, freqs: np.ndarray,
                      target: Callable[[float], float]) -> None:
    """Kinematic stroke check of the profile, in test order: raise at the first offending point."""
    if not isinstance(actuator, Shaker):
        return
    sh = actuator.with_load(actuator.added_mass, payload_mass=actuator.payload_mass + specimen.static_mass)
    half = 0.5 * sh.exciter.stroke_pp
    sag = abs(sh.static_sag)
    for f in freqs:
        amp = target(float(f)) / (2 * math.pi * f) ** 2
        if amp + sag > half:
            raise ShakerLimitError(
                "stroke", 2 * amp * 1e3, 2 * (half - sag) * 1e3, "mm", float(f), predicted=True,
                detail=(f"target {target(float(f)):.4g} m/s^2 needs {2 * amp * 1e3:.3f} mm peak-to-peak; "
                        f"{sh.exciter.stroke_pp * 1e3:.3f} mm stroke less 2 x {sag * 1e3:.3f} mm static sag "
                        f"leaves {2 * (half - sag) * 1e3:.3f} mm"))


def _settings_dict(**kw: Any) -> dict[str, Any]:
    out = {}
    for k, v in kw.items():
        out[k] = asdict(v) if hasattr(v, "__dataclass_fields__") else v
    return out


class _Run:
    """Shared machinery of the two drivers."""

    def __init__(self, shaker: Any, specimen: Specimen, controller: ControllerSettings | None,
                 sensors: SensorSet | None, seed: int, dt: float | None, n_sub: int,
                 drive_filter: DriveFilter | None):
        if not isinstance(specimen, Specimen):
            raise InputError(f"specimen = {type(specimen).__name__}; valid: an object with the rig.specimen."
                             "Specimen interface (instantaneous_mass, static_mass, step, get_state, set_state, reset)")
        self.ctl = controller or ControllerSettings()
        self.sensors = sensors or SensorSet.from_toml()
        fs = self.sensors.control.sample_rate
        if self.sensors.response.sample_rate != fs:
            raise InputError("control and response channels must share one sample rate; got "
                             f"{fs!r} and {self.sensors.response.sample_rate!r} Hz")
        self.dt = 1.0 / fs if dt is None else float(dt)
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise InputError(f"dt = {dt!r} s; valid: > 0")
        self.seed = int(seed)
        self.shaker = shaker
        self.specimen = specimen
        self.stepper = _stepper(shaker, specimen, self.dt, n_sub, drive_filter)
        self.gain = shaker.amplifier.gain if isinstance(shaker, Shaker) else math.nan
        self.sim = _CoSim(self.stepper, specimen, self.sensors, self.dt, n_sub, self.seed)
        self.buf = _Buffers()
        self.trace: dict[str, list[float]] = {k: [] for k in ("t", "f", "amplitude", "drive", "error")}
        self.points: list[PointLog] = []
        self.peaks: list[dict] = []

    def update(self, loop: AmplitudeLoop, amplitude: float, target: float, t: float, f: float,
               check_bands: bool) -> float:
        """One loop update, logged in the trace; returns the relative control error."""
        rel = loop.update(amplitude, target, t, f, check_bands=check_bands)
        for k, v in (("t", t), ("f", f), ("amplitude", amplitude), ("drive", float(loop.drive(t))),
                     ("error", rel)):
            self.trace[k].append(v)
        return rel

    def trace_arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.trace.items()}

    def block(self, f: float) -> int:
        return max(4, int(math.ceil(1.0 / (f * self.dt))))

    def pretest(self, f: float, theta0: float, target: float) -> tuple[float, float]:
        """Low-level pre-test at ``f``: returns (estimated drive for the target, phase at the end)."""
        c = self.ctl
        u0 = c.pretest_drive
        ramp = 2.0 / f
        t0 = self.sim.t

        def phase(t):
            return np.full_like(t, f), theta0 + 2 * np.pi * f * (t - t0)

        def amp(t):
            return u0 * np.clip((t - t0) / ramp, 0.0, 1.0)

        n = int(math.ceil((2 + c.pretest_cycles) / (f * self.dt)))
        self.stepper.reset_peaks()
        t, th, cc, r, u, ff = self.sim.run(n, phase, amp)
        est = track(cc, th, c.pretest_cycles)
        if est is None or est.amplitude <= 0:
            raise InputError(f"pre-test at {f:g} Hz measured no control signal; check the drive and the shaker")
        u_star = u0 * target / est.amplitude
        scale = target / est.amplitude
        if isinstance(self.shaker, Shaker):
            am = self.shaker.amplifier
            v_pred = am.gain * u_star
            if v_pred > c.preflight_margin * am.voltage_limit:
                raise ShakerLimitError("amplifier voltage", v_pred, am.voltage_limit, "V", f, predicted=True,
                                       detail=(f"pre-test at {u0:g} V drive gave {est.amplitude:.4g} m/s^2; the target "
                                               f"{target:.4g} m/s^2 needs about {u_star:.4g} V drive"))
            i_pred = self.stepper.i_peak * scale
            if i_pred > c.preflight_margin * am.current_limit:
                raise ShakerLimitError("amplifier current", i_pred, am.current_limit, "A", f, predicted=True,
                                       detail=(f"pre-test peak current {self.stepper.i_peak:.4g} A at "
                                               f"{est.amplitude:.4g} m/s^2, scaled to the target"))
        return u_star, float(phase(np.array([self.sim.t]))[1][0])


def _run_guarded(run: _Run, body: Callable[[], None], mode: str, settings: dict[str, Any],
                 t_wall: float) -> SineTestResult:
    failure = None
    try:
        body()
    except RigStop as err:
        failure = err.as_dict()
    sh = run.shaker
    name = (f"{sh.exciter.name} on {sh.amplifier.name}" if isinstance(sh, Shaker) else sh.name)
    return SineTestResult(mode=mode, points=run.points, failure=failure, settings=settings,
                          trace=run.trace_arrays(), seed=run.seed, wall_time_s=_time.perf_counter() - t_wall,
                          shaker=name, specimen=getattr(run.specimen, "name", type(run.specimen).__name__),
                          peaks=run.peaks)


# --------------------------------------------------------------------------- stepped sine

@dataclass(frozen=True)
class SteadyDwell:
    """End each stepped-sine point's dwell by steady state instead of a fixed time.

    The rule is Sec. 4's (:class:`sim.steady.PhasorRule`, ``data/fidelity.toml``): per drive cycle,
    the phasor of the response channel relative to the control channel (the measured
    transmissibility, so the loop's own corrections of the drive do not count as a transient); the
    mean phasors of the last blocks of ``B = max(block_cycles, ceil(block_tau tau_c))`` cycles (``tau_c``
    = ``decay_time_s`` in cycles of the point's frequency) bound the transient left, steady when
    within ``rtol`` of the amplitude for half a block running. A point ends its dwell when that rule
    has passed, the loop has settled, and, inside a ``resonance_bands`` band, ``near_tau`` decay times
    have passed since the point's start; or at ``cap_s`` (the point is then logged
    ``dwell_stop = "cap"``, not steady). Each point runs on from the previous one's state.

    Attributes
    ----------
    decay_time_s : float  Slowest modal decay time 1/(zeta omega) of the specimen (s).
    rtol : float  Relative tolerance of the rule (1).
    block_tau : float  Block length in decay times (1).
    block_cycles : int  Shortest block (cycles).
    min_cycles : int  No verdict before this many cycles of the point (count).
    cap_s : float  Longest dwell of one point, from its start (s).
    resonance_bands : tuple of (low, high)  Bands (Hz) treated as near a resonance.
    near_tau : float  Least dwell inside a band, in decay times (1).
    """

    decay_time_s: float
    rtol: float = 0.01
    block_tau: float = 0.3
    block_cycles: int = 5
    min_cycles: int = 10
    cap_s: float = 20.0
    resonance_bands: tuple = ()
    near_tau: float = 1.0

    def check(self, f_min: float) -> None:
        """One-line errors for a bad dwell rule; ``f_min`` (Hz) the lowest test frequency."""
        def bad(name, v, valid):
            raise InputError(f"steady dwell {name} = {v!r}; valid: {valid}")
        if not (math.isfinite(self.decay_time_s) and self.decay_time_s > 0):
            bad("decay_time_s", self.decay_time_s, "a finite time > 0 s (the specimen needs damping)")
        if not (0 < self.rtol < 0.5):
            bad("rtol", self.rtol, "0 < rtol < 0.5")
        if not (math.isfinite(self.block_tau) and self.block_tau > 0):
            bad("block_tau", self.block_tau, "a finite number > 0")
        for name in ("block_cycles", "min_cycles"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                bad(name, v, "an integer >= 1")
        if not (math.isfinite(self.cap_s) and self.cap_s >= 1.0 / f_min):
            bad("cap_s", self.cap_s, f"a finite time of at least one cycle of the lowest frequency "
                f"({1.0 / f_min:.4g} s at {f_min:g} Hz)")
        if not (math.isfinite(self.near_tau) and self.near_tau >= 0):
            bad("near_tau", self.near_tau, "a finite number >= 0")
        for b in self.resonance_bands:
            if len(b) != 2 or not (0 < b[0] <= b[1]):
                bad("resonance_bands", self.resonance_bands, "(low, high) pairs in Hz, 0 < low <= high")

    def rule(self, f: float) -> PhasorRule:
        tau_c = self.decay_time_s * f
        return PhasorRule(block_cycles(tau_c, self.block_tau, self.block_cycles), tau_c, self.rtol, self.min_cycles)

    def least_dwell(self, f: float) -> float:
        """Least dwell at ``f`` (s): ``near_tau`` decay times inside a resonance band, else 0."""
        near = any(lo <= f <= hi for lo, hi in self.resonance_bands)
        return self.near_tau * self.decay_time_s if near else 0.0


@dataclass(frozen=True)
class AdaptivePlan:
    """An adaptive stepped sine: a coarse grid, then a peak search inside each band.

    The coarse grid runs in ascending order; then, band by band, :func:`sim.peaks.peak_search`
    (parabolic steps on ``1/A^2`` with golden-section safeguards) maximises the response RMS with
    the loop closed, from the coarse point of largest response inside the band (the band's middle
    if none lies in it), its first steps ``step`` either side, to a bracket of half width ``xtol``
    (the stated resolution). Every point runs on from the previous one's state.

    Attributes
    ----------
    coarse : tuple of float  The coarse grid (Hz), ascending.
    bands : tuple of (low, high)  Where to search a peak (Hz), one search each.
    xtol : float  Frequency resolution: half width of the final bracket (Hz).
    step : float  First local steps of a search (Hz).
    labels : tuple  A label per band (e.g. the mode number): the search's stage is ``peak<label>``;
        default 1, 2, ...
    starts : tuple  A start per band (Hz, or None: the coarse point of largest response in the band,
        else the band's middle), e.g. the peak of another run over the same band.
    """

    coarse: tuple
    bands: tuple
    xtol: float = 0.01
    step: float = 0.05
    labels: tuple = ()
    starts: tuple = ()

    def check(self) -> None:
        f = np.asarray(self.coarse, dtype=float)
        if (f.size == 0 and not self.bands) or not np.all(np.isfinite(f)) or np.any(f <= 0) or np.any(np.diff(f) <= 0):
            raise InputError(f"adaptive plan coarse = {list(self.coarse)!r}; valid: increasing frequencies > 0 Hz")
        if not (math.isfinite(self.xtol) and self.xtol > 0):
            raise InputError(f"adaptive plan xtol = {self.xtol!r} Hz; valid: a finite number > 0 Hz")
        if not (math.isfinite(self.step) and self.step > 0):
            raise InputError(f"adaptive plan step = {self.step!r} Hz; valid: a finite number > 0 Hz")
        for b in self.bands:
            if len(b) != 2 or not (0 < b[0] < b[1] and math.isfinite(b[1])):
                raise InputError(f"adaptive plan bands = {list(self.bands)!r}; valid: (low, high) pairs in Hz, "
                                 "0 < low < high")
        for name in ("labels", "starts"):
            v = getattr(self, name)
            if v and len(v) != len(self.bands):
                raise InputError(f"adaptive plan {name} = {list(v)!r}; valid: one per band ({len(self.bands)})")
        for b, x in zip(self.bands, self.starts):
            if x is not None and not (b[0] <= x <= b[1]):
                raise InputError(f"adaptive plan start {x!r} Hz; valid: inside its band [{b[0]!r}, {b[1]!r}] Hz")

    def start(self, k: int, coarse: Sequence[PointLog] = ()) -> float:
        """Where band ``k`` (from 0)'s search starts (Hz): the given start, else the coarse point of
        largest response inside the band, else the band's middle."""
        lo, hi = self.bands[k]
        if self.starts and self.starts[k] is not None:
            return float(self.starts[k])
        inside = [p for p in coarse if lo <= p.frequency_hz <= hi]
        return max(inside, key=lambda p: p.response_rms).frequency_hz if inside else 0.5 * (lo + hi)

    @property
    def first(self) -> float:
        """The plan's first frequency (Hz)."""
        return float(self.coarse[0]) if len(self.coarse) else self.start(0)

    @property
    def span(self) -> np.ndarray:
        """Every frequency the plan may visit, for the pre-flight checks (Hz)."""
        edges = [x for b in self.bands for x in b]
        return np.unique(np.concatenate([np.asarray(self.coarse, float), np.asarray(edges, float)]))

    def run(self, measure: Callable[[float, str], PointLog]) -> list[dict]:
        """Run the plan through ``measure(f, stage)``; the peaks found, one dict per band."""
        coarse = [measure(float(f), "coarse") for f in self.coarse]
        peaks = []
        for k, (lo, hi) in enumerate(self.bands, 1):
            start = self.start(k - 1, coarse)
            stage = f"peak{self.labels[k - 1] if self.labels else k}"
            known = {float(start): p for p in coarse if p.frequency_hz == start}  # measured already

            def evaluate(f, best, stage=stage, known=known):
                pt = known.pop(float(f), None) or measure(float(f), stage)
                return pt.response_rms, pt

            res = peak_search(evaluate, float(lo), float(hi), self.xtol, start=float(start),
                              step=min(self.step, 0.25 * (hi - lo)))
            peaks.append(dict(stage=stage, band_low=float(lo), band_high=float(hi), frequency=res.frequency,
                              amplitude=res.amplitude, resolution=res.resolution, at_edge=res.at_edge,
                              n_runs=res.n_runs))
        return peaks


def run_stepped_sine(shaker: Shaker | PrescribedBase, specimen: Specimen,
                     frequencies_hz: Sequence[float] | AdaptivePlan, target: float | Callable[[float], float], *,
                     controller: ControllerSettings | None = None,
                     open_loop_drive: float | None = None,
                     sensors: SensorSet | None = None, seed: int = 0,
                     measure_cycles: int = 10, min_dwell_s: float = 0.0,
                     steady: SteadyDwell | None = None,
                     dt: float | None = None, n_sub: int = 1,
                     drive_filter: DriveFilter | None = DriveFilter()) -> SineTestResult:
    """Stepped-sine test at ``frequencies_hz`` (in the given order) or by an :class:`AdaptivePlan`.

    Parameters
    ----------
    shaker : Shaker or PrescribedBase
    specimen : Specimen  (reset to rest at the start).
    frequencies_hz : list of float or AdaptivePlan  Test frequencies (Hz), in test order; or a
        coarse grid with a peak search in each band (``SineTestResult.peaks``).
    target : float or callable  Control amplitude (m/s^2 peak), or a function of frequency.
    controller : ControllerSettings  Loop, bands and pre-test (default settings if None).
    open_loop_drive : float, optional  If given, no loop: this fixed drive amplitude (V) at
        every point (ramped in over two cycles at the start); ``target`` is then only the
        reference for ``control_error``.
    sensors : SensorSet  Default: ``SensorSet.from_toml()``.
    seed : int  Noise seed (same seed, same result).
    measure_cycles : int  Whole cycles in each measurement window.
    min_dwell_s : float  Least time at each point before its measurement (s).
    steady : SteadyDwell, optional  End each dwell by steady state (with a cap); the measurement
        window is then the last ``max(measure_cycles, block)`` cycles of the dwell (the rule judges
        the block's mean). None: settle, then measure ``measure_cycles`` more cycles.
    dt : float  Co-simulation step (s); default the acquisition's sample period.
    n_sub : int  Substeps per step handed to the specimen.
    drive_filter : DriveFilter or None  The DAC's reconstruction filter ahead of the
        amplifier (default order 4 at 0.1 x the step rate; see :class:`rig.shaker.DriveFilter`).

    Returns
    -------
    SineTestResult  (never raises for a hardware limit or the abort band: see ``failure``).
    """
    t_wall = _time.perf_counter()
    plan = frequencies_hz if isinstance(frequencies_hz, AdaptivePlan) else None
    if plan is not None:
        plan.check()
        freqs = plan.span
        first = plan.first
    else:
        freqs = np.asarray(frequencies_hz, dtype=float).reshape(-1)
        if freqs.size == 0 or not np.all(np.isfinite(freqs)) or np.any(freqs <= 0):
            raise InputError(f"frequencies_hz = {frequencies_hz!r}; valid: one or more frequencies > 0 Hz")
        first = float(freqs[0])
    tgt = _target_fn(target)
    if int(measure_cycles) != measure_cycles or measure_cycles < 1:
        raise InputError(f"measure_cycles = {measure_cycles!r}; valid: an integer >= 1")
    if not (math.isfinite(min_dwell_s) and min_dwell_s >= 0):
        raise InputError(f"min_dwell_s = {min_dwell_s!r} s; valid: >= 0 s")
    if open_loop_drive is not None and not (math.isfinite(open_loop_drive) and open_loop_drive > 0):
        raise InputError(f"open_loop_drive = {open_loop_drive!r} V; valid: > 0 V")
    if steady is not None:
        steady.check(float(np.min(freqs)))
    run = _Run(shaker, specimen, controller, sensors, seed, dt, n_sub, drive_filter)
    specimen.reset()
    fmax = 0.5 * (1.0 / run.dt)
    if np.any(freqs >= 0.1 * fmax):
        raise InputError(f"frequencies_hz up to {freqs.max():g} Hz; valid: below a tenth of the Nyquist "
                         f"frequency {fmax:g} Hz of the co-simulation step")
    settings = _settings_dict(controller=run.ctl, open_loop_drive=open_loop_drive, drive_filter=drive_filter,
                              measure_cycles=measure_cycles, min_dwell_s=min_dwell_s, dt=run.dt,
                              n_sub=n_sub, steady=steady, plan=plan,
                              frequencies_hz=None if plan is not None else freqs.tolist())
    c = run.ctl
    state: dict[str, Any] = {}

    def start() -> None:
        theta = 0.0
        if open_loop_drive is None:
            u_star, theta = run.pretest(first, theta, tgt(first))
            loop = AmplitudeLoop(c, c.pretest_drive, run.sim.t)
            # start-up: ramp at the compression rate from the pre-test level to startup_db
            # below the estimated drive, then close the loop
            loop.start_ramp(u_star * 10 ** (c.startup_db / 20.0), c.compression, run.sim.t)
            amp = loop.drive
        else:
            loop = None
            t_ol0, ramp = run.sim.t, 2.0 / first

            def amp(t):
                return open_loop_drive * np.clip((np.asarray(t) - t_ol0) / ramp, 0.0, 1.0)
        state.update(theta=theta, loop=loop, amp=amp)

    def measure(f: float, stage: str = "grid") -> PointLog:
        """One point at ``f`` (Hz), phase-continuous from the previous one; logged and returned."""
        loop, amp, theta = state["loop"], state["amp"], state["theta"]
        T = tgt(f)
        run.buf.clear()
        t_pt, th_pt = run.sim.t, theta

        def phase(t, f=f, th0=th_pt, t0=t_pt):
            return np.full_like(t, f), th0 + 2 * np.pi * f * (t - t0)

        nb = run.block(f)
        keep = nb * (c.tracking_cycles + 2)
        n_cycles = int(measure_cycles)
        if steady is not None:
            # the rule judges block means, so the measurement is over a block at least
            rule, least = steady.rule(f), max(min_dwell_s, steady.least_dwell(f))
            n_cycles = max(n_cycles, rule.block)
            keep = max(keep, nb * (n_cycles + 2))
        streak, entered, ttc, converged = 0, math.nan, math.nan, False
        side, overshoot = 0.0, 0.0
        verdict, dwell_stop = None, "fixed"
        # settle: loop active, bands not checked (a new step starts off target);
        # open loop: dwell only; with a steady dwell also until the response is steady
        while True:
            run.buf.add(*run.sim.run(nb, phase, amp))
            t_now = run.sim.t
            if steady is not None:
                _, th, cc, rr, *_ = run.buf.arrays(keep_last=keep)
                i = last_cycles(th, 1)
                if th[-1] - th[0] >= 2 * np.pi and th.size - i >= 3:
                    ec, er = demodulate(cc[i:], th[i:]), demodulate(rr[i:], th[i:])
                    if ec.amplitude > 0:   # the rule's verdict on this cycle (it persists inside the rule)
                        verdict = rule.add(er.amplitude / ec.amplitude * np.exp(1j * (er.phase - ec.phase)))
            if loop is None:
                if t_now - t_pt >= max(min_dwell_s, 2.0 / f):
                    if steady is None:
                        break
                    if verdict == "steady" and t_now - t_pt >= least:
                        dwell_stop = "steady"
                        break
                    if t_now - t_pt >= steady.cap_s:
                        dwell_stop = "cap"
                        break
                continue
            if loop.ramping(t_now):
                continue
            _, th, cc, *_ = run.buf.arrays(keep_last=keep)
            est = track(cc, th, c.tracking_cycles)
            if est is None:
                continue
            rel = run.update(loop, est.amplitude, T, t_now, f, check_bands=False)
            side = side or (-1.0 if rel < 0 else 1.0)
            overshoot = max(overshoot, -side * rel)
            if abs(rel) <= c.settle_tolerance:
                entered = t_now if streak == 0 else entered
                streak += 1
            else:
                streak = 0
            settled = streak >= c.settle_confirm and t_now - t_pt >= min_dwell_s
            if settled and not converged:
                converged, ttc = True, entered - t_pt
            if steady is None:
                if settled:
                    break
            else:
                # the loop within its tolerance over the whole measurement window, the response steady
                held = streak >= max(c.settle_confirm, n_cycles - c.tracking_cycles + 1)
                if held and verdict == "steady" and t_now - t_pt >= least:
                    dwell_stop = "steady"
                    break
                if (settled and t_now - t_pt >= steady.cap_s) or t_now - t_pt > max(c.max_settle_s, steady.cap_s):
                    dwell_stop = "cap"
                    break
            if t_now - t_pt > c.max_settle_s and not converged:
                if abs(db(1.0 + rel)) > c.abort_db:
                    raise ControlAbort("abort band", abs(db(1.0 + rel)), c.abort_db, "dB", f, t_now,
                                       detail=f"not settled within {c.max_settle_s:g} s")
                dwell_stop = "fixed" if steady is None else "cap"
                break
        if steady is None:
            # measure: whole cycles with the loop running and the bands checked
            run.buf.clear()
            run.stepper.reset_peaks()
            n_meas = int(math.ceil(measure_cycles / (f * run.dt))) + 2
            done = 0
            while done < n_meas:
                n = min(nb, n_meas - done)
                run.buf.add(*run.sim.run(n, phase, amp))
                done += n
                if loop is not None and done < n_meas:
                    _, th, cc, *_ = run.buf.arrays()
                    est = track(cc, th, c.tracking_cycles)
                    if est is not None:
                        rel = run.update(loop, est.amplitude, T, run.sim.t, f, check_bands=True)
                        overshoot = max(overshoot, -side * rel) if side else overshoot
        pt = _measure(run.buf, n_cycles, T, run.stepper, run.gain, t_pt, ttc,
                      converged, c.alarm_db, overshoot if loop is not None else math.nan)
        pt.stage, pt.dwell_stop = stage, dwell_stop
        run.stepper.reset_peaks()
        if loop is not None and abs(db(pt.control_amplitude / T)) > c.abort_db:
            raise ControlAbort("abort band", abs(db(pt.control_amplitude / T)), c.abort_db, "dB", f,
                               run.sim.t, detail="over the measurement window")
        run.points.append(pt)
        state["theta"] = float(phase(np.array([run.sim.t]))[1][0])
        return pt

    def body() -> None:
        _preflight_stroke(shaker, specimen, freqs, tgt)
        start()
        if plan is None:
            for f in freqs:
                measure(float(f))
        else:
            run.peaks.extend(plan.run(measure))

    return _run_guarded(run, body, "stepped" if open_loop_drive is None else "stepped, open loop",
                        settings, t_wall)


# --------------------------------------------------------------------------- swept sine

def run_swept_sine(shaker: Shaker | PrescribedBase, specimen: Specimen, f_start: float, f_stop: float,
                   target: float | Callable[[float], float], rate: float, *, law: str = "log",
                   controller: ControllerSettings | None = None, sensors: SensorSet | None = None,
                   seed: int = 0, log_every_cycles: int = 1, dt: float | None = None,
                   n_sub: int = 1, drive_filter: DriveFilter | None = DriveFilter()) -> SineTestResult:
    """Swept-sine test from ``f_start`` to ``f_stop`` (Hz) with continuous correction.

    ``law = "log"``: ``rate`` in oct/min; ``"linear"``: ``rate`` in Hz/s (its sign is set
    by the direction of the sweep).  The loop first locks at ``f_start`` (pre-test, start-up,
    settle) and then sweeps; each log row covers the last ``tracking_cycles`` cycles,
    ``time_to_converge`` is the start-up lock time in the first row and NaN after.
    Other parameters as :func:`run_stepped_sine`.
    """
    t_wall = _time.perf_counter()
    for n_, v in (("f_start", f_start), ("f_stop", f_stop), ("rate", rate)):
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"{n_} = {v!r}; valid: > 0")
    if f_start == f_stop:
        raise InputError(f"f_stop = {f_stop!r} Hz; valid: different from f_start")
    if law not in ("log", "linear"):
        raise InputError(f"law = {law!r}; valid: 'log' (rate in oct/min) or 'linear' (rate in Hz/s)")
    if int(log_every_cycles) != log_every_cycles or log_every_cycles < 1:
        raise InputError(f"log_every_cycles = {log_every_cycles!r}; valid: an integer >= 1")
    tgt = _target_fn(target)
    run = _Run(shaker, specimen, controller, sensors, seed, dt, n_sub, drive_filter)
    specimen.reset()
    fmax = 0.5 / run.dt
    if max(f_start, f_stop) >= 0.1 * fmax:
        raise InputError(f"sweep up to {max(f_start, f_stop):g} Hz; valid: below a tenth of the Nyquist "
                         f"frequency {fmax:g} Hz of the co-simulation step")
    sgn = 1.0 if f_stop > f_start else -1.0
    r = sgn * rate
    if law == "linear":
        duration = (f_stop - f_start) / r
    else:
        duration = math.log2(f_stop / f_start) / (r / 60.0)
    settings = _settings_dict(controller=run.ctl, law=law, rate=rate, drive_filter=drive_filter,
                              rate_unit="oct/min" if law == "log" else "Hz/s", f_start=f_start,
                              f_stop=f_stop, log_every_cycles=log_every_cycles, dt=run.dt, n_sub=n_sub)
    c = run.ctl

    def body() -> None:
        grid = np.geomspace(f_start, f_stop, 200) if law == "log" else np.linspace(f_start, f_stop, 200)
        _preflight_stroke(shaker, specimen, grid, tgt)
        # lock at f_start: one stepped point's worth of settling
        f0 = float(f_start)
        u_star, theta = run.pretest(f0, 0.0, tgt(f0))
        loop = AmplitudeLoop(c, c.pretest_drive, run.sim.t)
        loop.start_ramp(u_star * 10 ** (c.startup_db / 20.0), c.compression, run.sim.t)
        t_lock0 = run.sim.t
        th_lock0 = theta

        def phase_lock(t):
            return np.full_like(t, f0), th_lock0 + 2 * np.pi * f0 * (t - t_lock0)

        nb = run.block(f0)
        streak, entered = 0, math.nan
        while True:
            out = run.sim.run(nb, phase_lock, loop.drive)
            run.buf.add(*out)
            t_now = run.sim.t
            if loop.ramping(t_now):
                continue
            _, th, cc, *_ = run.buf.arrays(keep_last=int(4 * nb * c.tracking_cycles))
            est = track(cc, th, c.tracking_cycles)
            if est is None:
                continue
            rel = run.update(loop, est.amplitude, tgt(f0), t_now, f0, check_bands=False)
            if abs(rel) <= c.settle_tolerance:
                entered = t_now if streak == 0 else entered
                streak += 1
            else:
                streak = 0
            if streak >= c.settle_confirm:
                break
            if t_now - t_lock0 > c.max_settle_s:
                raise ControlAbort("abort band", abs(db(1.0 + rel)), c.abort_db, "dB", f0, t_now,
                                   detail=f"no lock at the start frequency within {c.max_settle_s:g} s")
        ttc_first = entered - t_lock0
        theta = float(phase_lock(np.array([run.sim.t]))[1][0])
        # sweep
        t_sw0 = run.sim.t
        th_sw0 = theta

        def phase_sweep(t):
            f, th = sweep_phase(np.asarray(t) - t_sw0, f0, r, law)
            return f, th_sw0 + th

        run.buf.clear()
        run.stepper.reset_peaks()
        cycles_since_log = 0
        first = True
        while run.sim.t - t_sw0 < duration:
            f_now = float(phase_sweep(np.array([run.sim.t]))[0][0])
            n = run.block(f_now)
            n = min(n, max(1, int(math.ceil((duration - (run.sim.t - t_sw0)) / run.dt))))
            out = run.sim.run(n, phase_sweep, loop.drive)
            run.buf.add(*out)
            t_now = run.sim.t
            keep = int(2 * run.block(max(f_now, 1e-3)) * (c.tracking_cycles + 1))
            _, th, cc, _, _, fw = run.buf.arrays(keep_last=keep)
            i = last_cycles(th, c.tracking_cycles)
            est = track(cc, th, c.tracking_cycles)
            if est is None:
                continue
            f_win = float(np.mean(fw[i:]))
            T = tgt(f_win)
            run.update(loop, est.amplitude, T, t_now, f_win, check_bands=True)
            cycles_since_log += 1
            if cycles_since_log >= log_every_cycles:
                cycles_since_log = 0
                pt = _measure(run.buf, c.tracking_cycles, T, run.stepper, run.gain, None,
                              ttc_first if first else math.nan, True, c.alarm_db)
                first = False
                pt.stage = "sweep"
                run.points.append(pt)
                run.stepper.reset_peaks()

    return _run_guarded(run, body, f"swept ({law})", settings, t_wall)
