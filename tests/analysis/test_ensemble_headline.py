"""The ensemble_fig10 campaign's headline intervals (analysis.ensemble.headline) and the report's "How sure"
pages, on closed-form scenes (glued particles, seconds): the campaign file of data/campaigns with the bed
glued and 3 replicates, and the a glued sensitivity study."""
from __future__ import annotations

import io
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from tmpd.analysis.ensemble import headline
from tmpd.analysis.report import build_report
from tmpd.analysis.results import load_results_dirs, paper_results
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.check import check_bands, load_bounds
from tmpd.rig.sensitivity import run_study
from tmpd.sim.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
#: a study over closed-form scenes (the bed glued): seconds
STUDY = """
[study]
name = "glued_study"
method = "morris"
trajectories = 2
seed = 3
metrics = "fig10"

[scene]
excitation = "force"
level = 0.11
particles = "glued"
xtol = 0.02

[factors."particles.density"]
range = "assumed"
[factors."beam.damping_ratio"]
lo = 0.005
hi = 0.008
"""


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    root = tmp_path_factory.mktemp("headline")
    text = (ROOT / "data" / "campaigns" / "ensemble_fig10.toml").read_text()
    text = text.replace("replicates = 8", "replicates = 3").replace('level = 0.11\n', 'level = 0.11\nparticles = "glued"\n')
    f = root / "ensemble_fig10.toml"
    f.write_text(text)
    assert run_campaign(f, workers=1, out=root / "results" / "ensemble_fig10", stream=io.StringIO()).ok
    (root / "study.toml").write_text(STUDY)
    run_study(root / "study.toml", out=root / "results" / "glued_study", workers=1, stream=io.StringIO())
    return root


def test_headline_over_identical_packings_has_zero_width_and_a_spread_gives_the_t_interval(stored):
    rs = load_results_dirs([stored / "results"], spec_file=lambda n: stored / f"{n}.toml")
    t = rs.get("ensemble_fig10")
    per, summ = headline(t, paper_results())
    assert len(per) == 3
    s = summ.set_index("metric")
    assert s.at["pd_peak", "n"] == 3 and s.at["pd_peak", "sd"] == 0.0  # glued: the packing does not enter
    assert s.at["pd_reduction", "mean"] == pytest.approx(1 - s.at["pd_peak", "mean"] / s.at["baseline_peak", "mean"])
    f = t.frame.copy()
    pd_rows = f["config"] == "pd"
    f.loc[pd_rows, "peak_amplitude"] *= 1.0 + 0.02 * f.loc[pd_rows, "replicate"]
    per2, summ2 = headline(type(t)(**{**t.__dict__, "frame": f}), paper_results())
    v = per2["pd_peak"].to_numpy(float)
    h = stats.t.ppf(0.975, 2) * v.std(ddof=1) / math.sqrt(3)
    r = summ2.set_index("metric").loc["pd_peak"]
    assert r["lo"] == pytest.approx(v.mean() - h) and r["hi"] == pytest.approx(v.mean() + h)
    assert r["inside"] == bool(r["lo"] <= paper_results()["sec4.fig10_pd_peak"].value <= r["hi"])
    assert np.allclose(v / v[0], [1.0, 1.02, 1.04])


def test_report_draws_the_how_sure_pages(stored, tmp_path):
    rep = build_report([stored / "results"], tmp_path / "r.pdf")
    kinds = {p.title: p.kind for p in rep.pages}
    ens = [k for t, k in kinds.items() if t.startswith("How sure")]
    sens = [k for t, k in kinds.items() if t.startswith("Which input matters")]
    assert ens == ["figure"] and sens == ["figure"], kinds
    assert not any(k == "error" for k in kinds.values()), kinds


def test_band_check_fails_outside_the_band_and_passes_a_listed_deviation(stored, tmp_path, monkeypatch):
    data = tmp_path / "data"
    shutil.copytree(ROOT / "data", data)
    monkeypatch.setenv("TMPD_DATA_DIR", str(data))
    bounds = load_bounds()
    bounds["ensemble_bands"]["keys"] = ["sec4.fig10_pd_peak", "sec4.fig10_baseline_peak"]
    (data / "deviations.toml").unlink(missing_ok=True)
    rows = {b.name: b for b in check_bands(bounds, [stored / "results"])}
    base, pd_ = rows["sec4.fig10_baseline_peak"], rows["sec4.fig10_pd_peak"]
    assert base.passed and base.value < 1e-3  # zeta is calibrated to it
    assert pd_.value > bounds["ensemble_bands"]["limit"] and not pd_.passed  # glued: far from the paper's PD
    (data / "deviations.toml").write_text('[sec4.fig10_pd_peak]\nattribution = "glued bed in this test"\n'
                                          'evidence = "tests/analysis/test_ensemble_headline.py"\n')
    pd_ = {b.name: b for b in check_bands(bounds, [stored / "results"])}["sec4.fig10_pd_peak"]
    assert pd_.passed and pd_.verdict == "pass (listed deviation)" and "glued bed" in pd_.detail
    (data / "deviations.toml").write_text('[sec4.no_such_key]\nattribution = "x"\nevidence = "y"\n')
    with pytest.raises(InputError, match="no_such_key"):
        check_bands(bounds, [stored / "results"])
    bounds["ensemble_bands"]["keys"] = ["table3.pd_we"]  # no replicated table3 stored
    (data / "deviations.toml").unlink()
    with pytest.raises(InputError, match="table3.pd_we has no interval"):
        check_bands(bounds, [stored / "results"])


def test_report_attributes_the_gaps_over_the_stored_study(stored, tmp_path):
    rep = build_report([stored / "results"], tmp_path / "r.pdf")
    att = [p for p in rep.pages if p.title.startswith("Attribution")]
    assert [p.kind for p in att] == ["table"], [(p.title, p.kind) for p in rep.pages]
