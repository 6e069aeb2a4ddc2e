"""tmpd check's coupled resonances (rig.check.check_coupled_peaks): a deliberately shifted model, a
TMPD beam 3 % stiffer in a copied data folder, fails the regression bound against a reference
computed from the stated model, and the reference is named stale."""
from __future__ import annotations

import io
import re
import shutil
from pathlib import Path

import pytest

from tmpd.analysis.bounds import load_bounds
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.check import check_coupled_peaks
from tmpd.rig.reference import write_reference

ROOT = Path(__file__).resolve().parents[2]


def _one_search(path: Path) -> Path:
    """data/campaigns/check_peaks.toml with only the TMPD's first peak at 0.11 N."""
    text = (ROOT / "data" / "campaigns" / "check_peaks.toml").read_text()
    sweep = re.search(r"case = \[\n(.*?)\n\]", text, re.S)
    first_tmpd = next(ln for ln in sweep.group(1).splitlines() if "tmpd" in ln and "0.11" in ln and "mode = 1" in ln)
    path.write_text(text.replace(sweep.group(0), "case = [\n" + first_tmpd.rstrip(",") + "\n]"))
    return path


def _stiffer_tmpd_beam(dest: Path, factor: float) -> Path:
    shutil.copytree(ROOT / "data", dest, ignore=shutil.ignore_patterns("campaigns", "reference", "sensitivity"))
    f = dest / "inputs.toml"
    text = f.read_text()
    head, rest = text.split("[tmpd_beam.youngs_modulus]", 1)
    value = float(re.search(r"value = ([0-9.eE+-]+)", rest).group(1))
    f.write_text(head + "[tmpd_beam.youngs_modulus]" + rest.replace(f"value = {value:g}", f"value = {value * factor:g}", 1))
    return dest


@pytest.mark.slow
def test_a_stiffer_tmpd_beam_fails_the_peak_regression(tmp_path, monkeypatch):
    bounds = load_bounds()
    camp = _one_search(tmp_path / "check_peaks.toml")
    s = run_campaign(camp, workers=1, out=tmp_path / "results" / "check_peaks", stream=io.StringIO())
    assert s.ok
    write_reference(tmp_path / "results", dest=tmp_path / "ref")
    name = "sec4.tmpd_peak_frequency_mode1"

    # the stated model against its own reference: the searches are the reference's, stored
    rows = check_coupled_peaks(bounds, campaigns=[camp], reference=tmp_path / "ref", out=tmp_path / "results", workers=1)
    same = next(b for b in rows if b.check == "peak_regression" and b.name == name)
    assert same.passed and "STALE" not in same.detail

    monkeypatch.setenv("TMPD_DATA_DIR", str(_stiffer_tmpd_beam(tmp_path / "data", 1.03)))
    rows = check_coupled_peaks(bounds, campaigns=[camp], reference=tmp_path / "ref", out=tmp_path / "shifted", workers=1)
    moved = next(b for b in rows if b.check == "peak_regression" and b.name == name)
    assert not moved.passed and moved.value > 2 * moved.limit, moved.detail
    assert "REFERENCE STALE" in moved.detail  # the reference was computed by another model (its data hash)
    search = next(b for b in rows if b.check == "coupled_peaks" and b.name == name)
    f_new = float(re.search(r"search ([0-9.]+) Hz", search.detail).group(1))
    f_ref = float(re.search(r"reference ([0-9.]+) Hz", moved.detail).group(1))
    # a beam 3 % stiffer: its frequency sqrt(1.03) = 1.5 % higher; the coupled peak follows most of it
    assert 1.005 < f_new / f_ref < 1.02
