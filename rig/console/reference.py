"""``tmpd reference [RESULTS] [--bench DIR ...] [--report PDF] [--json]``: copy a full replica's tables into
the shipped reference, ``data/reference/`` (:func:`rig.reference.write_reference`), write its report
(``reports/tmpd-replica.pdf``) and regenerate README's results table from it (:mod:`analysis.readme`)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tmpd.analysis.jsonio import dumps
from tmpd.analysis.readme import BEGIN, replace_block, results_block
from tmpd.analysis.report import build_report
from tmpd.analysis.results import reference_dir
from tmpd.rig.reference import write_reference

README = Path(__file__).resolve().parents[2] / "README.md"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", nargs="?", default="results", metavar="RESULTS",
                        help="the full replica's folder (tmpd replicate --out; default results/)")
    parser.add_argument("--bench", metavar="DIR", nargs="*", default=[],
                        help="speed-vs-error benchmark folders to ship too (tmpd bench accuracy --out, each "
                             "holding accuracy_summary.csv)")
    parser.add_argument("--report", metavar="PDF", default="reports/tmpd-replica.pdf",
                        help="the report to write from the reference (default reports/tmpd-replica.pdf)")
    parser.add_argument("--json", action="store_true", help="print reference.json as JSON (keys: docs/json.md)")


def run(args: argparse.Namespace) -> int:
    doc = write_reference(args.results, bench=args.bench, command="tmpd " + " ".join(sys.argv[1:]))
    rep = build_report([reference_dir()], args.report)
    readme = "no README.md with a generated block beside the package"
    if README.is_file() and BEGIN in README.read_text():
        README.write_text(replace_block(README.read_text(), results_block(rep.comparison, doc)))
        readme = f"{README}: results table regenerated"
    if args.json:
        print(dumps({**doc, "report": str(rep.pdf), "readme": readme}))
        return 1 if rep.problems else 0
    print(f"tmpd reference: wrote {len(doc['campaigns'])} tables from {doc['source']} "
          f"({doc['bytes'] / 1e6:.2f} MB in all)")
    for name, c in doc["campaigns"].items():
        print(f"  {name:18s} {c['points']:5d} points  {c['bytes'] / 1e3:8.1f} kB"
              + ("" if c["complete"] is not False else "  INCOMPLETE"))
    for b in doc["bench"]:
        print(f"  {b:18s} benchmark tables")
    print(f"tmpd reference: report {rep.pdf} ({len(rep.pages)} pages); {readme}")
    for line in rep.problems:
        print(f"tmpd reference: report: {line}", file=sys.stderr)
    return 1 if rep.problems else 0
