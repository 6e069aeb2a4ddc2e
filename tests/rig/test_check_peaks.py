"""tmpd check's coupled resonances (rig.check.check_coupled_peaks): a deliberately shifted model, a
TMPD beam 3 % stiffer in a copied data folder, fails the regression bound against a reference
computed from the stated model, the reference is named stale, and the searched peaks move as the
modal analysis says the structure's frequencies do."""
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


def _tmpd_searches(path: Path) -> Path:
    """data/campaigns/check_peaks.toml with only the TMPD's two peaks at 0.11 N."""
    text = (ROOT / "data" / "campaigns" / "check_peaks.toml").read_text()
    sweep = re.search(r"case = \[\n(.*?)\n\]", text, re.S)
    tmpd = [ln for ln in sweep.group(1).splitlines() if "tmpd" in ln and "0.11" in ln]
    assert len(tmpd) == 2
    path.write_text(text.replace(sweep.group(0), "case = [\n" + "\n".join(tmpd) + "\n]"))
    return path


def _stiffer_tmpd_beam(dest: Path, factor: float) -> Path:
    shutil.copytree(ROOT / "data", dest, ignore=shutil.ignore_patterns("campaigns", "reference", "sensitivity"))
    f = dest / "inputs.toml"
    text = f.read_text()
    head, rest = text.split("[tmpd_beam.youngs_modulus]", 1)
    value = float(re.search(r"value = ([0-9.eE+-]+)", rest).group(1))
    f.write_text(head + "[tmpd_beam.youngs_modulus]" + rest.replace(f"value = {value:g}", f"value = {value * factor:g}", 1))
    return dest


def _modal_shift(data: Path, config: str, particles: str) -> list[float]:
    """The relative change of the first two natural frequencies of ``config`` in the data folder ``data``."""
    from tmpd.analysis.modes_report import compute

    def freqs():
        row = next(r for r in compute(2)["configurations"] if r["config"] == config and r["particles"] == particles)
        return [m["analytic_hz"] for m in row["modes"][:2]]

    before = freqs()
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TMPD_DATA_DIR", str(data))
        after = freqs()
    return [a / b - 1.0 for a, b in zip(after, before)]


@pytest.mark.slow
def test_a_stiffer_tmpd_beam_fails_the_peak_regression(tmp_path, monkeypatch):
    bounds = load_bounds()
    camp = _tmpd_searches(tmp_path / "check_peaks.toml")
    s = run_campaign(camp, workers=2, out=tmp_path / "results" / "check_peaks", stream=io.StringIO())
    assert s.ok
    write_reference(tmp_path / "results", dest=tmp_path / "ref")
    names = ("sec4.tmpd_peak_frequency_mode1", "sec4.tmpd_peak_frequency_mode2")

    # the stated model against its own reference: the searches are the reference's, stored
    rows = check_coupled_peaks(bounds, campaigns=[camp], reference=tmp_path / "ref", out=tmp_path / "results", workers=2)
    for name in names:
        same = next(b for b in rows if b.check == "peak_regression" and b.name == name)
        assert same.passed and same.value == 0.0 and "STALE" not in same.detail

    data = _stiffer_tmpd_beam(tmp_path / "data", 1.03)
    shift = _modal_shift(data, "tmpd", "fixed")
    monkeypatch.setenv("TMPD_DATA_DIR", str(data))
    rows = check_coupled_peaks(bounds, campaigns=[camp], reference=tmp_path / "ref", out=tmp_path / "shifted", workers=2)
    for mode, name in enumerate(names):
        moved = next(b for b in rows if b.check == "peak_regression" and b.name == name)
        assert not moved.passed, moved.detail
        assert "REFERENCE STALE" in moved.detail  # the reference was computed by another model (its data hash)
        f_new, f_ref = map(float, re.findall(r"([0-9.]+) Hz", moved.detail)[:2])
        # the coupled peak moves with the structure's natural frequency (modal analysis: +0.46 % and +1.0 %
        # for a TMPD beam 3 % stiffer, its frequencies sqrt(1.03) - 1 = 1.5 % higher alone)
        assert f_new / f_ref - 1.0 == pytest.approx(shift[mode], abs=0.0025), (name, f_new, f_ref, shift)
