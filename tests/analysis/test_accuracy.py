"""The speed-vs-error analysis (analysis.accuracy) on a synthetic table of known errors and times."""
import math

import pandas as pd
import pytest

from tmpd.analysis.accuracy import choose, compare


def table(rows):
    """rows: (setting, order, point, amplitude, dissipated, work, cpu s)."""
    return pd.DataFrame([{"setting": s, "settings": o, "point_name": p, "config": "tmpd", "level": 0.11,
                          "frequency": 5.7, "method": "coupled_dem", "amplitude": a, "dissipation_structural": d,
                          "dissipation_particles": 0.0, "work_external": w, "cpu_time": t, "wall_time": 2 * t}
                         for s, o, p, a, d, w, t in rows])


REF = [("reference", 0, "p1", 1.0, 2.0, 3.0, 100.0), ("reference", 0, "p2", 2.0, 4.0, 6.0, 100.0)]


def test_errors_speedups_and_the_fastest_setting_within_tolerance():
    t = table(REF + [
        ("good", 1, "p1", 1.005, 2.0, 3.0, 10.0), ("good", 1, "p2", 2.0, 4.0 * 0.995, 6.0, 10.0),
        ("fast_bad", 2, "p1", 1.0, 2.0, 3.0, 5.0), ("fast_bad", 2, "p2", 2.0, 4.0, 6.0 * 1.02, 5.0)])
    per, summary = compare(t)
    row = per[(per.setting == "good") & (per.point_name == "p2")].iloc[0]
    assert row.dissipated_err == pytest.approx(0.005) and row.speedup == pytest.approx(10.0)
    s = summary.set_index("setting")
    assert s.loc["fast_bad", "worst_err"] == pytest.approx(0.02) and s.loc["good", "speedup"] == pytest.approx(10.0)
    assert choose(summary, 0.01) == "good"
    assert choose(summary, 0.03) == "fast_bad"
    assert choose(summary, 0.001) is None
    assert bool(s.loc["fast_bad", "pareto"]) and bool(s.loc["good", "pareto"]) and not math.isnan(s.loc["good", "time"])


def test_a_timing_tie_goes_to_the_setting_listed_first():
    t = table(REF + [
        ("simple", 1, "p1", 1.0, 2.0, 3.0, 10.2), ("simple", 1, "p2", 2.0, 4.0, 6.0, 10.2),
        ("more_knobs", 2, "p1", 1.0, 2.0, 3.0, 10.0), ("more_knobs", 2, "p2", 2.0, 4.0, 6.0, 10.0)])
    _, summary = compare(t)
    assert choose(summary, 0.01) == "simple"
    assert choose(summary, 0.01, tie=0.0) == "more_knobs"


def test_bad_campaign_file_is_one_line(tmp_path):
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "tmpd.rig.console", "bench", "accuracy", "--campaign",
                        str(tmp_path / "nosuch.toml"), "--analyse-only"], capture_output=True, text=True)
    assert p.returncode == 2 and "--campaign" in p.stderr and "no such file" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_low_level_campaign_is_a_valid_benchmark():
    """The low-level benchmark has the reference setting and every setting at every point."""
    from tmpd.rig.campaign.spec import load_campaign
    from tmpd.sim.parameters import data_dir

    c = load_campaign(data_dir() / "campaigns" / "bench_lowlevel.toml")
    settings = [s["setting"] for s in c.sweep["settings"]]
    assert "reference" in settings and "soft_0.01_auto" in settings
    assert c.n_points() == len(settings) * len(c.sweep["case"])
