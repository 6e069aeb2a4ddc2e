"""Replica numbers over replicates (analysis.ensemble): one derivation per replicate, then an interval.

A real fig10 table (the glued campaign of tests/analysis/test_report.py, closed form, seconds) run with
``replicates = 3`` through the campaign runner: the replicates are points of their own and, without particles
in motion, their numbers do not, so every interval has zero width; then the PD's amplitudes of
replicate r scaled by 1 + 0.01 r on disk: the PD peak's interval is that spread's.
"""
from __future__ import annotations

import io
import math

import pytest

from test_report import CAMPAIGN_FILES
from tmpd.analysis.derived import comparison_rows, replica_values
from tmpd.analysis.ensemble import bands, ensemble, ensemble_values, replicate_sets
from tmpd.analysis.modes_report import compute
from tmpd.analysis.results import load_results_dirs, paper_results, paper_units
from tmpd.rig.campaign.runner import run_campaign


@pytest.fixture(scope="module")
def fig10(tmp_path_factory):
    root = tmp_path_factory.mktemp("ensemble")
    f = root / "fig10.toml"
    f.write_text(CAMPAIGN_FILES["fig10"].replace('seed = 10\n', 'seed = 10\nreplicates = 3\n'))
    assert run_campaign(f, workers=1, out=root / "results" / "fig10", stream=io.StringIO()).ok
    return load_results_dirs([root / "results"], spec_file=lambda name: root / f"{name}.toml")


def _values(rs):
    modal = compute()
    return [replica_values(s, modal, {}, paper_results(), {})[0] for s in replicate_sets(rs)]


def test_each_replicate_is_derived_on_its_own_and_identical_replicates_give_zero_width(fig10):
    t = fig10.get("fig10")
    assert sorted(t.frame["replicate"].unique()) == [0, 1, 2]
    assert t.frame["key"].nunique() == len(t.frame)  # each replicate its own points (and seeds)
    sets = replicate_sets(fig10)
    assert [len(s.get("fig10").frame) for s in sets] == [len(t.frame) // 3] * 3
    ens = ensemble(_values(fig10))
    pd_peak = ens["sec4.fig10_pd_peak"]
    assert pd_peak.n == 3 and pd_peak.sd == 0.0 and pd_peak.lo == pd_peak.hi == pd_peak.mean
    single = replica_values(fig10, compute(), {}, paper_results(), {})[0]
    assert pd_peak.mean == pytest.approx(single["sec4.fig10_pd_peak"].value, rel=1e-12)


def test_a_spread_between_replicates_is_the_intervals(fig10):
    t = fig10.get("fig10")
    f = t.frame.copy()
    pd_rows = f["config"] == "pd"
    f.loc[pd_rows, "amplitude"] *= 1.0 + 0.01 * f.loc[pd_rows, "replicate"]
    rs = type(fig10)(**{**fig10.__dict__, "tables": {"fig10": type(t)(**{**t.__dict__, "frame": f})}})
    vals = _values(rs)
    peaks = [v["sec4.fig10_pd_peak"].value for v in vals]
    assert peaks[1] / peaks[0] == pytest.approx(1.01, rel=1e-9) and peaks[2] / peaks[0] == pytest.approx(1.02, rel=1e-9)
    iv = ensemble(vals)["sec4.fig10_pd_peak"]
    assert iv.mean == pytest.approx(1.01 * peaks[0]) and iv.sd == pytest.approx(0.01 * peaks[0])
    assert iv.half_width == pytest.approx(4.302652729911275 * 0.01 * peaks[0] / math.sqrt(3))
    assert ensemble(vals)["sec4.fig10_baseline_peak"].sd == 0.0  # the baseline's points were not touched


def test_ensemble_of_lists_and_of_a_key_only_one_replicate_has():
    per = [{"a": [1.0, None, 3.0], "b": 2.0, "word": "x"}, {"a": [2.0, None, 5.0]}]
    ens = ensemble(per)
    assert [iv.mean if iv else None for iv in ens["a"]] == [1.5, None, 4.0]
    assert ens["b"].method == "none" and ens["b"].n == 1 and "word" not in ens


def test_intervals_reach_the_comparison_and_the_bands_are_the_replicates_range(fig10):
    t = fig10.get("fig10")
    f = t.frame.copy()
    pd_rows = f["config"] == "pd"
    f.loc[pd_rows, "amplitude"] *= 1.0 + 0.01 * f.loc[pd_rows, "replicate"]
    rs = type(fig10)(**{**fig10.__dict__, "tables": {"fig10": type(t)(**{**t.__dict__, "frame": f})}})
    paper = paper_results()
    ivs = ensemble_values(rs, compute(), {}, paper, {})
    assert ivs and all(k.startswith("sec4.fig10") for k in ivs)  # only the replicated campaign's keys
    rep = replica_values(rs, compute(), {}, paper, {})[0]
    rows = {r["label"]: r for r in comparison_rows(rs, rep, paper, paper_units(), {}, ivs)}
    r = rows["sec4.fig10_pd_peak"]
    iv = ivs["sec4.fig10_pd_peak"]
    assert r["n"] == 3 and r["lo"] == pytest.approx(1e3 * iv.lo) and r["hi"] == pytest.approx(1e3 * iv.hi)
    assert r["inside"] == (iv.lo <= paper["sec4.fig10_pd_peak"].value <= iv.hi)
    assert rows["modal.tmpd_free_f1"]["n"] is None  # no spread claimed where none was measured
    b = bands(rs)["fig10"]
    g = f[pd_rows].groupby("frequency")["amplitude"]
    pb = b[b["config"] == "pd"].set_index("frequency")
    assert (pb["lo"] == g.min()).all() and (pb["hi"] == g.max()).all() and (pb["n"] == 3).all()
