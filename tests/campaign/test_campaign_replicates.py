"""Replicates over independent packings: a scene campaign with ``replicates = N`` hands each point its
replicate number, and a shared ``bed_seed`` becomes one bed per replicate (replicate 0 keeps it, so one
replicate gives exactly the former inputs); seeds distinct and reproducible."""
from __future__ import annotations

from campaign_helpers import write

from tmpd.rig.campaign.spec import load_campaign, points
from tmpd.rig.scenes import ScenePoint, replicate_bed_seed

SCENE = """
    [campaign]
    name = "rep"
    task = "rig.scenes:scene_point"
    seed = 5
    replicates = {n}
    [scene]
    config = "pd"
    particles = "free"
    excitation = "force"
    level = 0.11
    {bed}
    [sweep]
    frequency = [7.0, 7.15]
"""


def _points(tmp_path, n: int, bed: str = "bed_seed = 1"):
    return points(load_campaign(write(tmp_path / f"rep{n}.toml", SCENE.format(n=n, bed=bed))))


def test_one_replicate_is_handed_no_replicate_and_keeps_its_bed(tmp_path):
    pts = _points(tmp_path, 1)
    assert all("replicate" not in p.task_input() for p in pts)
    assert [ScenePoint.from_dict(p.task_input()).bed_seed_for(p.seed) for p in pts] == [1, 1]


def test_each_replicate_has_its_own_bed_shared_by_its_points(tmp_path):
    pts = _points(tmp_path, 3)
    assert [p.task_input()["replicate"] for p in pts] == [0, 1, 2, 0, 1, 2]  # replicate innermost
    beds = [ScenePoint.from_dict(p.task_input()).bed_seed_for(p.seed) for p in pts]
    assert beds[:3] == beds[3:] and beds[0] == 1 and len(set(beds[:3])) == 3
    assert beds == [ScenePoint.from_dict(p.task_input()).bed_seed_for(p.seed) for p in _points(tmp_path, 3)]
    assert len({p.seed for p in pts}) == len(pts) and len({p.key for p in pts}) == len(pts)
    assert replicate_bed_seed(1, 2) == beds[2] and replicate_bed_seed(2, 1) != replicate_bed_seed(1, 2)
    # replicate 0 is the one-replicate campaign's point: the same key, seed and bed (its stored result holds)
    one = _points(tmp_path, 1)
    assert [(p.key, p.seed) for p in pts if p.replicate == 0] == [(p.key, p.seed) for p in one]


def test_without_a_shared_bed_every_point_draws_its_own_from_its_seed(tmp_path):
    pts = _points(tmp_path, 2, bed="")
    beds = [ScenePoint.from_dict(p.task_input()).bed_seed_for(p.seed) for p in pts]
    assert beds == [p.seed for p in pts] and len(set(beds)) == 4


def test_a_kind_without_replicates_is_not_handed_one(tmp_path):
    f = write(tmp_path / "sdof.toml", """
        [campaign]
        name = "s"
        task = "campaign_helpers:flaky"
        replicates = 2
        [sweep]
        x = [1.0]
    """)
    assert all("replicate" not in p.task_input() for p in points(load_campaign(f)))
