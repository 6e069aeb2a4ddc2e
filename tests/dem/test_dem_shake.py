"""The shaken-box scene and the CLI entries (tmpd shake, tmpd bench dem)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from tmpd.rig.console import main
from tmpd.sim.dem.initial import random_positions, settle
from tmpd.sim.dem.shake import Drive, shake
from tmpd.sim.errors import InputError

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
