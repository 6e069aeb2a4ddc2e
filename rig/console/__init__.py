"""The ``tmpd`` command: one console on top of the lab, one module per subcommand.

Each subcommand is a module of this package (``tmpd.rig.console.<name>``) with two functions::

    add_arguments(parser: argparse.ArgumentParser) -> None
    run(args: argparse.Namespace) -> int      # the process exit code

This package owns every parser and all printing; the lab (:mod:`rig`), the analysis
(:mod:`analysis`) and the physics (:mod:`sim`) below it return results and raise errors.
Only the module of the chosen subcommand is imported, so ``tmpd --help`` and ``tmpd X --help``
stay fast.

Exit codes (every error is one line on stderr, without a traceback):

===  ==========================================================================================
0    done: every point, page or bound ok
1    a failed point, page or bound (the others still ran; see the command's output)
2    input error: :class:`sim.errors.InputError` (bad input, a malformed, binary or non-UTF-8
     file, a number that overflows), ``tmpd X: error: ...``; also argparse's usage errors
3    a run-time stop of the project's own (``sim.dem.DemError``, the rig's ``RigStop``: a
     ``RuntimeError`` from a ``tmpd.`` module), ``tmpd X: stopped: ...``
4    environment fault: the file system or OS refused (disk full, quota, permission,
     read-only: an :class:`OSError`), ``tmpd X: environment fault: <what> (<path>): <strerror>``
130  Ctrl-C
===  ==========================================================================================
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import unicodedata

from tmpd.sim.errors import InputError, describe_os_error

#: subcommand -> one-line help; the module is ``rig.console.<subcommand>``
SUBCOMMANDS: dict[str, str] = {
    "modes": "natural frequencies per configuration: analytic, FE, the paper",
    "check": "CI error bounds against the paper; exits non-zero on a broken bound",
    "run": "one scene point: a configuration under a force or base excitation",
    "calibrate": "fit the inputs the paper does not state to its reported frequencies",
    "shake": "shaken-box DEM scene: dissipated power, ledger, effective mass, loss factor",
    "bench": "timing benchmarks (bench dem: the DEM engine on the paper's bed)",
    "campaign": "run or resume a campaign file on local cores or a Dask cluster",
    "report": "PDF comparison of stored results with the paper, figure by figure (never simulates)",
    "sensitivity": "Morris or Sobol' study of the replica's numbers over uncertain inputs (a campaign; resumes)",
    "replicate": "run every replica campaign (resumes), then write reports/tmpd-replica[-quick].pdf",
    "reference": "copy a full replica's tables into the shipped reference, data/reference/",
}


def module(name: str):
    """The console module of subcommand ``name``."""
    return importlib.import_module(f"{__name__}.{name}")


def build_parser(commands=tuple(SUBCOMMANDS)) -> argparse.ArgumentParser:
    """The ``tmpd`` parser, with the arguments of the subcommands in ``commands`` (default all)."""
    parser = argparse.ArgumentParser(prog="tmpd", description="A virtual vibration lab for the tuned mass particle damper.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, help_ in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name in commands:
            module(name).add_arguments(p)
    return parser


def _command(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (its first word that is one), or None."""
    return next((a for a in argv if a in SUBCOMMANDS), None)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = _command(argv)
    parser = build_parser((command,) if command else ())
    for a in argv:  # argparse (3.11) reads ``--opt=--`` as an empty list, never calling the option's type
        if a.startswith("--") and a.endswith("=--") and len(a) > 4:
            parser.error(f"argument {a[:-3]}: expected one argument ('--' ends the options, it is not a value)")
    args = parser.parse_args(argv)
    try:
        return int(module(args.command).run(args) or 0)
    except InputError as exc:
        print(f"tmpd {args.command}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except RuntimeError as exc:
        # the project's own run-time stops (a DEM run gone invalid, a rig limit) name what happened
        # in their message: one line, exit 3; anything else keeps its traceback
        if not type(exc).__module__.startswith("tmpd."):
            raise
        print(f"tmpd {args.command}: stopped: {type(exc).__name__}: {one_line(str(exc))}", file=sys.stderr)
        return 3
    except OverflowError as exc:  # a number given too large for a float (``--freq 1e999`` and the like)
        given = numbers_given(argv)
        print(f"tmpd {args.command}: error: a value out of range ({one_line(str(exc))})"
              + (f" from the numbers given ({', '.join(given)})" if given else "")
              + "; valid: finite numbers of a sensible size", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"tmpd {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (``tmpd modes | head``): stop quietly
        sys.stdout = open(os.devnull, "w")
        return 141
    except OSError as exc:
        if exc.errno is None and not getattr(exc, "what", None):
            raise  # not the file system or the OS saying no: keep the traceback
        print(f"tmpd {args.command}: environment fault: {one_line(describe_os_error(exc))}", file=sys.stderr)
        return 4


def one_line(text: str) -> str:
    """``text`` as one line: line breaks and other control characters (a key or value of a file
    quoted in a message may hold them) written as escapes, ``\\n``, ``\\x0c``, ``\\u2028``."""
    return "".join(c.encode("unicode_escape").decode("ascii") if unicodedata.category(c) in ("Cc", "Zl", "Zp")
                   else c for c in text)


def numbers_given(argv: list[str]) -> list[str]:
    """The options of ``argv`` given a number (``--freq 1e-308``, ``--duration=1e308``), as written."""
    def number(text: str) -> bool:
        try:
            float(text)
        except ValueError:
            return False
        return True

    out = []
    for i, a in enumerate(argv):
        if a.startswith("--") and "=" in a and number(a.split("=", 1)[1]):
            out.append(a.replace("=", " ", 1))
        elif a.startswith("--") and i + 1 < len(argv) and number(argv[i + 1]):
            out.append(f"{a} {argv[i + 1]}")
    return out
