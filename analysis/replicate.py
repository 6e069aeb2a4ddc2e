"""``tmpd replicate [--quick] [--out DIR] [--workers N]``: every replica campaign, then the report.

Runs, through :func:`rig.campaign.runner.run_campaign`, each campaign of
:data:`REPLICA` that exists in ``data/campaigns/`` (the Sec. 3 rig campaign once it
exists; the sdof demos are not part of the replica), each into ``DIR/<name>/``, then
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

#: the campaigns of the replica, in the paper's order
REPLICA = ("sec3", "fig10", "fig11", "table3", "fig14", "fig15")


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: valid: an integer >= 1") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: valid: an integer >= 1")
    return n


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="the campaigns' [quick] versions (coarse grids, short caps); report tmpd-replica-quick.pdf")
    parser.add_argument("--out", metavar="DIR", default="results",
                        help="results directory: each campaign goes to DIR/<name>/ (default results/)")
    parser.add_argument("--workers", type=_positive_int, metavar="N", default=None,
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
    rep = build_report([out], report, prefer_quick=quick)
    summary = {"quick": quick, "out": str(out.resolve()), "campaigns": runs, "absent": absent,
               "report": {"pdf": str(rep.pdf), "page_count": len(rep.pages), "missing": rep.missing,
                          "pages": [p.to_dict() for p in rep.pages]},
               "ok": all(r["ok"] for r in runs), "wall_s": time.monotonic() - t0}
    return summary, rep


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
    print(f"report: {rep['pdf']} ({rep['page_count']} pages; missing campaigns: "
          f"{', '.join(rep['missing']) or 'none'})")
    print(f"total wall time {res['wall_s']:.1f} s ({res['wall_s'] / 60:.1f} min)")
    return 0 if res["ok"] else 1
