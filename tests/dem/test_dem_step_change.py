"""Changing the DEM time step between two steps (DemState.set_time_step): exact in free flight,
energy-conserving through impacts, refused above the stability limit."""
from __future__ import annotations

import numpy as np
import pytest

from tmpd.sim.dem import DemState, advance
from tmpd.sim.errors import InputError

from dem_helpers import G, make_config


def _ballistic(dts_steps, v0=(0.3, -0.2, 0.5)):
    """One sphere in free flight in a large box, advanced by ``steps`` at each ``dt`` in turn; returns
    (state, total time)."""
    cfg = make_config(1, box=(1.0, 1.0, 1.0))
    dt0 = dts_steps[0][0]
    x0 = np.array([[0.0, 0.0, 0.5]])
    g = np.array([0.0, 0.0, -G])
    v_half = np.array([v0]) - 0.5 * dt0 * g  # leapfrog velocities start at -dt/2
    s = DemState.create(cfg, x0, dt=dt0, impact_speed=1.0, velocities=v_half)
    t = 0.0
    for dt, n in dts_steps:
        s.set_time_step(dt, 1.0)
        z = np.zeros((n, 3))
        advance(s, z, z)
        t += dt * n
    return s, t


def test_free_flight_stays_exact_across_step_changes():
    """Leapfrog is exact under constant acceleration; the step change's resync keeps it exact."""
    dt = 2e-7
    s, t = _ballistic([(dt, 300), (2.5 * dt, 200), (0.7 * dt, 400), (1.9 * dt, 100)])
    v0 = np.array([0.3, -0.2, 0.5])
    g = np.array([0.0, 0.0, -G])
    x_exact = np.array([0.0, 0.0, 0.5]) + v0 * t + 0.5 * g * t * t
    assert s.time == pytest.approx(t, rel=1e-12)
    np.testing.assert_allclose(s.x[0], x_exact, rtol=0, atol=1e-13)
    v_exact = v0 + g * (t - 0.5 * s.dt)  # velocities at t - dt/2 of the last step
    np.testing.assert_allclose(s.v[0], v_exact, rtol=0, atol=1e-13)


def _bounce_speed_error(cfg, dt, chunks, per, switch):
    """Worst relative error of the free-flight speed of a sphere bouncing between floor and ceiling
    (e = 1, mu = 0, no gravity: it should keep 0.25 m/s), the step switched between dt and 2.5 dt
    every ``per`` steps if ``switch``."""
    r = 0.5 * 3.2e-3
    s = DemState.create(cfg, [[0.0, 0.0, r + 1e-4]], dt=dt, impact_speed=0.3, velocities=[[0.0, 0.0, -0.25]])
    z = np.zeros((per, 3))
    worst, free = 0.0, 0
    for k in range(chunks):
        if switch:
            s.set_time_step(dt * (2.5 if k % 2 else 1.0), 0.3)
        res = advance(s, z, z, record=("contacts",))
        if res.contacts[-2:, 1:3].max() == 0:  # in free flight at the chunk's end
            worst = max(worst, abs(abs(s.v[0, 2]) / 0.25 - 1.0))
            free += 1
    assert free > 40
    return worst


def test_a_bouncing_sphere_keeps_its_speed_when_the_step_changes_during_impacts():
    """A sphere bouncing between floor and ceiling 0.2 mm apart, the step switched between dt (1/50 of
    the contact time) and 2.5 dt about once per bounce, inside impacts too: its speed after ~100
    impacts is within 1 % (a switch inside an impact breaks the leapfrog's symmetric error
    cancellation over it: an error of order (pi/n)^2 of its energy, n steps per contact); the fixed
    steps alone within 0.2 %."""
    r = 0.5 * 3.2e-3
    cfg = make_config(1, box=(0.02, 0.02, 2 * r + 2e-4), e=1.0, mu=0.0, gravity=(0.0, 0.0, 0.0))
    dt = cfg.time_step(0.3)
    assert _bounce_speed_error(cfg, 2.5 * dt, 45, 1110, False) < 2e-3
    assert _bounce_speed_error(cfg, dt, 100, 1110, True) < 1e-2


def test_a_step_above_the_limit_is_refused_before_anything_changes():
    cfg = make_config(1, box=(0.05, 0.05, 0.05))
    s = DemState.create(cfg, [[0.0, 0.0, 0.01]], dt=1e-7, impact_speed=1.0)
    lim = cfg.numerics.dt_limit_fraction * cfg.contact_time(1.0)
    with pytest.raises(InputError, match="dt = "):
        s.set_time_step(2 * lim, 1.0)
    assert s.dt == 1e-7


def test_max_overlaps_of_a_sphere_pressed_into_the_floor_and_a_neighbour():
    cfg = make_config(2, box=(0.05, 0.05, 0.05))
    r = 0.5 * 3.2e-3
    x = [[0.0, 0.0, r - 1e-6], [2 * r - 3e-6, 0.0, r + 5e-7]]
    s = DemState.create(cfg, x, dt=1e-7, impact_speed=1.0)
    pp, pw = s.max_overlaps()
    d = np.hypot(2 * r - 3e-6, 1.5e-6)
    assert pw == pytest.approx(1e-6, rel=1e-6)
    assert pp == pytest.approx(2 * r - d, rel=1e-6)
