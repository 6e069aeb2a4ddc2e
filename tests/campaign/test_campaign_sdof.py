"""The closed-form reference task: limits, resonance, time marching, peak search."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from tmpd.rig.campaign import sdof
from tmpd.sim.errors import InputError

M, K, F = 1.0, 1388.3, 0.1
FN = math.sqrt(K / M) / (2 * math.pi)


def point(**kw):
    base = {"mass_kg": M, "stiffness_n_per_m": K, "damping_ratio": 0.02, "force_n": F,
            "frequency_hz": 5.0, "fidelity": {}}
    base.update(kw)
    return base


def test_static_resonance_and_mass_limits():
    x, phi = sdof.amplitude_phase(M, K, 0.02, F, 1e-6)
    assert x == pytest.approx(F / K, rel=1e-9) and phi == pytest.approx(0.0, abs=1e-6)
    x, phi = sdof.amplitude_phase(M, K, 0.02, F, FN)
    assert x == pytest.approx(F / (2 * 0.02 * K), rel=1e-12) and phi == pytest.approx(math.pi / 2, abs=1e-12)
    f = 1e4
    x, phi = sdof.amplitude_phase(M, K, 0.02, F, f)
    assert x == pytest.approx(F / (M * (2 * math.pi * f) ** 2), rel=1e-5) and phi == pytest.approx(math.pi, abs=1e-3)


def test_task_output_and_acceleration():
    r = sdof.sdof_frf(point(frequency_hz=6.2), seed=1)
    x, phi = sdof.amplitude_phase(M, K, 0.02, F, 6.2)
    assert r["amplitude_m"] == x and r["phase_rad"] == phi and r["frequency_hz"] == 6.2
    assert r["acceleration_m_s2"] == pytest.approx((2 * math.pi * 6.2) ** 2 * x, rel=1e-15)


def test_noise_is_drawn_from_the_seed():
    a = sdof.sdof_frf(point(noise_rel=0.01), seed=11)["amplitude_m"]
    b = sdof.sdof_frf(point(noise_rel=0.01), seed=11)["amplitude_m"]
    c = sdof.sdof_frf(point(noise_rel=0.01), seed=12)["amplitude_m"]
    x, _ = sdof.amplitude_phase(M, K, 0.02, F, 5.0)
    assert a == b != c
    assert abs(a / x - 1) < 0.05


def test_agrees_with_time_marching():
    """Closed form vs integrating m x'' + c x' + k x = F cos(wt) to steady state."""
    zeta, f = 0.05, 6.3
    w, c = 2 * math.pi * f, 2 * zeta * math.sqrt(K * M)
    sol = solve_ivp(lambda t, y: [y[1], (F * math.cos(w * t) - c * y[1] - K * y[0]) / M],
                    (0.0, 14.0), [0.0, 0.0], method="DOP853", rtol=1e-10, atol=1e-13, dense_output=True)
    t = np.linspace(14.0 - 10 / f, 14.0, 4001)
    x = sol.sol(t)[0]
    a, b = np.linalg.lstsq(np.column_stack([np.cos(w * t), np.sin(w * t)]), x, rcond=None)[0]
    amp, phase = math.hypot(a, b), math.atan2(b, a)  # x = X cos(wt - phi)
    x_ref, phi_ref = sdof.amplitude_phase(M, K, zeta, F, f)
    assert amp == pytest.approx(x_ref, rel=1e-6)
    assert phase == pytest.approx(phi_ref, abs=1e-6)


@pytest.mark.parametrize("zeta", [0.005, 0.02, 0.1, 0.3])
def test_peak_search_matches_closed_form(zeta):
    p = point(damping_ratio=zeta, f_lo_hz=3.0, f_hi_hz=8.0)
    del p["frequency_hz"]
    sdof.validate_peak(p)
    r = sdof.sdof_peak(p, seed=0)
    f_r = FN * math.sqrt(1 - 2 * zeta**2)
    x_r = F / (2 * K * zeta * math.sqrt(1 - zeta**2))
    assert r["peak_frequency_hz"] == pytest.approx(f_r, abs=1e-5)
    assert r["peak_amplitude_m"] == pytest.approx(x_r, rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(zeta=st.floats(0.005, 0.5), f=st.floats(0.1, 50.0))
def test_no_frequency_exceeds_the_resonant_peak(zeta, f):
    x, phi = sdof.amplitude_phase(M, K, zeta, F, f)
    x_r = F / (2 * K * zeta * math.sqrt(1 - zeta**2))
    assert 0.0 <= phi <= math.pi
    assert x <= x_r * (1 + 1e-12)


@pytest.mark.parametrize("bad, key", [
    ({"mass_kg": -1.0}, "mass_kg"),
    ({"stiffness_n_per_m": 0}, "stiffness_n_per_m"),
    ({"damping_ratio": -0.1}, "damping_ratio"),
    ({"frequency_hz": "fast"}, "frequency_hz"),
    ({"noise_rel": 2.0}, "noise_rel"),
    ({"sleep_s": -1}, "sleep_s"),
    ({"colour": "red"}, "colour"),
    ({"fidelity": {"dt_s": 1e-5}}, "fidelity.dt_s"),
])
def test_validate_names_the_key(bad, key):
    with pytest.raises(InputError, match=rf"^{key}\b"):
        sdof.validate_frf(point(**bad))


def test_validate_missing_and_band():
    p = point()
    del p["force_n"]
    with pytest.raises(InputError, match="force_n: missing"):
        sdof.validate_frf(p)
    q = point(f_lo_hz=6.0, f_hi_hz=5.0)
    del q["frequency_hz"]
    with pytest.raises(InputError, match="f_hi_hz"):
        sdof.validate_peak(q)
