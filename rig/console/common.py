"""Argument types and parsers shared by the subcommands."""
from __future__ import annotations

import argparse
import math

from tmpd.sim.errors import InputError


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (e.g. ``--workers``)."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: valid: an integer >= 1") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: valid: an integer >= 1")
    return n


def finite_float(text: str) -> float:
    """argparse type: a finite number (``1e999``, which ``float`` reads as inf, and ``nan`` are refused)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: valid: a finite number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r}: valid: a finite number (|x| < 1.8e308)")
    return x


def parse_fidelity(items: list[str]) -> dict:
    """``KEY=VALUE`` overrides of ``data/fidelity.toml`` (``--fidelity``, repeatable) as a dict:
    true/false as switches, integers and floats as numbers, anything else as a word
    (:class:`sim.coupled.Fidelity` checks every value)."""
    out = {}
    for item in items:
        if "=" not in item:
            raise InputError(f"--fidelity {item!r}; valid: KEY=VALUE with a data/fidelity.toml key")
        k, v = item.split("=", 1)
        if v.strip().lower() in ("true", "false"):  # a switch (enclosure_rotation)
            out[k] = v.strip().lower() == "true"
            continue
        try:
            out[k] = int(v) if v.strip().lstrip("-").isdigit() else float(v)
        except ValueError:
            out[k] = v.strip()  # a word (steady_rule)
            continue
        if isinstance(out[k], float) and math.isinf(out[k]) and v.strip().lstrip("+-").lower() not in ("inf", "infinity"):
            raise InputError(f"--fidelity {item!r}: {v.strip()} overflows a float (it would read as inf); "
                             "valid: a finite number, |x| < 1.8e308")
    return out
