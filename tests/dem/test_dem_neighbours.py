"""Contact detection: the Verlet list (linked cells, skin, adaptive rebuild) against brute force."""
from __future__ import annotations

import numpy as np
import pytest

from tmpd.sim.dem import DemState, advance
from tmpd.sim.dem.initial import random_positions
from tmpd.sim.dem.neighbours import build_verlet, cell_grid, contacts_reference
from tmpd.sim.dem.shake import Drive

from dem_helpers import G, PAPER_BOX, make_config


def test_verlet_build_finds_every_pair_within_the_cutoff():
    rng = np.random.default_rng(0)
    n = 300
    L, W, H = PAPER_BOX
    x = rng.uniform([-L / 2, -W / 2, 0], [L / 2, W / 2, H], size=(n, 3))
    r = np.full(n, 1.6e-3)
    skin = 0.4e-3
    ncell, csize = cell_grid(L, W, H, 2 * 1.6e-3 + skin)
    start, nj = np.zeros(n + 1, np.int64), np.zeros(n * n, np.int64)
    cnt = build_verlet(x, r, 0.0, 0.0, 0.0, L, W, H, skin, ncell, csize, np.zeros(int(ncell.prod()), np.int64),
                       np.zeros(n, np.int64), start, nj)
    got = {(i, int(j)) for i in range(n) for j in nj[start[i]:start[i + 1]]}
    assert len(got) == cnt
    assert got == contacts_reference(x, r + skin / 2)
    for i in range(n):  # canonical order
        seg = nj[start[i]:start[i + 1]]
        assert np.all(np.diff(seg) > 0)


@pytest.mark.parametrize("model", ["coulomb", "mindlin"])
def test_verlet_and_brute_force_agree_bit_for_bit_over_a_long_run(model):
    """A shaken bed, 60 000 steps: identical contact counts and enclosure forces every step, identical state."""
    cfg = make_config(120, PAPER_BOX, model=model)
    drive = Drive.from_acceleration(10.0, 3.0, G)
    v_imp = 1.5 * (2 * drive.velocity + np.sqrt(2 * G * PAPER_BOX[2]))
    dt = cfg.time_step(v_imp)
    x0 = random_positions(cfg, seed=11)
    a = DemState.create(cfg, x0, dt=dt, impact_speed=v_imp, neighbour_mode="verlet")
    b = DemState.create(cfg, x0, dt=dt, impact_speed=v_imp, neighbour_mode="brute")
    rec = ("force", "moment", "contacts")
    for k in range(3):
        bp, bv, _ = drive.path((k * 20_000 + np.arange(20_000)) * dt)
        ra = advance(a, bp, bv, record=rec)
        rb = advance(b, bp, bv, record=rec)
        assert np.array_equal(ra.contacts, rb.contacts)
        assert np.array_equal(ra.force, rb.force)
        assert np.array_equal(ra.moment, rb.moment)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v) and np.array_equal(a.w, b.w)
    assert np.array_equal(a.ledger, b.ledger)
    assert a.rebuilds > 5 and b.rebuilds == 1  # the list was rebuilt adaptively
    # the contacts counted in a step are exactly the overlapping pairs at its positions
    ref = contacts_reference(a.x, a.radius)
    bp, bv, _ = drive.path(np.array([60_000 * dt]))
    assert len(ref) > 0
    assert advance(a, bp, bv, record=("contacts",)).contacts[0, 0] == len(ref)


def test_rebuilds_follow_relative_not_lab_displacement():
    """A bed moving rigidly with the enclosure (no gravity, no contacts moving) never rebuilds."""
    cfg = make_config(60, PAPER_BOX, gravity=(0.0, 0.0, 0.0))
    x0 = random_positions(cfg, seed=2)
    dt = cfg.time_step(1.0)
    vel = np.array([0.3, 0.0, 0.2])
    s = DemState.create(cfg, x0, dt=dt, impact_speed=1.0, velocities=np.tile(vel, (60, 1)), box_vel=vel)
    n = 50_000
    t = (np.arange(n) * dt)[:, None]
    advance(s, vel * t, np.tile(vel, (n, 1)))
    assert s.rebuilds == 1
    assert n * dt * np.linalg.norm(vel) > 10 * s.skin
