"""rig.specimen: the protocol, the base-excited modal model against its closed form, ZOH
stepping, substeps, warm start."""
from __future__ import annotations

import control
import numpy as np
import pytest

from tmpd.rig.specimen import LinearSpecimen, RigidMass, Specimen, SpecimenStep
from tmpd.sim.errors import InputError

import rig_helpers as H


def test_protocol_is_satisfied():
    assert isinstance(H.specimen(), Specimen)
    assert isinstance(RigidMass(0.2), Specimen)
    assert not isinstance(object(), Specimen)


def test_masses():
    sp = H.specimen()
    meff = sum(g * g for g in H.GAMMA)
    assert sp.static_mass == pytest.approx(H.MASS)
    assert sp.instantaneous_mass == pytest.approx(H.MASS - meff)


def test_frequency_response_equals_closed_form():
    """eta_r = -Gamma_r a / (w_r^2 - w^2 + 2j zeta w w_r);
    F = -a (M + sum Gamma^2 w^2 / den), a_tip = a (1 + sum phi Gamma w^2 / den)."""
    sp = H.specimen()
    f = np.linspace(0.5, 30, 300)
    w = 2 * np.pi * f
    F = np.full(f.shape, -H.MASS, dtype=complex)
    R = np.ones(f.shape, dtype=complex)
    for fr, g, phi in zip((H.F1, H.F2), H.GAMMA, H.PHI_TIP):
        wr = 2 * np.pi * fr
        den = wr ** 2 - w ** 2 + 2j * H.ZETA * w * wr
        F -= g * g * w ** 2 / den
        R += phi * g * w ** 2 / den
    reac, resp = sp.frequency_response(f)
    assert np.allclose(reac, F, rtol=1e-10)
    assert np.allclose(resp, R, rtol=1e-10)
    assert np.allclose(sp.apparent_mass(f), -F, rtol=1e-10)


def test_reaction_feedthrough_is_minus_instantaneous_mass():
    sp = H.specimen()
    D = np.asarray(sp.state_space().D)
    assert D[0, 0] == pytest.approx(-sp.instantaneous_mass)


def test_zoh_stepping_matches_c2d():
    """State and reaction at the step ends as control.c2d; the response is the exact mean of
    the continuous response over each step (checked against a fine ZOH grid)."""
    sp = H.specimen()
    dt = 1 / 2048
    rng = np.random.default_rng(1)
    a = rng.standard_normal(300)
    sp.reset()
    out = np.array([sp.step(float(x), dt) for x in a])
    sd = control.c2d(sp.state_space(), dt, "zoh")
    ref = control.forced_response(sd, np.arange(301) * dt, np.concatenate([a, [a[-1]]]))
    # reaction at t_{k+1} for the input held over step k
    reac = np.asarray(ref.outputs)[0, 1:] + np.asarray(sd.D)[0, 0] * (a - np.concatenate([a[1:], [a[-1]]]))
    assert np.allclose(out[:, 0], reac, rtol=1e-9, atol=1e-12)
    # response mean over each step, from 64 sub-samples per step (midpoint rule, O(1/64^2))
    q = 64
    fine = control.c2d(sp.state_space(), dt / q, "zoh")
    af = np.repeat(a, q)
    tf = np.arange(af.size + 1) * dt / q
    yf = control.forced_response(fine, tf, np.concatenate([af, [af[-1]]])).outputs[1]
    # value at the middle of each sub-interval ~ average of its two ends for the held input
    mid = 0.5 * (yf[:-1] + yf[1:]) + 0.5 * np.asarray(fine.D)[1, 0] * (af - np.concatenate([af[1:], [af[-1]]]))
    mean = mid.reshape(-1, q).mean(axis=1)
    assert np.allclose(out[:, 1], mean, rtol=0, atol=1e-4 * np.abs(mean).max())


def test_substeps_equal_smaller_steps():
    a = np.array([0.3, -0.1, 0.7, 0.2])
    s1, s2 = H.specimen(), H.specimen()
    r1 = s1.step(a, 4e-3)
    r2 = [s2.step(float(x), 1e-3) for x in a]
    assert np.allclose(s1.get_state(), s2.get_state(), rtol=1e-12, atol=1e-15)
    assert r1.reaction_force == pytest.approx(r2[-1].reaction_force, rel=1e-12)
    assert r1.response_accel == pytest.approx(np.mean([r.response_accel for r in r2]), rel=1e-12)
    assert isinstance(r1, SpecimenStep)


def test_warm_start_from_copied_state():
    sp = H.specimen()
    for k in range(300):
        sp.step(np.sin(0.05 * k), 1e-3)
    saved = sp.get_state()
    a = [sp.step(0.2, 1e-3) for _ in range(50)]
    sp.set_state(saved)
    b = [sp.step(0.2, 1e-3) for _ in range(50)]
    assert a == b
    saved[0] = 99.0                      # the copy is independent of the specimen
    assert sp.get_state()[0] != 99.0
    sp.reset()
    assert not np.any(sp.get_state())


def test_rigid_mass():
    rm = RigidMass(0.3)
    r = rm.step(2.0, 1e-3)
    assert r.reaction_force == pytest.approx(-0.6) and r.response_accel == pytest.approx(2.0)
    assert rm.instantaneous_mass == rm.static_mass == pytest.approx(0.3)


def test_bad_inputs():
    with pytest.raises(InputError, match="total_mass"):
        LinearSpecimen.from_modal([5.0], 0.01, [1.0], [1.0], 0.5)     # Gamma^2 = 1 kg > 0.5 kg
    with pytest.raises(InputError, match="damping_ratios"):
        LinearSpecimen.from_modal([5.0], 1.2, [0.5], [1.0], 0.5)
    with pytest.raises(InputError, match="frequencies_hz"):
        LinearSpecimen.from_modal([-5.0], 0.01, [0.5], [1.0], 0.5)
    with pytest.raises(InputError, match="participation"):
        LinearSpecimen.from_modal([5.0, 6.0], 0.01, [0.5], [1.0, 1.0], 0.5)
    sys = control.ss([[0.0]], [[0.0]], [[0.0], [0.0]], [[+0.1], [1.0]])
    with pytest.raises(InputError, match="instantaneous mass"):
        LinearSpecimen(sys, 0.1)
    with pytest.raises(InputError, match="state of shape"):
        H.specimen().set_state(np.zeros(3))
