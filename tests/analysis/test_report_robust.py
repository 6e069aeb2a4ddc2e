"""``tmpd report`` with tables that are damaged, foreign, incomplete or stale: nothing silently wrong.

Two real campaign tables are made once through the campaign runner (fig10 and fig15 of
tests/analysis/test_report.py: particles glued to the floor, closed form, tiny grids, seconds), plus
the synthetic Sec. 3 table of that module; then altered on disk: truncated, a column dropped,
stored under another campaign's name, given a provenance record (the Parquet schema metadata
``b"tmpd"`` the runner writes) that says incomplete or computed by another model, or a
``validity`` column with a flagged point.  One report is built from them through the console.
"""
from __future__ import annotations

import io
import json
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from test_report import CAMPAIGN_FILES, _pdf_pages, write_sec3
from tmpd.analysis.derived import REPLICA_PARTS, comparison_rows, replica_values
from tmpd.analysis.results import PROVENANCE_FORMAT, load_results_dirs, paper_results, paper_units
from tmpd.sim.provenance import model_digest

TITLES = {"fig10": "Fig. 10: frequency responses of the four configurations, A = 0.11 N",
          "fig11": "Fig. 11: suppression ratio sigma_r0/sigma_r per force level",
          "fig14": "Fig. 14 and Table 4: enclosure aspect ratio gamma = height / length",
          "fig15": "Fig. 15: peak response vs volumetric filling ratio v_g / v_gmax",
          "sec3": "Sec. 3 frequency responses (Figs. 7-9)"}


def record(campaign: str, table: str, n: int, **over) -> dict:
    """A provenance record as rig/campaign/store.py writes it, of the current model unless ``over`` says."""
    rec = {"format": PROVENANCE_FORMAT, "campaign": campaign, "table": table, "quick": False, "points_total": n,
           "points_ok": n, "complete": True, "points_sha256": "0" * 64, "context": {**model_digest(), "task": "0" * 16},
           "written_utc": "2025-01-01T00:00:00+00:00"}
    rec.update(over)
    return rec


def store(frame: pd.DataFrame, path: Path, rec: dict | None) -> None:
    """Write ``frame`` as the Parquet table ``path`` with the provenance record ``rec`` (None: without one)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    if rec is not None:
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"tmpd": json.dumps(rec).encode()})
    pq.write_table(table, path)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """The fig10 and fig15 tables of the small glued campaigns, and the synthetic Sec. 3 table."""
    from tmpd.rig.campaign.runner import run_campaign

    root = tmp_path_factory.mktemp("robust")
    out = {}
    for name in ("fig10", "fig15"):
        f = root / f"{name}.toml"
        f.write_text(CAMPAIGN_FILES[name])
        s = run_campaign(f, workers=1, out=root / name, stream=io.StringIO())
        assert s.ok
        # the tests set the validity column themselves (the runner's may flag a point of these tiny grids)
        out[name] = pd.read_parquet(root / name / f"{name}.parquet").drop(columns=["validity"], errors="ignore")
    write_sec3(root)
    out["sec3"] = pd.read_parquet(root / "sec3" / "sec3-quick.parquet")
    out["fig15_file"] = root / "fig15" / "fig15.parquet"  # a real table's bytes, to cut short
    return out


@pytest.fixture(scope="module")
def results(tables, tmp_path_factory):
    """A result folder with one thing wrong per campaign (and one table that is fine)."""
    res = tmp_path_factory.mktemp("results")
    f10, f15, s3 = tables["fig10"], tables["fig15"], tables["sec3"]
    # sec3: fine, its record of the current model
    store(s3, res / "sec3" / "sec3-quick.parquet", record("sec3", "sec3-quick", s3["key"].nunique(), quick=True))
    # fig10: without the amplitude column its page needs
    store(f10.drop(columns=["amplitude"]), res / "fig10" / "fig10.parquet", record("fig10", "fig10", 24))
    # fig11: a Parquet file cut short (the first half of a real table's bytes)
    (res / "fig11").mkdir()
    data = tables["fig15_file"].read_bytes()
    (res / "fig11" / "fig11.parquet").write_bytes(data[: len(data) // 2])
    # fig14: fig15's table copied under the fig14 name
    store(f15, res / "fig14" / "fig14.parquet", record("fig15", "fig15", 6))
    # fig15: incomplete (5 of 6 points), computed by another simulator, one point flagged by its validity check
    validity = ["ok"] * len(f15)
    validity[2] = "small_deflection: enclosure amplitude 202 mm > 10 % of the beam length; rigid_floor: lift-off"
    ctx = {**model_digest(), "sim": "f" * 16, "task": "0" * 16}
    store(f15.assign(validity=validity), res / "fig15" / "fig15.parquet",
          record("fig15", "fig15", 6, points_ok=5, complete=False, context=ctx))
    return res


@pytest.fixture(scope="module")
def built(results, tmp_path_factory):
    """``tmpd report RESULTS -o PDF --json`` through the console: (exit code, JSON, stderr, PDF)."""
    import contextlib

    from tmpd.rig.console import main

    pdf = tmp_path_factory.mktemp("pdf") / "r.pdf"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["report", str(results), "-o", str(pdf), "--json"])
    return code, json.loads(out.getvalue()), err.getvalue(), pdf


def _page(doc, title):
    hits = [p for p in doc["pages"] if p["title"] == title]
    assert len(hits) == 1, (title, [p["title"] for p in doc["pages"]])
    return hits[0]


def test_the_report_is_built_and_exits_1_naming_the_failed_pages(built):
    code, doc, err, pdf = built
    assert code == 1
    assert _pdf_pages(pdf) == doc["page_count"] == len(doc["pages"]) >= 15
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    errors = [p for p in doc["pages"] if p["kind"] == "error"]
    assert {p["title"] for p in errors} == {TITLES["fig10"], TITLES["fig11"], TITLES["fig14"]}
    assert len(lines) == len(errors) == len(doc["problems"])  # one line per failed page, nothing else
    for p in errors:
        assert any(f"page {p['number']} ({p['title']})" in ln for ln in lines)
    assert set(doc["failed"]) == {"fig10", "fig11", "fig14"}
    assert doc["derivation_failed"] == {}
    # every other page is drawn: the fine sec3 table, the flagged fig15 table, the pages without tables
    assert _page(doc, TITLES["sec3"])["kind"] == "figure"
    assert _page(doc, TITLES["fig15"])["kind"] == "figure" and _page(doc, TITLES["fig15"])["figures"]
    assert _page(doc, "Modal results vs the paper (Sec. 2.1, Fig. 2, Sec. 4.1)")["kind"] == "figure"
    assert doc["pages"][-1]["title"].startswith("Every reported number vs the replica")


def test_a_truncated_table_gets_a_page_saying_why(built, results):
    _, doc, _, _ = built
    f = doc["failed"]["fig11"]
    assert f["table"] == str(results / "fig11" / "fig11.parquet")
    assert "cannot be read as a Parquet table" in f["why"] and f["command"] == "tmpd campaign data/campaigns/fig11.toml --quick"
    page = _page(doc, TITLES["fig11"])
    assert page["figures"] == [] and any(n.startswith("unusable: fig11: ") and "fig11.parquet" in n for n in page["notes"])
    # its comparison rows say why they have no number
    row = next(r for r in doc["comparison"] if r["key"] == "sec4.pd_optimum_force")
    assert row["status"] == "not computed" and "unusable" in row["note"] and "fig11.toml" in row["note"]


def test_a_table_missing_a_column_gets_a_page_naming_it(built):
    _, doc, _, _ = built
    why = doc["failed"]["fig10"]["why"]
    assert "lacks the column amplitude" in why and "fig10.parquet" in why
    assert any("lacks the column amplitude" in n for n in _page(doc, TITLES["fig10"])["notes"])


def test_another_campaigns_table_is_refused(built):
    _, doc, _, _ = built
    why = doc["failed"]["fig14"]["why"]
    assert "holds campaign fig15's table" in why and "refused" in why
    assert "fig14" not in doc["campaigns"]
    assert any("fig15's table" in n for n in _page(doc, TITLES["fig14"])["notes"])


def test_incomplete_stale_and_invalid_points_are_flagged(built):
    _, doc, _, _ = built
    flags = {f["kind"]: f for f in doc["campaigns"]["fig15"]["flags"]}
    assert set(flags) == {"incomplete", "stale", "validity"}
    assert all(f["level"] == "bad" for f in flags.values())
    assert flags["incomplete"]["text"] == "incomplete: 5 of 6 points"
    assert flags["stale"]["text"].startswith("stale: computed by another model (sim")
    assert "data" not in flags["stale"]["text"]
    assert flags["validity"]["text"].startswith("1 of 6 points flagged") and "small_deflection" in flags["validity"]["text"]
    assert doc["campaigns"]["fig15"]["provenance"]["complete"] is False
    page = _page(doc, TITLES["fig15"])
    assert len(page["flags"]) == 3 and all(t.startswith("fig15.parquet: ") for t in page["flags"])
    assert sum(n.startswith("flag: ") for n in page["notes"]) == 3
    assert any("validity: " in n and "level=" in n and "small_deflection" in n for n in page["notes"])
    # the closure page draws fig15 too; the title and comparison pages list it; its comparison rows are marked
    assert any("fig15.parquet" in t and "incomplete" in t for t in doc["pages"][0]["flags"])
    row = next(r for r in doc["comparison"] if r["key"] == "fig15.critical_fill_mode2")
    assert any(t.startswith("fig15: incomplete") for t in row["flags"])


def test_a_table_whose_record_is_fine_has_no_banner(built):
    _, doc, _, _ = built
    assert doc["campaigns"]["sec3"]["flags"] == []
    for title in (TITLES["sec3"], "Sec. 3 control-loop performance"):
        page = _page(doc, title)
        assert page["flags"] == [] and not any(n.startswith("flag") for n in page["notes"])


def test_tables_without_a_record_are_flagged_unknown(tables, tmp_path):
    store(tables["fig10"], tmp_path / "fig10" / "fig10.parquet", None)
    bad = tmp_path / "fig15" / "fig15.parquet"
    store(tables["fig15"], bad, None)
    t = pq.read_table(bad)
    pq.write_table(t.replace_schema_metadata({**t.schema.metadata, b"tmpd": b"{not json"}), bad)
    rs = load_results_dirs([tmp_path])
    assert [(f.kind, f.level) for f in rs.get("fig10").flags] == [("no_provenance", "unknown")]
    assert "cannot tell whether it is current" in rs.get("fig10").flags[0].text
    assert [(f.kind, f.level) for f in rs.get("fig15").flags] == [("provenance", "bad")]
    # a record of the current model, complete, under its own name: no flag; renamed: flagged
    store(tables["fig10"], tmp_path / "fig10" / "fig10.parquet", record("fig10", "fig10", 24))
    store(tables["fig15"], bad, record("fig15", "fig15-quick", 6, quick=True))
    rs = load_results_dirs([tmp_path])
    assert rs.get("fig10").flags == []
    assert [f.kind for f in rs.get("fig15").flags] == ["renamed"] and rs.get("fig15").quick


def test_one_campaigns_derivation_failing_keeps_the_others(tables, tmp_path, monkeypatch):
    store(tables["fig10"], tmp_path / "fig10" / "fig10.parquet", None)
    store(tables["fig15"], tmp_path / "fig15" / "fig15.parquet", None)
    rs = load_results_dirs([tmp_path])

    def broken(*_):
        raise KeyError("peak_amplitude")

    parts = tuple((n, broken if n == "fig15" else f) for n, f in REPLICA_PARTS)
    monkeypatch.setattr("tmpd.analysis.derived.REPLICA_PARTS", parts)
    modal = {"configurations": [{"config": "absorber", "modes": [{"paper_key": None, "fe_hz": 5.0},
                                                                 {"paper_key": None, "fe_hz": 10.0}]}]}
    paper = paper_results()
    values, failed = replica_values(rs, modal, {}, paper, {})
    assert set(failed) == {"fig15"} and "KeyError" in failed["fig15"]
    assert values["sec4.fig10_baseline_peak"].value is not None  # fig10 derived all the same
    rows = comparison_rows(rs, values, paper, paper_units(), failed)
    row = next(r for r in rows if r["key"] == "fig15.critical_fill_mode2")
    assert row["status"] == "not computed" and "fig15 values could not be derived (KeyError" in row["note"]
