"""Chained campaigns (continuation): each point gets its predecessor's result, in every executor."""
from __future__ import annotations

import io

import pandas as pd
import pytest

from campaign_helpers import write
from rig.campaign.runner import run_campaign
from rig.campaign.spec import load_campaign, plan
from sim.errors import InputError

CHAIN = """
[campaign]
name = "ch"
task = "running_sum"
modules = ["campaign_helpers"]
chain = "x"
{extra}

[scene]
{scene}

[sweep]
g = [1, 10, 100]
x = [1, 2, 3, 4]
"""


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
