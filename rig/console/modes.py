"""``tmpd modes``: natural frequencies per configuration, analytic beside FE beside the paper
(:func:`analysis.modes_report.compute`)."""
from __future__ import annotations

from tmpd.analysis.jsonio import dumps
from tmpd.analysis.modes_report import compute, format_table
from tmpd.rig.points import MAX_MODES
from tmpd.sim.errors import InputError

#: the most FE elements per segment: the FE matrices are dense, 1000 elements per segment are 4000
#: degrees of freedom (two 128 MB matrices, minutes of the eigensolver for the five cases)
MAX_ELEMENTS = 1000


def add_arguments(parser) -> None:
    parser.add_argument("--modes", type=int, default=4, help="number of modes per configuration (default 4)")
    parser.add_argument("--elements", type=int, default=40, help="FE elements per segment (default 40)")
    parser.add_argument("--json", action="store_true", help="print JSON (keys: docs/json.md)")


def run(args) -> int:
    if args.modes > MAX_MODES:
        raise InputError(f"--modes = {args.modes}; valid: an integer from 1 to {MAX_MODES} (the exact modal "
                         f"analysis takes seconds at {MAX_MODES} modes and grows as the fourth power)")
    if args.elements > MAX_ELEMENTS:
        raise InputError(f"--elements = {args.elements}; valid: an integer from 1 to {MAX_ELEMENTS} (dense FE "
                         f"matrices: {MAX_ELEMENTS} elements per segment are {4 * MAX_ELEMENTS} degrees of freedom)")
    rep = compute(args.modes, args.elements)
    if args.json:
        print(dumps(rep))
    else:
        print(format_table(rep))
    return 0
