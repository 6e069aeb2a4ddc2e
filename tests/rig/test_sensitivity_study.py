"""A sensitivity study end to end on closed-form scenes (glued particles): its design, campaign and indices.

Physics the indices must show: a factor the model does not read (the particles' friction when the bed
is glued; the particles' density for the baseline, which has none) has an elementary effect of exactly
zero; more structural damping lowers the baseline's resonant peak (negative signed mu)."""
from __future__ import annotations

import math

import pandas as pd
import pytest

from tmpd.analysis.sensitivity import row_metrics

from tmpd.rig.sensitivity import load_study, run_study
from tmpd.sim.errors import InputError

STUDY = """
[study]
name = "glued_study"
method = "morris"
trajectories = 2
levels = 4
seed = 3
metrics = "fig10"

[scene]
excitation = "force"
level = 0.11
particles = "glued"
xtol = 0.02

[factors."particles.friction"]
lo = 0.44
hi = 0.60
[factors."particles.density"]
range = "assumed"
[factors."beam.damping_ratio"]
lo = 0.005
hi = 0.008
"""


def _write(tmp_path, text, name="study.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_glued_study_indices_follow_what_the_model_reads(tmp_path):
    res = run_study(_write(tmp_path, STUDY), out=tmp_path / "out", workers=1)
    assert res.rows == 2 * (3 + 1) and not res.missing
    idx = res.indices.set_index(["metric", "factor"])
    for m in ("baseline_peak", "pd_peak", "tmpd_peak", "pd_reduction", "tmpd_f1"):
        assert idx.at[(m, "particles.friction"), "mu_star"] == 0.0
    assert idx.at[("baseline_peak", "particles.density"), "mu_star"] == 0.0
    assert idx.at[("pd_peak", "particles.density"), "mu_star"] > 0.0  # the glued bed's mass is the PD's
    assert idx.at[("baseline_peak", "beam.damping_ratio"), "mu"] < 0.0
    # the baseline's peak scales as 1/zeta: its elementary effect over [0.005, 0.008] is bounded by that
    base = res.metrics["baseline_peak"]
    assert base.min() > 0 and math.isclose(base.max() / base.min(), 0.008 / 0.005, rel_tol=0.05)
    for f in ("design.csv", "campaign.toml", "metrics.csv", "indices.csv", "study.json"):
        assert (tmp_path / "out" / f).is_file()
    again = run_study(tmp_path / "study.toml", out=tmp_path / "out", workers=1)  # resumes: nothing runs
    assert again.campaign["skipped"] == again.campaign["total"]
    assert again.metrics.equals(res.metrics)


def test_study_refusals_name_the_key(tmp_path):
    bad = {
        "unknown input": STUDY.replace('[factors."particles.friction"]', '[factors."particles.colour"]'),
        "assumed range of a stated input": STUDY.replace("lo = 0.44\nhi = 0.60", 'range = "assumed"'),
        "inverse below zero": STUDY.replace("lo = 0.005\nhi = 0.008", "lo = -1.0\nhi = 0.008\nscale = \"inverse\""),
        "bad method": STUDY.replace('method = "morris"', 'method = "fast"'),
        "odd levels": STUDY.replace("levels = 4", "levels = 3"),
        "bad metrics": STUDY.replace('metrics = "fig10"', 'metrics = "fig99"'),
    }
    words = {"unknown input": "particles.colour", "assumed range of a stated input": "no plausible range",
             "inverse below zero": "lo > 0", "bad method": "study.method", "odd levels": "levels",
             "bad metrics": "study.metrics"}
    for what, text in bad.items():
        with pytest.raises(InputError, match=words[what]):
            load_study(_write(tmp_path, text, f"{what.replace(' ', '_')}.toml"))


def test_study_file_faults_are_one_line_errors(tmp_path):
    (tmp_path / "bin.toml").write_bytes(b"\xff\xfe\x00binary")
    for path, words in ((tmp_path / "bin.toml", "not valid TOML"), (tmp_path, "is a directory"),
                        (tmp_path / "none.toml", "no such file")):
        with pytest.raises(InputError, match=words):
            load_study(path)


def test_stored_analysis_runs_nothing_and_says_how_current_the_table_is(tmp_path):
    first = run_study(_write(tmp_path, STUDY), out=tmp_path / "out", workers=1)
    again = run_study(tmp_path / "study.toml", out=tmp_path / "out", stored=True)
    assert again.campaign["run"] == 0 and again.metrics.equals(first.metrics)
    assert again.flags == first.flags and not any(f.startswith("stale") for f in again.flags)
    with pytest.raises(InputError, match="--stored: no table"):
        run_study(tmp_path / "study.toml", out=tmp_path / "elsewhere", stored=True)


def test_edge_peaks_are_dropped_or_kept_as_lower_bounds():
    table = pd.DataFrame({"row": [0, 0, 0, 0, 1, 1, 1, 1], "case": [0, 1, 2, 3] * 2,
                          "peak_amplitude": [10.0, 6.0, 2.0, 1.0, 10.0, 7.0, 2.5, 1.0],
                          "peak_frequency": [7.1, 7.0, 5.6, 9.9, 7.1, 7.0, 5.6, 9.9],
                          "peak_at_edge": [False, True, False, False, False, False, False, False]})
    drop = row_metrics(table, "fig10", 2)
    keep = row_metrics(table, "fig10", 2, keep_edge=True)
    assert math.isnan(drop.at[0, "pd_peak"]) and keep.at[0, "pd_peak"] == 6.0
    assert list(keep["edge_searches"]) == [1, 0] and drop.at[1, "pd_reduction"] == pytest.approx(0.3)
    assert keep.at[0, "tmpd_peak"] == 2.0 and keep.at[0, "tmpd_reduction"] == pytest.approx(0.8)


def test_a_study_on_dask_gives_the_serial_indices(tmp_path):
    pytest.importorskip("distributed")
    serial = run_study(_write(tmp_path, STUDY), out=tmp_path / "serial", workers=1)
    dask = run_study(tmp_path / "study.toml", out=tmp_path / "dask", scheduler="local", workers=2)
    assert dask.campaign["executor"] == "dask" and dask.campaign["failed"] == 0
    pd.testing.assert_frame_equal(dask.metrics, serial.metrics)
    pd.testing.assert_frame_equal(dask.indices, serial.indices)
