"""Several campaigns on one executor (``run_campaigns``, as ``tmpd replicate`` runs them): the same
tables as each run alone, every campaign resumable on its own, and a worker that one campaign leaves
idle taking another's points."""
from __future__ import annotations

import heapq
import io

import pandas as pd
import pytest

from campaign_helpers import CHAIN_FILE, FLAKY_FILE, write
from tmpd.rig.campaign.executor import Job, JobQueue
from tmpd.rig.campaign.runner import CampaignRun, run_campaign, run_campaigns

CHAIN = CHAIN_FILE.format(scene="", extra="")  # 3 chains of 4 points
FLAKY = FLAKY_FILE.format(scene="")  # 6 points


def _files(tmp_path):
    return write(tmp_path / "ch.toml", CHAIN), write(tmp_path / "fl.toml", FLAKY)


@pytest.mark.parametrize("workers", [1, 2])
def test_shared_run_gives_each_campaigns_own_table(tmp_path, workers):
    ch, fl = _files(tmp_path)
    alone = [run_campaign(f, workers=1, out=tmp_path / "alone" / f.stem, stream=io.StringIO()) for f in (ch, fl)]
    log = io.StringIO()
    shared = run_campaigns([CampaignRun(f, out=tmp_path / "shared" / f.stem) for f in (ch, fl)],
                           workers=workers, stream=log)
    assert [s.campaign for s in shared] == ["ch", "fl"]
    for a, s in zip(alone, shared):
        assert s.ok and s.run == a.run and s.executor == ("serial" if workers == 1 else "processes")
        pd.testing.assert_frame_equal(pd.read_parquet(a.table), pd.read_parquet(s.table))
    # each line names its campaign, as two campaigns share the stream
    lines = [ln for ln in log.getvalue().splitlines() if "] ok" in ln]
    assert len(lines) == 18 and all(ln.startswith(("tmpd campaign: ch [", "tmpd campaign: fl [")) for ln in lines)


def test_each_campaign_of_a_shared_run_resumes_on_its_own(tmp_path):
    ch, fl = _files(tmp_path)
    out = tmp_path / "o"
    run_campaigns([CampaignRun(ch, out=out / "ch"), CampaignRun(fl, out=out / "fl")], workers=2, stream=io.StringIO())
    again = run_campaign(fl, workers=1, out=out / "fl", stream=io.StringIO())
    assert (again.run, again.skipped) == (0, 6)
    for p in (out / "ch" / "points").glob("*.json"):
        p.unlink()
        break
    resumed = run_campaigns([CampaignRun(ch, out=out / "ch"), CampaignRun(fl, out=out / "fl")], workers=2,
                            stream=io.StringIO())
    assert [(s.run, s.skipped) for s in resumed] == [(1, 11), (0, 6)]


def test_a_failure_stays_in_its_campaign(tmp_path):
    ch = write(tmp_path / "ch.toml", CHAIN_FILE.format(scene="fail_at = 3", extra=""))
    fl = write(tmp_path / "fl.toml", FLAKY)
    s_ch, s_fl = run_campaigns([CampaignRun(ch, out=tmp_path / "ch"), CampaignRun(fl, out=tmp_path / "fl")],
                               workers=2, stream=io.StringIO())
    assert (s_ch.failed, s_fl.failed) == (6, 0) and s_fl.ok and not s_ch.ok  # x = 3, 4 of the three chains


def makespan(groups: list[list[Job]], cost: float, workers: int) -> float:
    """Wall time of the job groups on ``workers`` workers, every job taking ``cost`` s: one queue of
    them all (a single group) or the groups one after another (several)."""
    t_end = 0.0
    for jobs in groups:
        q = JobQueue(jobs)
        t, running, free = t_end, [], workers
        while q or running:
            while q and free:
                job = q.popleft()
                heapq.heappush(running, (t + cost, job.key))
                free -= 1
            t, key = heapq.heappop(running)
            free += 1
            q.release(key, [], cost)
        t_end = t
    return t_end


def test_sharing_the_workers_beats_campaigns_one_after_another():
    # a chained campaign of one 10-job chain (one core busy) and an unchained one of 10 jobs, 2 workers
    chain = [Job(f"a{k}", {}, 0, "", f"a{k - 1}" if k else None, group="a") for k in range(10)]
    flat = [Job(f"b{k}", {}, 0, "", group="b") for k in range(10)]
    one_after_another = makespan([chain, flat], 1.0, 2)
    shared = makespan([chain + flat], 1.0, 2)
    assert one_after_another == 15.0 and shared == 10.0  # the chain's own length: the lower bound


def test_a_chain_not_started_is_estimated_from_its_own_campaign():
    jobs = [Job("a0", {}, 0, "", group="a"), Job("a1", {}, 0, "", "a0", group="a"),
            Job("b0", {}, 0, "", group="b"), Job("b1", {}, 0, "", group="b"),
            Job("c0", {}, 0, "", group="b"), Job("c1", {}, 0, "", "c0", group="b")]
    q = JobQueue(jobs)
    assert [q.popleft().key for _ in range(2)] == ["a0", "b0"]  # nothing known: the order given
    q.release("a0", [], 100.0)
    q.release("b0", [], 1.0)
    # c0 (2 jobs left) at b's mean (1 s) = 2 s; b1 alone at 1 s; a1: 1 job at a's 100 s
    assert [q.popleft().key for _ in range(3)] == ["a1", "c0", "b1"]


def test_workers_read_the_data_folder_of_the_run_not_of_the_first_pool(tmp_path, monkeypatch):
    """A forkserver worker inherits the fork server's environment; the pool hands each worker the
    parent's TMPD_DATA_DIR, so a second run in the same process after changing it computes with it."""
    f = write(tmp_path / "probe.toml", """
    [campaign]
    name = "probe"
    task = "env_probe"
    modules = ["campaign_helpers"]

    [sweep]
    x = [1, 2, 3]
    """)
    first = run_campaign(f, workers=2, out=tmp_path / "a", stream=io.StringIO())
    assert set(pd.read_parquet(first.table)["data_dir"]) != {str(tmp_path / "data")}
    (tmp_path / "data").mkdir()
    monkeypatch.setenv("TMPD_DATA_DIR", str(tmp_path / "data"))
    second = run_campaign(f, workers=2, out=tmp_path / "b", stream=io.StringIO())
    assert set(pd.read_parquet(second.table)["data_dir"]) == {str(tmp_path / "data")}
