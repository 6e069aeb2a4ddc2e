"""``tmpd report``: the PDF comparison of stored results with the paper
(:func:`analysis.report.build_report`; never simulates)."""
from __future__ import annotations

import argparse
import sys

from tmpd.analysis.jsonio import dumps
from tmpd.analysis.report import build_report
from tmpd.analysis.results import reference_dir
from tmpd.sim.errors import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", nargs="*", metavar="RESULTS", default=None,
                        help="result directories, searched in order (default: the shipped reference, "
                             "data/reference/)")
    parser.add_argument("-o", "--output", metavar="PDF", default="reports/tmpd-report.pdf",
                        help="the PDF to write (default reports/tmpd-report.pdf)")
    parser.add_argument("--quick", action="store_true",
                        help="prefer a campaign's -quick table when the full one is also stored")
    parser.add_argument("--json", action="store_true", help="print what was written as JSON (keys: docs/json.md)")


def run(args: argparse.Namespace) -> int:
    dirs = args.results or [reference_dir()]
    if not args.results:
        if not dirs[0].is_dir():
            raise InputError(f"no shipped reference at {dirs[0]}; valid: a results folder (tmpd report RESULTS), "
                             "or write the reference first (tmpd reference RESULTS)")
        print(f"tmpd report: from the shipped reference, {dirs[0]}", file=sys.stderr)
    rep = build_report(dirs, args.output, prefer_quick=args.quick)
    problems = rep.problems
    for line in problems:  # one line each, no traceback (the PDF's error pages hold the details)
        print(f"tmpd report: {line}", file=sys.stderr)
    if args.json:
        print(dumps(rep.to_dict()))
        return 1 if problems else 0
    print(f"tmpd report: wrote {rep.pdf} ({len(rep.pages)} pages, {rep.wall_s:.1f} s)")
    for name, t in rep.campaigns.items():
        print(f"  {name:7s} {t['table']} ({t['points']} points{', quick' if t['quick'] else ''})")
        for f in t["flags"]:
            print(f"  {'':7s}   {'flagged' if f['level'] == 'bad' else 'note'}: {f['text']}")
    for name, f in rep.failed.items():
        print(f"  {name:7s} unusable: {f['why']}; regenerate it with: {f['command']}")
    for name, m in rep.missing.items():
        print(f"  {name:7s} missing: {m['why']}; produce it with: {m['command']}")
    n_comp = sum(r["status"] == "computed" for r in rep.comparison)
    n_num = sum(r["status"] != "coordinate" for r in rep.comparison)
    failed = [b for b in rep.bounds if not b["passed"]]
    print(f"  paper numbers with a replica value: {n_comp} of {n_num}; CI bounds: "
          f"{len(rep.bounds) - len(failed)} of {len(rep.bounds)} hold")
    return 1 if problems else 0
