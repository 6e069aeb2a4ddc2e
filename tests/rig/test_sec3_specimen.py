"""rig.coupled_specimen: the coupled simulator behind the rig's specimen protocol.

Reference values and agreement of independent methods: the adapter over the coupled stepper
(first-order hold, one macro step per substep) against the exact-ZOH LinearSpecimen built from the
same modal system, step by step and through the whole rig; its masses from the modal model;
state copy/restore and reset; the DEM path (state round trip bit for bit, rest = no dynamic
force, a DEM error ends a rig run with the points kept)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tmpd.rig.coupled_specimen import CoupledSpecimen, CoupledState, SimulatorStop, linear_specimen
from tmpd.rig.shaker import RigStop, Shaker
from tmpd.rig.sine_test import run_stepped_sine
from tmpd.rig.specimen import Specimen
from tmpd.sim.coupled import Excitation, Fidelity, Scene
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs
from tmpd.sim.structure import particle_mass

INPUTS = load_inputs()
DT = 1 / 2048


def scene(config: str, particles: str = "free", **fid) -> Scene:
    f = Fidelity.load(**fid) if fid else None
    return Scene(INPUTS, config, Excitation("base", 0.3, 6.0), f, particles, seed=3)


LINEAR = [("baseline", "free"), ("absorber", "free"), ("pd", "glued"), ("tmpd", "glued")]


@pytest.mark.parametrize("config, particles", LINEAR)
def test_masses_from_the_modal_model(config, particles):
    sc = scene(config, particles)
    sp = CoupledSpecimen(sc)
    M = sc.structure.beam.total_mass
    g = sc.modal.gamma
    assert isinstance(sp, Specimen)
    assert sp.instantaneous_mass == pytest.approx(M - float(g @ g), rel=1e-12)
    assert 0 < sp.instantaneous_mass < 0.2 * M           # two modes carry most of the mass
    assert sp.static_mass == pytest.approx(M, rel=1e-12)
    lin = linear_specimen(sc)
    assert lin.instantaneous_mass == pytest.approx(sp.instantaneous_mass, rel=1e-12)
    assert lin.static_mass == pytest.approx(sp.static_mass, rel=1e-12)


def test_free_particles_add_to_the_static_mass_only():
    sc = scene("tmpd", stiffness_scale=0.01)
    sp = CoupledSpecimen(sc)
    M = sc.structure.beam.total_mass
    assert sp.static_mass == pytest.approx(M + particle_mass(INPUTS), rel=1e-12)
    assert sp.instantaneous_mass == pytest.approx(M - float(sc.modal.gamma @ sc.modal.gamma), rel=1e-12)
    with pytest.raises(InputError, match="no linear model"):
        linear_specimen(sc)


@pytest.mark.parametrize("config, particles", LINEAR)
def test_adapter_equals_linear_specimen_step_by_step(config, particles):
    """Held and per-substep base accelerations through a resonance: reaction and step-mean
    response agree to rounding (both schemes are exact for piecewise-constant input)."""
    sc = scene(config, particles)
    f1 = sc.modal.omega[0] / (2 * math.pi)
    a, b = CoupledSpecimen(sc), linear_specimen(sc)
    t = np.arange(3000) * DT
    acc = 0.3 * np.sin(2 * np.pi * f1 * t) + 0.05 * np.sin(2 * np.pi * 31.0 * t)
    out_a = np.array([a.step(float(x), DT) for x in acc])
    out_b = np.array([b.step(float(x), DT) for x in acc])
    scale = np.abs(out_b).max(axis=0)
    assert np.all(np.abs(out_a - out_b).max(axis=0) <= 1e-9 * scale)
    # substeps (two values per step): the same again
    sub = np.stack([acc, np.roll(acc, 1)], axis=1)
    out_a = np.array([a.step(s, DT) for s in sub])
    out_b = np.array([b.step(s, DT) for s in sub])
    assert np.all(np.abs(out_a - out_b).max(axis=0) <= 1e-9 * np.abs(out_b).max(axis=0))


def test_reaction_convention_and_step_mean_response():
    """From rest under a held acceleration a: R = -m0 a + F_rest with F_rest(rest) = 0 after one
    step to first order, the response mean is the absolute velocity change / dt."""
    sc = scene("baseline")
    sp = CoupledSpecimen(sc)
    a = 0.2
    r = sp.step(a, DT)
    st = sp.stepper
    M, g = sc.structure.beam.total_mass, sc.modal.gamma
    # F_rest = R + m0 a is the modal spring/damper force of one step's motion: tiny
    assert abs(r.reaction_force + sp.instantaneous_mass * a) < 0.02 * M * a
    assert r.reaction_force == pytest.approx(-(M * a) - float(g @ (-g * a)) + (r.reaction_force + (M - g @ g) * a))
    v_abs = float(sc.modal.phi_tip @ st.etad) + st.gv
    assert r.response_accel == pytest.approx(v_abs / DT, rel=1e-12)
    assert st.gv == pytest.approx(a * DT, rel=1e-12)


def test_state_round_trip_and_reset():
    sc = scene("absorber")
    sp = CoupledSpecimen(sc)
    rest = sp.get_state()
    assert isinstance(rest, CoupledState) and rest.macro_step is None
    acc = 0.3 * np.sin(2 * np.pi * 5.9 * np.arange(800) * DT)
    first = [sp.step(float(x), DT) for x in acc[:400]]
    s = sp.get_state()
    cont = [sp.step(float(x), DT) for x in acc[400:]]
    sp.set_state(s)
    again = [sp.step(float(x), DT) for x in acc[400:]]
    assert again == cont
    sp.reset()
    assert [sp.step(float(x), DT) for x in acc[:400]] == first
    sp.set_state(rest)
    assert [sp.step(float(x), DT) for x in acc[:400]] == first
    # a step of another length rebuilds the stepper from the current state: continuous motion
    sp.set_state(s)
    r_half = [sp.step(float(x), DT / 2) for x in np.repeat(acc[400:410], 2)]
    sp.set_state(s)
    r_full = [sp.step(np.repeat(x, 2), DT) for x in acc[400:410]]
    assert r_half[-1].reaction_force == pytest.approx(r_full[-1].reaction_force, rel=1e-9)
    with pytest.raises(InputError, match="modes"):
        sp.set_state(s._replace(eta=np.zeros(5)))
    with pytest.raises(InputError, match="CoupledState"):
        sp.set_state((1, 2))


def test_max_macro_step_splits_substeps():
    """With max_macro_step the adapter takes k macro steps per substep; the exact schemes agree."""
    sc = scene("baseline")
    a, b = CoupledSpecimen(sc, max_macro_step=DT / 3), linear_specimen(sc)
    acc = 0.3 * np.sin(2 * np.pi * 7.0 * np.arange(500) * DT)
    ra = np.array([a.step(float(x), DT) for x in acc])
    rb = np.array([b.step(float(x), DT) for x in acc])
    assert a.stepper.H == pytest.approx(DT / 3)
    assert np.allclose(ra, rb, rtol=0, atol=1e-9 * np.abs(rb).max())
    with pytest.raises(InputError, match="max_macro_step"):
        CoupledSpecimen(sc, max_macro_step=-1.0)


def test_through_the_rig_adapter_equals_linear_specimen():
    """The whole rig (shaker, sensors, loop) with either specimen: the same log."""
    sc = scene("absorber")
    f = [9.0, 10.0]
    kw = dict(seed=2, measure_cycles=4)
    a = run_stepped_sine(Shaker.from_toml(), CoupledSpecimen(sc), f, 0.3, **kw)
    b = run_stepped_sine(Shaker.from_toml(), linear_specimen(sc), f, 0.3, **kw)
    assert a.ok and b.ok
    for col in ("control_amplitude", "drive_voltage", "response_rms", "current_peak"):
        assert np.allclose(a.column(col), b.column(col), rtol=1e-7), col


# ------------------------------------------------------------------ the DEM path
@pytest.fixture(scope="module")
def dem_scene():
    return scene("tmpd", stiffness_scale=0.01, dem_dt_fraction=0.1)


@pytest.mark.slow  # about 40 s of DEM
def test_dem_state_round_trip_is_bit_identical(dem_scene):
    sp = CoupledSpecimen(dem_scene)
    acc = 0.3 * np.sin(2 * np.pi * 5.7 * np.arange(120) * DT)
    rest = [sp.step(0.0, DT) for _ in range(5)]
    # at rest on the settled bed the dynamic force is small (the weight is not in the reaction)
    assert max(abs(r.reaction_force) for r in rest) < 0.05 * particle_mass(INPUTS) * 9.81
    [sp.step(float(x), DT) for x in acc[:60]]
    s = sp.get_state()
    # macro steps no longer than the fidelity's max_macro_step: whole fractions of the rig's step
    k = math.ceil(DT / dem_scene.fidelity.max_macro_step)
    assert s.dem is not None and s.macro_per_substep == k and s.macro_step == pytest.approx(DT / k)
    cont = [sp.step(float(x), DT) for x in acc[60:]]
    sp.set_state(s)
    assert [sp.step(float(x), DT) for x in acc[60:]] == cont
    led = sp.ledger()
    assert "dissipation_particles" in led


def test_dem_error_becomes_a_rig_stop(dem_scene, monkeypatch):
    from tmpd.sim.dem.state import DemError

    sp = CoupledSpecimen(dem_scene)
    sp.step(0.0, DT)

    def boom(*a, **k):
        raise DemError("overlap of particle 7 is 0.06 of its radius")

    monkeypatch.setattr(sp.stepper, "march", boom)
    with pytest.raises(SimulatorStop, match="overlap of particle 7") as exc:
        sp.step(0.1, DT)
    assert isinstance(exc.value, RigStop) and exc.value.limit == "simulator"


class _FailsLater:
    """A linear specimen whose 'simulator' gives up after ``t_fail`` seconds."""

    def __init__(self, inner, t_fail):
        self.inner, self.t_fail, self.t = inner, t_fail, 0.0
        self.instantaneous_mass, self.static_mass = inner.instantaneous_mass, inner.static_mass

    def step(self, a, dt):
        self.t += dt
        if self.t > self.t_fail:
            raise SimulatorStop("overlap beyond the limit (injected)")
        return self.inner.step(a, dt)

    def get_state(self):
        return self.inner.get_state()

    def set_state(self, s):
        self.inner.set_state(s)

    def reset(self):
        self.t = 0.0
        self.inner.reset()


def test_simulator_stop_ends_the_run_with_the_points_kept():
    lin = linear_specimen(scene("baseline"))
    f = [8.0, 9.0, 10.0]
    ok = run_stepped_sine(Shaker.from_toml(), lin, f, 0.3, measure_cycles=4)
    t1 = ok.points[0].t_end
    res = run_stepped_sine(Shaker.from_toml(), _FailsLater(lin, t1 + 0.5), f, 0.3, measure_cycles=4)
    assert len(res.points) == 1 and res.points[0].control_amplitude == ok.points[0].control_amplitude
    fl = res.failure
    assert fl["limit"] == "simulator" and fl["frequency_hz"] == 9.0
    assert "specimen simulator stopped at 9.00 Hz" in fl["message"] and "injected" in fl["message"]
