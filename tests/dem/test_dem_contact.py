"""Contact law: alpha(e) inversion, closed-form Hertz time, numerical collisions in the kernel."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmpd.sim.dem import DemState, advance, hertz_contact_time, restitution_from_alpha, tsuji_alpha
from tmpd.sim.dem.contact import HERTZ_TAU, _collide_dimensionless, contact_force, hertz_max_overlap, hertz_overlap_speed
from tmpd.sim.errors import InputError

from dem_helpers import CPP, CPW, D, E, make_config, mass

R = D / 2


@pytest.mark.parametrize("e", [0.3, 0.6, 0.89, 0.95, 0.999])
def test_alpha_inverts_restitution(e):
    a = tsuji_alpha(e)
    assert a > 0
    assert restitution_from_alpha(a) == pytest.approx(e, abs=1e-9)


def test_alpha_edges():
    assert tsuji_alpha(1.0) == 0.0
    assert restitution_from_alpha(0.0) == 1.0
    for bad in (0.0, -0.1, 1.2):
        with pytest.raises(InputError, match="restitution"):
            tsuji_alpha(bad)


def test_dimensionless_contact_time_is_closed_form():
    e, tau = _collide_dimensionless(0.0, damping=False)
    assert e == pytest.approx(1.0, abs=1e-8)
    assert tau == pytest.approx(HERTZ_TAU, rel=1e-8)


def _wall_collision(v0, e=E, dt_fraction=None):
    cfg = make_config(1, gravity=(0.0, 0.0, 0.0), e=e, mu=0.0)
    dt = cfg.time_step(v0) if dt_fraction is None else dt_fraction * cfg.contact_time(v0)
    x0 = [[0.0, 0.0, R + 3 * v0 * dt]]
    s = DemState.create(cfg, x0, dt=dt, impact_speed=v0, velocities=[[0.0, 0.0, -v0]])
    n = int(1.5 * cfg.contact_time(v0) / dt) + 10
    res = advance(s, np.zeros((n, 3)), np.zeros((n, 3)), record=("contacts",))
    return s, res, dt


def _pair_collision(v0, e=E, mass_ratio=1.0, dt_fraction=None):
    cfg = make_config(2, gravity=(0.0, 0.0, 0.0), e=e, mu=0.0)
    # the time step from the lighter pair's contact time (reduced mass <= m/2)
    dt = cfg.time_step(v0) if dt_fraction is None else dt_fraction * cfg.contact_time(v0)
    gap = 3 * v0 * dt
    x0 = [[-R - gap / 2, 0.0, 0.025], [R + gap / 2, 0.0, 0.025]]
    s = DemState.create(cfg, x0, dt=dt, impact_speed=v0, velocities=[[v0 / 2, 0, 0], [-v0 / 2, 0, 0]])
    if mass_ratio != 1.0:  # heavier second sphere, same radius (reduced mass enters eta)
        s.mass[1] *= mass_ratio
        s.inertia[1] *= mass_ratio
        s.inv_mass[:] = 1 / s.mass
        s.inv_inertia[:] = 1 / s.inertia
        s.cw[:] = s.fpar[7] * np.sqrt(s.mass * s.kw)
        s.mtw[:] = 1 / (s.inv_mass + R ** 2 * s.inv_inertia)
        # momentum-free start: v1 = -v0/(1+q), v2 = ... keeps the relative speed v0
        s.v[0, 0] = v0 * mass_ratio / (1 + mass_ratio)
        s.v[1, 0] = -v0 / (1 + mass_ratio)
        s.u[:] = s.v
    m_red = mass() * mass_ratio / (1 + mass_ratio)
    tc = hertz_contact_time(m_red, CPP * math.sqrt(R / 2), v0)
    n = int(1.5 * tc / dt) + 10
    res = advance(s, np.zeros((n, 3)), np.zeros((n, 3)), record=("contacts",))
    return s, res, dt


@pytest.mark.parametrize("v0", [0.02, 0.3, 1.0, 3.0])
def test_wall_restitution_at_several_speeds(v0):
    s, res, _ = _wall_collision(v0)
    assert res.contacts[-1, 1] == 0  # separated
    assert s.v[0, 2] / v0 == pytest.approx(E, rel=0.01)


@pytest.mark.parametrize("v0", [0.02, 0.3, 1.0, 3.0])
def test_pair_restitution_at_several_speeds(v0):
    s, res, _ = _pair_collision(v0)
    assert res.contacts[-1, 0] == 0
    assert (s.v[1, 0] - s.v[0, 0]) / v0 == pytest.approx(E, rel=0.01)


@pytest.mark.parametrize("q", [3.0, 10.0])
def test_pair_restitution_independent_of_mass_ratio(q):
    s, _, _ = _pair_collision(0.5, mass_ratio=q)
    assert (s.v[1, 0] - s.v[0, 0]) / 0.5 == pytest.approx(E, rel=0.01)


@pytest.mark.parametrize("v0", [0.05, 0.5, 2.0])
def test_undamped_contact_time_matches_closed_form(v0):
    s, res, dt = _wall_collision(v0, e=1.0, dt_fraction=1 / 400)
    t_wall = res.contacts[:, 1].sum() * dt
    assert t_wall == pytest.approx(hertz_contact_time(mass(), CPW * math.sqrt(R), v0), rel=0.01)
    assert s.v[0, 2] / v0 == pytest.approx(1.0, abs=1e-4)
    s, res, dt = _pair_collision(v0, e=1.0, dt_fraction=1 / 400)
    t_pp = res.contacts[:, 0].sum() * dt
    assert t_pp == pytest.approx(hertz_contact_time(mass() / 2, CPP * math.sqrt(R / 2), v0), rel=0.01)


def test_largest_overlap_of_an_undamped_impact():
    v0 = 1.0
    cfg = make_config(1, gravity=(0.0, 0.0, 0.0), e=1.0, mu=0.0)
    dt = cfg.contact_time(v0) / 400
    s = DemState.create(cfg, [[0.0, 0.0, R + 2 * v0 * dt]], dt=dt, impact_speed=v0, velocities=[[0, 0, -v0]])
    zs = []
    for _ in range(250):
        advance(s, np.zeros((1, 3)), np.zeros((1, 3)))
        zs.append(s.x[0, 2])
    assert R - min(zs) == pytest.approx(hertz_max_overlap(mass(), CPW * math.sqrt(R), v0), rel=2e-3)


def _reference_force(n, delta, v, k, c, mt, mu, stick, dt):
    """NumPy reference of the Coulomb law of sim.dem.contact (Eqs. 12, 16, 17)."""
    n = np.asarray(n)
    v = np.asarray(v)
    fs = k * delta ** 1.5
    vn = v @ n
    fn = max(fs + c * delta ** 0.25 * vn, 0.0)
    vt = v - vn * n
    s = np.linalg.norm(vt)
    ft = -min(mu * fn, stick * mt * s / dt) * vt / s if s > 0 else np.zeros(3)
    return fs, fn - fs, ft


@settings(max_examples=200, deadline=None)
@given(th=st.floats(0, math.pi), ph=st.floats(0, 2 * math.pi), delta=st.floats(1e-9, 1e-4),
       v=st.lists(st.floats(-3, 3), min_size=3, max_size=3))
def test_coulomb_law_matches_reference_and_never_injects_energy(th, ph, delta, v):
    n = np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)])
    k, c, mt, mu, stick, dt = 1.8e8, 0.3, 5.8e-6, 0.52, 0.1, 5e-7
    hist = np.zeros((1, 4))
    fs, fd, ftx, fty, ftz, ut = contact_force(n[0], n[1], n[2], delta, v[0], v[1], v[2], k, c, mt, mu, 1.0,
                                              0.1, stick, dt, 0, hist, 0)
    rfs, rfd, rft = _reference_force(n, delta, v, k, c, mt, mu, stick, dt)
    assert fs == pytest.approx(rfs, rel=1e-12)
    assert fd == pytest.approx(rfd, rel=1e-9, abs=1e-12 * rfs)
    assert np.allclose([ftx, fty, ftz], rft, rtol=1e-9, atol=1e-15)
    assert fs + fd >= 0.0  # no tension
    vt = np.asarray(v) - (np.asarray(v) @ n) * n
    assert ftx * vt[0] + fty * vt[1] + ftz * vt[2] <= 1e-18  # friction opposes the slip
    assert math.hypot(ftx, fty, ftz) <= 0.52 * (fs + fd) * (1 + 1e-12)
    assert ut == 0.0


def test_overlap_speed_inverts_the_largest_overlap():
    k = CPW * math.sqrt(0.5 * D)
    for v in (1e-3, 0.05, 1.5):
        assert hertz_overlap_speed(mass(), k, hertz_max_overlap(mass(), k, v)) == pytest.approx(v, rel=1e-12)
