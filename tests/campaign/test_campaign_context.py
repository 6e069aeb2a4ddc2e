"""A task's context (its model: data files, code) enters every point's key but not its seed."""
from campaign_helpers import write

from tmpd.rig.campaign.spec import load_campaign, points
from tmpd.rig.campaign.tasks import register_task

MODEL = {"version": 1}


@register_task("contextual", context=lambda: dict(MODEL))
def contextual(point: dict, seed: int):
    return {"y": point["x"] * MODEL["version"]}


def test_context_changes_keys_not_seeds(tmp_path):
    f = write(tmp_path / "c.toml", """
        [campaign]
        name = "c"
        task = "test_campaign_context:contextual"
        [sweep]
        x = [1.0, 2.0]
    """)
    before = points(load_campaign(f))
    MODEL["version"] = 2
    try:
        after = points(load_campaign(f))
    finally:
        MODEL["version"] = 1
    assert [p.seed for p in before] == [p.seed for p in after]
    assert all(a.key != b.key for a, b in zip(before, after))
    assert points(load_campaign(f))[0].key == before[0].key
