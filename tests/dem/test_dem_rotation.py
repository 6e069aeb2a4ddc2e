"""Rotating walls (``box_rot``): a tilted box with gravity vertical behaves like the level box with
gravity tilted, a bed at rest loads the box with its weight's moment, zero pitch is the fixed walls'
result, and a rocking box's ledger closes."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tmpd.sim.dem import DemState, advance
from tmpd.sim.dem.initial import random_positions

from dem_helpers import CPW, D, G, MU, PAPER_BOX, make_config, mass

R = D / 2
BOX = (1.0, 0.05, 0.05)  # long enough that nothing reaches the end walls


def _rot(beta, n):
    """Lab = R box for a pitch ``beta`` (rad) about +y, and an (n, 2) constant pitch path."""
    c, s = math.cos(beta), math.sin(beta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]), np.tile([beta, 0.0], (n, 1))


def _sphere_on_floor(theta, tilt_walls):
    """One sphere at its static overlap on the floor of a box pitched by ``theta`` (rad): the walls
    turned with gravity vertical, or the box level with gravity turned. Returns (acceleration along
    the box's x axis (m/s^2), box-frame x velocity / (R w_y) at the end)."""
    g_box = (G * math.sin(theta), 0.0, -G * math.cos(theta))
    cfg = make_config(1, BOX, gravity=(0.0, 0.0, -G) if tilt_walls else g_box)
    k = CPW * math.sqrt(R)
    delta = (mass() * G * math.cos(theta) / k) ** (2 / 3)
    dt = cfg.time_step(0.5)
    l0 = np.array([-0.45, 0.0, R - delta])
    Rm, _ = _rot(theta, 1)
    x0 = (Rm @ l0)[None, :] if tilt_walls else l0[None, :]
    s = DemState.create(cfg, x0, dt=dt, impact_speed=0.5, box_rot=(theta, 0.0) if tilt_walls else (0.0, 0.0))

    def run(n):  # the box-frame velocity after n steps
        z = np.zeros((n, 3))
        advance(s, z, z, box_rot=_rot(theta, n)[1] if tilt_walls else None)
        return (Rm.T @ s.v[0]) if tilt_walls else s.v[0].copy()

    v0 = run(2000)[0]  # let the contact settle in
    t0 = s.time
    v1 = run(int(0.02 / dt))
    return (v1[0] - v0) / (s.time - t0), v1[0] / (R * s.w[0, 1])


@pytest.mark.parametrize("theta_deg", [20.0, 55.0, 65.0, 75.0])
def test_tilted_walls_roll_below_and_slip_above_the_friction_angle_like_tilted_gravity(theta_deg):
    """The tilted-floor test of test_dem_friction.py with the walls turned instead of gravity: a sphere
    rolls at 5/7 g sin(theta) without slipping when tan(theta) <= 7 mu / 2 (a sphere on a slope is
    never at rest: it rolls), and slips at g (sin - mu cos) above; both frames give the same motion."""
    th = math.radians(theta_deg)
    acc, ratio = _sphere_on_floor(th, tilt_walls=True)
    acc_g, ratio_g = _sphere_on_floor(th, tilt_walls=False)
    if math.tan(th) <= 3.5 * MU:
        assert acc == pytest.approx(5 / 7 * G * math.sin(th), rel=0.01)
        assert ratio == pytest.approx(1.0, rel=0.01)
    else:
        assert acc == pytest.approx(G * (math.sin(th) - MU * math.cos(th)), rel=0.01)
        assert ratio > 1 / 0.9
    assert acc == pytest.approx(acc_g, rel=1e-6)
    assert ratio == pytest.approx(ratio_g, rel=1e-6)


def _angular_momentum(s):
    """Angular momentum of the particles about the origin (kg m^2/s; half-step velocities)."""
    return (np.cross(s.x, s.mass[:, None] * s.v) + s.inertia[:, None] * s.w).sum(axis=0)


def test_bed_at_rest_in_a_tilted_box_loads_it_with_its_weights_moment():
    """210 spheres (contacts softened 1000 times) settled in the paper's box held at 8 degrees, gravity
    vertical: over 3000 steps the particles' force on the enclosure is their weight and their moment
    about B (at the origin) the weight's at the bed's centre of mass, within 1 % (the bed still creeps
    down the slope), and within 1e-4 once the bed's own change of angular momentum is taken off (the
    balance the leapfrog keeps step by step); about a pivot below and behind the floor (the beam's
    node) likewise."""
    from tmpd.sim.dem import ContactLaw, DemConfig, Enclosure, Numerics, ParticleSpec

    from dem_helpers import CPP, NU, RHO

    cfg = DemConfig(Enclosure(*PAPER_BOX), ParticleSpec(210, D, RHO),
                    ContactLaw(CPP * 1e-3, CPW * 1e-3, 0.3, MU, NU, "coulomb"), (0.0, 0.0, -G), Numerics.from_file())
    beta = math.radians(8.0)
    Rm, _ = _rot(beta, 1)
    dt = cfg.time_step(0.5)
    s = DemState.create(cfg, random_positions(cfg, seed=4) @ Rm.T, dt=dt, impact_speed=0.5, box_rot=(beta, 0.0))
    n = int(0.8 / dt)
    advance(s, np.zeros((n, 3)), np.zeros((n, 3)), box_rot=_rot(beta, n)[1])  # settle
    m = float(s.mass.sum())
    weight = np.array([0.0, 0.0, -m * G])
    L0, P0 = _angular_momentum(s), (s.mass[:, None] * s.v).sum(axis=0)
    steps = 3000
    z, path = np.zeros((1, 3)), _rot(beta, 1)[1]
    force, moment, m_weight = np.zeros(3), np.zeros(3), np.zeros(3)
    for _ in range(steps):  # step by step: the weight's moment at every step's positions
        m_weight += np.cross((s.mass[:, None] * s.x).sum(axis=0) / m, weight)
        r = advance(s, z, z, record=("force", "moment"), box_rot=path)
        force += r.force_mean
        moment += r.moment_mean
    force, moment, m_weight = force / steps, moment / steps, m_weight / steps
    T = steps * dt
    dL = (_angular_momentum(s) - L0) / T
    dP = ((s.mass[:, None] * s.v).sum(axis=0) - P0) / T
    assert (s.mass[:, None] * s.x).sum(axis=0)[0] / m > 1e-3  # the bed leans on the low (+x) end: a lever arm
    assert force == pytest.approx(weight - dP, abs=1e-9 * m * G)
    assert force[2] == pytest.approx(-m * G, rel=1e-3)
    scale = np.linalg.norm(m_weight)
    assert moment[1] == pytest.approx(m_weight[1], rel=1e-2)
    assert moment == pytest.approx(m_weight - dL, abs=1e-4 * scale)
    pivot = Rm @ np.array([-0.004, 0.0, -0.005])
    m_pivot = moment - np.cross(pivot, force)
    m_pivot_ref = m_weight - np.cross(pivot, weight) - (dL - np.cross(pivot, dP))
    assert m_pivot == pytest.approx(m_pivot_ref, abs=1e-4 * np.linalg.norm(m_pivot_ref))


@pytest.mark.parametrize("model", ["coulomb", "mindlin"])
def test_zero_pitch_gives_the_fixed_walls_result(model):
    """Rotation on with the pitch held at zero: the fixed walls' forces, moments and motion, to
    round-off (the rotating path sums the wall forces before they join the others)."""
    cfg = make_config(210, PAPER_BOX, model=model)
    x0 = random_positions(cfg, seed=1)
    dt = cfg.time_step(1.0)
    n = 3000
    t = np.arange(n) * dt
    bp, bv = np.zeros((n, 3)), np.zeros((n, 3))
    bp[:, 2] = 1e-3 * np.sin(2 * np.pi * 8 * t)
    bv[:, 2] = 1e-3 * 2 * np.pi * 8 * np.cos(2 * np.pi * 8 * t)
    a = DemState.create(cfg, x0, dt=dt, impact_speed=1.0)
    b = a.copy()
    ra = advance(a, bp, bv, record=("force", "moment", "contacts"))
    rb = advance(b, bp, bv, record=("force", "moment", "contacts"), box_rot=np.zeros((n, 2)))
    assert ra.contacts.sum() > 0 and np.array_equal(ra.contacts, rb.contacts)
    scale = np.abs(ra.force).max()
    assert np.abs(ra.force - rb.force).max() < 1e-9 * scale
    assert np.abs(ra.moment - rb.moment).max() < 1e-9 * scale * PAPER_BOX[0]
    assert np.abs(a.x - b.x).max() < 1e-12
    assert a.ledger == pytest.approx(b.ledger, rel=1e-8, abs=1e-15)


def _rocking(cfg, beta0, n_steps, seed):
    """A bed in a box rocking about B by ``beta0 sin(2 pi 8 t)`` (rad) while it heaves 1 mm at 8 Hz."""
    x0 = random_positions(cfg, seed=seed)
    dt = cfg.time_step(1.5)
    s = DemState.create(cfg, x0, dt=dt, impact_speed=1.5)
    w = 2 * np.pi * 8
    t = np.arange(n_steps) * dt
    bp, bv = np.zeros((n_steps, 3)), np.zeros((n_steps, 3))
    bp[:, 2] = 1e-3 * np.sin(w * t)
    bv[:, 2] = 1e-3 * w * np.cos(w * t)
    rot = np.stack([beta0 * np.sin(w * t), beta0 * w * np.cos(w * t)], axis=1)
    snap = s.snapshot()
    advance(s, bp, bv, box_rot=rot)
    return s.ledger_since(snap)


def test_rocking_box_without_dissipation_work_equals_stored_change():
    led = _rocking(make_config(60, PAPER_BOX, e=1.0, mu=0.0), 0.2, 40_000, seed=2)
    assert led.gross > 0
    assert led.dissipated == pytest.approx(0.0, abs=1e-15)
    assert abs(led.residual) < 1e-5 * led.gross


@pytest.mark.parametrize("model", ["coulomb", "mindlin"])
def test_ledger_closes_in_a_rocking_box(model):
    """Friction and damping on (Table 2), the box rocking by 0.2 rad: the wall work is booked at the
    contact points, so |W - dE - D| stays at the fixed walls' level (test_dem_energy.py)."""
    led = _rocking(make_config(100, PAPER_BOX, model=model), 0.2, 40_000, seed=3)
    assert led.dissipated > 0 and all(v >= 0 for v in led.friction.values())
    assert abs(led.residual) < 5e-4 * led.gross


def test_bad_pitch_path_is_refused():
    from tmpd.sim.errors import InputError

    cfg = make_config(1, BOX)
    s = DemState.create(cfg, [[0.0, 0.0, 0.01]], dt=cfg.time_step(0.5), impact_speed=0.5)
    z = np.zeros((3, 3))
    with pytest.raises(InputError, match=r"box_rot shape \(2, 2\); valid: \(3, 2\)"):
        advance(s, z, z, box_rot=np.zeros((2, 2)))
