"""Errors a user can fix by changing an input."""
from __future__ import annotations

import os

import numpy as np


class InputError(ValueError):
    """Bad input: the message names the field, its value and what is valid.

    The CLI prints it as one line without a traceback.
    """


def require_positive(field: str, value: float, unit: str = "") -> float:
    """Return ``value`` as float if it is finite and > 0, else raise :class:`InputError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{field} = {value!r} is not a number; valid: a finite number > 0 {unit}".rstrip()) from None
    if not (v > 0.0 and v < float("inf")):
        raise InputError(f"{field} = {value!r} {unit}".rstrip() + f"; valid: a finite number > 0 {unit}".rstrip())
    return v


def require_integer(field: str, value: object, minimum: int) -> int:
    """Return ``value`` as int if it is an integer (not a bool) >= ``minimum``, else raise :class:`InputError`."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{field} = {value!r}; valid: an integer >= {minimum}")
    return int(value)


def describe_os_error(exc: OSError) -> str:
    """``<what> (<path>): <strerror>`` for an :class:`OSError`: ``what`` is the attribute the lab sets
    (:func:`rig.campaign.faults.environment_fault`), else ``file access`` or ``operating-system call``."""
    what = getattr(exc, "what", None) or ("file access" if exc.filename else "operating-system call")
    where = f" ({exc.filename})" if exc.filename else ""
    strerror = exc.strerror or (os.strerror(exc.errno) if exc.errno else str(exc))
    return f"{what}{where}: {strerror}"
