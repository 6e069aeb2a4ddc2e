"""Energy: conservation with damping and friction off, ledger closure on the shaken box, friction's sign."""
from __future__ import annotations

import numpy as np
import pytest

from tmpd.sim.dem import DemState, advance
from tmpd.sim.dem import kernel as K
from tmpd.sim.dem.initial import random_positions
from tmpd.sim.dem.shake import Drive, shake

from dem_helpers import G, PAPER_BOX, make_config


def _total(state):
    return float(state.energy_array().sum())


def test_closed_box_conserves_energy_without_damping_and_friction():
    """A gas of 210 spheres bouncing in the still paper box under gravity, e = 1, mu = 0: 1e5 steps."""
    cfg = make_config(210, PAPER_BOX, e=1.0, mu=0.0)
    rng = np.random.default_rng(5)
    v0 = rng.normal(0.0, 0.3, size=(210, 3))
    x0 = random_positions(cfg, seed=3)
    v_imp = 1.5 * (2 * 0.3 * 3 + np.sqrt(2 * G * PAPER_BOX[2]))
    s = DemState.create(cfg, x0, dt=cfg.time_step(v_imp), impact_speed=v_imp, velocities=v0)
    e0 = _total(s)
    drift = []
    z = np.zeros((10_000, 3))
    for _ in range(10):
        res = advance(s, z, z, record=("contacts",))
        drift.append(abs(_total(s) - e0) / e0)
        assert res.contacts[:, 0].max() > 0 and res.contacts[:, 1:].max() > 0  # collisions happen
    assert s.steps == 100_000
    assert max(drift) < 1e-5


def test_moving_box_without_dissipation_work_equals_stored_change():
    cfg = make_config(60, PAPER_BOX, e=1.0, mu=0.0)
    drive = Drive.from_acceleration(10.0, 3.0, G)
    res = shake(cfg, drive, 0.1, positions=random_positions(cfg, seed=2), transient_cycles=0)
    led = res.ledger
    assert led.dissipated == pytest.approx(0.0, abs=1e-15)
    assert abs(led.residual) < 1e-5 * led.gross


@pytest.mark.parametrize("accel_g", [0.5, 3.0])
def test_ledger_closes_on_the_shaken_paper_bed(accel_g):
    """All on (Table 2), 210 spheres in the paper's box, 10 Hz: |W - dE - D| < 0.5 % of int |P_wall| dt."""
    cfg = make_config(210, PAPER_BOX)
    res = shake(cfg, Drive.from_acceleration(10.0, accel_g, G), 0.1, positions=random_positions(cfg, seed=1),
                transient_cycles=0)
    led = res.ledger
    assert led.gross > 0 and led.dissipated > 0
    assert all(v >= 0 for v in led.damping.values()) and all(v >= 0 for v in led.friction.values())
    assert abs(led.residual) < 0.005 * led.gross
    # the closure is in fact far tighter than the bound
    assert abs(led.residual) < 5e-4 * led.gross


def test_ledger_closes_with_the_mindlin_model():
    cfg = make_config(120, PAPER_BOX, model="mindlin")
    res = shake(cfg, Drive.from_acceleration(10.0, 3.0, G), 0.1, positions=random_positions(cfg, seed=4),
                transient_cycles=0)
    led = res.ledger
    assert led.friction["pp"] > 0 and led.friction["floor_ceiling"] > 0
    assert abs(led.residual) < 0.005 * led.gross


@pytest.mark.parametrize("model", ["coulomb", "mindlin"])
def test_friction_dissipation_never_negative_per_step(model):
    """Coulomb: no step's friction work on the relative motion is positive; Mindlin: the cumulative sum."""
    cfg = make_config(150, PAPER_BOX, model=model)
    drive = Drive.from_acceleration(10.0, 2.0, G)
    v_imp = 1.5 * (2 * drive.velocity + np.sqrt(2 * G * PAPER_BOX[2]))
    dt = cfg.time_step(v_imp)
    s = DemState.create(cfg, random_positions(cfg, seed=6), dt=dt, impact_speed=v_imp)
    bp, bv, _ = drive.path(np.arange(40_000) * dt)
    led = advance(s, bp, bv, record=("ledger",)).ledger
    for w_slot, u_slot in ((K.W_T_PP, K.U_T_PP), (K.W_T_FC, K.U_T_FC), (K.W_T_SW, K.U_T_SW)):
        d_fric = -led[:, w_slot] - led[:, u_slot]  # cumulative friction dissipation
        assert d_fric[-1] > 0
        if model == "coulomb":
            assert np.all(np.diff(d_fric) >= -1e-18)
        else:
            assert np.all(d_fric >= -1e-12)
