"""The validity envelope (sim/validity.py, data/validity.toml): refused before any work where the limit is
known up front, flagged (and stopped when far outside) where only the response shows it."""
from __future__ import annotations

import math

import numpy as np
import pytest

import tmpd.sim.dem.initial as initial
import tmpd.sim.dem.shake as shake_mod
from tmpd.rig.console import main
from tmpd.sim import validity as V
from tmpd.sim.coupled import Excitation, Fidelity, Scene
from tmpd.sim.dem import DemConfig
from tmpd.sim.dem.shake import Drive, shake
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs
from tmpd.sim.structure import build

LIM = V.limits()


@pytest.fixture(scope="module")
def inputs():
    return load_inputs()


def _force_for_ratio(inputs, config, f, ratio):
    """The force (N) whose closed-form primary-tip amplitude is ``ratio`` x the host beam's length."""
    unit = Scene(inputs, config, Excitation("force", 1.0, f), particles="glued").steady_state()
    return ratio * inputs["host_beam.length"] / unit.amplitude  # linear: amplitude per newton


# ----------------------------------------------------------------------------------------- small deflections
@pytest.mark.parametrize("factor, ok", [(0.5, True), (0.99, True), (1.01, False), (3.0, False)])
def test_the_closed_form_is_flagged_exactly_beyond_the_deflection_limit(inputs, factor, ok):
    A = _force_for_ratio(inputs, "baseline", 6.0, factor * LIM.deflection_ratio)
    r = Scene(inputs, "baseline", Excitation("force", A, 6.0)).steady_state()
    assert r.amplitude / inputs["host_beam.length"] == pytest.approx(factor * LIM.deflection_ratio, rel=1e-9)
    assert (r.validity == V.OK) is ok
    assert ok or r.validity.startswith("small_deflection: primary tip")
    assert r.to_row()["validity"] == r.validity


def test_the_tmpd_beam_is_judged_by_its_own_length(inputs):
    # at the absorber's first mode the TMPD beam moves far more than the primary tip
    f = build(inputs, "absorber").beam.modes(2).frequency[0]
    A = _force_for_ratio(inputs, "absorber", f, 0.2 * LIM.deflection_ratio)
    r = Scene(inputs, "absorber", Excitation("force", A, f)).steady_state()
    assert r.amplitude / inputs["host_beam.length"] < LIM.deflection_ratio  # the primary tip is inside
    assert "enclosure relative to the primary tip" in r.validity


def test_a_march_far_outside_stops_and_says_so(inputs):
    f = build(inputs, "absorber").beam.modes(2).frequency[0]
    A = _force_for_ratio(inputs, "absorber", f, 10 * LIM.deflection_ratio)
    scene = Scene(inputs, "absorber", Excitation("force", A, f))
    r = scene.run(duration=20.0, steady_stop=False)
    assert r.sim_time < 20.0 * 0.5 and not r.steady  # stopped long before its cap
    assert "stopped: cycle" in r.validity and "small_deflection" in r.validity
    inside = Scene(inputs, "absorber", Excitation("force", A / 1000, f)).run(duration=1.0, steady_stop=False)
    assert inside.validity == V.OK and inside.sim_time == pytest.approx(math.floor(1.0 * f) / f, rel=1e-6)  # whole cycles


def test_cli_run_flags_an_invalid_result_and_exits_1(capsys):
    assert main(["run", "--config", "baseline", "--force", "1e300", "--freq", "7"]) == 1
    io = capsys.readouterr()
    assert "outside the model's validity: small_deflection" in io.err and "Traceback" not in io.err
    assert "OUTSIDE THE MODEL" in io.out
    assert main(["run", "--config", "baseline", "--force", "0.11", "--freq", "7"]) == 0
    assert "validity: ok" in capsys.readouterr().out


# ----------------------------------------------------------------------------------------- before any work
def test_a_drive_near_the_first_omitted_mode_is_refused_and_more_modes_admit_it(inputs):
    f3 = build(inputs, "tmpd", "glued").beam.modes(3).frequency[2]
    ok = LIM.truncation_ratio * f3 * 0.99
    Scene(inputs, "tmpd", Excitation("force", 0.01, ok), particles="glued")
    with pytest.raises(InputError, match=r"frequency = .* n_modes = 2.*n_modes=3"):
        Scene(inputs, "tmpd", Excitation("force", 0.01, LIM.truncation_ratio * f3 * 1.01), particles="glued")
    Scene(inputs, "tmpd", Excitation("force", 0.01, LIM.truncation_ratio * f3 * 1.01),
          Fidelity.load(n_modes=3), particles="glued")


def test_a_run_shorter_than_a_cycle_or_beyond_a_day_of_dem_is_refused(inputs):
    s = Scene(inputs, "baseline", Excitation("force", 0.1, 0.5))
    with pytest.raises(InputError, match=r"duration = 1 s is shorter than one drive cycle \(2 s"):
        s.run(duration=1.0)
    dem = Scene(inputs, "pd", Excitation("force", 1e300, 7.0))  # the contact time shrinks with the impact
    with pytest.raises(InputError, match="DEM steps"):
        dem.run()
    with pytest.raises(InputError, match="macro steps per drive cycle"):
        Scene(inputs, "pd", Excitation("force", 0.1, 1e-4))


def test_packing_bound_is_the_densest_random_packing():
    d, L, W, H = 0.0032, 0.034, 0.0246, 0.0193
    n_max = int(LIM.packing_fraction_max * L * W * H / (math.pi * d**3 / 6))
    V.check_packing(n_max, d, L, W, H)
    with pytest.raises(InputError, match=rf"particles.count = {n_max + 1} .*at most {n_max} particles"):
        V.check_packing(n_max + 1, d, L, W, H)
    with pytest.raises(InputError, match="particles.diameter"):
        V.check_packing(1, 0.03, L, W, H)


def test_an_overfull_box_and_an_unresolved_drive_are_refused_before_settling(inputs, monkeypatch):
    def no_work(*a, **k):
        raise AssertionError("simulated before refusing")

    monkeypatch.setattr(initial, "advance", no_work)
    monkeypatch.setattr(shake_mod, "settle", no_work)
    full = DemConfig.from_inputs(inputs.replace(particles__count=5000))
    with pytest.raises(InputError, match="particles.count = 5000 .* cannot fit"):
        initial.settle(full)
    with pytest.raises(InputError, match="particles.count = 5000"):
        shake(full, Drive.from_acceleration(20.0, 1.0, 9.81), 1.0)
    cfg = DemConfig.from_inputs(inputs)
    with pytest.raises(InputError, match=r"DEM steps of .* per drive cycle"):
        shake(cfg, Drive.from_acceleration(1e6, 1.0, 9.81), 0.01)
    with pytest.raises(InputError, match="DEM steps"):
        shake(cfg, Drive.from_acceleration(20.0, 1.0, 9.81), 1e9)
    with pytest.raises(InputError, match="cannot fit"):
        Scene(inputs.replace(particles__count=5000), "pd", Excitation("force", 0.1, 7.0))


# ----------------------------------------------------------------------------------------- energy honesty
def test_energy_flag_threshold():
    assert V.energy_flags(0.95, 1.0) == [] and V.energy_flags(1.05, 1.0) == []
    assert V.energy_flags(LIM.driven_fraction * 1.0001, 1.0) == []
    (flag,) = V.energy_flags(0.5, 1.0)
    assert flag.startswith("energy: the drive supplied 50 %") and "stored energy" in flag
    (flag,) = V.energy_flags(1.5, 1.0)
    assert "too short" in flag
    assert V.energy_flags(0.0, 0.0) == []


def test_shake_splits_the_dissipation_between_drive_and_stored_energy(inputs):
    cfg = DemConfig.from_inputs(inputs.replace(particles__count=40))
    bed = initial.settle(cfg, seed=3)
    x = bed.positions.copy()
    x[:, 2] += 2e-3  # the bed let go 2 mm above its rest: its fall is stored energy, not the drive's
    low = shake(cfg, Drive.from_acceleration(20.0, 0.05, 9.81), 0.15, positions=x, transient_cycles=0)
    lw = low.ledger_window
    t = low.window[1] - low.window[0]
    # the split is the ledger's balance: dissipated = drive + stored release - residual
    assert low.mean_power == pytest.approx(low.drive_power + low.stored_power - lw.residual / t, rel=1e-9, abs=1e-15)
    assert low.driven_fraction < LIM.driven_fraction and low.validity.startswith("energy:")
    assert low.as_dict()["validity"] == low.validity
    # above lift-off over ten cycles: the drive feeds the dissipation (over four the bouncing bed's kinetic
    # energy at the window's ends still differs by a tenth of it)
    high = shake(cfg, Drive.from_acceleration(20.0, 3.0, 9.81), 0.6, positions=bed.positions, transient_cycles=2)
    assert high.driven_fraction == pytest.approx(high.ledger_window.work_enclosure / high.ledger_window.dissipated)
    assert high.driven_fraction > LIM.driven_fraction and high.validity == V.OK
    assert np.isfinite(high.loss_factor)
