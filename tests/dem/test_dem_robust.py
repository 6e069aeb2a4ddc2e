"""Hard cases, errors that stop a run, validation, and bit-for-bit reproducibility."""
from __future__ import annotations

import numpy as np
import pytest

from tmpd.sim.dem import DemConfig, DemError, DemState, Enclosure, Numerics, ParticleSpec, advance
from tmpd.sim.dem.initial import max_particles, random_positions
from tmpd.sim.dem.shake import Drive, shake
from tmpd.sim.errors import InputError

from dem_helpers import G, PAPER_BOX, make_config


def test_hard_case_never_loses_a_particle():
    """5 g at 40 Hz, the densest fill that fits, dt at the stability limit: every particle stays inside."""
    n_max = max_particles(make_config(1, PAPER_BOX))
    cfg = make_config(n_max, PAPER_BOX)
    drive = Drive.from_acceleration(40.0, 5.0, G)
    v_imp = cfg.numerics.impact_speed_margin * (2 * drive.velocity + np.sqrt(2 * G * PAPER_BOX[2]))
    dt = cfg.numerics.dt_limit_fraction * cfg.contact_time(v_imp)
    res = shake(cfg, drive, 0.1, positions=random_positions(cfg, seed=1), dt=dt, transient_cycles=1)
    assert res.dt == dt and res.steps > 10_000
    # rerun the last state: positions inside the cavity (up to the allowed overlap)
    s = DemState.create(cfg, random_positions(cfg, seed=1), dt=dt, impact_speed=v_imp)
    bp, bv, _ = drive.path(np.arange(res.steps) * dt)
    advance(s, bp, bv)
    local = s.x - bp[-1] - bv[-1] * dt
    r = s.radius[:, None]
    lim = np.array(PAPER_BOX) * [0.5, 0.5, 1.0]
    lo = np.array([-lim[0], -lim[1], 0.0])
    assert np.all(local - lo > r * (1 - cfg.numerics.max_overlap_fraction))
    assert np.all(lim - local > r * (1 - cfg.numerics.max_overlap_fraction))


def test_time_step_above_the_stability_limit_is_refused_before_the_run():
    cfg = make_config(1)
    lim = cfg.numerics.dt_limit_fraction * cfg.contact_time(1.0)
    with pytest.raises(InputError, match="dt = .*valid: <="):
        DemState.create(cfg, [[0, 0, 0.01]], dt=1.01 * lim, impact_speed=1.0)
    DemState.create(cfg, [[0, 0, 0.01]], dt=lim, impact_speed=1.0)


def test_nan_stops_the_run_naming_step_time_and_particle():
    cfg = make_config(30, PAPER_BOX)
    dt = cfg.time_step(1.0)
    s = DemState.create(cfg, random_positions(cfg, 1), dt=dt, impact_speed=1.0)
    advance(s, np.zeros((100, 3)), np.zeros((100, 3)))
    s.v[7, 1] = np.nan
    with pytest.raises(DemError, match=r"particle 7 at step 100 \(t = "):
        advance(s, np.zeros((10, 3)), np.zeros((10, 3)))


def test_excess_overlap_stops_the_run():
    cfg = make_config(2, gravity=(0.0, 0.0, 0.0))
    dt = cfg.time_step(1.0)
    x0 = [[0.0, 0.0, 0.02], [3.2e-3 * 0.9, 0.0, 0.02]]  # 10 % of a diameter: 20 % of a radius
    s = DemState.create(cfg, x0, dt=dt, impact_speed=1.0)
    with pytest.raises(DemError, match=r"overlap of particle 0 is 0.2 of its radius at step 0"):
        advance(s, np.zeros((5, 3)), np.zeros((5, 3)))
    # a fast impact at a coarse step: stopped, not a silent tunnelling
    cfg = make_config(1, gravity=(0.0, 0.0, 0.0))
    dt = cfg.numerics.dt_limit_fraction * cfg.contact_time(0.1)
    s = DemState.create(cfg, [[0, 0, 0.01]], dt=dt, impact_speed=0.1, velocities=[[0, 0, -300.0]])
    with pytest.raises(DemError, match="overlap of particle 0"):
        advance(s, np.zeros((2000, 3)), np.zeros((2000, 3)))


def test_particles_that_do_not_fit_are_an_input_error():
    n = max_particles(make_config(1, PAPER_BOX))
    with pytest.raises(InputError, match=f"does not fit.*valid: <= {n}"):
        random_positions(make_config(n + 1, PAPER_BOX), seed=0)
    x = random_positions(make_config(n, PAPER_BOX), seed=0)
    d = np.linalg.norm(x[:, None] - x[None], axis=-1) + np.eye(n)
    assert d.min() > 3.2e-3


def test_a_dense_fill_is_settled_in_a_taller_box_then_checked_against_the_ceiling():
    """A dense fill (210 spheres under a ceiling 8.7 mm high: more than the random placement's lattice
    holds) settles with the ceiling out of the way and fits under it; a box too low for this bed is an
    InputError naming the settled bed's height, one too low for any random packing is refused up front."""
    from tmpd.sim.dem.initial import settle

    box = (PAPER_BOX[0], PAPER_BOX[1], 8.7e-3)
    cfg = make_config(210, box)
    assert max_particles(cfg) < 210
    bed = settle(cfg, seed=1)
    r = 1.6e-3
    assert bed.positions[:, 2].max() + r <= box[2] and bed.positions[:, 2].min() - r > -0.02 * r
    d = np.linalg.norm(bed.positions[:, None] - bed.positions[None], axis=-1) + np.eye(210)
    assert d.min() > 2 * r * (1 - 0.01)  # resting contacts overlap by far less than 1 % of a diameter
    # a box the densest random packing could fill (6.7 mm) but this bed does not: refused after settling
    with pytest.raises(InputError, match=r"the bed settled in a taller enclosure is .* m tall, above the enclosure height"):
        settle(make_config(210, (PAPER_BOX[0], PAPER_BOX[1], 7.0e-3)), seed=1)
    # a box no packing could fill: refused before any settling (sim/validity.py)
    with pytest.raises(InputError, match=r"particles.count = 210 .* cannot fit below the ceiling"):
        settle(make_config(210, (PAPER_BOX[0], PAPER_BOX[1], 5.0e-3)), seed=1)


@pytest.mark.parametrize("bad, match", [
    (lambda: Enclosure(-0.01, 0.02, 0.02), r"Enclosure.length = -0.01; valid: a finite number > 0 m"),
    (lambda: ParticleSpec(0, 3.2e-3, 1190.0), r"ParticleSpec.count = 0; valid: an integer >= 1"),
    (lambda: make_config(1, e=0.0), r"restitution = 0.0; valid"),
    (lambda: make_config(1, mu=-0.1), r"friction = -0.1; valid: 0 <= mu < 10"),
    (lambda: make_config(1, model="hertz"), r"friction_model = 'hertz'; valid: 'coulomb' or 'mindlin'"),
    (lambda: Numerics.from_file(skin=0.1), r"unknown key 'skin'"),
    (lambda: Numerics.from_file(stick_fraction=2.0), r"stick_fraction = 2.0; valid"),
    (lambda: make_config(1, box=(0.003, 0.05, 0.05)), r"diameter"),
])
def test_validation_names_field_value_and_range(bad, match):
    with pytest.raises(InputError, match=match):
        bad()


def test_from_inputs_reads_the_paper_scene():
    inputs = {"enclosure.inner_length": 0.03404, "enclosure.inner_width": 0.02464, "enclosure.inner_height": 0.0193,
              "particles.count": 210, "particles.diameter": 0.0032, "particles.density": 1190.0,
              "particles.kn_pp_coeff": 2.5e9, "particles.kn_pw_coeff": 4.5e9, "particles.restitution": 0.89,
              "particles.friction": 0.52, "particles.poisson_ratio": 0.35, "gravity": 9.81}
    cfg = DemConfig.from_inputs(inputs)
    assert cfg.enclosure.height == 0.0193 and cfg.particles.count == 210 and cfg.gravity == (0.0, 0.0, -9.81)
    assert cfg.contact.k_pp(1.6e-3, 1.6e-3) == pytest.approx(2.5e9 * np.sqrt(1.6e-3 / 2))
    assert cfg.contact.k_pw(1.6e-3) == pytest.approx(4.5e9 * np.sqrt(1.6e-3))
    from tmpd.sim.parameters import load_inputs
    assert DemConfig.from_inputs(load_inputs()).particles.count == 210


def test_same_seed_same_numbers_bit_for_bit():
    cfg = make_config(80, PAPER_BOX)
    drive = Drive.from_acceleration(10.0, 2.0, G)
    a = shake(cfg, drive, 0.1, positions=random_positions(cfg, seed=9), transient_cycles=0)
    b = shake(cfg, drive, 0.1, positions=random_positions(cfg, seed=9), transient_cycles=0)
    da, db = a.as_dict(), b.as_dict()
    da.pop("wall_time_s"), db.pop("wall_time_s")
    assert da == db
    assert not np.array_equal(random_positions(cfg, 9), random_positions(cfg, 10))


def test_copy_is_a_warm_start_that_continues_identically():
    cfg = make_config(80, PAPER_BOX, model="mindlin")
    dt = cfg.time_step(1.5)
    s = DemState.create(cfg, random_positions(cfg, 3), dt=dt, impact_speed=1.5)
    drive = Drive.from_acceleration(10.0, 2.0, G)
    bp, bv, _ = drive.path(np.arange(30_000) * dt)
    advance(s, bp[:10_000], bv[:10_000])
    c = s.copy()
    ra = advance(s, bp[10_000:], bv[10_000:], record=("force",))
    rc = advance(c, bp[10_000:], bv[10_000:], record=("force",))
    assert np.array_equal(ra.force, rc.force) and np.array_equal(s.x, c.x) and np.array_equal(s.nbr_xi, c.nbr_xi)
