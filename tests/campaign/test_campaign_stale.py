"""No stale table trusted: the assembled table says what plan it holds (Parquet metadata ``tmpd``),
and a table of another plan is moved to ``OUT/stale/`` before a run starts, so a rerun with another
spec that fails part way (an exception, Ctrl-C, SIGKILL) leaves no table that looks current."""
from __future__ import annotations

import hashlib
import io
import json
import signal
import subprocess
import time

import pandas as pd
import pyarrow.parquet as pq
import pytest

from campaign_helpers import PYTHON, sdof_campaign, subprocess_env, write
from tmpd.rig.campaign import store as store_mod
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.campaign.spec import load_campaign, plan
from tmpd.rig.campaign.store import read_table_metadata
from tmpd.rig.campaign.tasks import TaskRef, register_task, resolve

META_KEYS = {"format", "campaign", "table", "quick", "points_total", "points_ok", "complete", "points_sha256",
             "context", "written_utc"}


@register_task("stale_ctx", context=lambda: {"model": "m1"})
def stale_ctx(point: dict, seed: int):
    return {"y": 2.0 * point["x"]}


def _sha(f, quick=False) -> str:
    return hashlib.sha256("\n".join(p.key for p in plan(load_campaign(f, quick=quick))).encode()).hexdigest()


def _stale_files(out):
    return sorted(p.name for p in (out / "stale").iterdir()) if (out / "stale").exists() else []


def test_table_metadata_is_the_contract(tmp_path):
    f = sdof_campaign(tmp_path / "c.toml", name="m")
    s = run_campaign(f, workers=1, out=tmp_path / "o", stream=io.StringIO())
    raw = pq.read_schema(s.table).metadata[b"tmpd"]
    meta = json.loads(raw)
    assert set(meta) == META_KEYS
    assert meta["format"] == "tmpd.campaign.table/1"
    assert (meta["campaign"], meta["table"], meta["quick"]) == ("m", "m", False)
    assert (meta["points_total"], meta["points_ok"], meta["complete"]) == (8, 8, True)
    assert meta["points_sha256"] == _sha(f)
    assert meta["context"] is None  # sdof_frf has no context
    assert meta["written_utc"].endswith("+00:00") and "." not in meta["written_utc"]
    assert read_table_metadata(s.table) == meta and s.complete is True and s.stale is None
    assert pd.read_parquet(s.table).shape[0] == 8  # pandas still reads it (its own metadata kept)


def test_metadata_holds_the_kinds_context_and_quick(tmp_path):
    f = write(tmp_path / "c.toml", """
        [campaign]
        name = "cx"
        task = "test_campaign_stale:stale_ctx"
        [sweep]
        x = [1.0, 2.0, 3.0]
        [quick]
        sweep = {x = [1.0]}
        """)
    s = run_campaign(f, workers=1, quick=True, out=tmp_path / "o", stream=io.StringIO())
    meta = read_table_metadata(s.table)
    assert (meta["table"], meta["quick"], meta["points_total"], meta["context"]) == ("cx-quick", True, 1, {"model": "m1"})
    assert meta["points_sha256"] == _sha(f, quick=True)


def test_failed_rerun_with_another_spec_leaves_no_current_looking_table(tmp_path, monkeypatch):
    out = tmp_path / "o"
    a = sdof_campaign(tmp_path / "a.toml", name="s", freqs=(5.0, 6.0))
    first = run_campaign(a, workers=1, out=out, stream=io.StringIO())
    old = read_table_metadata(first.table)
    b = sdof_campaign(tmp_path / "b.toml", name="s", freqs=(5.0, 6.0, 7.0))  # another plan, same table name

    real = store_mod.Store.save
    calls = {"n": 0}

    def save_then_die(self, *args, **kw):
        calls["n"] += 1
        if calls["n"] > 1:
            raise RuntimeError("simulated crash part way")
        return real(self, *args, **kw)

    monkeypatch.setattr(store_mod.Store, "save", save_then_die)
    with pytest.raises(RuntimeError, match="simulated crash"):
        run_campaign(b, workers=1, out=out, stream=io.StringIO())
    assert not (out / "s.parquet").exists() and not (out / "s.csv").exists()
    stale = _stale_files(out)
    assert len(stale) == 2 and stale[0].endswith(".csv") and stale[1].endswith(".parquet")
    assert read_table_metadata(out / "stale" / stale[1]) == old  # the old table, moved as it was
    assert stale[1].startswith("s.") and ":" not in stale[1]

    monkeypatch.setattr(store_mod.Store, "save", real)
    done = run_campaign(b, workers=1, out=out, stream=io.StringIO())  # resumes; no table to move now
    assert done.stale is None and read_table_metadata(done.table)["points_sha256"] == _sha(b)
    assert done.skipped == 5 and done.complete  # the 4 points both plans share, the one stored before the crash


def test_ctrl_c_in_a_rerun_with_another_spec(tmp_path, monkeypatch):
    out = tmp_path / "o"
    run_campaign(sdof_campaign(tmp_path / "a.toml", name="s", freqs=(5.0,)), workers=1, out=out, stream=io.StringIO())

    def interrupt(self, *args, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(store_mod.Store, "save", interrupt)
    with pytest.raises(KeyboardInterrupt):
        run_campaign(sdof_campaign(tmp_path / "b.toml", name="s", freqs=(6.0,)), workers=1, out=out,
                     stream=io.StringIO())
    assert not (out / "s.parquet").exists() and len(_stale_files(out)) == 2


def test_rerun_of_the_same_spec_with_a_failed_point_writes_complete_false(tmp_path):
    f = write(tmp_path / "f.toml", """
        [campaign]
        name = "ff"
        task = "campaign_helpers:flaky"
        [scene]
        fail_at = 2
        [sweep]
        x = [1, 2, 3]
        """)
    out = tmp_path / "o"
    for attempt in range(2):
        s = run_campaign(f, workers=1, out=out, stream=io.StringIO())
        meta = read_table_metadata(s.table)
        assert (s.failed, s.complete, s.stale) == (1, False, None), attempt  # the same plan: not moved
        assert (meta["points_total"], meta["points_ok"], meta["complete"]) == (3, 2, False)
        assert pd.read_parquet(s.table)["x"].tolist() == [1, 3]
        assert "incomplete: 2 of 3 points" in s.text()
    assert not (out / "stale").exists()


def test_a_table_without_metadata_and_a_lone_csv_are_moved_aside(tmp_path):
    f = sdof_campaign(tmp_path / "c.toml", name="n", freqs=(5.0,))
    out = tmp_path / "o"
    out.mkdir()
    pd.DataFrame({"a": [1]}).to_parquet(out / "n.parquet")  # an old table: no tmpd metadata
    (out / "n.csv").write_text("a\n1\n")
    dry = run_campaign(f, workers=1, out=out, dry_run=True, stream=io.StringIO())
    assert dry.stale is None and (out / "n.parquet").exists()  # a dry run moves nothing
    s = run_campaign(f, workers=1, out=out, stream=io.StringIO())
    assert s.stale["reason"].startswith("no tmpd metadata") and len(s.stale["moved"]) == 2
    assert "moved the previous table aside (no tmpd metadata" in s.text()
    assert read_table_metadata(s.table)["complete"]

    (out / "n.parquet").unlink()  # a .csv without its .parquet goes too
    s = run_campaign(f, workers=1, out=out, stream=io.StringIO())
    assert s.stale["reason"] == "a .csv without its .parquet" and len(s.stale["moved"]) == 1
    assert len(_stale_files(out)) == 3  # names never collide


def test_changed_inputs_move_the_table_even_when_the_rerun_succeeds(tmp_path):
    out = tmp_path / "o"
    run_campaign(sdof_campaign(tmp_path / "a.toml", name="s", freqs=(5.0,)), workers=1, out=out, stream=io.StringIO())
    s = run_campaign(sdof_campaign(tmp_path / "a.toml", name="s", freqs=(5.5,)), workers=1, out=out,
                     stream=io.StringIO())
    assert s.stale["reason"].startswith("a table of another plan") and s.complete


def test_sec3_task_has_a_context_with_the_rig_modules():
    kind = resolve(TaskRef("sec3_sine", ("tmpd.rig.sec3",)))
    ctx = kind.context()
    assert {"data", "sim", "rig"} <= set(ctx) and len(ctx["rig"]) == 16


@pytest.mark.slow  # a campaign in a subprocess, killed
def test_sigkill_in_a_rerun_with_another_spec(tmp_path):
    out = tmp_path / "o"
    run_campaign(sdof_campaign(tmp_path / "a.toml", name="s", freqs=(5.0,)), workers=1, out=out, stream=io.StringIO())
    b = sdof_campaign(tmp_path / "b.toml", name="s", freqs=(6.0, 6.5, 7.0, 7.5), sleep_s=0.5)
    proc = subprocess.Popen([PYTHON, "-m", "tmpd.rig.console", "campaign", str(b), "--workers", "1", "--out", str(out)],
                            env=subprocess_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    before = len(list((out / "points").glob("*.json")))
    t_end = time.monotonic() + 60
    while len(list((out / "points").glob("*.json"))) <= before and time.monotonic() < t_end:  # one new point
        assert proc.poll() is None
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert not (out / "s.parquet").exists() and len(_stale_files(out)) == 2
