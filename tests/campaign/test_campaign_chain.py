"""Chained campaigns (continuation): each point gets its predecessor's result, in every executor."""
from __future__ import annotations

import io
import math

import pandas as pd
import pytest

from campaign_helpers import CHAIN_FILE, write
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.campaign.spec import load_campaign, plan
from tmpd.sim.errors import InputError

CHAIN = CHAIN_FILE


def _file(tmp_path, scene="", extra=""):
    return write(tmp_path / "ch.toml", CHAIN.format(scene=scene, extra=extra))


def quiet(**kw):
    return {"stream": io.StringIO(), **kw}


def _expected(g, x):
    return g * x * (x + 1) / 2  # g (1 + 2 + ... + x)


@pytest.mark.parametrize("workers", [1, 2])
def test_each_point_gets_its_predecessors_result(tmp_path, workers):
    s = run_campaign(_file(tmp_path), workers=workers, out=tmp_path / "o", **quiet())
    assert s.ok and s.run == 12
    t = pd.read_parquet(s.table)
    assert t.point.tolist() == list(range(12))
    for r in t.itertuples():
        assert r.y == _expected(r.g, r.x) and r.links == r.x


def test_chains_run_on_dask_too(tmp_path):
    pytest.importorskip("distributed")
    s = run_campaign(_file(tmp_path), scheduler="local", workers=2, out=tmp_path / "o", **quiet())
    t = pd.read_parquet(s.table)
    assert s.ok and all(r.y == _expected(r.g, r.x) for r in t.itertuples())


def test_a_failure_stops_its_chain_only(tmp_path):
    s = run_campaign(_file(tmp_path, scene="fail_at = 99"), workers=1, out=tmp_path / "o", **quiet())
    assert s.ok
    # x = 2 fails in every chain (scene key): x = 3, 4 are not run, x = 1 is kept
    s = run_campaign(_file(tmp_path, scene="fail_at = 2"), workers=2, out=tmp_path / "p", **quiet())
    assert (s.run, s.failed) == (12, 9)
    assert sum("not run: the point before it in its chain" in f["error"] for f in s.failures) == 6
    t = pd.read_parquet(s.table)
    assert sorted(t.x.tolist()) == [1, 1, 1]


def test_resume_hands_stored_results_on_and_an_upstream_change_reruns_downstream(tmp_path):
    f = _file(tmp_path)
    out = tmp_path / "o"
    first = run_campaign(f, workers=1, out=out, **quiet())
    again = run_campaign(f, workers=2, out=out, **quiet())
    assert (again.run, again.skipped) == (0, 12)
    pts = plan(load_campaign(f))
    # forget the last two points of the g = 10 chain: only they run, from the stored x = 2 result
    for p in pts:
        if p.labels["g"] == 10 and p.labels["x"] >= 3:
            (out / "points" / f"{p.key}.json").unlink()
    resumed = run_campaign(f, workers=2, out=out, **quiet())
    assert (resumed.run, resumed.skipped) == (2, 10)
    pd.testing.assert_frame_equal(pd.read_parquet(first.table), pd.read_parquet(resumed.table))


def test_keys_follow_the_chain(tmp_path):
    pts = plan(load_campaign(_file(tmp_path)))
    by = {(p.labels["g"], p.labels["x"]): p for p in pts}
    assert by[(1, 1)].after is None and by[(1, 2)].after == by[(1, 1)].key
    assert by[(10, 4)].after == by[(10, 3)].key
    assert all(p.chained and "previous" in p.task_input() for p in pts)


def test_chain_must_name_a_swept_key_of_a_task_that_takes_it(tmp_path):
    with pytest.raises(InputError, match="campaign.chain = 'y'.*valid: a swept key of values \\(g, x\\)"):
        load_campaign(write(tmp_path / "a.toml", CHAIN.format(scene="", extra="").replace('chain = "x"', 'chain = "y"')))
    flaky = """
    [campaign]
    name = "fl"
    task = "flaky"
    modules = ["campaign_helpers"]
    chain = "x"
    [sweep]
    x = [1, 2]
    """
    with pytest.raises(InputError, match="does not take a predecessor's result"):
        load_campaign(write(tmp_path / "b.toml", flaky))


def test_chained_peak_search_follows_the_peak_from_level_to_level(tmp_path):
    """scene_peak in a chain along the level (closed-form configurations: linear, so the peak stays
    put): each level after the first searches locally from the last level's peak, in fewer runs, finds
    the coarse pass's peak within the resolution, and measures the response's exponent in the level
    as 1 (linear)."""
    body = """
    [campaign]
    name = "pk"
    task = "rig.scenes:scene_peak"
    seed = 1
    {chain}
    [scene]
    excitation = "force"
    xtol = 0.005
    [sweep]
    level = [0.05, 0.1, 0.2]
    case = [{{config = "baseline", band = {{mode = 1, margin = 0.02}}}}, {{config = "absorber", band = {{mode = 2, margin = 0.02}}}}]
    """
    chained = run_campaign(write(tmp_path / "c.toml", body.format(chain='chain = "level"')), workers=1,
                           out=tmp_path / "c", **quiet())
    plain = run_campaign(write(tmp_path / "p.toml", body.format(chain="")), workers=1, out=tmp_path / "p", **quiet())
    c, p = pd.read_parquet(chained.table), pd.read_parquet(plain.table)
    assert chained.ok and plain.ok and len(c) == len(p) == 6
    for rc, rp in zip(c.itertuples(), p.itertuples()):
        assert abs(rc.peak_frequency - rp.peak_frequency) <= 2 * max(rc.peak_resolution, rp.peak_resolution)
        assert rc.peak_amplitude == pytest.approx(rp.peak_amplitude, rel=1e-4)
        if rc.level == 0.05:
            assert math.isnan(rc.peak_start) and math.isnan(rc.level_exponent)
        else:
            prev = c[(c.case == rc.case) & (c.level == rc.level / 2)].iloc[0]
            assert rc.peak_start == prev.peak_frequency and rc.peak_runs < rp.peak_runs
            assert rc.level_exponent == pytest.approx(1.0, abs=1e-3)
    assert "level_exponent" not in p.columns


@pytest.mark.parametrize("key,value", [("amp_rtol", 0.9), ("chain_step", 0.0), ("xtol", -1), ("n_coarse", 2)])
def test_peak_search_settings_are_checked_before_anything_runs(tmp_path, key, value):
    body = f"""
    [campaign]
    name = "bad"
    task = "rig.scenes:scene_peak"
    [scene]
    excitation = "force"
    {key} = {value}
    [sweep]
    level = [0.05]
    case = [{{config = "baseline", band = {{mode = 1, margin = 0.02}}}}]
    """
    with pytest.raises(InputError, match=f"point 0 .*{key} = {value}; valid"):
        plan(load_campaign(write(tmp_path / "b.toml", body)))


@pytest.mark.slow  # about 60 s of DEM; the Sec. 4 files no longer sweep in steps (docs/campaigns.md, bench_sweep)
def test_stepped_sweep_starts_each_frequency_from_the_last(tmp_path, monkeypatch):
    """scene_point chained along the frequency (a stepped sine sweep, PD at 0.01 N where the bed cannot
    lift off): the first point starts from the rigid-bed model, each next one from the point before's
    final state moved by that model's change of steady state; every point is steady at its first
    chance and within 1 % of the rigid-bed model (the DEM's low-level limit), its ledger closed."""
    from tmpd.sim.coupled import Excitation, Scene
    from tmpd.sim.parameters import load_inputs

    monkeypatch.setenv("TMPD_CACHE_DIR", str(tmp_path / "cache"))
    body = """
    [campaign]
    name = "sw"
    task = "rig.scenes:scene_point"
    seed = 1
    chain = "frequency"
    [scene]
    excitation = "force"
    config = "pd"
    level = 0.01
    [sweep]
    frequency = [7.0, 7.05]
    """
    s = run_campaign(write(tmp_path / "sw.toml", body), workers=1, out=tmp_path / "o", **quiet())
    t = pd.read_parquet(s.table)
    assert s.ok and len(t) == 2 and t.final_state.notna().all()
    inputs = load_inputs()
    for r in t.itertuples():
        scene = Scene(inputs, "pd", Excitation("force", 0.01, r.frequency))
        model = abs(complex(scene.modal.phi_tip @ scene.rigid_bed_phasor()))
        assert r.steady and r.amplitude == pytest.approx(model, rel=0.01)
        assert r.closure_relative < 5e-3
    assert t.cycles.iloc[1] <= t.cycles.iloc[0]
