"""README's commands as a newcomer types them: every command and flag it shows exists, and the main
job's campaigns validate (``--dry-run``: every point checked, nothing run).  CI runs the set-up and
test command itself; the main job's full run is the replica (``tmpd replicate --quick``)."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from tmpd.rig.console import SUBCOMMANDS
from tmpd.rig.replicate import REPLICA

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def tmpd(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "tmpd.rig.console", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


def _commands() -> list[str]:
    """Every ``tmpd ...`` command README shows: in code blocks and in backticks."""
    code = re.findall(r"```[a-z]*\n(.*?)```", README, re.S) + re.findall(r"`([^`\n]+)`", README)
    found = [m for c in code for m in re.findall(r"(?:^|[\s/])tmpd ([a-z]+(?: [^&\n]*)?)", c)]
    return [c.strip().replace("\\|", "|") for c in found]


def test_readme_is_short_and_shows_the_two_commands():
    assert len(README.encode()) < 12_000
    block = re.search(r"```bash\n(.*?)```", README, re.S).group(1)
    assert ".venv/bin/tmpd replicate --quick" in block
    ci = (ROOT / ".ci" / "run").read_text()
    test_cmd = next(line for line in block.splitlines() if "pytest" in line)
    assert test_cmd.split("&&")[-1].strip() in ci  # CI runs README's test command


def test_every_command_and_flag_in_readme_exists():
    cmds = _commands()
    assert {c.split()[0] for c in cmds} >= {"replicate", "campaign", "report", "check"}
    helps = {}
    for c in cmds:
        sub = c.split()[0]
        assert sub in SUBCOMMANDS, f"README names `tmpd {c}`; tmpd has no subcommand {sub!r}"
        if sub not in helps:
            p = tmpd(sub, "--help")
            assert p.returncode == 0, p.stderr
            helps[sub] = p.stdout
        for flag in re.findall(r"(?<![\w-])--[a-z][a-z-]*", c):
            assert flag in helps[sub], f"README's `tmpd {c}`: `tmpd {sub} --help` has no {flag}"


@pytest.mark.parametrize("name", REPLICA)
def test_the_main_jobs_campaigns_validate(name, tmp_path):
    p = tmpd("campaign", str(ROOT / "data" / "campaigns" / f"{name}.toml"), "--quick", "--dry-run", "--out",
             str(tmp_path / name))
    assert p.returncode == 0, p.stderr
    assert "points valid" in p.stdout


def test_the_results_table_is_generated_from_the_shipped_reference(tmp_path):
    """README's results block is there exactly when a reference is shipped, and then it is what
    ``tmpd reference`` generates from it (no number typed by hand)."""
    from tmpd.analysis.readme import BEGIN, END, results_block
    from tmpd.analysis.report import build_report
    from tmpd.analysis.results import load_reference_info

    text = (ROOT / "README.md").read_text()
    ref = ROOT / "data" / "reference"
    assert (BEGIN in text) == ref.is_dir(), "README's generated block and data/reference/ go together"
    if ref.is_dir():
        rep = build_report([ref], tmp_path / "r.pdf")
        got = text[text.index(BEGIN):text.index(END) + len(END)]
        want = results_block(rep.comparison, load_reference_info([ref]))
        assert got == want, "README's results table differs from the reference: run tmpd reference"
