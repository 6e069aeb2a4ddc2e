"""``tmpd modes``: natural frequencies per configuration, analytic beside FE beside the paper
(:func:`analysis.modes_report.compute`)."""
from __future__ import annotations

from tmpd.analysis.jsonio import dumps
from tmpd.analysis.modes_report import compute, format_table


def add_arguments(parser) -> None:
    parser.add_argument("--modes", type=int, default=4, help="number of modes per configuration (default 4)")
    parser.add_argument("--elements", type=int, default=40, help="FE elements per segment (default 40)")
    parser.add_argument("--json", action="store_true", help="print JSON (keys: docs/json.md)")


def run(args) -> int:
    rep = compute(args.modes, args.elements)
    if args.json:
        print(dumps(rep))
    else:
        print(format_table(rep))
    return 0
