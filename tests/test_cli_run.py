"""`tmpd run` as a user runs it: its JSON keys (docs/json.md) and the per-cycle amplitudes."""
import json
import os
import subprocess
import sys

import pytest


def tmpd(*args, env=None):
    return subprocess.run([sys.executable, "-m", "tmpd.rig.console", *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=300)


KEYS = {"config", "particles", "excitation", "level", "frequency", "seed", "method", "amplitude_m", "phase_rad",
        "rms_displacement_m", "rms_accel_abs_m_s2", "enclosure_amplitude_m", "steady", "cycles", "sim_time_s",
        "wall_time_s", "cycle_amplitudes_m", "cycle_phases_rad", "ledger_j", "dem_steps", "validity", "fidelity"}


@pytest.mark.slow  # a DEM run in a fresh process (compile, settle), up to 2 min
def test_run_json_keys_and_cycle_amplitudes():
    p = tmpd("run", "--config", "tmpd", "--force", "0.11", "--freq", "5.7", "--duration", "0.9", "--full-duration",
             "--seed", "1", "--fidelity", "stiffness_scale=0.001", "--fidelity", "dem_dt_fraction=0.05", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out) == KEYS
    assert out["validity"] == "ok"
    amps = out["cycle_amplitudes_m"]
    assert out["method"] == "coupled_dem" and len(amps) == out["cycles"] == 5
    # from rest the response grows cycle by cycle; the run's amplitude is the last cycles' Fourier amplitude
    assert all(b > a for a, b in zip(amps, amps[1:]))
    assert min(amps) < out["amplitude_m"] < max(amps) * 1.001
    assert out["ledger_j"]["closure_relative"] < 5e-3
    d = out["dem_steps"]
    assert d["steps"] > 0 and 0 < d["dt_min"] <= d["dt_max"] and d["changes"] >= 0


def test_fidelity_switch_is_parsed_as_a_boolean():
    p = tmpd("run", "--config", "baseline", "--force", "0.11", "--freq", "7.14", "--fidelity",
             "enclosure_rotation=true", "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["fidelity"]["enclosure_rotation"] is True


def test_closed_form_point_has_no_cycles():
    p = tmpd("run", "--config", "baseline", "--force", "0.11", "--freq", "7.14", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["method"] == "closed_form" and out["cycle_amplitudes_m"] == []


@pytest.mark.parametrize("args,message", [
    (["--config", "tmpd", "--force", "0.11", "--freq", "5.7", "--fidelity", "stiffness_scale=2"],
     "fidelity.stiffness_scale = 2"),
    (["--config", "tmpd", "--force", "0.11", "--freq", "5.7", "--fidelity", "steady_rule=3"],
     "fidelity.steady_rule = 3"),
    (["--config", "tmpd", "--force", "0.11", "--freq", "5.7", "--fidelity", "stiffness_scale=soft"],
     "fidelity.stiffness_scale = 'soft'"),
    (["--config", "tmpd", "--force", "0.11", "--freq", "5.7", "--fidelity", "enclosure_rotation=1"],
     "fidelity.enclosure_rotation = 1; valid: true or false"),
])
def test_bad_fidelity_is_one_line(args, message):
    p = tmpd("run", *args)
    assert p.returncode == 2 and message in p.stderr and len(p.stderr.strip().splitlines()) == 1
