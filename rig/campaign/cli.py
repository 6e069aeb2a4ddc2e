"""``tmpd campaign FILE``: run or resume a campaign.

Exit code 0 when every point is stored and valid, 1 when any point failed
(the others still ran), 2 for bad input (one line naming the key), 130 on
Ctrl-C (finished points are kept; rerun the same command to resume).
"""
from __future__ import annotations

import argparse


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (e.g. ``--workers``)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: valid: an integer >= 1") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: valid: an integer >= 1")
    return n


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
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    parser.add_argument("--dry-run", action="store_true",
                        help="validate every point and count stored ones; run nothing")


def run(args: argparse.Namespace) -> int:
    import json

    from .runner import run_campaign

    summary = run_campaign(args.file, quick=args.quick, workers=args.workers, scheduler=args.scheduler,
                           out=args.out, dry_run=args.dry_run)
    if args.json:
        print(json.dumps(summary.to_dict(), indent=2, sort_keys=True))
    elif args.dry_run:
        print(f"tmpd campaign: {summary.campaign}: {summary.total} points valid; {summary.skipped} stored, "
              f"{summary.total - summary.skipped} to run; out {summary.out}")
    else:
        print(summary.text())
    return 0 if summary.ok else 1


def main(argv: list[str] | None = None) -> int:
    """``python -m rig.campaign``: the same command without the rest of ``tmpd``.

    Mirrors the ``tmpd`` dispatcher: bad input prints one line and returns 2,
    Ctrl-C returns 130.
    """
    import sys

    from sim.errors import InputError

    parser = argparse.ArgumentParser(prog="tmpd campaign",
                                     description="Run or resume a campaign file on local cores or a Dask cluster.")
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return int(run(args) or 0)
    except InputError as exc:
        print(f"tmpd campaign: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tmpd campaign: interrupted", file=sys.stderr)
        return 130
