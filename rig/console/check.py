"""``tmpd check``: every CI bound of ``data/check_bounds.toml`` (:data:`rig.check.CHECKS`);
prints them all and exits 1 naming every broken bound."""
from __future__ import annotations

import sys

from tmpd.analysis.jsonio import dumps
from tmpd.rig.check import CHECKS, check_bands, load_bounds


LISTED = "pass (listed deviation)"  # analysis.bounds.Bound.verdict of a listed deviation
SHORT = {LISTED: "pass*"}


def add_arguments(parser) -> None:
    parser.add_argument("--results", metavar="DIR", nargs="+", default=None,
                        help="also check the headline numbers' intervals over packings stored in DIR (ensemble_fig10, "
                             "replicated campaigns) against the paper (ensemble_bands; data/deviations.toml)")
    parser.add_argument("--json", action="store_true", help="print JSON: every bound with value, limit, passed")


def run(args) -> int:
    bounds = load_bounds()
    bands = check_bands(bounds, args.results) if args.results else []  # stored tables: refused before the rig runs
    rows = [b for check in CHECKS for b in check(bounds)] + bands
    failed = [b for b in rows if not b.passed]
    if args.json:
        print(dumps({"passed": not failed, "bounds": [b.row() for b in rows]}))
    else:
        print(f"{'check':16s} {'name':34s} {'value':>9s} {'limit':>9s}  result  detail")
        for b in rows:
            print(f"{b.check:16s} {b.name:34s} {100 * b.value:8.4f}% {100 * b.limit:8.4f}%  "
                  f"{SHORT.get(b.verdict, b.verdict):6s}  {b.detail}")
        n_dev = sum(1 for b in rows if b.verdict == LISTED)
        print(f"{len(rows) - len(failed)} of {len(rows)} bounds hold"
              + (f" ({n_dev} as deviations listed with their attribution in data/deviations.toml: pass*)" if n_dev else ""))
    for b in failed:
        print(f"tmpd check: broken bound: {b.check} {b.name}: {100 * b.value:.4f} % > {100 * b.limit:.4f} % ({b.detail})",
              file=sys.stderr)
    return 1 if failed else 0
