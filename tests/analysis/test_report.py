"""The PDF report (analysis.report) built from a small stored result set.

The result set is made here, cheaply, through the real campaign runner and the real scene
tasks: every campaign of the replica with the particles glued to the floor (closed-form
steady states and short modal marches, no DEM), on tiny grids, so the tables have the real
column names and layout (bands as dicts, peak-search columns, per-cycle history rows).  The
Sec. 3 rig table does not exist yet in the project; a small synthetic one with the columns
issue 6 documents stands in for it in one test.
"""
from __future__ import annotations

import io
import json
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tmpd.analysis.derived import critical_fill, crossings
from tmpd.analysis.report import CAMPAIGNS, build_report
from tmpd.analysis.results import load_results_dirs, mode_column

#: the module replicates small campaigns and builds reports (about 2 min): the slow tier
pytestmark = pytest.mark.slow

GLUED = 'particles = "glued"\nexcitation = "force"\n'

CAMPAIGN_FILES = {
    "fig10": f"""
[campaign]
name = "fig10"
task = "rig.scenes:scene_point"
seed = 10
[scene]
{GLUED}level = 0.11
[sweep]
config = ["baseline", "pd", "absorber", "tmpd"]
frequency = [5.0, 5.7, 7.0, 7.15, 7.4, 10.0]
""",
    "fig11": f"""
[campaign]
name = "fig11"
task = "rig.scenes:scene_peak"
seed = 11
[scene]
{GLUED}xtol = 0.3
n_coarse = 3
[sweep]
level = [0.05, 0.11, 0.24]
case = [
    {{config = "baseline", band = {{mode = 1, margin = 0.02}}}},
    {{config = "pd", band = {{mode = 1, margin = 0.02}}}},
    {{config = "absorber", band = {{mode = 1, margin = 0.02}}}},
    {{config = "absorber", band = {{mode = 2, margin = 0.02}}}},
    {{config = "tmpd", band = {{mode = 1, margin = 0.02}}}},
    {{config = "tmpd", band = {{mode = 2, margin = 0.02}}}},
]
""",
    "table3": f"""
[campaign]
name = "table3"
task = "rig.scenes:scene_peak"
seed = 3
[scene]
{GLUED}duration = 0.6
steady_stop = false
history = true
xtol = 0.3
n_coarse = 3
warm_start = false
[sweep]
level = [0.11]
case = [
    {{config = "pd", band = {{mode = 1, margin = 0.02}}}},
    {{config = "tmpd", band = {{mode = 1, margin = 0.02}}}},
    {{config = "tmpd", band = {{mode = 2, margin = 0.02}}}},
]
[fidelity]
steps_per_cycle = 40
""",
    "fig14": f"""
[campaign]
name = "fig14"
task = "rig.scenes:scene_peak"
seed = 14
[scene]
{GLUED}config = "tmpd"
xtol = 0.3
n_coarse = 3
duration = 0.5
[sweep]
level = [0.24]
gamma = [1.0, 2.0]
case = [{{band = {{mode = 1, margin = 0.02}}}}, {{band = {{mode = 2, margin = 0.02}}}}]
[fidelity]
steps_per_cycle = 40
""",
    "table4": f"""
[campaign]
name = "table4"
task = "rig.scenes:scene_peak"
seed = 4
[scene]
{GLUED}config = "tmpd"
level = 0.24
duration = 0.5
steady_stop = false
xtol = 0.3
n_coarse = 3
warm_start = false
[sweep]
case = [{{gamma = 1.0, band = {{mode = 1, margin = 0.02}}}}, {{gamma = 2.0, band = {{mode = 2, margin = 0.02}}}}]
[fidelity]
steps_per_cycle = 40
""",
    "fig15": f"""
[campaign]
name = "fig15"
task = "rig.scenes:scene_peak"
seed = 15
[scene]
{GLUED}config = "tmpd"
xtol = 0.3
n_coarse = 3
[sweep]
level = [0.24]
fill_ratio = [0.3, 0.5, 0.8]
case = [{{band = {{mode = 1, margin = 0.02}}}}, {{band = {{mode = 2, margin = 0.02}}}}]
""",
}


def write_sec3(results: Path) -> None:
    """A tiny stand-in for the Sec. 3 rig table (the columns of rig/sec3.py, which is not committed yet)."""
    rows = []
    for cfg in ("baseline", "pd", "absorber", "tmpd"):
        for lv in (0.15, 0.25, 0.30):
            for base in ("rig", "ideal"):
                key = f"k{cfg}{lv}{base}"
                for f in np.linspace(4, 12, 9):
                    rows.append({"point": len(rows), "replicate": 0, "key": key, "config": cfg,
                                 "level": lv, "base": base, "frequency": f, "measured": True,
                                 "rms_accel_abs": lv * (1 + 5 / (1 + (f - 6.5) ** 2)),
                                 "control_error": 0.004 * math.sin(f) if base == "rig" else 0.0,
                                 "run_wall_s": 2.0})
    d = results / "sec3"
    d.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_parquet(d / "sec3-quick.parquet")


#: page titles every report holds, whatever is stored
ALWAYS = [
    "Replica of the TMPD paper: comparison report",
    "Inputs: stated, assumed and calibrated",
    "Modal results vs the paper (Sec. 2.1, Fig. 2, Sec. 4.1)",
    "Calibration readings and residuals",
    "Speed vs error: fidelity settings against the full-fidelity reference",
    "CI bounds (tmpd check)",
]
#: page titles of the Sec. 4 campaigns when stored
SEC4 = [
    "Fig. 10: frequency responses of the four configurations, A = 0.11 N",
    "Fig. 11: suppression ratio sigma_r0/sigma_r per force level",
    "Figs. 12-13: cumulative energies at A = 0.11 N (PD; TMPD modes 1 and 2)",
    "Table 3: work of the force (WE) and remaining energy (RE) at the peaks",
    "Table 3: work of the force (WE) and remaining energy (RE) at the peaks (table)",
    "Fig. 14 and Table 4: enclosure aspect ratio gamma = height / length",
    "Fig. 15: peak response vs volumetric filling ratio v_g / v_gmax",
    "Energy-ledger closure of every time-marched run",
]
#: axes titles the Sec. 4 figures must carry
FIGURES = [
    "Fig. 2 equivalent: first two mode shapes of the absorber (analytic)",
    "Fig. 10: tip amplitude vs frequency, A = 0.11 N",
    "(a) mode 1", "(b) mode 2", "(c) peak-frequency shift with level",
    "Fig. 12: PD at 0.11 N", "Fig. 13(a): TMPD, mode 1 at 0.11 N", "Fig. 13(b): TMPD, mode 2 at 0.11 N",
    "Table 3 RE/WE: replica vs paper",
    "(a) Fig. 14, mode 1", "(b) Fig. 14, mode 2", "(c) mode-1 peak frequency",
    "(a) Fig. 15, mode 1", "(b) Fig. 15, mode 2",
    "Distribution of the relative closure residual",
    "Pareto: CPU time vs worst error",
]


def _pdf_pages(path: Path) -> int:
    """Page count from the PDF's own page objects (no PDF library needed)."""
    return len(re.findall(rb"/Type\s*/Page[^s]", path.read_bytes()))


@pytest.fixture(scope="module", autouse=True)
def modal_once():
    """The modal analysis (analysis.modes_report.compute, tested elsewhere) once for the module:
    every report here asks for the same frequencies, twice per report (its page and tmpd check)."""
    import tmpd.analysis.modes_report as mr

    real, memo = mr.compute, {}

    def compute(n_modes=4, elements_per_segment=40, inputs=None):
        if inputs is not None:
            return real(n_modes, elements_per_segment, inputs)
        key = (n_modes, elements_per_segment)
        if key not in memo:
            memo[key] = real(n_modes, elements_per_segment)
        return memo[key]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(mr, "compute", compute)
        yield


@pytest.fixture(scope="module")
def replicated(tmp_path_factory):
    """``tmpd replicate`` on the small campaigns (their files stand in for data/campaigns/)."""
    from tmpd.rig.replicate import replicate

    root = tmp_path_factory.mktemp("report")
    files = root / "campaigns"
    files.mkdir()
    for name, text in CAMPAIGN_FILES.items():
        (files / f"{name}.toml").write_text(text)
    results = root / "results"
    write_sec3(results)  # the Sec. 3 table is stored; its campaign file does not exist
    from tmpd.analysis.accuracy import compare

    bench = results / "bench_accuracy"
    bench.mkdir(parents=True)
    per, summ = compare(pd.DataFrame([
        {"setting": s, "settings": i, "point_name": p, "config": "tmpd", "level": 0.11, "frequency": 5.7,
         "method": "coupled_dem", "amplitude": a * (1 + e), "dissipation_structural": a, "dissipation_particles": 0.0,
         "work_external": a, "cpu_time": t, "wall_time": t}
        for i, (s, e, t) in enumerate([("reference", 0.0, 100.0), ("soft", 0.004, 10.0), ("coarse", 0.03, 3.0)])
        for p, a in (("p1", 1.0), ("p2", 2.0))]))
    per.to_csv(bench / "accuracy.csv", index=False)
    summ.to_csv(bench / "accuracy_summary.csv", index=False)
    import tmpd.rig.check

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("tmpd.analysis.report.campaign_file", lambda name: files / f"{name}.toml")
        mp.setattr("tmpd.rig.replicate.campaign_file", lambda name: files / f"{name}.toml")
        mp.setattr(tmpd.rig.check, "CHECKS", (tmpd.rig.check.check_modal,))  # the modal bounds only: seconds
        summary, rep = replicate(out=results, workers=1, report=root / "reports" / "r.pdf", stream=io.StringIO())
    return root, results, summary, rep


@pytest.fixture(scope="module")
def stored(replicated):
    return replicated[0], replicated[1]


@pytest.fixture(scope="module")
def report(replicated):
    return replicated[3]


def test_replicate_runs_every_campaign_then_the_report(replicated):
    root, results, summary, rep = replicated
    assert summary["ok"]
    assert [c["campaign"] for c in summary["campaigns"]] == ["fig10", "fig11", "table3", "fig14", "table4", "fig15"]
    assert summary["absent"] == {name: f"data/campaigns/{name}.toml does not exist yet"
                                 for name in ("sec3", "sec3_sweep", "check_peaks", "check_peaks_fig14")}
    assert all(c["failed"] == 0 and c["run"] == c["total"] for c in summary["campaigns"])
    assert summary["report"]["page_count"] == len(rep.pages) and rep.pdf == root / "reports" / "r.pdf"
    assert set(summary["report"]["missing"]) == {"sec3_sweep"}  # sec3 is stored although its file is absent
    assert (results / "fig11" / "fig11.parquet").is_file()
    # the CI bounds were stored beside the results, and the report says so
    stored = json.loads((results / "check.json").read_text())
    assert summary["checks"]["bounds"] == len(stored["bounds"]) == len(rep.bounds) > 0
    # the Sec. 3 compute time comes from run_wall_s, once per run: 4 configs x 3 levels x 2 bases x 2 s
    assert rep.campaigns["sec3"]["compute_s"] == pytest.approx(48.0)
    assert rep.campaigns["fig10"]["seed"] == 10 and rep.campaigns["fig10"]["points"] == 24
    # the span, from the point manifests: one worker ran the points one after another, so it covers
    # their summed wall time (the manifests' finish times are whole seconds)
    f10 = rep.campaigns["fig10"]
    assert f10["compute_s"] - 1.0 <= f10["span_s"] <= f10["compute_s"] + 30.0


def test_every_page_and_figure_title_present(report):
    assert [p.title for p in report.pages if p.kind == "error"] == []  # no page failed to draw
    titles = report.titles
    for t in ALWAYS + SEC4 + ["Sec. 3 frequency responses (Figs. 7-9)", "Sec. 3 control-loop performance"]:
        assert t in titles, t
    assert any(t.startswith("Every reported number vs the replica") for t in titles)
    figs = report.figure_titles
    for f in FIGURES:
        assert f in figs, f
    assert "Sec. 3 frequency responses (Figs. 7-9)" in titles
    assert any(f.startswith("(a) PD, G = 0.15") for f in figs)
    # the page order follows the paper: modal, Sec. 3, Fig. 10 ... comparison last
    order = [titles.index(t) for t in (ALWAYS[2], "Sec. 3 frequency responses (Figs. 7-9)", SEC4[0], SEC4[1],
                                       SEC4[2], SEC4[3], SEC4[5], SEC4[6], ALWAYS[5])]
    assert order == sorted(order)
    assert titles[-1].startswith("Every reported number vs the replica")


def test_pdf_holds_the_pages(report):
    assert report.pdf.is_file()
    assert _pdf_pages(report.pdf) == len(report.pages) >= 20
    if shutil.which("pdftotext"):
        text = subprocess.run(["pdftotext", str(report.pdf), "-"], capture_output=True, text=True).stdout
        for t in ("Fig. 10: frequency responses of the four configurations", "CI bounds (tmpd check)",
                  "Every reported number vs the replica"):
            assert t in text, t


def test_missing_campaigns_name_the_command(stored, tmp_path):
    _, results = stored
    only = tmp_path / "results"
    shutil.copytree(results / "fig10", only / "fig10")
    rep = build_report([only], tmp_path / "r.pdf")
    assert set(rep.missing) == set(CAMPAIGNS) - {"fig10"}
    assert rep.missing["fig11"]["command"] == "tmpd campaign data/campaigns/fig11.toml --quick"
    missing = [p for p in rep.pages if p.kind == "missing"]
    assert {p.title for p in missing} >= {"Sec. 3 frequency responses (Figs. 7-9) and the control loop",
                                          SEC4[1], SEC4[2], SEC4[3], SEC4[5], SEC4[6],
                                          "Speed vs error: fidelity settings against the full-fidelity reference"}
    assert all(p.figures == [] for p in missing)  # a missing page draws no figure
    assert any("bench_accuracy" in n for p in missing for n in p.notes)
    fig10 = next(p for p in rep.pages if p.title == SEC4[0])
    assert fig10.kind == "figure" and fig10.figures
    # numbers the missing campaigns would give are 'not computed', naming the campaign
    row = next(r for r in rep.comparison if r["key"] == "sec4.pd_optimum_force")
    assert row["status"] == "not computed" and "fig11" in row["note"]


def test_replica_values_against_the_stored_tables(report, stored):
    _, results = stored
    rows = {r["label"]: r for r in report.comparison}
    # the baseline is closed form: its refined Fig. 10 peak is the calibrated 11.25 mm, within the
    # sub-grid fit's error on this 9-point grid
    b = rows["sec4.fig10_baseline_peak"]
    assert b["status"] == "computed" and b["unit"] == "mm"
    assert abs(b["rel_diff"]) < 0.01
    # the peak table agrees with the stored rows it came from
    t11 = pd.read_parquet(results / "fig11" / "fig11.parquet")
    pdf = t11[(t11["config"] == "pd") & np.isclose(t11["level"], 0.11)]
    assert rows["sec4.pd_peak_frequency"]["replica"] == pytest.approx(float(pdf["peak_frequency"].iloc[0]))
    # Table 4 comes from the table4 campaign (runs from rest over a fixed window), not from Fig. 14
    t4 = pd.read_parquet(results / "table4" / "table4.parquet")
    r4 = t4[(t4["gamma"] == 1.0) & (t4["band"].astype(str).str.contains("'mode': 1"))].iloc[0]
    row = rows["table4.re_we_mode1[gamma=1]"]
    assert row["status"] == "computed" and "table4 runs" in row["note"]
    assert row["replica"] == pytest.approx(r4["energy_primary"] / r4["work_external"])
    assert rows["table4.re_we_mode1[gamma=2]"]["status"] == "not computed"  # mode 1 ran at gamma = 1 only
    # every paper key appears, once per element
    from tmpd.sim.parameters import load_results

    n = sum(len(e.value) if isinstance(e.value, tuple) else 1 for e in load_results().values())
    assert len(report.comparison) == n
    # modal keys: the calibrated model, within the CI bound
    for k in ("modal.tmpd_free_f1", "modal.tmpd_fixed_f2"):
        assert abs(rows[k]["rel_diff"]) < 0.01
    assert all(b["passed"] in (True, False) for b in report.bounds) and report.bounds


def test_peak_campaign_modes_from_bands(stored):
    _, results = stored
    rs = load_results_dirs([results])
    t = rs.get("fig14")
    assert sorted(t.frame["mode"].unique()) == [1, 2]
    df = pd.DataFrame({"band": ["{'mode': 2, 'margin': 0.02}", None], "band_low": [9.7, 5.5], "band_high": [10.5, 6.0]})
    assert mode_column(df) == [2, 1]


def test_derivation_helpers():
    assert critical_fill([0.2, 0.3, 0.5, 0.8], [1.0, 0.98, 1.05, 1.5]) == 0.5
    assert critical_fill([0.2, 0.5], [1.0, 0.9]) is None
    cr = crossings(np.array([0.05, 0.1, 0.2]), np.array([1.0, -1.0, 1.0]))
    assert [s for _, s in cr] == [-1, 1] and cr[0][0] == pytest.approx(0.075)


def test_bench_page_reads_the_adaptive_step_benchmark(stored, tmp_path):
    """The bench page also reads bench_adaptive (the benchmark data/fidelity.toml's DEM step was chosen by)."""
    _, results = stored
    only = tmp_path / "results"
    shutil.copytree(results / "bench_accuracy", only / "bench_adaptive")
    rep = build_report([only], tmp_path / "r.pdf")
    page = next(p for p in rep.pages if p.title.startswith("Speed vs error"))
    assert page.kind == "figure" and page.figures
    empty = tmp_path / "empty"
    empty.mkdir()
    rep = build_report([empty], tmp_path / "e.pdf")
    page = next(p for p in rep.pages if p.title.startswith("Speed vs error"))
    assert page.kind == "missing"


def test_the_reference_holds_the_replica_and_the_report_builds_from_it(stored, tmp_path):
    """tmpd reference: the replica's tables (provenance kept), compact manifests and the benchmark; the
    report from the reference gives the same numbers, commits and compute times as from the results."""
    from tmpd.rig.reference import write_reference

    _, stored_results = stored
    results = tmp_path / "results"  # the stored Sec. 3 table is a quick one, which a reference refuses
    shutil.copytree(stored_results, results, ignore=lambda d, names: ["sec3"] if "sec3" in names else [])
    ref = tmp_path / "reference"
    doc = write_reference(results, dest=ref, bench=[results / "bench_accuracy"], command="tmpd reference")
    assert set(doc["campaigns"]) == {"fig10", "fig11", "table3", "fig14", "table4", "fig15"}
    assert (ref / "reference.json").is_file() and (ref / "check.json").is_file()
    assert not list(ref.rglob("points"))  # no per-point files: manifests.json per campaign
    assert doc["machine"]["cores"] and doc["replicate"]["campaigns"]  # the replicate's own summary
    a = build_report([results], tmp_path / "a.pdf")
    b = build_report([ref], tmp_path / "b.pdf")
    val = {r["key"]: r["replica"] for r in a.comparison}
    assert {r["key"]: r["replica"] for r in b.comparison} == val
    for name in doc["campaigns"]:
        assert b.campaigns[name]["compute_s"] == pytest.approx(a.campaigns[name]["compute_s"])
        assert b.campaigns[name]["flags"] == a.campaigns[name]["flags"]
        for k in ("span_s", "commits"):
            if k in a.campaigns[name]:
                assert b.campaigns[name][k] == a.campaigns[name][k], (name, k)
    assert not any(p.kind == "missing" and p.title.startswith("Speed vs error") for p in b.pages)
    # what the reference lacks is named with the full campaign, not the quick one
    assert b.missing["sec3"]["command"] == ("tmpd campaign data/campaigns/sec3.toml --out results/sec3, "
                                            "then tmpd reference results")
    # a table of another model is stale in the reference, and the title page says so
    rs = load_results_dirs([ref], model={**load_results_dirs([ref]).model, "sim": "0" * 16})
    assert all(any(f.kind == "stale" for f in t.flags) for t in rs.tables.values())
    from tmpd.analysis.figures.pages import _reference_line

    class Ctx:
        pass

    ctx = Ctx()
    ctx.rs = rs
    line = _reference_line(rs.reference, ctx)
    assert "STALE: 6 of 6 tables" in line and f"{doc['machine']['cores']} cores" in line
    # README's results table, generated from the reference's comparison rows: every number is the report's
    from tmpd.analysis.readme import BEGIN, END, ROWS, replace_block, results_block

    info = rs.reference
    block = results_block(b.comparison, info)
    assert block.startswith(BEGIN) and block.endswith(END) and info["format"] == "tmpd.reference/1"
    table = [ln for ln in block.splitlines() if ln.startswith("| ") and not ln.startswith("| result")]
    assert len(table) == len(ROWS)
    pd_row = next(ln for ln in table if ln.startswith("| Fig. 10, PD peak"))
    want = next(r for r in b.comparison if r["key"] == "sec4.fig10_pd_peak")["replica"]
    assert pd_row.split(" | ")[2].split(" / ")[0] == f"{want:.4g}"
    text = f"intro\n{BEGIN}\nold\n{END}\nrest\n"
    assert replace_block(text, block) == f"intro\n{block}\nrest\n"
    with pytest.raises(ValueError, match="no generated block"):
        replace_block("no markers", block)


def test_the_reference_refuses_quick_tables_and_an_empty_folder(stored, tmp_path):
    from tmpd.rig.reference import write_reference
    from tmpd.sim.errors import InputError

    _, results = stored
    with pytest.raises(InputError, match="sec3-quick.parquet: a quick table; valid: a full-fidelity run"):
        write_reference(results, dest=tmp_path / "ref")
    (tmp_path / "empty").mkdir()
    with pytest.raises(InputError, match="no campaign table found"):
        write_reference(tmp_path / "empty", dest=tmp_path / "ref")
    assert not (tmp_path / "ref").exists()  # nothing written
