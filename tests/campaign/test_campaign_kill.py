"""SIGKILL mid-run, resume: the table is identical to an uninterrupted run; Ctrl-C keeps what finished."""
from __future__ import annotations

import io
import json
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest

from campaign_helpers import PYTHON, sdof_campaign, subprocess_env
from tmpd.rig.campaign.runner import run_campaign

N = 16
SLEEP = 0.5  # s per point: 2 workers -> about 4 s of work in all


def _default_sigint() -> None:
    # the runner as a user starts it from a terminal: SIGINT at its default. A test process started in
    # the background of a non-interactive shell has SIGINT ignored, and an ignored signal is inherited
    # across exec, so the runner would never see the Ctrl-C (seen on a CI run started with `&`)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(f: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([PYTHON, "-m", "tmpd.rig.console", "campaign", str(f), "--workers", "2", "--out", str(out), *extra],
                            env=subprocess_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)


def wait_for_points(out: Path, n: int, proc: subprocess.Popen, timeout: float = 60.0) -> list:
    """Wait until ``n`` manifests are stored; return the runner's descendants then."""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if proc.poll() is not None:
            pytest.fail(f"runner ended early: {proc.communicate()}")
        if len(list((out / "points").glob("*.json"))) >= n:
            try:
                return psutil.Process(proc.pid).children(recursive=True)
            except psutil.NoSuchProcess:
                return []
        time.sleep(0.02)
    pytest.fail("no points stored in time")


def campaign(tmp_path: Path) -> Path:
    return sdof_campaign(tmp_path / "c.toml", name="k", freqs=(5.0, 5.5, 5.9, 6.3, 6.8, 7.5, 8.0, 9.0),
                         sleep_s=SLEEP)


@pytest.mark.slow  # campaigns in subprocesses, killed and resumed, 20-30 s each
def test_sigkill_then_resume_gives_the_uninterrupted_table(tmp_path):
    f = campaign(tmp_path)
    reference = run_campaign(f, workers=2, out=tmp_path / "ref", stream=io.StringIO())
    assert reference.run == N and reference.ok

    out = tmp_path / "out"
    proc = start(f, out)
    workers = wait_for_points(out, 4, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    proc.stdout.close(), proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    assert workers, "the runner had worker processes"
    gone, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive, f"orphaned workers still running: {alive}"
    stored = len(list((out / "points").glob("*.json")))
    assert 4 <= stored < N, stored
    assert not (out / "k.parquet").exists()

    resumed = subprocess.run([PYTHON, "-m", "tmpd.rig.console", "campaign", str(f), "--workers", "2", "--out", str(out), "--json"],
                             env=subprocess_env(), capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout)
    assert summary["skipped"] >= 4 and summary["skipped"] + summary["run"] == N and summary["failed"] == 0
    pd.testing.assert_frame_equal(pd.read_parquet(summary["table"]), pd.read_parquet(reference.table))
    assert Path(summary["csv"]).read_bytes() == Path(reference.csv).read_bytes()


@pytest.mark.slow  # campaigns in subprocesses, killed and resumed, 20-30 s each
def test_ctrl_c_stops_cleanly_and_keeps_finished_points(tmp_path):
    f = campaign(tmp_path)
    out = tmp_path / "out"
    proc = start(f, out)
    workers = wait_for_points(out, 2, proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert err.strip().splitlines()[-1] == "tmpd campaign: interrupted"
    assert "Traceback" not in err
    _, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive
    again = run_campaign(f, workers=2, out=out, stream=io.StringIO())
    assert again.skipped >= 2 and again.skipped + again.run == N and again.ok
