"""Nothing silently wrong: duplicate points refused before anything runs (every executor), sizes checked
before building, environment faults (disk full, permission) as exit 4 with one line, undecodable or
overflowing input as exit 2 naming the file or key, the bed cache checked up front, file modes by
the umask."""
from __future__ import annotations

import errno
import io
import os
import stat
import types

import pytest

import tmpd.rig.console as tmpd_cli
from campaign_helpers import sdof_campaign, write
from tmpd.rig.campaign import store as store_mod
from tmpd.rig.campaign.executor import DaskExecutor, Job, JobQueue, ProcessExecutor, SerialExecutor
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.campaign.spec import MAX_POINTS, expand_range, expand_sweep, load_campaign, plan
from tmpd.rig.campaign.tasks import TaskRef, register_task
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import read_toml


@pytest.fixture
def only_campaign(monkeypatch):
    """The real dispatcher, with only this subcommand."""
    monkeypatch.setattr(tmpd_cli, "SUBCOMMANDS", {"campaign": tmpd_cli.SUBCOMMANDS["campaign"]})
    return tmpd_cli.main


@register_task("raises_oserror")
def raises_oserror(point: dict, seed: int):
    raise OSError(errno.ENOSPC, "No space left on device", "/somewhere/else")


def _no_traceback(err: str) -> None:
    assert "Traceback" not in err and "File \"" not in err


# --------------------------------------------------------------------------- duplicates


DUP = """
    [campaign]
    name = "dup"
    task = "rig.campaign.sdof:sdof_frf"
    [scene]
    mass_kg = 1.0
    stiffness_n_per_m = 1388.3
    force_n = 0.1
    [sweep]
    damping_ratio = [0.01, 0.05]
    frequency_hz = {values}
    """


@pytest.mark.parametrize("values", ["[5.0, 6.0, 5.0]", "[5, 6.0, 5.0]"])
def test_duplicates_refused_by_plan_naming_key_value_positions(tmp_path, values):
    f = write(tmp_path / "d.toml", DUP.format(values=values))
    with pytest.raises(InputError) as exc:
        plan(load_campaign(f))
    msg = str(exc.value)
    assert "\n" not in msg
    assert "sweep.frequency_hz[0] = 5" in msg and "sweep.frequency_hz[2] = 5.0" in msg
    assert "points 0 and 2" in msg and "valid: each value once" in msg


def test_duplicate_files_by_content_are_the_same_point(tmp_path):
    (tmp_path / "a.csv").write_text("1\n")
    (tmp_path / "b.csv").write_text("1\n")
    f = write(tmp_path / "d.toml", """
        [campaign]
        name = "dup"
        task = "campaign_helpers:flaky"
        [scene]
        x = 1
        [sweep]
        rows_file = ["a.csv", "b.csv"]
        """)
    with pytest.raises(InputError, match=r"sweep.rows_file\[0\] = 'a.csv' and sweep.rows_file\[1\] = 'b.csv'"):
        plan(load_campaign(f))


def test_a_chain_may_visit_a_value_twice(tmp_path):
    """Up and down a chain (continuation): the same value twice is two points (predecessors differ)."""
    f = write(tmp_path / "c.toml", """
        [campaign]
        name = "ud"
        task = "campaign_helpers:running_sum"
        chain = "x"
        [scene]
        g = 1.0
        [sweep]
        x = [1.0, 2.0, 1.0]
        """)
    assert len({p.key for p in plan(load_campaign(f))}) == 3


@pytest.mark.parametrize("how", ["in-process", "local processes", "dask local"])
def test_duplicates_refused_before_anything_runs_on_every_executor(tmp_path, how):
    f = write(tmp_path / "d.toml", DUP.format(values="[5.0, 5.0]"))
    kw = {"in-process": {"workers": 1}, "local processes": {"workers": 2},
          "dask local": {"scheduler": "local", "workers": 1}}[how]
    with pytest.raises(InputError, match=r"sweep.frequency_hz\[0\] = 5.0 and sweep.frequency_hz\[1\] = 5.0"):
        run_campaign(f, out=tmp_path / "o", stream=io.StringIO(), **kw)
    assert not (tmp_path / "o").exists()


def test_duplicates_via_the_console_exit_2(tmp_path, capsys, only_campaign):
    f = write(tmp_path / "d.toml", DUP.format(values="[5.0, 5]"))
    assert only_campaign(["campaign", str(f), "--workers", "1", "--out", str(tmp_path / "o")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "are the same input" in err


def _jobs():
    return [Job("k1", {"x": 1}, 1, "x=1"), Job("k2", {"x": 2}, 2, "x=2"), Job("k1", {"x": 1}, 1, "x=1 again")]


def test_job_queue_refuses_a_duplicate_key():
    with pytest.raises(ValueError, match=r"job key 'k1' given twice \(jobs 0 and 2: x=1 again\)"):
        JobQueue(_jobs())


@pytest.mark.parametrize("make", [SerialExecutor, lambda: ProcessExecutor(2),
                                  lambda: DaskExecutor.__new__(DaskExecutor)])  # no cluster needed to refuse
def test_executors_refuse_a_duplicate_key_clearly(make):
    ex = make()
    try:
        with pytest.raises(ValueError, match="given twice"):
            next(iter(ex.run(TaskRef("flaky", ("campaign_helpers",)), _jobs())))
    finally:
        if isinstance(ex, ProcessExecutor):
            ex.close()


# --------------------------------------------------------------------------- sizes


def test_huge_integer_range_refused_before_building():
    with pytest.raises(InputError, match=r"sweep.n: 1000000000001 values; valid: at most 1000000"):
        expand_range("sweep.n", {"start": 0, "stop": 10**12, "step": 1})
    with pytest.raises(InputError, match=r"sweep.n: 10{400}1 values"):
        expand_range("sweep.n", {"start": 0, "stop": 10**401, "step": 1})


def test_list_of_ranges_refused_before_building():
    half = {"start": 0, "stop": MAX_POINTS // 2 + 10, "step": 1}
    with pytest.raises(InputError, match=r"sweep.n: 1000022 values or more"):
        expand_sweep("sweep.n", [half, half])


def test_product_refused_before_the_points(tmp_path):
    f = write(tmp_path / "p.toml", """
        [campaign]
        name = "big"
        task = "campaign_helpers:flaky"
        replicates = 3
        [sweep]
        x = {start = 1, stop = 1000, step = 1}
        y = {start = 1, stop = 1000, step = 1}
        z = {start = 1, stop = 1000000, step = 1}
        """)
    with pytest.raises(InputError, match=r"sweep: 3000000 points up to sweep.y \(1000 x 1000 x 3 replicates\)"):
        load_campaign(f)


# --------------------------------------------------------------------------- undecodable, overflowing


@pytest.mark.parametrize("data", [b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe", "[campaign]\nname = 'caf\u00e9'\n".encode("latin-1")])
def test_binary_or_latin1_campaign_file_exit_2_naming_the_file(tmp_path, capsys, only_campaign, data):
    f = tmp_path / "bin.toml"
    f.write_bytes(data)
    assert only_campaign(["campaign", str(f), "--out", str(tmp_path / "o")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and str(f) in err
    assert err.startswith("tmpd campaign: error: ") and ("not UTF-8" in err or "not valid TOML" in err)


def test_overflowing_number_exit_2_naming_the_key(tmp_path, capsys, only_campaign):
    f = sdof_campaign(tmp_path / "c.toml", name="ov", extra="")
    f.write_text(f.read_text().replace("force_n = 0.1", "force_n = 1e999"))
    assert only_campaign(["campaign", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "scene.force_n = 1e999: overflows a float" in err


def test_huge_integer_in_a_campaign_refused(tmp_path):
    f = write(tmp_path / "c.toml", f"[campaign]\nname = 'h'\ntask = 'campaign_helpers:flaky'\n[scene]\nx = {10**30}\n")
    with pytest.raises(InputError, match=r"scene.x = 10{30}: beyond a 64-bit integer"):
        load_campaign(f)


def test_data_files_binary_and_overflowing_are_input_errors(tmp_path):
    (tmp_path / "b.toml").write_bytes(b"a = 'caf\xe9'\n")
    with pytest.raises(InputError, match=r"b.toml: data file is not UTF-8 text"):
        read_toml(tmp_path / "b.toml")
    (tmp_path / "o.toml").write_text("[x]\nvalue = -1e999\n")
    with pytest.raises(InputError, match=r"o.toml: the number -1e999 overflows a float"):
        read_toml(tmp_path / "o.toml")
    (tmp_path / "i.toml").write_text("a = inf\n")
    assert read_toml(tmp_path / "i.toml") == {"a": float("inf")}  # the literal stays a valid TOML value


def test_overflowing_fidelity_override_is_an_input_error():
    from tmpd.rig.console.common import finite_float, parse_fidelity

    with pytest.raises(InputError, match=r"--fidelity 'dt=1e999': 1e999 overflows a float"):
        parse_fidelity(["dt=1e999"])
    assert parse_fidelity(["dt=1e-3", "n=3", "rule=rms"]) == {"dt": 1e-3, "n": 3, "rule": "rms"}
    import argparse

    with pytest.raises(argparse.ArgumentTypeError, match="valid: a finite number"):
        finite_float("1e999")


def test_overflow_error_in_a_command_is_exit_2(monkeypatch, capsys):
    def run(args):
        raise OverflowError("int too large to convert to float")

    fake = types.SimpleNamespace(add_arguments=lambda p: None, run=run)
    monkeypatch.setattr(tmpd_cli, "module", lambda name: fake)
    assert tmpd_cli.main(["modes"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tmpd modes: error: a value out of range")


# --------------------------------------------------------------------------- environment faults


def _fail_writes(monkeypatch, exc_errno, where=lambda path: True):
    real = store_mod.atomic_write_bytes

    def write_bytes(path, data):
        if where(os.fspath(path)):
            raise OSError(exc_errno, os.strerror(exc_errno), os.fspath(path))
        return real(path, data)

    monkeypatch.setattr(store_mod, "atomic_write_bytes", write_bytes)


def test_disk_full_everywhere_is_exit_4_one_line(tmp_path, capsys, only_campaign, monkeypatch):
    f = sdof_campaign(tmp_path / "c.toml", name="full")
    out = tmp_path / "o"
    _fail_writes(monkeypatch, errno.ENOSPC)
    assert only_campaign(["campaign", str(f), "--workers", "1", "--out", str(out)]) == 4
    stdout, err = capsys.readouterr()
    _no_traceback(err)
    lines = [ln for ln in err.splitlines() if ln.startswith("tmpd campaign: environment fault:")]
    assert lines == [f"tmpd campaign: environment fault: writing the campaign table ({out / 'full.csv'}): "
                     "No space left on device"]
    assert not (out / "full.parquet").exists()


def test_disk_full_storing_points_stops_the_run_exit_4(tmp_path, capsys, only_campaign, monkeypatch):
    f = sdof_campaign(tmp_path / "c.toml", name="pf")
    out = tmp_path / "o"
    _fail_writes(monkeypatch, errno.ENOSPC, lambda p: os.sep + "points" + os.sep in p)
    assert only_campaign(["campaign", str(f), "--workers", "1", "--out", str(out), "--json"]) == 4
    stdout, err = capsys.readouterr()
    _no_traceback(err)
    assert [ln for ln in err.splitlines() if ln.startswith("tmpd campaign: environment fault:")] == [
        f"tmpd campaign: environment fault: storing a point's result ({out / 'points'}"
        + err.split(str(out / "points"), 1)[1].split("\n", 1)[0]]
    import json

    s = json.loads(stdout)
    assert s["failed"] == 8 and s["run"] == 1 and all(x["environment"] for x in s["failures"])
    assert "No space left on device" in s["environment_fault"] and s["complete"] is False
    assert sum(x["error"].startswith("not run: the run stopped") for x in s["failures"]) == 7


def test_permission_denied_storing_points_is_exit_4(tmp_path, capsys, only_campaign, monkeypatch):
    f = sdof_campaign(tmp_path / "c.toml", name="ro")
    out = tmp_path / "o"
    if os.geteuid() == 0:  # root writes anywhere: simulate the refusal
        _fail_writes(monkeypatch, errno.EACCES, lambda p: os.sep + "points" + os.sep in p)
    else:
        (out / "points").mkdir(parents=True)
        (out / "points").chmod(0o555)
    try:
        assert only_campaign(["campaign", str(f), "--workers", "1", "--out", str(out)]) == 4
    finally:
        if (out / "points").exists():
            (out / "points").chmod(0o755)
    err = capsys.readouterr().err
    _no_traceback(err)
    lines = [ln for ln in err.splitlines() if ln.startswith("tmpd campaign: environment fault:")]
    assert len(lines) == 1 and lines[0].endswith("Permission denied")


def test_mixed_failures_exit_1(tmp_path, capsys, only_campaign, monkeypatch):
    """A point that failed by itself, then a full disk: not every failure is the environment's."""
    f = write(tmp_path / "f.toml", """
        [campaign]
        name = "mx"
        task = "campaign_helpers:flaky"
        [scene]
        fail_at = 1
        [sweep]
        x = [1, 2, 3]
        """)
    n = {"writes": 0}

    def where(path):
        n["writes"] += 1
        return n["writes"] > 1 and os.sep + "points" + os.sep in path  # the failed point's manifest is stored

    _fail_writes(monkeypatch, errno.ENOSPC, where)
    assert only_campaign(["campaign", str(f), "--workers", "1", "--out", str(tmp_path / "o")]) == 1
    out, err = capsys.readouterr()
    _no_traceback(err)
    assert "environment fault: storing a point's result" in out


def test_oserror_inside_a_task_is_a_failed_point_exit_1(tmp_path, capsys, only_campaign):
    f = write(tmp_path / "t.toml", """
        [campaign]
        name = "to"
        task = "test_campaign_faults:raises_oserror"
        [sweep]
        x = [1, 2]
        """)
    out = tmp_path / "o"
    assert only_campaign(["campaign", str(f), "--workers", "1", "--out", str(out)]) == 1
    stdout, err = capsys.readouterr()
    _no_traceback(err)
    assert "failed point 0" in stdout and "No space left on device" in stdout
    assert len(list((out / "points").glob("*.json"))) == 2  # stored as failed


def test_any_oserror_reaching_main_is_exit_4_one_line(monkeypatch, capsys):
    def run(args):
        raise PermissionError(errno.EACCES, "Permission denied", "/x/y.parquet")

    fake = types.SimpleNamespace(add_arguments=lambda p: None, run=run)
    monkeypatch.setattr(tmpd_cli, "module", lambda name: fake)
    assert tmpd_cli.main(["modes"]) == 4
    assert capsys.readouterr().err == "tmpd modes: environment fault: file access (/x/y.parquet): Permission denied\n"


def test_unwritable_cache_dir_exit_2_before_any_point(tmp_path, capsys, only_campaign, monkeypatch):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the cache should be")
    monkeypatch.setenv("TMPD_CACHE_DIR", str(blocker))
    f = sdof_campaign(tmp_path / "c.toml", name="cd")
    assert only_campaign(["campaign", str(f), "--workers", "1", "--out", str(tmp_path / "o")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith(f"tmpd campaign: error: TMPD_CACHE_DIR = '{blocker}': not a writable folder (")
    assert err.rstrip().endswith("valid: a folder you can write, or unset it")
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- file modes


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_result_files_follow_the_umask(tmp_path, umask):
    old = os.umask(umask)
    store_mod.file_mode.cache_clear()
    try:
        s = run_campaign(sdof_campaign(tmp_path / "c.toml", name="um", freqs=(5.0,)), workers=1,
                         out=tmp_path / "o", stream=io.StringIO())
    finally:
        os.umask(old)
        store_mod.file_mode.cache_clear()
    files = [s.table, s.csv, *(tmp_path / "o" / "points").iterdir()]
    assert len(files) == 6
    for p in files:
        assert stat.S_IMODE(os.stat(p).st_mode) == 0o666 & ~umask, p
