"""The point store: atomic files, validity checks, and recomputation of bad results."""
from __future__ import annotations

import io
import json
import shutil

import pandas as pd
import pytest

from campaign_helpers import sdof_campaign
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.campaign.spec import load_campaign, plan
from tmpd.rig.campaign.store import Store, atomic_write_bytes
from tmpd.rig.campaign.tasks import evaluate
from tmpd.sim.errors import InputError


@pytest.fixture
def stored(tmp_path):
    """A store holding two evaluated sdof points."""
    c = load_campaign(sdof_campaign(tmp_path / "c.toml", freqs=(5.0,), dampings=(0.01, 0.05)))
    pts = plan(c)
    store = Store(tmp_path / "out")
    for p in pts:
        store.save(c.name, c.kind.name, p, evaluate(c.task, p.task_input(), p.seed))
    return store, pts


def test_saved_point_reads_back(stored):
    store, pts = stored
    table, reason = store.check(pts[0])
    assert reason == "ok" and table.num_rows == 1
    m = store.manifest(pts[0].key)
    assert m["status"] == "ok" and m["seed"] == pts[0].seed and m["inputs"]["damping_ratio"] == 0.01
    assert m["code_version"]["package"] and m["wall_s"] >= 0 and m["parquet_sha256"]
    assert not list(store.points_dir.glob(".tmp-*"))


def test_truncated_result_is_detected(stored):
    store, pts = stored
    path = store.parquet_path(pts[0].key)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    assert store.check(pts[0]) == (None, "result file checksum differs")


def test_result_of_another_point_is_detected(stored):
    store, pts = stored
    shutil.copy(store.parquet_path(pts[1].key), store.parquet_path(pts[0].key))
    assert store.check(pts[0])[1] == "result file checksum differs"


def test_manifest_from_other_inputs_is_detected(stored):
    store, pts = stored
    a, b = pts
    shutil.copy(store.manifest_path(b.key), store.manifest_path(a.key))  # whole manifest of b
    assert store.check(a) == (None, "manifest of another point")
    m = store.manifest(b.key)  # same key and seed, edited inputs
    m["identity"]["inputs"]["damping_ratio"] = 0.02
    store.manifest_path(b.key).write_text(json.dumps(m))
    assert store.check(b) == (None, "manifest inputs differ")


@pytest.mark.parametrize("text, reason", [
    ("{not json", "manifest unreadable"),
    ('{"format": "other"}', "manifest of unknown format"),
    ("", "manifest unreadable"),
])
def test_unreadable_manifest_is_detected(stored, text, reason):
    store, pts = stored
    store.manifest_path(pts[0].key).write_text(text)
    assert store.check(pts[0]) == (None, reason)


def test_missing_result_and_failed_point_are_not_valid(stored):
    store, pts = stored
    store.parquet_path(pts[0].key).unlink()
    assert store.check(pts[0]) == (None, "result file missing")
    store.save("t", "sdof_frf", pts[1], {"status": "failed", "error": "boom", "traceback": "tb"})
    assert store.check(pts[1]) == (None, "stored as 'failed'")
    assert store.manifest(pts[1].key)["error"] == "boom"


def test_atomic_write_and_stale_temps(tmp_path):
    store = Store(tmp_path / "o")
    atomic_write_bytes(store.points_dir / "a.bin", b"123")
    (store.points_dir / ".tmp-a.bin.xyz").write_bytes(b"half")
    assert (store.points_dir / "a.bin").read_bytes() == b"123"
    assert store.clean_temps() == 1 and sorted(p.name for p in store.points_dir.iterdir()) == ["a.bin"]


def test_out_dir_is_locked_by_a_run(tmp_path):
    a, b = Store(tmp_path / "o"), Store(tmp_path / "o")
    with a.lock():
        with pytest.raises(InputError, match="in use by another tmpd campaign run"):
            with b.lock():
                pass
    with b.lock():
        pass


def test_run_recomputes_only_the_corrupt_points(tmp_path):
    """A truncated result and a manifest from other inputs: both recomputed, table unchanged."""
    f = sdof_campaign(tmp_path / "c.toml", freqs=(5.0, 5.5, 6.0), dampings=(0.01, 0.05))
    out = tmp_path / "out"
    first = run_campaign(f, workers=1, out=out, stream=io.StringIO())
    ref = pd.read_parquet(first.table)
    pts = plan(load_campaign(f))
    store = Store(out)
    victim = store.parquet_path(pts[1].key)
    victim.write_bytes(victim.read_bytes()[:-40])
    m = store.manifest(pts[4].key)
    m["identity"]["inputs"]["force_n"] = 0.2  # a manifest written for other inputs
    store.manifest_path(pts[4].key).write_text(json.dumps(m))
    again = run_campaign(f, workers=1, out=out, stream=io.StringIO())
    assert (again.run, again.skipped, again.failed) == (2, 4, 0)
    assert again.recomputed == {"result file checksum differs": 1, "manifest inputs differ": 1}
    pd.testing.assert_frame_equal(pd.read_parquet(again.table), ref)
    assert all(store.check(p)[1] == "ok" for p in pts)
