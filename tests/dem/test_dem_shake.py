"""The shaken-box scene and the CLI entries (tmpd shake, tmpd bench dem)."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from tmpd.rig.bench.shake_dt import RAYLEIGH_FRACTION, rayleigh_time, shake_dt
from tmpd.rig.console import main
from tmpd.sim.dem.initial import random_positions, settle
from tmpd.sim.dem.shake import Drive, shake
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs

from dem_helpers import G, PAPER_BOX, make_config


def test_drive_amplitudes():
    d = Drive.from_acceleration(10.0, 3.0, G)
    assert d.acceleration == pytest.approx(3 * G)
    assert d.displacement == pytest.approx(3 * G / (2 * np.pi * 10) ** 2)
    pos, vel, acc = d.path(np.array([0.0, 0.025]))
    assert pos[0, 2] == 0 and vel[0, 2] == 0 and acc[0] == pytest.approx(3 * G)
    with pytest.raises(InputError, match="Drive.frequency = -1"):
        Drive(-1.0, 1e-3)


def test_a_bed_below_lift_off_moves_as_its_mass_and_barely_dissipates():
    cfg = make_config(60, PAPER_BOX)
    bed = settle(cfg, seed=2)
    res = shake(cfg, Drive.from_acceleration(20.0, 0.3, G), 0.15, positions=bed.positions, transient_cycles=1)
    assert res.off_floor_fraction == 0.0
    assert res.effective_mass.real == pytest.approx(res.bed_mass, rel=0.02)
    assert abs(res.loss_factor) < 0.02
    assert abs(res.ledger.residual) < 0.005 * res.ledger.gross


def test_a_bed_above_lift_off_leaves_the_floor_and_dissipates():
    cfg = make_config(60, PAPER_BOX)
    res = shake(cfg, Drive.from_acceleration(10.0, 3.0, G), 0.3, positions=random_positions(cfg, 2),
                transient_cycles=1)
    assert 0.2 < res.off_floor_fraction < 1.0
    assert res.mean_power > 0 and res.loss_factor > 0.1
    # only the fundamental of the force works against a sinusoid: P_1 is the walls' mean power
    t_win = res.window[1] - res.window[0]
    assert res.fundamental_power == pytest.approx(res.ledger_window.work_enclosure / t_win, rel=0.02)
    d = res.as_dict()
    json.dumps(d)
    assert {"mean_dissipated_power_w", "off_floor_fraction", "effective_mass_kg", "loss_factor", "ledger"} <= set(d)
    assert res.to_row().shape[0] == 1


def test_shake_cli_reports_input_errors_on_one_line(capsys):
    assert main(["shake", "--freq", "10", "--accel", "3", "--duration", "-1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tmpd shake: error: duration = -1") and err.count("\n") == 1


@pytest.mark.slow
def test_shake_cli_json_on_the_paper_scene(capsys):
    assert main(["shake", "--freq", "10", "--accel", "3", "--duration", "0.3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["n_particles"] == 210 and d["ledger"]["relative_residual"] < 0.005


@pytest.mark.slow
def test_bench_dem_json(capsys):
    assert main(["bench", "dem", "--json", "--steps", "2000", "--repeat", "1"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [lv["accel_g"] for lv in d["levels"]] == [0.5, 3.0]
    assert all(lv["us_per_step"] > 0 for lv in d["levels"])


@pytest.mark.slow  # about a minute of DEM
def test_bench_shake_dt_rows_are_against_the_smallest_step_and_the_default():
    """tmpd bench shake-dt's table: the reference row's errors are zero, the default step's speed-up is
    one, the Rayleigh rule's step is a fifth of the Rayleigh time, every row from the same bed."""
    rows = shake_dt(levels=(1.5,), freq=20.0, duration=0.15, fractions=(0.01, 0.02), transient_cycles=1)
    assert [r["rule"] for r in rows] == ["contact", "contact", "rayleigh", "scatter"]
    ref, default, ray, scatter = rows
    assert ref["err_power"] == ref["err_loss"] == ref["err_mass"] == 0.0
    assert default["speedup"] == 1.0 and default["steps_per_contact"] == pytest.approx(50.0)
    assert ray["dt_s"] == pytest.approx(RAYLEIGH_FRACTION * rayleigh_time(load_inputs()))
    assert scatter["fraction"] == default["fraction"] and scatter["power_w"] != default["power_w"]
    assert all(np.isfinite(r["err_power"]) and r["power_w"] > 0 for r in rows)
    with pytest.raises(InputError, match="fractions"):
        shake_dt(fractions=(0.05, 0.01))


@pytest.mark.slow  # a minute of DEM and two LAMMPS runs; skipped where LAMMPS is not installed
@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) is not installed")
def test_bench_dem_lammps_gives_both_ratios(capsys):
    """--lammps: LAMMPS at this engine's step and at its users' usual step (a fifth of the Rayleigh time),
    this engine at its own steps with the error of each against its 1/100 step from the same state."""
    assert main(["bench", "dem", "--json", "--steps", "1000", "--repeat", "1", "--levels", "3", "--lammps"]) == 0
    d = json.loads(capsys.readouterr().out)
    lv, lm = d["levels"][0], d["lammps"][0]
    assert lm["dt_s"] == lv["dt_s"] and lm["steps"] == 1000 and lm["atoms_at_end"] == 210
    assert lm["usual_step"]["dt_s"] == pytest.approx(RAYLEIGH_FRACTION * rayleigh_time(load_inputs()))
    rules = [r["rule"] for r in lv["own_steps"]]
    assert rules == ["reference", "engine default", "coupled policy", "LAMMPS users' rule"]
    assert lv["own_steps"][0]["dissipated_error"] == 0.0
    assert all(r["dissipated_j"] > 0 and r["simulated_s_per_wall_s"] > 0 for r in lv["own_steps"])
    assert lv["default_fidelity"]["stiffness_scale"] < 1.0
