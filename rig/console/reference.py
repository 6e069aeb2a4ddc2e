"""``tmpd reference [RESULTS] [--bench DIR ...] [--json]``: copy a full replica's tables into the
shipped reference, ``data/reference/`` (:func:`rig.reference.write_reference`)."""
from __future__ import annotations

import argparse
import sys

from tmpd.analysis.jsonio import dumps
from tmpd.rig.reference import write_reference


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", nargs="?", default="results", metavar="RESULTS",
                        help="the full replica's folder (tmpd replicate --out; default results/)")
    parser.add_argument("--bench", metavar="DIR", nargs="*", default=[],
                        help="speed-vs-error benchmark folders to ship too (tmpd bench accuracy --out, each "
                             "holding accuracy_summary.csv)")
    parser.add_argument("--json", action="store_true", help="print reference.json as JSON (keys: docs/json.md)")


def run(args: argparse.Namespace) -> int:
    doc = write_reference(args.results, bench=args.bench, command="tmpd " + " ".join(sys.argv[1:]))
    if args.json:
        print(dumps(doc))
        return 0
    print(f"tmpd reference: wrote {len(doc['campaigns'])} tables from {doc['source']} "
          f"({doc['bytes'] / 1e6:.2f} MB in all)")
    for name, c in doc["campaigns"].items():
        print(f"  {name:16s} {c['points']:5d} points  {c['bytes'] / 1e3:8.1f} kB"
              + ("" if c["complete"] is not False else "  INCOMPLETE"))
    for b in doc["bench"]:
        print(f"  {b:16s} benchmark tables")
    return 0
