"""`tmpd modes`, `tmpd check`, `tmpd calibrate` as a user runs them, and their bad-input errors."""
import json
import os
import shutil
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from tmpd.sim.parameters import data_dir


def tmpd(*args, env=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "tmpd.rig.console", *args], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=timeout)


def test_modes_json_carries_frequencies_and_inputs():
    r = tmpd("modes", "--json", "--modes", "3")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["n_modes"] == 3
    rows = {(c["config"], c["particles"]): c for c in rep["configurations"]}
    assert set(rows) == {("baseline", "absent"), ("pd", "fixed"), ("absorber", "absent"), ("tmpd", "free"), ("tmpd", "fixed")}
    m = rows[("tmpd", "fixed")]["modes"][0]
    assert m["paper_hz"] == 5.66 and abs(m["rel_error"]) < 0.01
    assert abs(m["fe_rel_diff"]) < 5e-4
    assert rep["inputs"]["host_beam.length"] == 0.3
    assert rep["input_kinds"]["host_beam.length"] == "stated"


def test_modes_table_is_readable():
    r = tmpd("modes")
    assert r.returncode == 0, r.stderr
    assert "tmpd (particles fixed)" in r.stdout and "5.66" in r.stdout and "9.94" in r.stdout


@pytest.mark.slow  # runs tmpd check in a subprocess: the rig's stepped sine and the coupled-peak searches,
# 5-10 min on 2 cores when the session's cache holds none of the searches yet, else about a minute
def test_check_passes_and_reports_every_bound():
    r = tmpd("check", "--json", timeout=2400)
    assert r.returncode == 0, r.stdout + r.stderr
    rep = json.loads(r.stdout)
    assert rep["passed"] and len(rep["bounds"]) >= 12
    assert all(b["passed"] for b in rep["bounds"])


@pytest.mark.slow  # runs tmpd check in a subprocess (as above; the searches stored by the test before, if it ran)
def test_check_fails_naming_the_broken_bound(tmp_path):
    shutil.copytree(data_dir(), tmp_path, dirs_exist_ok=True)
    text = (tmp_path / "check_bounds.toml").read_text()
    (tmp_path / "check_bounds.toml").write_text(text.replace("[paper_frequency]\nlimit = 0.01", "[paper_frequency]\nlimit = 0.0001"))
    r = tmpd("check", env={"TMPD_DATA_DIR": str(tmp_path)}, timeout=2400)
    assert r.returncode == 1
    assert "broken bound: paper_frequency modal.tmpd_free_f1" in r.stderr


@pytest.mark.parametrize("args,message", [
    (("modes", "--modes", "0"), "--modes = 0; valid: an integer >= 1"),
    (("modes", "--elements", "0"), "elements_per_segment = 0; valid: an integer >= 1"),
])
def test_bad_arguments_give_one_line(args, message):
    r = tmpd(*args)
    assert r.returncode == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_malformed_data_file_gives_one_line(tmp_path):
    shutil.copytree(data_dir(), tmp_path, dirs_exist_ok=True)
    (tmp_path / "assumed.toml").write_text((tmp_path / "assumed.toml").read_text() + "\n[oops\n")
    r = tmpd("modes", env={"TMPD_DATA_DIR": str(tmp_path)})
    assert r.returncode == 2 and "assumed.toml: malformed TOML" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.slow  # the whole calibration, about 55 s
def test_calibration_reproduces_the_stored_file(tmp_path):
    """`tmpd calibrate` rerun from the committed data gives the committed calibrated.toml; the Eq. 5
    readings (rotary inertias only) cannot reach 1 %, the kept reading reaches it on all four."""
    from tmpd.sim.calibration import calibrate, write_calibrated

    shutil.copytree(data_dir(), tmp_path, dirs_exist_ok=True)
    report = calibrate(tmp_path)
    stored = tomllib.loads((data_dir() / "calibrated.toml").read_text())
    assert report["chosen"] == stored["calibration"]["chosen"]
    rows = {r["reading"]: r for r in report["readings"]}
    assert rows[report["chosen"]]["max_error"] < 0.01 and rows[report["chosen"]]["plausible"]
    assert rows["eq5_inertias"]["max_error"] > 0.015
    write_calibrated(report, tmp_path)
    new = tomllib.loads((tmp_path / "calibrated.toml").read_text())
    for key in ("tip_block", "enclosure", "beam"):
        for k, v in stored[key].items():
            if isinstance(v["value"], float):
                assert np.isclose(new[key][k]["value"], v["value"], rtol=1e-6, atol=1e-9), (key, k)
