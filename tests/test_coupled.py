"""The modal stepper and the coupled simulator: exactness, order, closed form vs marching, ledgers."""
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tmpd.sim.coupled import CoupledStepper, Excitation, Fidelity, Scene
from tmpd.sim.errors import InputError
from tmpd.sim.modal import ModalSystem
from tmpd.sim.parameters import load_inputs
from tmpd.sim.structure import build

INPUTS = load_inputs()


def one_mode():
    return ModalSystem(build(INPUTS, "baseline"), 1, 0.02)


def march(ms, h, T, force):
    d = ms.discretise(h)
    eta, etad = np.zeros(ms.n), np.zeros(ms.n)
    n = int(round(T / h))
    for k in range(n):
        ms.step(d, eta, etad, force(k * h), force((k + 1) * h))
    return eta.copy(), etad.copy()


def test_held_force_is_exact():
    """A constant modal force from rest: η = N/ω² (1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t))."""
    ms = one_mode()
    w, z, N = ms.omega[0], ms.zeta[0], 0.3
    T = 0.37
    eta, _ = march(ms, T / 7, T, lambda t: np.array([N]))
    wd = w * math.sqrt(1 - z * z)
    exact = N / w**2 * (1 - math.exp(-z * w * T) * (math.cos(wd * T) + z / math.sqrt(1 - z * z) * math.sin(wd * T)))
    assert eta[0] == pytest.approx(exact, rel=1e-12)


def test_linear_force_is_exact_and_sine_converges_at_second_order():
    ms = one_mode()
    w, z = ms.omega[0], ms.zeta[0]
    rhs = lambda f: (lambda t, y: [y[1], f(t) - 2 * z * w * y[1] - w * w * y[0]])
    ramp = lambda t: np.array([2.0 * t])
    T = 0.5
    ref = solve_ivp(rhs(lambda t: 2.0 * t), (0, T), [0, 0], rtol=1e-12, atol=1e-15).y[:, -1]
    eta, etad = march(ms, T / 5, T, ramp)
    np.testing.assert_allclose([eta[0], etad[0]], ref, rtol=1e-9)
    wf = 1.3 * w
    ref = solve_ivp(rhs(lambda t: math.sin(wf * t)), (0, T), [0, 0], rtol=1e-12, atol=1e-15).y[0, -1]
    errs = [abs(march(ms, T / n, T, lambda t: np.array([math.sin(wf * t)]))[0][0] - ref) for n in (50, 100, 200)]
    assert 3.5 < errs[0] / errs[1] < 4.5 and 3.5 < errs[1] / errs[2] < 4.5  # O(h²)


def fast(**kw):
    return Fidelity.load(**{"steps_per_cycle": 100, **kw})


@pytest.mark.parametrize("config", ["baseline", "absorber"])
@pytest.mark.parametrize("kind,level", [("force", 0.11), ("base", 0.25)])
def test_time_marching_matches_closed_form(config, kind, level):
    """Configurations 1 and 3 need no DEM: their closed-form steady state is what marching converges to."""
    f = 7.0 if config == "baseline" else 5.8
    scene = Scene(INPUTS, config, Excitation(kind, level, f), fast())
    closed = scene.steady_state()
    marched = scene.run(duration=45.0, steady_stop=False)
    assert marched.method == "modal_march" and closed.method == "closed_form"
    assert marched.amplitude == pytest.approx(closed.amplitude, rel=2e-3)
    assert marched.rms_accel_abs == pytest.approx(closed.rms_accel_abs, rel=2e-3)
    assert abs(marched.ledger["closure_residual"]) < 1e-3 * marched.ledger["work_external"]


@pytest.mark.parametrize("rule", ["flat", "phasor"])
def test_steady_state_stop_is_not_fooled_by_the_startup_beat(rule):
    """Either rule stops a run from rest on the linear structure (a slow start-up beat at 7.0 Hz, near
    the 7.10 Hz mode) within 1 % of the closed-form steady state, before the cap."""
    scene = Scene(INPUTS, "baseline", Excitation("force", 0.11, 7.0), fast(steady_rule=rule))
    r = scene.run()
    assert r.steady and r.amplitude == pytest.approx(scene.steady_state().amplitude, rel=0.01)


def test_glued_particles_peak_at_the_fixed_frequency():
    """With the particles glued to the floor the response peaks at the particles-fixed modal frequency."""
    f_fixed = build(INPUTS, "tmpd", "glued").beam.modes(2).frequency
    f = np.linspace(5.0, 11.0, 6001)
    scene = Scene(INPUTS, "tmpd", Excitation("force", 0.11, 6.0), particles="glued")
    H = np.abs(scene.modal.receptance(f))
    peaks = f[1:-1][(H[1:-1] > H[:-2]) & (H[1:-1] > H[2:])]
    np.testing.assert_allclose(peaks, f_fixed, atol=2 * (f[1] - f[0]))


def test_bad_scene_inputs():
    with pytest.raises(InputError, match="config = 'tmd'"):
        Scene(INPUTS, "tmd", Excitation("force", 0.1, 6.0))
    with pytest.raises(InputError, match="excitation amplitude = -0.1 N"):
        Excitation("force", -0.1, 6.0)
    with pytest.raises(InputError, match="excitation kind"):
        Excitation("torque", 0.1, 6.0)
    with pytest.raises(InputError, match="fidelity: unknown key 'steps'"):
        Fidelity.load(steps=3)
    with pytest.raises(InputError, match="fidelity.steps_per_cycle = 4"):
        Fidelity.load(steps_per_cycle=4)
    with pytest.raises(InputError, match="no closed form"):
        Scene(INPUTS, "tmpd", Excitation("force", 0.1, 6.0)).steady_state()


def test_coupled_dem_ledger_closes_and_rest_is_weight():
    """A short TMPD run with softened contacts: the global ledger (drive = beam + damping + particles)
    closes within 0.5 % of the drive's work, and the static weight never shows as work."""
    fid = fast(stiffness_scale=1e-2, steps_per_cycle=200)
    scene = Scene(INPUTS, "tmpd", Excitation("force", 0.11, 5.7), fid, seed=3)
    r = scene.run(duration=0.5, steady_stop=False)
    led = r.ledger
    assert r.method == "coupled_dem"
    assert led["closure_relative"] < 5e-3
    assert led["dissipation_particles"] >= 0 and led["dissipation_pp"] >= 0
    # the DEM's wall work is the beam's particle work apart from the weight's offset and the coupling error
    assert abs(led["work_external"]) > 10 * abs(led["particles_stored_change"])


def test_compiled_march_equals_single_steps():
    """CoupledStepper.march (the compiled macro loop) gives the numbers of as many step() calls, bit for
    bit, with the DEM running: the stepper's state goes in and out of the loop intact."""
    scene = Scene(INPUTS, "tmpd", Excitation("force", 0.3, 5.7), fast(stiffness_scale=1e-3), seed=2)
    H = 1.0 / 5.7 / 100
    n = 60
    f = 0.3 * np.sin(2 * np.pi * 5.7 * H * np.arange(n + 1))
    a, b = scene.stepper(H), scene.stepper(H)
    assert a.dem is not None and a.n_sub > 1
    out = a.march(f[:-1], f[1:], np.zeros(n), np.zeros(n))
    singles = [b.step(f[k], f[k + 1]) for k in range(n)]
    assert np.array_equal(out.tip, [s.tip for s in singles])
    assert np.array_equal(out.reaction_force, [s.reaction_force for s in singles])
    assert a.ledger() == b.ledger()
    assert np.array_equal(a.dem.x, b.dem.x) and np.array_equal(a.eta, b.eta)
    with pytest.raises(InputError, match="force0, force1, a0, a1 shapes"):
        a.march(f[:3], f[:2], np.zeros(3), np.zeros(3))


@pytest.mark.parametrize("kind,level", [("force", 0.11), ("base", 2.0)])
def test_warm_start_closes_its_ledger_and_keeps_the_bed_in_the_enclosure(kind, level):
    """A run started from another frequency's final state (a peak search's warm start): the bed keeps its
    place relative to the enclosure (the base's displacement carries over), and the new run's ledger
    closes like a cold run's (its stored-energy snapshot sees the enclosure where it is)."""
    fid = fast(stiffness_scale=1e-2, steps_per_cycle=200)
    a = Scene(INPUTS, "tmpd", Excitation(kind, level, 5.7), fid, seed=3).run(duration=0.5, steady_stop=False)
    (eta, etad, gb, gv), dem = a.final_state
    scene = Scene(INPUTS, "tmpd", Excitation(kind, level, 6.0), fid, seed=3)
    z_end, v_end = float(scene.modal.phi_enc @ eta) + gb, float(scene.modal.phi_enc @ etad) + gv
    v0 = float(scene.excitation.base_motion(0.0)[1]) if kind == "base" else 0.0
    st = scene.stepper(1.0 / 6.0 / 200, dem_state=dem, beam_state=a.final_state[0], base_velocity=v0)
    assert np.max(np.abs((st.dem.x[:, 2] - st.enclosure_z()) - (dem.x[:, 2] - z_end))) < 1e-12
    assert np.max(np.abs((st.dem.v[:, 2] - st.enclosure_v()) - (dem.v[:, 2] - v_end))) < 1e-12
    if kind == "base":  # the new drive starts with its own base velocity: the particles move with it
        assert abs(v0 - gv) > 1e-3
    b = scene.run(duration=0.5, steady_stop=False, dem_state=dem, beam_state=a.final_state[0])
    assert a.ledger["closure_relative"] < 5e-3
    assert b.ledger["closure_relative"] < 5e-3


def test_stop_below_cuts_short_only_a_run_that_cannot_reach_it():
    """A run told to stop below an amplitude it cannot reach (twice its steady state) stops early,
    flagged and not steady; told a level it does reach, it runs to steady state as usual."""
    scene = Scene(INPUTS, "baseline", Excitation("force", 0.11, 6.8), fast())
    a_ss = scene.steady_state().amplitude
    full = scene.run()
    cut = scene.run(stop_below=2 * a_ss)
    assert full.steady and not full.below
    assert cut.below and not cut.steady and cut.cycles < full.cycles / 2
    reach = scene.run(stop_below=0.9 * a_ss)
    assert reach.steady and reach.cycles == full.cycles and reach.amplitude == full.amplitude
    with pytest.raises(InputError, match="stop_below"):
        scene.run(stop_below=-1.0)


def test_rigid_bed_phasor_is_the_dem_low_level_limit():
    """Without particles the rigid-bed phasor is the modal closed form; with a bed that cannot lift off
    (PD, 0.01 N) the coupled DEM run started from it stays there: steady within a few blocks, its
    amplitude within 1 % of the model's (the DEM couples the bed vertically at the enclosure node, as
    this model does; the glued structure also carries the bed's rotary inertia and differs by ~3 %)."""
    from tmpd.rig.scenes import _rigid_bed_start

    base = Scene(INPUTS, "baseline", Excitation("force", 0.11, 7.0))
    np.testing.assert_allclose(base.rigid_bed_phasor(), base._modal_phasor(), rtol=1e-12)
    scene = Scene(INPUTS, "pd", Excitation("force", 0.01, 7.1), seed=1)
    z = complex(scene.modal.phi_tip @ scene.rigid_bed_phasor())
    start = _rigid_bed_start(scene)
    assert start["dem_frame"] == (0.0, 0.0)
    r = scene.run(duration=6.0, **start)
    assert r.steady and r.sim_time < 5.0
    assert r.amplitude == pytest.approx(abs(z), rel=0.01)
    assert r.ledger["closure_relative"] < 5e-3


def test_rigid_bed_peak_is_the_models_largest_response_and_none_where_the_bed_lifts_off():
    """The first local search's start (rig.scenes.rigid_bed_peak) is the rigid-bed model's peak: it
    agrees with a dense grid of the model (1e-4 of the band), lies between the PD's particles-fixed
    and particles-free frequencies, and is refused where the model's enclosure reaches the lift-off
    fraction of g (TMPD at 0.30 N, whose particles hit the ceiling)."""
    from tmpd.rig.scenes import band_of, rigid_bed_peak

    for config, level, mode in (("pd", 0.01, 1), ("tmpd", 0.01, 1), ("tmpd", 0.01, 2)):
        lo, hi = band_of(INPUTS, config, {"mode": mode, "margin": 0.02})
        scene = Scene(INPUTS, config, Excitation("force", level, 1.0))
        f = rigid_bed_peak(scene, lo, hi)
        grid = np.linspace(lo, hi, 40001)
        amp = [abs(complex(scene.modal.phi_tip @ scene.rigid_bed_phasor(g))) for g in grid]
        assert f == pytest.approx(grid[int(np.argmax(amp))], abs=1e-4 * (hi - lo))
        assert lo < f < hi
    lo, hi = band_of(INPUTS, "tmpd", {"mode": 1, "margin": 0.02})
    assert rigid_bed_peak(Scene(INPUTS, "tmpd", Excitation("force", 0.30, 1.0)), lo, hi) is None


def test_continued_start_is_the_next_levels_steady_state_where_the_response_is_linear():
    """A chained search's first run (rig.scenes._continued_start): from the steady state at 0.01 N (PD,
    a bed that cannot lift off, so the response is linear in the force) the final state, stored as JSON
    and read back bit for bit, scaled by the level ratio, is the steady state at 0.02 N: the run from it
    passes the steady-state test at its first chance with twice the amplitude (within 1 %), its ledger
    closes, and the bed starts where it was in the enclosure."""
    from tmpd.rig.scenes import _continued_start, _rigid_bed_start
    from tmpd.sim.coupled import CoupledStepper, state_from_json, state_to_json

    low = Scene(INPUTS, "pd", Excitation("force", 0.01, 7.1), seed=1)
    a = low.run(duration=6.0, **_rigid_bed_start(low))
    text = state_to_json(a.final_state)
    (eta, etad, gb, gv), bed = state_from_json(text)
    assert np.array_equal(eta, a.final_state[0][0]) and np.array_equal(bed.x, a.final_state[1].x)
    assert np.array_equal(bed.w, a.final_state[1].w) and (gb, gv) == (0.0, 0.0)
    high = Scene(INPUTS, "pd", Excitation("force", 0.02, 7.1), seed=1)
    prev = {"final_state": text, "level": 0.01, "level_exponent": float("nan")}
    start = _continued_start(high, prev)
    np.testing.assert_allclose(start["beam_state"][0], 2 * eta, rtol=1e-15)
    b = high.run(duration=6.0, **start)
    assert a.steady and b.steady and b.cycles <= a.cycles
    assert b.amplitude == pytest.approx(2 * a.amplitude, rel=0.01)
    assert b.ledger["closure_relative"] < 5e-3
    st = CoupledStepper(high, 1.0 / 7.1 / 400, start["dem_state"], start["beam_state"], dem_frame=start["dem_frame"])
    z_was = float(low.modal.phi_enc @ eta) + gb
    assert np.max(np.abs((st.dem.x[:, 2] - st.enclosure_z()) - (bed.x[:, 2] - z_was))) < 1e-12


def test_enclosure_rotation_is_off_by_default_and_then_changes_nothing():
    """``enclosure_rotation`` defaults to false, and false is the translating enclosure bit for bit
    (the same run with the flag given explicitly); a non-boolean value is refused by name."""
    assert Fidelity.load().enclosure_rotation is False
    runs = [Scene(INPUTS, "tmpd", Excitation("force", 0.11, 5.7), fid, seed=3).run(duration=0.3, steady_stop=False)
            for fid in (fast(stiffness_scale=1e-3), fast(stiffness_scale=1e-3, enclosure_rotation=False))]
    a, b = runs
    assert a.ledger == b.ledger and a.amplitude == b.amplitude
    assert np.array_equal(a.final_state[1].x, b.final_state[1].x)
    with pytest.raises(InputError, match=r"fidelity.enclosure_rotation = 'yes'; valid: true or false"):
        Fidelity.load(enclosure_rotation="yes")


def test_rotating_enclosure_closes_its_ledger_at_the_tmpd_resonance():
    """Rotation on, a resonant TMPD point (0.11 N, 5.70 Hz, 2.5 s, softened contacts): the run's ledger
    closes within the 0.5 % of the cold runs above, the beam's own balance holds with the particles'
    work including their moment's (M dtheta), and the rotation changes the response."""
    fid = Fidelity.load(stiffness_scale=1e-3, dem_dt_fraction=0.05, enclosure_rotation=True)
    scene = Scene(INPUTS, "tmpd", Excitation("force", 0.11, 5.7), fid, seed=0)
    r = scene.run(duration=2.5, steady_stop=False)
    led = r.ledger
    assert r.method == "coupled_dem"
    assert led["closure_relative"] < 5e-3
    assert led["dissipation_particles"] > 0.05 * led["work_external"]
    beam = led["work_external"] - led["dissipation_structural"] + led["work_particles_on_beam"]
    # (the moment's work is small, about 1e-4 of the drive's at 1 s, but the balance is 5e-6)
    assert abs(led["energy_beam_change"] - beam) < 3e-5 * led["work_external"]
    off = Scene(INPUTS, "tmpd", Excitation("force", 0.11, 5.7), replace(fid, enclosure_rotation=False),
                seed=0).run(duration=2.5, steady_stop=False)
    assert abs(r.amplitude / off.amplitude - 1) > 1e-3


@pytest.mark.slow  # two coupled DEM runs of 2.5 s
def test_mindlin_friction_closes_the_coupled_ledger_and_changes_the_bed_not_the_paper_default():
    """friction_model = mindlin in a coupled run (0.11 N at the TMPD's first peak, 2.5 s, softened
    contacts): the ledger closes within the 0.5 % of the Coulomb runs, the tangential springs' energy
    is in it, and the default stays the paper's Eq. 17."""
    assert Fidelity.load().friction_model == "coulomb"
    fid = Fidelity.load(stiffness_scale=1e-3, dem_dt_fraction=0.05, friction_model="mindlin")
    r = Scene(INPUTS, "tmpd", Excitation("force", 0.11, 5.7), fid, seed=0).run(duration=2.5, steady_stop=False)
    assert r.method == "coupled_dem" and r.ledger["closure_relative"] < 5e-3
    assert r.ledger["dissipation_particles"] > 0.05 * r.ledger["work_external"]
    c = Scene(INPUTS, "tmpd", Excitation("force", 0.11, 5.7), replace(fid, friction_model="coulomb"),
              seed=0).run(duration=2.5, steady_stop=False)
    assert r.amplitude != c.amplitude
    with pytest.raises(InputError, match="friction_model"):
        Fidelity.load(friction_model="hertz")


def test_rotating_enclosure_starts_with_the_bed_turned_with_it():
    """A rotating enclosure started from a deflected beam (the rigid-bed model's steady state) with the
    settled bed: the box starts pitched by the slope, the bed in it where it settled (box frame), and
    at the bed's rest moment the held moment has no dynamic part."""
    from tmpd.rig.scenes import _rigid_bed_start

    fid = Fidelity.load(stiffness_scale=1e-3, dem_dt_fraction=0.05, enclosure_rotation=True)
    scene = Scene(INPUTS, "pd", Excitation("force", 0.01, 7.1), fid, seed=1)
    start = _rigid_bed_start(scene)
    st = CoupledStepper(scene, 1.0 / 7.1 / 400, None, start["beam_state"], dem_frame=start["dem_frame"])
    theta = st.enclosure_theta()
    assert abs(theta) > 1e-4
    from tmpd.sim.coupled import settled_positions
    from tmpd.sim.dem import DemConfig

    bed = settled_positions(DemConfig.from_inputs(INPUTS), 1)
    beta = -theta
    c, s = math.cos(beta), math.sin(beta)
    Rm = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    ax, az = scene.structure.enclosure_floor
    B = np.array([c * ax + s * az - ax, 0.0, st.enclosure_z() + c * az - s * ax - az])
    np.testing.assert_allclose((st.dem.x - B) @ Rm, bed, atol=1e-12)  # B at the start: node + R arm - arm
    assert st.Nm == 0.0 and st.Mp == pytest.approx(-st.m_p * st.grav * ax)


def test_adaptive_dem_step_grows_for_a_resting_bed_and_the_ledger_still_closes():
    """The TMPD at 0.01 N (the bed rests on the floor): the adaptive step grows well past the fixed
    one (sized for a fall from the ceiling), the ledger closes, the tip amplitude stays with the fixed
    step's, and the same inputs give the same numbers."""
    ex = Excitation("force", 0.01, 5.7)
    fixed = Scene(INPUTS, "tmpd", ex, fast(dem_dt_adaptive=False), seed=1).run(duration=1.2, steady_stop=False)
    runs = [Scene(INPUTS, "tmpd", ex, fast(dem_dt_adaptive=True), seed=1).run(duration=1.2, steady_stop=False)
            for _ in range(2)]
    ad = runs[0]
    assert fixed.dem_steps["changes"] == 0 and fixed.dem_steps["dt_min"] == fixed.dem_steps["dt_max"]
    assert ad.dem_steps["dt_min"] == fixed.dem_steps["dt_min"]  # the first cycle: the fixed step
    assert ad.dem_steps["dt_max"] > 1.5 * fixed.dem_steps["dt_max"]
    assert ad.dem_steps["steps"] < 0.8 * fixed.dem_steps["steps"]
    assert ad.ledger["closure_relative"] < 1e-3
    # within 1 %: short transients of a resting bed differ by 0.3-0.6 % between DEM steps (docs/benchmarks.md)
    assert ad.amplitude == pytest.approx(fixed.amplitude, rel=1e-2)
    assert runs[1].amplitude == ad.amplitude and runs[1].ledger == ad.ledger


def test_adaptive_dem_step_shrinks_for_fast_particles_and_keeps_the_clocks_together():
    """The step grows for a bed at rest, goes back to the fixed step at once when a particle moves
    fast, never below it, and the DEM's clock stays the beam's through the changes."""
    scene = Scene(INPUTS, "pd", Excitation("force", 0.11, 7.1), fast(), seed=2)
    H = 1.0 / 7.1 / 100
    st = scene.stepper(H)
    f = 0.11 * np.sin(2 * np.pi * 7.1 * H * np.arange(101))
    st.march(f[:-1], f[1:], np.zeros(100), np.zeros(100))
    n0 = st.n_sub
    st.vrel2[0] = 5.0 ** 2  # a particle 5 m/s off the box: faster than the fixed step is sized for,
    assert not st.adapt_dem_step() and st.n_sub == n0  # but the step never goes below the fixed one
    st.vrel2[0] = 0.0  # a bed at rest: the step grows (its contacts' overlaps still bound it)
    assert st.adapt_dem_step() and st.n_sub < n0
    n1 = st.n_sub
    assert not st.adapt_dem_step() and st.n_sub == n1  # the same motion changes nothing
    st.vrel2[0] = 5.0 ** 2  # fast again: back to the fixed step at once
    assert st.adapt_dem_step() and st.n_sub == n0
    st.march(f[:-1], f[1:], np.zeros(100), np.zeros(100))
    assert st.dem.time == pytest.approx(st.t, rel=1e-12)
    assert st.dem.dt == pytest.approx(H / n0, rel=1e-12)
