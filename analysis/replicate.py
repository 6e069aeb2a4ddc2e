"""``tmpd replicate [--quick] [--out DIR] [--workers N]``: every replica campaign, then the report.

Runs, through :func:`rig.campaign.runner.run_campaign`, each campaign of
:data:`REPLICA` that exists in ``data/campaigns/`` (the Sec. 3 rig campaign once it
exists; the sdof demos are not part of the replica), each into ``DIR/<name>/``; then
every CI bound of :mod:`analysis.check` (some simulate) into ``DIR/check.json``; then
writes ``reports/tmpd-replica[-quick].pdf`` with :func:`analysis.report.build_report`
from ``DIR``.  Running it again resumes: the runner skips every stored valid point.

A campaign whose file is invalid, or with failed points, does not stop the others; the
exit code is then 1 (0 when every point of every campaign is stored).  The report is
written in every case, from what is stored.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from rig.campaign.cli import positive_int

#: the campaigns of the replica, in the paper's order
REPLICA = ("sec3", "fig10", "fig11", "table3", "fig14", "table4", "fig15")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="the campaigns' [quick] versions (coarse grids, short caps); report tmpd-replica-quick.pdf")
    parser.add_argument("--out", metavar="DIR", default="results",
                        help="results directory: each campaign goes to DIR/<name>/ (default results/)")
    parser.add_argument("--workers", type=positive_int, metavar="N", default=None,
                        help="local worker processes per campaign (default: all cores; 1 = in this process)")
    parser.add_argument("--report", metavar="PDF", default=None,
                        help="the report to write (default reports/tmpd-replica[-quick].pdf)")
    parser.add_argument("--json", action="store_true", help="print the per-campaign summaries and the report as JSON")


def replicate(quick: bool = False, out: str | Path = "results", workers: int | None = None,
              report: str | Path | None = None, stream=None):
    """Run every replica campaign into ``out`` and write the report.

    Returns
    -------
    (dict, analysis.report.Report)
        The summary (the ``--json`` output: ``quick``, ``out``, ``campaigns`` (one runner summary
        each, plus ``ok`` and ``error``), ``absent`` (campaign -> why not run), ``report`` (``pdf``,
        ``page_count``, ``pages``, ``missing``), ``ok``, ``wall_s``) and the report itself.
    """
    from analysis.report import build_report, campaign_file
    from rig.campaign.runner import run_campaign
    from sim.errors import InputError

    stream = stream if stream is not None else sys.stderr
    t0 = time.monotonic()
    out = Path(out)
    report = Path(report) if report is not None else Path("reports") / f"tmpd-replica{'-quick' if quick else ''}.pdf"
    runs, absent = [], {}
    for name in REPLICA:
        f = campaign_file(name)
        if not f.is_file():
            absent[name] = f"data/campaigns/{name}.toml does not exist yet"
            print(f"tmpd replicate: {name}: skipped, {absent[name]}", file=stream)
            continue
        print(f"tmpd replicate: {name}: {f}{' --quick' if quick else ''} -> {out / name}", file=stream)
        try:
            s = run_campaign(f, quick=quick, workers=workers, out=out / name, stream=stream)
        except InputError as exc:
            runs.append({"campaign": name, "file": str(f), "error": str(exc), "ok": False})
            print(f"tmpd replicate: {name}: error: {exc}", file=stream)
            continue
        runs.append({**s.to_dict(), "ok": s.ok, "error": None})
    checks = run_checks(out / "check.json", stream)
    rep = build_report([out], report, prefer_quick=quick)
    summary = {"quick": quick, "out": str(out.resolve()), "campaigns": runs, "absent": absent, "checks": checks,
               "report": {"pdf": str(rep.pdf), "page_count": len(rep.pages), "missing": rep.missing,
                          "pages": [p.to_dict() for p in rep.pages]},
               "ok": all(r["ok"] for r in runs), "wall_s": time.monotonic() - t0}
    return summary, rep


def run_checks(path: Path, stream) -> dict:
    """Every CI bound (:data:`analysis.check.CHECKS`, some of which simulate), stored as ``path``
    in the ``tmpd check --json`` layout plus ``errors``, ``date`` and ``code_version``, for the report."""
    import datetime as dt
    import os

    from analysis.check import CHECKS, load_bounds
    from analysis.jsonio import dumps
    from rig.campaign.store import code_version
    from sim.errors import InputError

    t0 = time.monotonic()
    rows, errors = [], []
    try:
        cfg = load_bounds()
        for check in CHECKS:
            try:
                rows += [b.row() for b in check(cfg)]
            except InputError as exc:
                errors.append({"check": check.__name__, "error": str(exc)})
    except InputError as exc:
        errors.append({"check": "load_bounds", "error": str(exc)})
    doc = {"passed": not errors and all(r["passed"] for r in rows), "bounds": rows, "errors": errors,
           "date": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "code_version": code_version()}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(dumps(doc))
    os.replace(tmp, path)
    n_ok = sum(r["passed"] for r in rows)
    print(f"tmpd replicate: CI bounds: {n_ok} of {len(rows)} hold"
          + (f"; {len(errors)} check(s) could not run" if errors else "") + f" ({time.monotonic() - t0:.1f} s) -> {path}",
          file=stream)
    return {"path": str(path), "passed": doc["passed"], "bounds": len(rows), "held": n_ok, "errors": errors}


def run(args: argparse.Namespace) -> int:
    from analysis.jsonio import dumps

    res, _ = replicate(args.quick, args.out, args.workers, args.report)
    if args.json:
        print(dumps(res))
        return 0 if res["ok"] else 1
    print(f"{'campaign':9s} {'points':>7s} {'run':>5s} {'skipped':>8s} {'failed':>7s} {'wall (s)':>9s}  table")
    for r in res["campaigns"]:
        if r.get("error"):
            print(f"{r['campaign']:9s} error: {r['error']}")
            continue
        print(f"{r['campaign']:9s} {r['total']:7d} {r['run']:5d} {r['skipped']:8d} {r['failed']:7d} "
              f"{r['wall_s']:9.1f}  {r['table']}")
    for name, why in res["absent"].items():
        print(f"{name:9s} not run: {why}")
    rep = res["report"]
    ch = res["checks"]
    print(f"CI bounds: {ch['held']} of {ch['bounds']} hold" + (f"; could not run: "
          f"{', '.join(e['check'] for e in ch['errors'])}" if ch["errors"] else "") + f" ({ch['path']})")
    print(f"report: {rep['pdf']} ({rep['page_count']} pages; missing campaigns: "
          f"{', '.join(rep['missing']) or 'none'})")
    print(f"total wall time {res['wall_s']:.1f} s ({res['wall_s'] / 60:.1f} min)")
    return 0 if res["ok"] else 1
