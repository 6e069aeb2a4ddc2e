"""Argument types and parsers shared by the subcommands."""
from __future__ import annotations

import argparse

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
    return out
