"""``tmpd replicate [--quick] [--out DIR] [--workers N] [--scheduler ADDR] [--replicates N]``: every replica campaign, the CI bounds,
then the report (:func:`rig.replicate.replicate`; resumes)."""
from __future__ import annotations

import argparse

from tmpd.analysis.jsonio import dumps
from tmpd.rig.console.common import positive_int
from tmpd.rig.replicate import replicate


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="the campaigns' [quick] versions (coarse grids, short caps); report tmpd-replica-quick.pdf")
    parser.add_argument("--out", metavar="DIR", default="results",
                        help="results directory: each campaign goes to DIR/<name>/ (default results/)")
    parser.add_argument("--workers", type=positive_int, metavar="N", default=None,
                        help="worker processes, shared by every campaign (default: all cores; 1 = in this "
                             "process; with --scheduler local, the LocalCluster's)")
    parser.add_argument("--scheduler", metavar="ADDR", default=None,
                        help="run the points on Dask: 'local' (a LocalCluster) or tcp://HOST:PORT")
    parser.add_argument("--replicates", type=positive_int, metavar="N", default=1,
                        help="repeat Sec. 4's campaigns over N independent packings (the ensemble; the report "
                             "gives each number's interval; default 1, the replica; default report "
                             "tmpd-ensemble[-quick].pdf when N > 1)")
    parser.add_argument("--report", metavar="PDF", default=None,
                        help="the report to write (default reports/tmpd-replica[-quick].pdf)")
    parser.add_argument("--json", action="store_true", help="print the per-campaign summaries and the report as JSON")


def run(args: argparse.Namespace) -> int:
    res, _ = replicate(args.quick, args.out, args.workers, args.report, replicates=args.replicates,
                       scheduler=args.scheduler)
    if args.json:
        print(dumps(res))
        return 0 if res["ok"] else 1
    w = max([9] + [len(r["campaign"]) for r in res["campaigns"]] + [len(n) for n in res["absent"]])
    print(f"{'campaign':{w}s} {'points':>7s} {'run':>5s} {'skipped':>8s} {'failed':>7s} {'wall (s)':>9s}  table")
    for r in res["campaigns"]:
        if r.get("error"):
            print(f"{r['campaign']:{w}s} error: {r['error']}")
            continue
        print(f"{r['campaign']:{w}s} {r['total']:7d} {r['run']:5d} {r['skipped']:8d} {r['failed']:7d} "
              f"{r['wall_s']:9.1f}  {r['table']}")
    for name, why in res["absent"].items():
        print(f"{name:{w}s} not run: {why}")
    rep = res["report"]
    ch = res["checks"]
    print(f"CI bounds: {ch['held']} of {ch['bounds']} hold" + (f"; could not run: "
          f"{', '.join(e['check'] for e in ch['errors'])}" if ch["errors"] else "") + f" ({ch['path']})")
    print(f"report: {rep['pdf']} ({rep['page_count']} pages; missing campaigns: "
          f"{', '.join(rep['missing']) or 'none'})")
    for line in rep["problems"]:
        print(f"report: {line}")
    print(f"total wall time {res['wall_s']:.1f} s ({res['wall_s'] / 60:.1f} min)")
    return 0 if res["ok"] else 1
