"""The replica in one call: every replica campaign, the CI bounds, then the report (``tmpd replicate``).

Runs, through :func:`rig.campaign.runner.run_campaign`, each campaign of
:data:`REPLICA` that exists in ``data/campaigns/`` (the Sec. 3 rig campaign once it
exists; the sdof demos are not part of the replica), each into ``DIR/<name>/``; then
every CI bound of :mod:`rig.check` (some simulate) into ``DIR/check.json``; then
writes ``reports/tmpd-replica[-quick].pdf`` with :func:`analysis.report.build_report`
from ``DIR``.  Running it again resumes: the runner skips every stored valid point.

A campaign whose file is invalid, or with failed points, does not stop the others; the
exit code is then 1 (0 when every point of every campaign is stored).  The report is
written in every case, from what is stored.
"""
from __future__ import annotations

import datetime as dt
import os
import sys
import time
from pathlib import Path

from tmpd.analysis.jsonio import dumps
from tmpd.analysis.report import build_report, campaign_file
from tmpd.rig.campaign.runner import CampaignRun, run_campaigns
from tmpd.rig.campaign.store import code_version
from tmpd.rig.check import CHECK_CAMPAIGNS
from tmpd.rig.check import run_checks as _run_bounds
from tmpd.sim.errors import InputError

#: the campaigns of the replica, in the paper's order
REPLICA = ("sec3", "sec3_sweep", "fig10", "fig11", "table3", "fig14", "table4", "fig15", *CHECK_CAMPAIGNS)
#: campaigns of the full replica only (``--quick`` leaves them out: the main job's time). The check's
#: coupled peaks (``check_peaks*``) go into the reference, whose regression bound holds tmpd check's searches
FULL_ONLY = ("sec3_sweep", *CHECK_CAMPAIGNS)
#: the campaigns of an ensemble (``--replicates N``): Sec. 4's, whose DEM points it repeats over N packings.
#: The rig's Sec. 3 campaigns are not part of it (their spread between seeds is the sensors' noise on the
#: one rig; the main job runs them once)
ENSEMBLE = ("fig10", "fig11", "table3", "fig14", "table4", "fig15")


def replicate(quick: bool = False, out: str | Path = "results", workers: int | None = None,
              report: str | Path | None = None, stream=None, replicates: int = 1, scheduler: str | None = None):
    """Run every replica campaign into ``out`` and write the report.

    With ``replicates`` N > 1 only the campaigns of :data:`ENSEMBLE` run, each point repeated over N
    independent packings (replicate 0 is the one-replicate run's point, so a folder of the main
    job resumes), and the report draws each number's interval over them; the default report is then
    ``reports/tmpd-ensemble[-quick].pdf``.

    Every campaign's points share one executor (:func:`rig.campaign.runner.run_campaigns`: local
    processes, ``workers`` of them, or Dask at ``scheduler``), the chains with the most work left
    first, so no core waits for a campaign's last points while another campaign has work.

    Returns
    -------
    (dict, analysis.report.Report)
        The summary (the ``--json`` output: ``quick``, ``out``, ``campaigns`` (one runner summary
        each, plus ``ok`` and ``error``), ``absent`` (campaign -> why not run), ``report`` (``pdf``,
        ``page_count``, ``pages``, ``missing``), ``ok``, ``wall_s``) and the report itself.
    """
    stream = stream if stream is not None else sys.stderr
    t0 = time.monotonic()
    started = dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")
    out = Path(out)
    if not isinstance(replicates, int) or isinstance(replicates, bool) or replicates < 1:
        raise InputError(f"--replicates = {replicates!r}: valid: an integer >= 1")
    stem = "tmpd-ensemble" if replicates > 1 else "tmpd-replica"
    report = Path(report) if report is not None else Path("reports") / f"{stem}{'-quick' if quick else ''}.pdf"
    runs, absent = [], {}
    planned: list[tuple[str, CampaignRun]] = []
    for name in REPLICA:
        if replicates > 1 and name not in ENSEMBLE:
            absent[name] = "not part of the ensemble (tmpd replicate without --replicates runs it)"
            print(f"tmpd replicate: {name}: skipped, {absent[name]}", file=stream)
            continue
        if quick and name in FULL_ONLY:
            absent[name] = "full replica only (tmpd replicate without --quick)"
            print(f"tmpd replicate: {name}: skipped, {absent[name]}", file=stream)
            continue
        f = campaign_file(name)
        if not f.is_file():
            absent[name] = f"data/campaigns/{name}.toml does not exist yet"
            print(f"tmpd replicate: {name}: skipped, {absent[name]}", file=stream)
            continue
        n_rep = replicates if replicates > 1 else None
        print(f"tmpd replicate: {name}: {f}{' --quick' if quick else ''}"
              f"{f' --replicates {n_rep}' if n_rep else ''} -> {out / name}", file=stream)
        try:
            planned.append((name, CampaignRun(f, quick=quick, out=out / name, replicates=n_rep)))
        except InputError as exc:
            runs.append({"campaign": name, "file": str(f), "error": str(exc), "ok": False})
            print(f"tmpd replicate: {name}: error: {exc}", file=stream)
    if planned:  # one executor for all: a core one campaign leaves idle takes another's points
        summaries = run_campaigns([r for _, r in planned], workers=workers, scheduler=scheduler, stream=stream)
        runs.extend({**s.to_dict(), "ok": s.ok, "error": None} for s in summaries)
        order = {n: i for i, n in enumerate(REPLICA)}
        runs.sort(key=lambda r: order[r["campaign"]] if r["campaign"] in order else len(order))
    checks = run_checks(out / "check.json", stream, peaks_out=out, workers=workers)
    rep = build_report([out], report, prefer_quick=quick)
    summary = {"started_utc": started, "quick": quick, "replicates": replicates, "out": str(out.resolve()), "campaigns": runs, "absent": absent, "checks": checks,
               "report": {"pdf": str(rep.pdf), "page_count": len(rep.pages), "missing": rep.missing,
                          "problems": rep.problems, "pages": [p.to_dict() for p in rep.pages]},
               "ok": all(r["ok"] for r in runs) and not rep.problems, "wall_s": time.monotonic() - t0}
    _write_json(out / "replicate.json", summary)
    return summary, rep


def _write_json(path: Path, doc) -> None:
    """``doc`` as JSON at ``path``, atomically (the summary the reference copies: rig.reference)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(dumps(doc))
    os.replace(tmp, path)


def run_checks(path: Path, stream, peaks_out: Path | None = None, workers: int | None = None) -> dict:
    """Every CI bound (:data:`rig.check.CHECKS`, some of which simulate), stored as ``path``
    in the ``tmpd check --json`` layout plus ``errors``, ``date`` and ``code_version``, for the report.
    The coupled-peak searches go to ``peaks_out/<campaign>/`` (the full replica's own results folder:
    stored there already, so not run twice)."""
    t0 = time.monotonic()
    bounds, errors = _run_bounds(peaks_out=peaks_out, workers=workers)
    rows = [b.row() for b in bounds]
    doc = {"passed": not errors and all(r["passed"] for r in rows), "bounds": rows, "errors": errors,
           "date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "code_version": code_version()}
    _write_json(path, doc)
    n_ok = sum(r["passed"] for r in rows)
    print(f"tmpd replicate: CI bounds: {n_ok} of {len(rows)} hold"
          + (f"; {len(errors)} check(s) could not run" if errors else "") + f" ({time.monotonic() - t0:.1f} s) -> {path}",
          file=stream)
    return {"path": str(path), "passed": doc["passed"], "bounds": len(rows), "held": n_ok, "errors": errors}
