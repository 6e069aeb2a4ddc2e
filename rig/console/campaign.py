"""``tmpd campaign FILE``: run or resume a campaign.

Exit code 0 when every point is stored and valid, 1 when any point failed
(the others still ran), 2 for bad input (one line naming the key; also an unwritable
``$TMPD_CACHE_DIR``), 4 for an environment fault (the output folder cannot be written: disk full,
permission, read-only; when every failure of the run is one), 130 on Ctrl-C (finished points are
kept; rerun the same command to resume).
"""
from __future__ import annotations

import argparse
import json
import sys

from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.console.common import positive_int


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="campaign TOML file")
    parser.add_argument("--quick", action="store_true", help="apply the file's [quick] overrides")
    parser.add_argument("--workers", type=positive_int, metavar="N", default=None,
                        help="local worker processes (default: all cores; 1 = in this process), "
                             "or LocalCluster workers with --scheduler local")
    parser.add_argument("--scheduler", metavar="ADDR", default=None,
                        help="run on Dask: 'local' for a LocalCluster on loopback, or tcp://HOST:PORT")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output directory (default: ./results/<campaign name>)")
    parser.add_argument("--replicates", type=positive_int, metavar="N", default=None,
                        help="repeat every point N times, each DEM point from its own packing (overrides "
                             "campaign.replicates; replicate 0 is the one-replicate campaign's point)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    parser.add_argument("--dry-run", action="store_true",
                        help="validate every point and count stored ones; run nothing")


def run(args: argparse.Namespace) -> int:
    summary = run_campaign(args.file, quick=args.quick, workers=args.workers, scheduler=args.scheduler,
                           out=args.out, dry_run=args.dry_run,
                           replicates=args.replicates)
    if args.json:
        print(json.dumps(summary.to_dict(), indent=2, sort_keys=True))
    elif args.dry_run:
        print(f"tmpd campaign: {summary.campaign}: {summary.total} points valid; {summary.skipped} stored, "
              f"{summary.total - summary.skipped} to run; out {summary.out}")
    else:
        print(summary.text())
    if summary.environment_only:
        print(f"tmpd campaign: environment fault: {summary.environment_fault}", file=sys.stderr)
        return 4
    return 0 if summary.ok else 1
