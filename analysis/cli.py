"""The ``tmpd`` command: one entry point, one module per subcommand.

Each subcommand lives in the module that owns its concept and exposes two
functions::

    add_arguments(parser: argparse.ArgumentParser) -> None
    run(args: argparse.Namespace) -> int      # the process exit code

Every module is imported to build the parser, so a subcommand module keeps
its heavy imports (numba kernels, pandas, matplotlib) inside ``run``.  Errors a user can fix (bad input, a
malformed data file) are :class:`sim.errors.InputError` and print as one line,
without a traceback (exit 2); the project's own run-time stops (``sim.dem.DemError``, the rig's
``RigStop``) print one line too (exit 3).
"""
from __future__ import annotations

import argparse
import importlib
import sys

#: subcommand -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "modes": ("analysis.modes_report", "natural frequencies per configuration: analytic, FE, the paper"),
    "check": ("analysis.check", "CI error bounds against the paper; exits non-zero on a broken bound"),
    "run": ("rig.scenes", "one scene point: a configuration under a force or base excitation"),
    "calibrate": ("sim.calibration", "fit the inputs the paper does not state to its reported frequencies"),
    "shake": ("sim.dem.shake", "shaken-box DEM scene: dissipated power, ledger, effective mass, loss factor"),
    "bench": ("analysis.bench", "timing benchmarks (bench dem: the DEM engine on the paper's bed)"),
    "campaign": ("rig.campaign.cli", "run or resume a campaign file on local cores or a Dask cluster"),
    "report": ("analysis.report", "PDF comparison of stored results with the paper, figure by figure (never simulates)"),
    "replicate": ("analysis.replicate", "run every replica campaign (resumes), then write reports/tmpd-replica[-quick].pdf"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tmpd",
        description="A virtual vibration lab for the tuned mass particle damper.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module, help_) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        p.set_defaults(_module=module)
        importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    from sim.errors import InputError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except InputError as exc:
        print(f"tmpd {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        # the project's own run-time stops (a DEM run gone invalid, a rig limit) name what happened
        # in their message: one line, exit 3; anything else keeps its traceback
        if type(exc).__module__.split(".")[0] not in ("sim", "rig", "analysis"):
            raise
        print(f"tmpd {args.command}: stopped: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print(f"tmpd {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
