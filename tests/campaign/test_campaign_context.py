"""A task's context (its model: data files, code) enters every point's key but not its seed."""
import shutil
from pathlib import Path

from campaign_helpers import write

from tmpd.rig.campaign.spec import load_campaign, points
from tmpd.rig.campaign.tasks import register_task
from tmpd.sim.provenance import model_digest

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


def test_the_model_digest_holds_what_the_model_reads_not_what_judges_it(tmp_path, monkeypatch):
    data = tmp_path / "data"
    shutil.copytree(Path(__file__).resolve().parents[2] / "data", data)
    monkeypatch.setenv("TMPD_DATA_DIR", str(data))
    d0 = model_digest()
    for judge in ("check_bounds.toml", "paper_results.toml"):  # a bound or the paper's numbers: not the model
        (data / judge).write_text((data / judge).read_text() + "\n# edited\n")
    (data / "deviations.toml").write_text("# an attribution\n")
    assert model_digest() == d0
    (data / "fidelity.toml").write_text((data / "fidelity.toml").read_text() + "\n# edited\n")
    assert model_digest()["data"] != d0["data"] and model_digest()["sim"] == d0["sim"]
