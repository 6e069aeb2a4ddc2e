"""rig.shaker: data file, closed-form transfer function and asymptotes, resonance,
discretisation, energy balance, limits, coupling with a linear specimen."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from tmpd.rig.shaker import (DriveFilter, RigStop, Shaker, ShakerLimitError, default_hardware_path,
                        load_hardware)
from tmpd.rig.specimen import LinearSpecimen, RigidMass
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs

import rig_helpers as H


@pytest.fixture(scope="module")
def sh() -> Shaker:
    return H.shaker()


# ------------------------------------------------------------------ data file
def test_data_file_values_in_si(sh):
    e, a = sh.exciter, sh.amplifier
    assert "4809" in e.name and "2718" in a.name
    assert e.moving_mass == pytest.approx(0.060)
    assert e.suspension_stiffness == pytest.approx(12.0e3)
    assert e.force_factor == pytest.approx(6.4)
    assert e.coil_inductance == pytest.approx(0.3e-3)
    assert e.stroke_pp == pytest.approx(8.0e-3)
    assert a.voltage_limit == pytest.approx(21.2) and a.current_limit == pytest.approx(7.07)


def test_force_factor_consistent_with_rated_force(sh):
    """Bl x peak current limit reproduces the 44.5 N rating within 2 %."""
    e, a = sh.exciter, sh.amplifier
    assert e.force_factor * a.current_limit == pytest.approx(e.rated_force, rel=0.02)


def test_every_entry_states_source_and_basis():
    import tomllib

    raw = tomllib.loads(default_hardware_path().read_text())
    for sec, entries in raw.items():
        for key, e in entries.items():
            assert e["source"].strip(), f"{sec}.{key}"
            if e["basis"] == "estimate":
                assert "reason" in e and "min" in e and "max" in e, f"{sec}.{key} estimate needs reason and range"


def _rewrite(tmp_path: Path, old: str, new: str) -> Path:
    text = default_hardware_path().read_text()
    assert old in text
    p = tmp_path / "shaker.toml"
    p.write_text(text.replace(old, new, 1))
    return p


def test_loader_refuses_unknown_key(tmp_path):
    p = _rewrite(tmp_path, "[exciter.moving_mass]", "[exciter.moving_mas]")
    with pytest.raises(InputError, match="moving_mas"):
        load_hardware(p)


def test_loader_refuses_wrong_unit(tmp_path):
    p = _rewrite(tmp_path, 'value = 12.0\nunit = "N/mm"', 'value = 12.0\nunit = "kg"')
    with pytest.raises(InputError, match="suspension_stiffness.*unit"):
        load_hardware(p)


def test_loader_refuses_estimate_outside_its_range(tmp_path):
    p = _rewrite(tmp_path, 'value = 0.3\nunit = "mH"', 'value = 3.0\nunit = "mH"')
    with pytest.raises(InputError, match="coil_inductance"):
        load_hardware(p)


def test_override_and_unknown_override():
    assert Shaker.from_toml(voltage_limit=5.0).amplifier.voltage_limit == 5.0
    with pytest.raises(InputError, match="voltag_limit"):
        Shaker.from_toml(voltag_limit=5.0)


# ------------------------------------------------------------------ transfer function
def _closed_form(sh: Shaker, f):
    e, g = sh.exciter, sh.amplifier.gain
    s = 2j * np.pi * np.asarray(f)
    return g * e.force_factor * s ** 2 / ((e.coil_inductance * s + sh.loop_resistance)
                                         * (sh.mass * s ** 2 + e.suspension_damping * s
                                            + e.suspension_stiffness) + e.force_factor ** 2 * s)


def test_state_space_equals_closed_form(sh):
    f = np.geomspace(0.1, 1e5, 60)
    Hss = sh.frequency_response(f)
    assert np.allclose(Hss, _closed_form(sh, f), rtol=1e-9, atol=0)
    Htf = np.asarray(sh.tf_voltage_to_accel()(2j * np.pi * f)).ravel()
    assert np.allclose(Htf, Hss, rtol=1e-9)
    sys = sh.state_space()
    assert list(sys.input_labels) == ["u", "F_load"]
    assert list(sys.output_labels) == ["accel", "vel", "disp", "current"]


def test_low_frequency_asymptote(sh):
    """f << sqrt(k/m)/2pi: a/u -> g Bl w^2 / (R_t k), exact to O((f/f_s)^2)."""
    e = sh.exciter
    for f in (0.05, 0.5):
        w = 2 * np.pi * f
        asym = sh.amplifier.gain * e.force_factor * w ** 2 / (sh.loop_resistance * e.suspension_stiffness)
        rel = abs(sh.frequency_response(f)[0]) / asym - 1
        assert abs(rel) < 3 * (f / sh.suspension_frequency_hz) + 1e-6


def test_mass_line_asymptote():
    """With the electrical corner far above the mechanical scales, a/u -> g Bl / (R_t m)."""
    sh = Shaker.from_toml(coil_inductance=1e-9)
    e = sh.exciter
    asym = sh.amplifier.gain * e.force_factor / (sh.loop_resistance * sh.mass)
    w = 2e6   # rad/s: (c + Bl^2/R_t)/(m w) ~ 3e-4, w L / R_t ~ 1e-3
    assert abs(sh.frequency_response(w / (2 * np.pi))[0]) == pytest.approx(asym, rel=3e-3)


def test_inductive_asymptote(sh):
    """f >> R_t/(2 pi L): a/u -> g Bl / (L m w)."""
    e = sh.exciter
    w = 2 * np.pi * 1e6
    asym = sh.amplifier.gain * e.force_factor / (e.coil_inductance * sh.mass * w)
    assert abs(sh.frequency_response(w / (2 * np.pi))[0]) == pytest.approx(asym, rel=3e-3)


@pytest.mark.parametrize("added", [0.0, 0.45])
def test_suspension_resonance_at_sqrt_k_over_m(added):
    """Velocity is in phase with the drive exactly at sqrt(k/m) when L -> 0."""
    sh = Shaker.from_toml(coil_inductance=1e-12, added_mass=added)
    fn = math.sqrt(sh.exciter.suspension_stiffness / sh.mass) / (2 * math.pi)
    assert fn == pytest.approx(sh.suspension_frequency_hz)
    ph = lambda f: np.angle(sh.frequency_response(f, output="vel")[0])
    f0 = brentq(ph, 0.5 * fn, 2 * fn, xtol=1e-10)
    assert f0 == pytest.approx(fn, rel=1e-6)
    # with the coil inductance, Im[(R_t + jwL)(c + j(mw - k/w))] = 0 moves it to
    # sqrt(k / (m + L c / R_t)) exactly
    real = Shaker.from_toml(added_mass=added)
    e = real.exciter
    f1 = brentq(lambda f: np.angle(real.frequency_response(f, output="vel")[0]), 0.5 * fn, 2 * fn, xtol=1e-10)
    m_eff = real.mass + e.coil_inductance * e.suspension_damping / real.loop_resistance
    assert f1 == pytest.approx(math.sqrt(e.suspension_stiffness / m_eff) / (2 * math.pi), rel=1e-6)


# ------------------------------------------------------------------ discretisation
def test_zoh_step_response_exact(sh):
    dt = 1 / 2048
    d = sh.discretise(dt)
    n = 400
    y = np.empty(n)
    d.reset()
    for k in range(n):
        d.step(0.1, 0.0)
        y[k] = d.outputs(0.1, 0.0)[1]   # velocity at t_{k+1}
    t = dt * np.arange(1, n + 1)
    ref = control.forced_response(sh.state_space()[1, 0], np.concatenate([[0], t]), 0.1 * np.ones(n + 1)).outputs[1:]
    assert np.allclose(y, ref, rtol=0, atol=1e-9 * np.max(abs(ref)))


def test_discrete_frequency_response_matches_continuous(sh):
    """Below 12 Hz the ZOH model is the continuous one delayed by half a step, to O((w dt)^2)
    (constant about 3 here, set by the fast electrical pole)."""
    dt = 1 / 2048
    sd = sh.discretise(dt).sys
    for f in (4.0, 8.0, 12.0):
        w = 2 * np.pi * f
        Hd = np.asarray(sd(np.exp(1j * w * dt)))[1, 0]          # velocity output (no feedthrough)
        Hc = sh.frequency_response(f, output="vel")[0] * np.exp(-0.5j * w * dt)
        assert abs(Hd / Hc - 1) < 5 * (w * dt) ** 2


def test_drive_filter_removes_staircase_ripple(sh):
    """Without the DAC filter the sampled table acceleration of a 2048 Hz staircase is off by
    about 0.45 rad at 8 Hz (ripple through the mass line); with it, it is the continuous
    response (shaker x filter) delayed by half a step, within 0.2 %."""
    from tmpd.rig.controller import demodulate

    dt, f = 1 / 2048, 8.0
    w = 2 * np.pi * f
    out = {}
    for name, filt in (("bare", None), ("filtered", DriveFilter())):
        d = sh.discretise(dt, drive_filter=filt, ledger=False)
        n = int(3.0 / dt)
        t = dt * np.arange(n)
        a = np.empty(n)
        for k in range(n):
            d.step(0.1 * np.sin(w * t[k]))
            a[k] = d.accel()
        m = t > 2.0
        est = demodulate(a[m], w * (t[m] + dt))
        out[name] = est.amplitude * np.exp(1j * est.phase) / 0.1
    Hs = sh.frequency_response(f)[0] * np.exp(-0.5j * w * dt)
    Hf = np.asarray(DriveFilter().state_space(1 / dt)(1j * w)).ravel()[0]
    assert abs(out["bare"] / Hs - 1) > 0.3
    assert abs(out["filtered"] / (Hs * Hf) - 1) < 2e-3


# ------------------------------------------------------------------ energy
def test_discrete_ledger_closes(sh):
    """source + load work = heat + suspension loss + stored energy change, to rounding."""
    rng = np.random.default_rng(3)
    for filt in (None, DriveFilter()):
        d = sh.discretise(1 / 2048, n_sub=2, drive_filter=filt)
        d.reset()
        for k in range(3000):
            t = k / 2048
            d.step(0.3 * np.sin(2 * np.pi * 9 * t), 2.0 * np.sin(2 * np.pi * 5 * t) + 0.2 * rng.standard_normal())
        L = d.ledger
        assert L.source > 0 and L.heat > 0 and L.suspension > 0
        assert abs(L.residual(d.stored_energy())) < 1e-10 * (L.source + abs(L.load))


def test_continuous_power_balance(sh):
    """Integrated with an independent ODE solver: electrical input = coil heat + mechanical
    work on the load + suspension loss + stored energy, within the solver's tolerance."""
    e, g = sh.exciter, sh.amplifier.gain
    L, Rt, Bl, k, c, m = (e.coil_inductance, sh.loop_resistance, e.force_factor,
                          e.suspension_stiffness, e.suspension_damping, sh.mass)
    u = lambda t: 0.4 * np.sin(2 * np.pi * 6 * t) + 0.1 * np.sin(2 * np.pi * 70 * t)
    F = lambda t: 3.0 * np.cos(2 * np.pi * 4 * t)

    def rhs(t, y):
        i, z, v, Ein, Q, Qc, Wl = y
        di = (g * u(t) - Rt * i - Bl * v) / L
        dv = (Bl * i - k * z - c * v + F(t)) / m
        return [di, v, dv, g * u(t) * i, Rt * i * i, c * v * v, F(t) * v]

    sol = solve_ivp(rhs, (0, 0.5), np.zeros(7), method="LSODA", rtol=1e-10, atol=1e-14)
    i, z, v, Ein, Q, Qc, Wl = sol.y[:, -1]
    stored = 0.5 * (L * i * i + m * v * v + k * z * z)
    assert Ein > 0 and Q > 0 and Qc > 0 and stored > 0
    assert abs(Ein + Wl - Q - Qc - stored) < 1e-8 * (Ein + abs(Wl))


def test_ledger_equals_continuous_integrals(sh):
    """The Van Loan integrals are the exact integrals for held inputs (checked with an ODE solver)."""
    h = 1e-3
    d = sh.discretise(h)
    d.reset(np.array([0.5, 1e-4, -0.02]))
    d.step(0.7, -1.5)
    e, g = sh.exciter, sh.amplifier.gain
    L, Rt, Bl, k, c, m = (e.coil_inductance, sh.loop_resistance, e.force_factor,
                          e.suspension_stiffness, e.suspension_damping, sh.mass)

    def rhs(t, y):
        i, z, v = y[:3]
        return [(g * 0.7 - Rt * i - Bl * v) / L, v, (Bl * i - k * z - c * v - 1.5) / m,
                g * 0.7 * i, Rt * i * i, c * v * v, -1.5 * v]

    sol = solve_ivp(rhs, (0, h), [0.5, 1e-4, -0.02, 0, 0, 0, 0], method="Radau", rtol=1e-12, atol=1e-16)
    Ein, Q, Qc, Wl = sol.y[3:, -1]
    Lg = d.ledger
    assert Lg.source == pytest.approx(Ein, rel=1e-7)
    assert Lg.heat == pytest.approx(Q, rel=1e-7)
    assert Lg.suspension == pytest.approx(Qc, rel=1e-7)
    assert Lg.load == pytest.approx(Wl, rel=1e-7)
    assert np.allclose(d.x, sol.y[:3, -1], rtol=1e-8, atol=1e-14)


# ------------------------------------------------------------------ limits
def test_voltage_limit_raises_with_frequency_and_value(sh):
    d = sh.discretise(1 / 2048)
    d.frequency_hz = 6.5
    with pytest.raises(ShakerLimitError, match=r"amplifier voltage limit exceeded at 6\.50 Hz: 25 V > 21\.2 V") as ei:
        d.step(2.5)
    err = ei.value
    assert isinstance(err, RuntimeError) and isinstance(err, RigStop)
    assert err.limit == "amplifier voltage" and err.value == pytest.approx(25.0) and err.limit_value == pytest.approx(21.2)


def test_current_limit_raises():
    sh = Shaker.from_toml(current_limit=0.5)
    d = sh.discretise(1 / 2048)
    d.frequency_hz = 4.0
    with pytest.raises(ShakerLimitError, match="amplifier current limit exceeded at 4.00 Hz"):
        for _ in range(200):
            d.step(0.2)


def test_one_gravity_the_models():
    """The shaker's static sag uses the model's gravity (data/assumed.toml), kept through copies;
    an override sets another."""
    g = load_inputs()["gravity"]
    sh = Shaker.from_toml(payload_mass=1.0)
    assert sh.gravity == g and sh.with_load(0.5).gravity == g and Shaker(sh.exciter, sh.amplifier).gravity == g
    assert Shaker.from_toml(payload_mass=1.0, gravity=9.0).static_sag == pytest.approx(sh.static_sag * 9.0 / g,
                                                                                          rel=1e-12)
    with pytest.raises(InputError, match="gravity"):
        Shaker.from_toml(gravity=0.0)


def test_stroke_limit_counts_static_sag():
    """A 1 kg payload sags the flexures 0.82 mm; the table may then move 3.18 mm down only."""
    sh = Shaker.from_toml(payload_mass=1.0)
    assert sh.static_sag == pytest.approx(-1.0 * load_inputs()["gravity"] / 12e3, rel=1e-12)
    d = sh.discretise(1 / 2048, ledger=False)
    d.frequency_hz = 4.0
    d.reset(np.array([0.0, -3.3e-3, 0.0]))
    with pytest.raises(ShakerLimitError, match=r"stroke limit exceeded at 4\.00 Hz: 8\.\d+ mm > 8 mm"):
        d.step(0.0)


# ------------------------------------------------------------------ coupling
def test_rigid_mass_equals_added_mass(sh):
    f = np.linspace(1, 200, 40)
    a = sh.frequency_response(f, specimen=RigidMass(0.3))
    b = Shaker.from_toml(added_mass=0.3).frequency_response(f)
    assert np.allclose(a, b, rtol=1e-9)


def test_coupled_model_equals_impedance_formula(sh):
    """Table acceleration per volt = (g Bl/Z_e) j w / (Z_m + j w M_app + Bl^2/Z_e)."""
    sp = H.specimen()
    f = np.linspace(4, 12, 161)
    s = 2j * np.pi * f
    e = sh.exciter
    Ze = sh.loop_resistance + s * e.coil_inductance
    Zm = s * e.moving_mass + e.suspension_damping + e.suspension_stiffness / s + s * sp.apparent_mass(f)
    ref = s * (sh.amplifier.gain * e.force_factor / Ze) / (Zm + e.force_factor ** 2 / Ze)
    assert np.allclose(sh.frequency_response(f, specimen=sp), ref, rtol=1e-9)
    resp = sh.frequency_response(f, specimen=sp, output="response")
    assert np.allclose(resp, ref * sp.frequency_response(f)[1], rtol=1e-9)
    reac = sh.frequency_response(f, specimen=sp, output="reaction")
    assert np.allclose(reac, -ref * sp.apparent_mass(f), rtol=1e-9)
    tf = sh.tf_voltage_to_accel(sp)
    assert isinstance(tf, control.TransferFunction)
    assert np.allclose(np.asarray(tf(s)).ravel(), ref, rtol=1e-6)


def test_specimen_interaction_both_ways(sh):
    """At fixed drive the table acceleration dips at the specimen's resonance and peaks at the
    coupled mode: the specimen loads the shaker.  The bare shaker varies smoothly (f^2)."""
    sp = H.specimen()
    f = np.linspace(5.0, 7.0, 801)
    bare = abs(sh.frequency_response(f))
    loaded = abs(sh.frequency_response(f, specimen=sp))
    ratio = loaded / bare
    assert ratio.min() < 0.6 and ratio.max() > 1.6
    assert f[np.argmin(ratio)] == pytest.approx(H.F1, abs=0.05)
    below = f < H.F1
    # the peak sits a little below the coupled mode's natural frequency (the dip is next to it)
    assert f[below][np.argmax(loaded[below])] == pytest.approx(H.coupled_mode_hz(sh, sp), abs=0.05)
    assert np.all(np.diff(bare) > 0)


def test_bad_parameters_are_input_errors():
    with pytest.raises(InputError, match="coil_inductance"):
        Shaker.from_toml(coil_inductance=0.0)
    with pytest.raises(InputError, match="n_sub"):
        H.shaker().discretise(1e-3, n_sub=0)
