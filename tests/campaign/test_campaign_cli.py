"""``tmpd campaign``: registered in the dispatcher, one-line errors naming the key, JSON summary."""
from __future__ import annotations

import json

import pytest

import tmpd.rig.console as tmpd_cli
from campaign_helpers import sdof_campaign, write
from tmpd.rig.console import main as tmpd_main


@pytest.fixture
def only_campaign(monkeypatch):
    """The real dispatcher, with only this subcommand (others may not exist yet)."""
    monkeypatch.setattr(tmpd_cli, "SUBCOMMANDS", {"campaign": tmpd_cli.SUBCOMMANDS["campaign"]})
    return tmpd_cli.main


def test_registered_in_tmpd():
    assert "campaign" in tmpd_cli.SUBCOMMANDS and tmpd_cli.module("campaign").__name__ == "tmpd.rig.console.campaign"


BAD = {
    "unknown campaign key": ("[campaign]\nname = 'b'\ntask = 'rig.campaign.sdof:sdof_frf'\nsede = 1\n", "campaign.sede: unknown key"),
    "impossible range": ("[campaign]\nname = 'b'\ntask = 'rig.campaign.sdof:sdof_frf'\n[sweep]\n"
                         "frequency_hz = {start = 4.0, stop = 12.0, step = -0.1}\n", "sweep.frequency_hz.step = -0.1"),
    "missing file": ("[campaign]\nname = 'b'\ntask = 'rig.campaign.sdof:sdof_frf'\n[scene]\nmode_file = 'x.csv'\n",
                     "scene.mode_file = 'x.csv': file not found"),
    "task input": ("[campaign]\nname = 'b'\ntask = 'rig.campaign.sdof:sdof_frf'\n[scene]\nmass_kg = 1.0\n"
                   "stiffness_n_per_m = 1.0\ndamping_ratio = 0.1\nforce_n = 0.1\n[sweep]\nfrequency_hz = [1.0]\n"
                   "masss_kg = [2.0]\n", "masss_kg: unknown key; valid:"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_file_prints_one_line_naming_the_key(tmp_path, capsys, only_campaign, name):
    text, expected = BAD[name]
    f = write(tmp_path / "bad.toml", text)
    assert only_campaign(["campaign", str(f), "--out", str(tmp_path / "o")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("tmpd campaign: error: ")
    assert expected in err
    assert not (tmp_path / "o" / "points").exists() or not any((tmp_path / "o" / "points").iterdir())


def test_bad_workers_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        tmpd_main(["campaign", str(tmp_path / "c.toml"), "--workers", "0"])
    assert exc.value.code == 2 and "--workers: '0': valid: an integer >= 1" in capsys.readouterr().err


def test_json_summary(tmp_path, capsys, only_campaign):
    f = sdof_campaign(tmp_path / "c.toml", name="j")
    assert only_campaign(["campaign", str(f), "--workers", "1", "--out", str(tmp_path / "o"), "--json"]) == 0
    out, err = capsys.readouterr()
    s = json.loads(out)
    assert set(s) == {"campaign", "file", "out", "table", "csv", "quick", "executor", "workers", "total", "run",
                      "skipped", "failed", "recomputed", "wall_s", "failures", "code_version", "dry_run",
                      "stale", "environment_fault", "complete"}
    assert (s["campaign"], s["total"], s["run"], s["skipped"], s["failed"]) == ("j", 8, 8, 0, 0)
    assert s["table"].endswith("j.parquet") and "tmpd campaign: [8/8] ok" in err


def test_failures_give_exit_code_1_and_text_summary(tmp_path, capsys):
    f = write(tmp_path / "f.toml", """
        [campaign]
        name = "fl"
        task = "campaign_helpers:flaky"
        [scene]
        fail_at = 2
        [sweep]
        x = [1, 2, 3]
        """)
    assert tmpd_main(["campaign", str(f), "--workers", "1", "--out", str(tmp_path / "o")]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("tmpd campaign: fl: 3 points: run 3, skipped 0, failed 1, wall ")
    assert out[2].startswith("tmpd campaign: failed point 1 ") and "ValueError: x = 2" in out[2]


def test_dry_run_runs_nothing(tmp_path, capsys):
    f = sdof_campaign(tmp_path / "c.toml", name="dr")
    assert tmpd_main(["campaign", str(f), "--out", str(tmp_path / "o"), "--dry-run"]) == 0
    assert "8 points valid; 0 stored, 8 to run" in capsys.readouterr().out
    assert not list((tmp_path / "o" / "points").iterdir())
