"""rig.sine_test: the closed loop against a fixed drive across a resonance, the rig against the
ideal prescribed base, the co-simulation against the monolithic model, limits reported with
the points kept, swept sine, reproducibility, and a specimen written against the protocol only."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tmpd.rig.controller import ControllerSettings, demodulate
from tmpd.rig.sensors import SensorSet
from tmpd.rig.shaker import DriveFilter, Shaker
from tmpd.rig.sine_test import (PointLog, PrescribedBase, SineTestResult, _CoSim, _stepper,
                           run_stepped_sine, run_swept_sine, sweep_phase)
from tmpd.rig.specimen import LinearSpecimen, SpecimenStep
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs

import rig_helpers as H

ACROSS = np.round(np.arange(5.0, 7.001, 0.1), 3)     # 21 points through the first resonance


@pytest.fixture(scope="module")
def closed():
    return run_stepped_sine(H.shaker(), H.specimen(), ACROSS, H.G_TARGET, seed=11)


@pytest.fixture(scope="module")
def open_loop(closed):
    """The same points at the fixed drive that gives the target at the first point."""
    u0 = closed.points[0].drive_voltage
    return run_stepped_sine(H.shaker(), H.specimen(), ACROSS, H.G_TARGET, open_loop_drive=u0,
                            min_dwell_s=8.0, seed=11)


# ------------------------------------------------------------------ the loop holds, a fixed drive does not
def test_loop_holds_two_percent_at_every_point_across_the_resonance(closed):
    assert closed.ok, closed.failure
    assert len(closed.points) == ACROSS.size
    err = closed.column("control_error")
    assert np.all(np.abs(err) <= 0.02), np.round(err, 4)
    assert np.all(closed.column("converged") == 1)
    assert not np.any(closed.column("alarm"))
    # the response really goes through the resonance: RMS tip acceleration peaks at 5.9 Hz
    rms = closed.column("response_rms")
    assert ACROSS[np.argmax(rms)] == pytest.approx(H.F1)
    assert rms.max() / rms.min() > 10


def test_fixed_drive_visibly_does_not(open_loop, closed):
    err = open_loop.column("control_error")
    assert open_loop.ok and abs(err[0]) < 0.02
    assert np.max(np.abs(err)) > 0.3            # the specimen pulls the table by tens of percent
    assert err.min() < -0.3 and err.max() > 0.3  # dip at the specimen's resonance, peak at the coupled mode
    # the loop's drive varies by the same factor the fixed drive misses by
    drive = closed.column("drive_voltage")
    assert drive.max() / drive.min() > 2


def test_log_columns(closed):
    df = closed.to_frame()
    for col in ("frequency_hz", "target", "control_amplitude", "drive_voltage", "control_error",
                "time_to_converge", "response_rms", "amplifier_voltage", "current_peak", "displacement_pp"):
        assert col in df.columns
    assert np.allclose(df.amplifier_voltage, 10.0 * df.drive_voltage)
    assert df.attrs["mode"] == "stepped" and df.attrs["failure"] is None
    assert np.all(df.time_to_converge > 0) and np.all(np.isfinite(df.time_to_converge))
    # at 0.3 m/s^2 the 4809 needs well under a volt and an ampere, and 1 mm of stroke
    assert df.current_peak.max() < 1.0 and df.displacement_pp.max() < 1.5e-3


# ------------------------------------------------------------------ rig = ideal base away from resonance
AWAY = [4.0, 4.5, 5.0, 7.0, 8.0, 9.0, 12.0]     # >= 0.9 Hz from both modes


@pytest.fixture(scope="module")
def away():
    return run_stepped_sine(H.shaker(), H.specimen(), AWAY, H.G_TARGET, min_dwell_s=15.0, seed=5)


def test_rig_equals_ideal_base_away_from_resonance(away):
    """At the achieved base acceleration, the RMS tip acceleration equals the steady state of
    the prescribed-base model |H(f)| A / sqrt(2) within 1 %."""
    assert away.ok, away.failure
    sp = H.specimen()
    f = away.column("frequency_hz")
    A = away.column("control_amplitude")
    ideal = np.abs(sp.frequency_response(f)[1]) * A / math.sqrt(2)
    dev = away.column("response_rms") / ideal - 1
    assert np.all(np.abs(dev) < 0.01), np.round(dev, 4)


def test_rig_equals_prescribed_base_run():
    """The same pipeline with the ideal actuator (PrescribedBase): transmissibility within 1 %."""
    f = [4.5, 8.0]
    kw = dict(min_dwell_s=15.0, seed=5)
    rig = run_stepped_sine(H.shaker(), H.specimen(), f, H.G_TARGET, **kw)
    ideal = run_stepped_sine(PrescribedBase(), H.specimen(), f, H.G_TARGET, **kw)
    t_rig = rig.column("response_rms") / rig.column("control_amplitude")
    t_ideal = ideal.column("response_rms") / ideal.column("control_amplitude")
    assert np.allclose(t_rig, t_ideal, rtol=0.01)
    assert np.all(np.abs(ideal.column("control_error")) < 0.005)


# ------------------------------------------------------------------ co-simulation vs monolithic model
@pytest.mark.parametrize("f", [4.0, 5.9, 12.0])
def test_cosimulation_matches_monolithic_model(f):
    """Fixed drive through the partitioned co-simulation (instantaneous mass lumped, the rest of
    the reaction lagged one step with extrapolation) against the coupled linear model
    (shaker.coupled_state_space x drive filter): steady table acceleration within 0.1 % and
    the response/table ratio within 0.3 %."""
    sh, sp = H.shaker(), H.specimen(zeta=0.05)
    dt, U = 1 / 2048, 0.1
    st = _stepper(sh, sp, dt, 1, DriveFilter())
    sim = _CoSim(st, sp, SensorSet.from_toml(noise=False), dt, 1, 0)
    t, th, c, r, u, _ = sim.run(int(8.0 / dt), lambda t: (np.full_like(t, f), 2 * np.pi * f * t),
                                lambda t: np.full_like(t, U))
    m = t > 6.0
    ec, er = demodulate(c[m], th[m]), demodulate(r[m], th[m])
    w = 2 * np.pi * f
    Hf = np.asarray(DriveFilter().state_space(1 / dt)(1j * w)).ravel()[0]
    Ha = sh.frequency_response(f, specimen=sp)[0] * Hf
    assert ec.amplitude / U == pytest.approx(abs(Ha), rel=1e-3)
    assert er.amplitude / ec.amplitude == pytest.approx(abs(sp.frequency_response(f)[1][0]), rel=3e-3)


# ------------------------------------------------------------------ limits: reported, points kept
def test_stroke_too_long_at_4_hz_reported_before_the_first_point():
    res = run_stepped_sine(H.shaker(), H.specimen(), [4.0, 5.0, 6.0], 10.0)
    assert not res.ok and res.points == []
    fl = res.failure
    assert fl["limit"] == "stroke" and fl["predicted"] and fl["frequency_hz"] == 4.0
    assert fl["value"] == pytest.approx(2 * 10.0 / (2 * np.pi * 4.0) ** 2 * 1e3, rel=1e-9)   # 31.7 mm
    # the stroke less twice the static sag under the model's gravity (0.45 kg on 12 kN/m at 9.81 m/s^2)
    sh, sp = H.shaker(), H.specimen()
    sag = sp.static_mass * load_inputs()["gravity"] / sh.exciter.suspension_stiffness
    assert fl["limit_value"] == pytest.approx((sh.exciter.stroke_pp - 2 * sag) * 1e3, rel=1e-12)
    assert "stroke limit exceeded at 4.00 Hz: 31.66 mm > 7.264 mm (predicted before the run)" in fl["message"]


def test_stroke_reported_in_test_order():
    """A profile that only fails at its last frequency still stops before the first point."""
    res = run_stepped_sine(H.shaker(), H.specimen(), [12.0, 8.0, 4.0], 4.0)
    assert res.points == [] and res.failure["frequency_hz"] == 4.0


def test_target_beyond_the_amplifier_reported_at_the_first_point():
    """3 m/s^2 at the specimen's resonance: inside the stroke, but the pre-test extrapolates
    to ~10 A of coil current.  Below resonance the 4809's current and stroke limits nearly
    coincide (current ~ k x / Bl), so the amplifier runs out first where the specimen absorbs."""
    res = run_stepped_sine(H.shaker(), H.specimen(), [H.F1, 6.5], 3.0)
    assert res.points == []
    fl = res.failure
    assert fl["limit"] == "amplifier current" and fl["frequency_hz"] == H.F1
    # the pre-test (a few cycles at a low level) sees the table before the specimen's absorption
    # builds up, so at a lightly damped resonance it may under-predict; then the limit trips
    # during the start-up of the first point instead of before it
    assert fl["value"] > (0.95 if fl["predicted"] else 1.0) * 7.07
    # a lower amplifier voltage setting is reported as the voltage limit, at the first point
    res = run_stepped_sine(Shaker.from_toml(voltage_limit=1.5), H.specimen(), [H.F1, 6.5], 0.3)
    assert res.points == [] and res.failure["limit"] == "amplifier voltage"
    assert res.failure["frequency_hz"] == H.F1
    # off resonance the pre-test extrapolation is good and stops the test before the first point
    res = run_stepped_sine(Shaker.from_toml(voltage_limit=1.5), H.specimen(), [8.0, 6.5], 1.0)
    assert res.points == [] and res.failure["limit"] == "amplifier voltage" and res.failure["predicted"]


def test_limit_during_the_run_keeps_the_points_measured():
    """A 6 V amplifier limit is enough off resonance at 1.2 m/s^2 but not at 5.9 Hz, where the
    specimen's absorption doubles the drive needed: the test stops there, the earlier points kept."""
    sh = Shaker.from_toml(voltage_limit=6.0)
    f = [5.0, 5.3, 5.6, 5.9, 6.2]
    res = run_stepped_sine(sh, H.specimen(), f, 1.2)
    assert not res.ok
    fl = res.failure
    assert fl["limit"] == "amplifier voltage" and not fl["predicted"]
    assert fl["frequency_hz"] == H.F1 and math.isfinite(fl["time_s"])
    assert [p.frequency_hz for p in res.points] == pytest.approx(f[:3])
    assert all(abs(p.control_error) < 0.02 for p in res.points)
    assert res.to_frame().attrs["failure"]["limit"] == "amplifier voltage"


# ------------------------------------------------------------------ swept sine
def test_sweep_law():
    t = np.linspace(0, 60, 60001)
    f, th = sweep_phase(t, 4.0, 1.0, "log")
    assert f[-1] == pytest.approx(8.0)                        # 1 oct/min for a minute
    assert np.allclose(np.gradient(th, t)[1:-1] / (2 * np.pi), f[1:-1], rtol=1e-6)
    f, th = sweep_phase(t, 4.0, 0.1, "linear")
    assert f[-1] == pytest.approx(10.0)
    assert np.allclose(np.gradient(th, t)[1:-1] / (2 * np.pi), f[1:-1], rtol=1e-6)


def test_swept_sine_holds_away_from_resonance():
    res = run_swept_sine(H.shaker(), H.specimen(), 7.0, 9.0, H.G_TARGET, 0.05, law="linear", seed=2)
    assert res.ok, res.failure
    f = res.column("frequency_hz")
    assert f[0] == pytest.approx(7.0, abs=0.05) and f[-1] == pytest.approx(9.0, abs=0.05)
    assert np.all(np.diff(f) > 0)
    assert np.all(np.abs(res.column("control_error")) < 0.02)
    assert math.isfinite(res.points[0].time_to_converge)
    assert res.to_frame().attrs["mode"] == "swept (linear)"


@pytest.mark.slow
def test_swept_sine_through_the_resonances_needs_a_slow_rate():
    """4-12 Hz at 0.25 oct/min (6.3 min): within 2 % away from the modes (> 0.6 Hz from 5.9 Hz and
    > 0.8 Hz from 10.3 Hz), but about 14 % off at the first resonance; at 1 oct/min ~6 % off
    even away from them.  The campaign therefore uses the stepped sine."""
    sh, sp = H.shaker(), H.specimen()
    res = run_swept_sine(sh, sp, 4.0, 12.0, H.G_TARGET, 0.25, law="log")
    f, e = res.column("frequency_hz"), np.abs(res.column("control_error"))
    away = (abs(f - H.F1) > 0.6) & (abs(f - H.F2) > 0.8)
    assert res.ok and e[away].max() < 0.02 and e.max() > 0.05


# ------------------------------------------------------------------ reproducibility, inputs
def test_same_seed_same_result():
    kw = dict(measure_cycles=4)
    a = run_stepped_sine(H.shaker(), H.specimen(), [6.5], H.G_TARGET, seed=3, **kw).to_frame()
    b = run_stepped_sine(H.shaker(), H.specimen(), [6.5], H.G_TARGET, seed=3, **kw).to_frame()
    c = run_stepped_sine(H.shaker(), H.specimen(), [6.5], H.G_TARGET, seed=4, **kw).to_frame()
    assert a.equals(b)
    assert a.control_amplitude[0] != c.control_amplitude[0]


def test_bad_inputs():
    with pytest.raises(InputError, match="frequencies_hz"):
        run_stepped_sine(H.shaker(), H.specimen(), [], 0.3)
    with pytest.raises(InputError, match="target"):
        run_stepped_sine(H.shaker(), H.specimen(), [5.0], -0.3)
    with pytest.raises(InputError, match="specimen"):
        run_stepped_sine(H.shaker(), object(), [5.0], 0.3)
    with pytest.raises(InputError, match="law"):
        run_swept_sine(H.shaker(), H.specimen(), 4.0, 12.0, 0.3, 1.0, law="cubic")
    with pytest.raises(InputError, match="Nyquist"):
        run_stepped_sine(H.shaker(), H.specimen(), [500.0], 0.3)


# ------------------------------------------------------------------ a specimen written against the protocol
class OscillatorOnMass:
    """A rigid mass M0 carrying a spring-mass-damper (m, k, c), integrated by its own
    symplectic-Euler substeps: an example of what an external simulator implements."""

    def __init__(self, M0: float, m: float, k: float, c: float):
        self.M0, self.m, self.k, self.c = M0, m, k, c
        self.x = np.zeros(2)          # relative displacement, velocity of m

    instantaneous_mass = property(lambda self: self.M0)
    static_mass = property(lambda self: self.M0 + self.m)

    def step(self, a_base, dt):
        a = np.atleast_1d(np.asarray(a_base, dtype=float))
        h = dt / a.size / 2
        x, v = self.x
        r_sum = 0.0
        for aj in a:
            for _ in range(2):
                v += h * (-(self.k * x + self.c * v) / self.m - aj)
                x += h * v
                r_sum += -(self.k * x + self.c * v) / self.m       # absolute acceleration of m
        self.x = np.array([x, v])
        spring = self.k * x + self.c * v
        return SpecimenStep(-self.M0 * a[-1] + spring, r_sum / (2 * a.size))

    def get_state(self):
        return self.x.copy()

    def set_state(self, s):
        self.x = np.array(s, dtype=float)

    def reset(self):
        self.x = np.zeros(2)


def test_external_specimen_through_the_protocol():
    """The duck-typed specimen (substeps n_sub=2) gives the result of the equivalent LinearSpecimen."""
    M0, m, fn, zeta = 0.2, 0.25, 5.9, 0.02
    k = m * (2 * np.pi * fn) ** 2
    c = 2 * zeta * math.sqrt(k * m)
    ext = OscillatorOnMass(M0, m, k, c)
    lin = LinearSpecimen.from_modal([fn], zeta, [math.sqrt(m)], [1 / math.sqrt(m)], M0 + m)
    f = [5.5, 6.5]
    a = run_stepped_sine(H.shaker(), ext, f, H.G_TARGET, n_sub=2, seed=1, min_dwell_s=3.0)
    b = run_stepped_sine(H.shaker(), lin, f, H.G_TARGET, n_sub=2, seed=1, min_dwell_s=3.0)
    assert a.ok and b.ok
    assert np.allclose(a.column("response_rms"), b.column("response_rms"), rtol=5e-3)
    assert np.allclose(a.column("drive_voltage"), b.column("drive_voltage"), rtol=5e-3)
