"""``tmpd check``: every CI bound of ``data/check_bounds.toml`` (:data:`rig.check.CHECKS`);
prints them all and exits 1 naming every broken bound."""
from __future__ import annotations

import sys

from tmpd.analysis.jsonio import dumps
from tmpd.rig.check import CHECKS, load_bounds


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print JSON: every bound with value, limit, passed")


def run(args) -> int:
    bounds = load_bounds()
    rows = [b for check in CHECKS for b in check(bounds)]
    failed = [b for b in rows if not b.passed]
    if args.json:
        print(dumps({"passed": not failed, "bounds": [b.row() for b in rows]}))
    else:
        print(f"{'check':16s} {'name':34s} {'value':>9s} {'limit':>9s}  result  detail")
        for b in rows:
            print(f"{b.check:16s} {b.name:34s} {100 * b.value:8.4f}% {100 * b.limit:8.4f}%  "
                  f"{'pass' if b.passed else 'FAIL':6s}  {b.detail}")
        print(f"{len(rows) - len(failed)} of {len(rows)} bounds hold")
    for b in failed:
        print(f"tmpd check: broken bound: {b.check} {b.name}: {100 * b.value:.4f} % > {100 * b.limit:.4f} % ({b.detail})",
              file=sys.stderr)
    return 1 if failed else 0
