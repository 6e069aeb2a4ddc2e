"""Runs: executors agree, resume skips, changed inputs rerun only their points, failures are kept."""
from __future__ import annotations

import io
import json
import math
import os
from pathlib import Path

import pandas as pd
import pytest

from campaign_helpers import FLAKY_FILE, REPO, sdof_campaign, write
from tmpd.rig.campaign import sdof
from tmpd.rig.campaign.runner import assemble, run_campaign
from tmpd.rig.campaign.spec import load_campaign, plan
from tmpd.rig.campaign.store import Store

FLAKY = FLAKY_FILE


def quiet(**kw):
    return {"stream": io.StringIO(), **kw}


def test_serial_and_processes_give_identical_tables(tmp_path):
    f = sdof_campaign(tmp_path / "c.toml", freqs=(5.0, 5.5, 5.9, 6.3, 7.0), replicates=2)
    one = run_campaign(f, workers=1, out=tmp_path / "one", **quiet())
    two = run_campaign(f, workers=2, out=tmp_path / "two", **quiet())
    assert (one.executor, two.executor, two.workers) == ("serial", "processes", 2)
    assert one.run == two.run == 20 and one.failed == two.failed == 0
    a, b = pd.read_parquet(one.table), pd.read_parquet(two.table)
    pd.testing.assert_frame_equal(a, b)
    assert Path(one.csv).read_bytes() == Path(two.csv).read_bytes()
    assert list(a.columns[:6]) == ["point", "replicate", "seed", "key", "damping_ratio", "frequency_hz"]
    assert a["point"].tolist() == list(range(20))


def test_table_values_are_the_closed_form_within_the_noise(tmp_path):
    f = sdof_campaign(tmp_path / "c.toml")
    t = pd.read_parquet(run_campaign(f, workers=1, out=tmp_path / "o", **quiet()).table)
    for row in t.itertuples():
        x, phi = sdof.amplitude_phase(1.0, 1388.3, row.damping_ratio, 0.1, row.frequency_hz)
        assert abs(row.amplitude_m / x - 1) < 0.05 and row.phase_rad == phi


def test_rerun_skips_and_changed_input_reruns_only_its_points(tmp_path):
    out = tmp_path / "o"
    f = sdof_campaign(tmp_path / "c.toml", freqs=(5.0, 5.5, 6.0), dampings=(0.01, 0.05))
    first = run_campaign(f, workers=1, out=out, **quiet())
    again = run_campaign(f, workers=1, out=out, **quiet())
    assert (first.run, again.run, again.skipped) == (6, 0, 6)
    assert Path(first.table).read_bytes() == Path(again.table).read_bytes()
    sdof_campaign(f, freqs=(5.0, 5.5, 6.25), dampings=(0.01, 0.05))  # one frequency changed
    changed = run_campaign(f, workers=1, out=out, **quiet())
    assert (changed.run, changed.skipped, changed.total) == (2, 4, 6)
    sdof_campaign(f, freqs=(5.0, 5.5, 6.25), dampings=(0.01, 0.05, 0.1))  # one damping added
    added = run_campaign(f, workers=1, out=out, **quiet())
    assert (added.run, added.skipped) == (3, 6)


def test_failing_point_is_recorded_and_others_run(tmp_path):
    f = write(tmp_path / "f.toml", FLAKY.format(scene="fail_at = 4"))
    s = run_campaign(f, workers=2, out=tmp_path / "o", **quiet())
    assert (s.run, s.failed, s.ok) == (6, 1, False)
    assert s.failures[0]["index"] == 3 and "ValueError: x = 4 is where this task fails" in s.failures[0]["error"]
    pts = plan(load_campaign(f))
    m = Store(tmp_path / "o").manifest(pts[3].key)
    assert m["status"] == "failed" and "Traceback" in m["traceback"] and "ValueError" in m["error"]
    t = pd.read_parquet(s.table)
    assert t["x"].tolist() == [1, 2, 3, 5, 6] and t["y"].tolist() == [1.0, 4.0, 9.0, 25.0, 36.0]
    again = run_campaign(f, workers=1, out=tmp_path / "o", **quiet())  # failed points are retried
    assert (again.run, again.skipped, again.failed) == (1, 5, 1)


def test_point_that_kills_its_worker_fails_alone(tmp_path):
    f = write(tmp_path / "f.toml", FLAKY.format(scene="crash_at = 2"))
    s = run_campaign(f, workers=2, out=tmp_path / "o", **quiet())
    assert (s.run, s.failed) == (6, 1)
    assert s.failures[0]["index"] == 1 and "worker process died" in s.failures[0]["error"]
    assert pd.read_parquet(s.table)["x"].tolist() == [1, 3, 4, 5, 6]


def test_multi_row_results_keep_point_order(tmp_path):
    f = write(tmp_path / "f.toml", FLAKY.format(scene="rows = 3"))
    t = pd.read_parquet(run_campaign(f, workers=2, out=tmp_path / "o", **quiet()).table)
    assert len(t) == 18 and t["x"].tolist() == [x for x in range(1, 7) for _ in range(3)]
    assert t["j"].tolist() == [0, 1, 2] * 6


def test_seeds_reach_the_task_and_do_not_depend_on_order(tmp_path):
    f = write(tmp_path / "f.toml", FLAKY.format(scene=""))
    t = pd.read_parquet(run_campaign(f, workers=2, out=tmp_path / "o", **quiet()).table)
    import numpy as np

    assert t["u"].tolist() == [float(np.random.default_rng(s).uniform()) for s in t["seed"]]
    g = write(tmp_path / "g.toml", FLAKY.format(scene="").replace("[1, 2, 3, 4, 5, 6]", "[6, 5, 4, 3, 2, 1]"))
    u = pd.read_parquet(run_campaign(g, workers=1, out=tmp_path / "p", **quiet()).table)
    assert u.sort_values("x")["seed"].tolist() == t["seed"].tolist()


def test_default_out_and_quick_table(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    f = sdof_campaign(tmp_path / "c.toml", name="demo", extra="""
        [quick]
        sweep = {frequency_hz = [5.0]}
        """)
    s = run_campaign(f, quick=True, workers=1, **quiet())
    assert Path(s.table) == tmp_path / "results" / "demo" / "demo-quick.parquet" and s.total == 2
    d = run_campaign(f, dry_run=True, **quiet())
    assert (d.total, d.skipped, d.table) == (8, 2, None)  # the quick points are full points too


def test_assemble_of_nothing_is_an_empty_table():
    t = assemble([], {})
    assert list(t.columns) == ["point", "replicate", "seed", "key"] and len(t) == 0


def test_example_campaign_quick(tmp_path):
    s = run_campaign(REPO / "data" / "campaigns" / "sdof_demo.toml", quick=True, workers=1,
                     out=tmp_path / "o", **quiet())
    t = pd.read_parquet(s.table)
    assert s.ok and s.total == len(t) == 15
    x, _ = sdof.amplitude_phase(1.0, 1388.3, 0.005, 0.11, 6.0)
    r = t[(t.damping_ratio == 0.005) & (t.frequency_hz == 6.0)].iloc[0]
    assert abs(r.amplitude_m / x - 1) < 0.05
    assert math.isclose(r.frequency_hz, 6.0)


def test_progress_lines_when_not_a_tty(tmp_path):
    stream = io.StringIO()
    run_campaign(sdof_campaign(tmp_path / "c.toml"), workers=1, out=tmp_path / "o", stream=stream)
    lines = stream.getvalue().splitlines()
    assert lines[0] == "tmpd campaign: t: 8 points, 0 stored, 8 to run on serial (1 worker)"
    assert lines[1].startswith("tmpd campaign: [1/8] ok ") and "damping_ratio=0.01 frequency_hz=5.0 r=0" in lines[1]
    assert len(lines) == 9


@pytest.mark.parametrize("workers", [1, 2])
def test_warmup_runs_once_per_worker_process(tmp_path, workers):
    f = write(tmp_path / "w.toml", FLAKY.replace('"flaky"', '"warm"').format(scene=""))
    t = pd.read_parquet(run_campaign(f, workers=workers, out=tmp_path / "o", **quiet()).table)
    assert (t["warmups"] == 1).all() and t["pid"].nunique() <= workers
    if workers == 1:
        assert t["pid"].unique().tolist() == [os.getpid()]


def test_example_peak_campaign_validates_and_finds_the_peaks(tmp_path):
    f = REPO / "data" / "campaigns" / "sdof_peaks.toml"
    assert len(plan(load_campaign(f))) == 3 * 23 * 2
    t = pd.read_parquet(run_campaign(f, quick=True, workers=1, out=tmp_path / "o", **quiet()).table)
    assert len(t) == 6 and t["band"].tolist() == [0, 1] * 3
    fn = math.sqrt(1388.3) / (2 * math.pi)
    expected = [fn * math.sqrt(1 - 2 * z * z) for z in t["damping_ratio"]]
    assert t["peak_frequency_hz"].tolist() == pytest.approx(expected, abs=1e-5)
