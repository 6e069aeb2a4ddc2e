"""Friction with rotation: sliding to rolling at 5/7 v0, rolling and slipping on a tilted floor."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tmpd.sim.dem import DemState, advance

from dem_helpers import CPW, D, G, MU, make_config, mass

R = D / 2
BOX = (1.0, 0.05, 0.05)  # long enough that nothing reaches the end walls


def _resting_sphere(cfg, v0=0.0, impact=0.5):
    """One sphere on the floor at its static overlap (no normal bounce), sliding along x at ``v0``."""
    g_n = abs(cfg.gravity[2])
    k = CPW * math.sqrt(R)
    delta = (mass() * g_n / k) ** (2 / 3)
    dt = cfg.time_step(impact)
    x0 = [[-0.45, 0.0, R - delta]]
    return DemState.create(cfg, x0, dt=dt, impact_speed=impact, velocities=[[v0, 0.0, 0.0]]), dt




@pytest.mark.parametrize("model", ["coulomb", "mindlin"])
def test_sliding_sphere_decelerates_at_mu_g_then_rolls_at_five_sevenths(model):
    v0 = 0.2
    cfg = make_config(1, BOX, model=model)
    s, dt = _resting_sphere(cfg, v0)
    t_roll = 2 * v0 / (7 * MU * G)  # end of slipping
    # sliding phase: velocity at 0.3 and 0.7 of t_roll
    samples = {}
    for frac in (0.3, 0.7):
        n = int(frac * t_roll / dt) - s.steps
        advance(s, np.zeros((n, 3)), np.zeros((n, 3)))
        samples[frac] = (s.time, float(s.v[0, 0]))
    (ta, va), (tb, vb) = samples[0.3], samples[0.7]
    decel = -(vb - va) / (tb - ta)
    assert decel == pytest.approx(MU * G, rel=0.01)
    n = int(2 * t_roll / dt) - s.steps
    advance(s, np.zeros((n, 3)), np.zeros((n, 3)))
    assert s.v[0, 0] == pytest.approx(5 / 7 * v0, rel=0.01)
    assert s.w[0, 1] * R == pytest.approx(s.v[0, 0], rel=0.01)  # rolling without slip


@pytest.mark.parametrize("theta_deg", [20.0, 55.0, 65.0, 75.0])
def test_tilted_floor_rolls_below_and_slips_above_the_friction_angle(theta_deg):
    th = math.radians(theta_deg)
    cfg = make_config(1, BOX, gravity=(G * math.sin(th), 0.0, -G * math.cos(th)))
    s, dt = _resting_sphere(cfg)
    advance(s, np.zeros((2000, 3)), np.zeros((2000, 3)))  # let the contact settle in
    t0, v0 = s.time, float(s.v[0, 0])
    n = int(0.02 / dt)
    advance(s, np.zeros((n, 3)), np.zeros((n, 3)))
    acc = (s.v[0, 0] - v0) / (s.time - t0)
    if math.tan(th) <= 3.5 * MU:
        assert acc == pytest.approx(5 / 7 * G * math.sin(th), rel=0.01)
        assert s.w[0, 1] * R == pytest.approx(s.v[0, 0], rel=0.01)
    else:
        assert acc == pytest.approx(G * (math.sin(th) - MU * math.cos(th)), rel=0.01)
        assert s.w[0, 1] * R < 0.9 * s.v[0, 0]
