"""Dask distributed on loopback (2 worker processes) gives the serial table."""
from __future__ import annotations

import io
import logging
from pathlib import Path

import pandas as pd
import psutil
import pytest

from campaign_helpers import sdof_campaign
from tmpd.rig.campaign.runner import run_campaign
from tmpd.sim.errors import InputError

pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("dask")
    f = sdof_campaign(d / "c.toml", name="d", freqs=(5.0, 5.5, 5.9, 6.3, 7.0), replicates=2)
    serial = run_campaign(f, workers=1, out=d / "serial", stream=io.StringIO())
    return d, f, serial


def test_existing_scheduler_on_loopback(files):
    from distributed import LocalCluster

    d, f, serial = files
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tcp://127.0.0.1:")
        s = run_campaign(f, scheduler=addr, out=d / "tcp", stream=io.StringIO())
    assert (s.executor, s.workers, s.run, s.failed) == ("dask", 2, 20, 0)
    pd.testing.assert_frame_equal(pd.read_parquet(s.table), pd.read_parquet(serial.table))
    assert Path(s.csv).read_bytes() == Path(serial.csv).read_bytes()


def test_local_cluster_and_clean_shutdown(files):
    d, f, serial = files
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    s = run_campaign(f, scheduler="local", workers=2, out=d / "local", stream=io.StringIO())
    assert (s.executor, s.workers, s.run, s.failed) == ("dask", 2, 20, 0)
    pd.testing.assert_frame_equal(pd.read_parquet(s.table), pd.read_parquet(serial.table))
    new = [p for p in psutil.Process().children(recursive=True) if p.pid not in before]
    _, alive = psutil.wait_procs(new, timeout=10)
    assert not alive, f"Dask processes left running: {alive}"


def test_bad_scheduler_address_is_one_line_input_error(files):
    d, f, _ = files
    with pytest.raises(InputError, match=r"--scheduler 'localhost:8786': valid: 'local' or an address like tcp://"):
        run_campaign(f, scheduler="localhost:8786", out=d / "bad", stream=io.StringIO())


@pytest.mark.slow
def test_lost_worker_is_rescheduled_then_recorded(tmp_path):
    """A point that kills its Dask worker: retried by the scheduler, then failed with KilledWorker; others ok."""
    from campaign_helpers import write

    f = write(tmp_path / "f.toml", """
        [campaign]
        name = "lw"
        task = "campaign_helpers:flaky"
        [scene]
        crash_at = 3
        [sweep]
        x = [1, 2, 3, 4]
        """)
    s = run_campaign(f, scheduler="local", workers=2, out=tmp_path / "o", stream=io.StringIO())
    assert (s.run, s.failed) == (4, 1)
    assert s.failures[0]["index"] == 2 and "KilledWorker" in s.failures[0]["error"]
    assert pd.read_parquet(s.table)["x"].tolist() == [1, 2, 4]
