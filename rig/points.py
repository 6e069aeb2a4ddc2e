"""Typed campaign points: one frozen dataclass per task kind, every key with its default, unit and check.

The campaign runner hands a task a plain dict (:mod:`rig.campaign.tasks`); a task converts it once,
at its boundary, with :meth:`TaskPoint.from_dict`, which refuses an unknown key and a missing
required one (one line naming the key and the valid ones, as the data loader does) and checks
each value given.  A point class declares its keys with :func:`key`::

    @dataclass(frozen=True, kw_only=True)
    class MyPoint(TaskPoint):
        WHAT = "my point"
        frequency: float = key(unit="Hz", doc="drive frequency", check=positive, valid="a number > 0 Hz")
        cycles: int = key(10, doc="cycles measured", check=integer_at_least(1), valid="an integer >= 1")
"""
from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, Callable, ClassVar, Mapping

from tmpd.sim.coupled import Fidelity
from tmpd.sim.errors import InputError

__all__ = ["TaskPoint", "key", "is_number", "positive", "at_least", "integer_at_least", "is_bool", "is_table",
           "one_of", "MAX_MODES", "check_fidelity_overrides"]

#: the most modes a scene (``fidelity.n_modes``, a search band's ``mode``) or ``tmpd modes --modes`` may
#: ask for: the exact modal analysis (sim/beam.py) takes seconds at 20 modes and grows as the fourth
#: power (about a minute at 40); far beyond, its root search breaks down (a singular matrix, or a
#: misleading "a natural frequency lies below" error)
MAX_MODES = 20


def check_fidelity_overrides(overrides: Mapping[str, Any], where: str = "fidelity") -> None:
    """Refuse the overrides of :class:`sim.coupled.Fidelity` that it would take wrongly: true or false
    for one of its numbers (a bool is an int to Python: ``stiffness_scale = true`` would run at 1.0)
    and more than :data:`MAX_MODES` modes (its other checks are its own)."""
    kinds = {f.name: f.type for f in fields(Fidelity)}
    switches = sorted(k for k, t in kinds.items() if t in ("bool", bool))
    for k, v in overrides.items():
        if isinstance(v, bool) and kinds.get(k) in ("int", "float", int, float):
            raise InputError(f"{where} {k} = {str(v).lower()}; valid: a number (true/false only for the "
                             f"switches {', '.join(switches)})")
        if k == "n_modes" and isinstance(v, int) and not isinstance(v, bool) and v > MAX_MODES:
            raise InputError(f"{where} n_modes = {v}; valid: an integer from 1 to {MAX_MODES} (the exact modal "
                             f"analysis takes seconds at {MAX_MODES} modes and grows as the fourth power)")


def key(default: Any = MISSING, *, factory: Callable[[], Any] | None = None, unit: str = "", doc: str = "",
        check: Callable[[Any], bool] | None = None, valid: str = "") -> Any:
    """A point key: its default (none given: required; ``factory`` for a fresh table), its unit (SI;
    empty for none), its meaning, and ``check(value) -> bool`` with the text of the valid values
    (a check may also raise its own :class:`InputError`).  A key whose default is None accepts None."""
    md = {"unit": unit, "doc": doc, "check": check, "valid": valid}
    if factory is not None:
        return field(default_factory=factory, metadata=md)
    return field(default=default, metadata=md)


def is_number(v: Any) -> bool:
    """A finite int or float (not a bool)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def positive(v: Any) -> bool:
    """A finite number > 0."""
    return is_number(v) and v > 0


def at_least(lo: float) -> Callable[[Any], bool]:
    """A finite number >= ``lo``."""
    return lambda v: is_number(v) and v >= lo


def integer_at_least(lo: int) -> Callable[[Any], bool]:
    """An int (not a bool) >= ``lo``."""
    return lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= lo


def is_bool(v: Any) -> bool:
    """true or false."""
    return isinstance(v, bool)


def is_table(v: Any) -> bool:
    """A table (a mapping)."""
    return isinstance(v, Mapping)


def one_of(values) -> Callable[[Any], bool]:
    """One of ``values`` (strings)."""
    vals = tuple(values)
    return lambda v: isinstance(v, str) and v in vals


@dataclass(frozen=True, kw_only=True)
class TaskPoint:
    """Base of the typed points: the keys are the dataclass fields (see :func:`key`)."""

    #: the point's name in messages ("scene point: unknown key(s) ...")
    WHAT: ClassVar[str] = "point"

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        """Every key a point may have, sorted."""
        return tuple(sorted(f.name for f in fields(cls)))

    @classmethod
    def required(cls) -> tuple[str, ...]:
        """The keys without a default, in declaration order."""
        return tuple(f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING)

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        """The default of every optional key."""
        out = {}
        for f in fields(cls):
            if f.default is not MISSING:
                out[f.name] = f.default
            elif f.default_factory is not MISSING:
                out[f.name] = f.default_factory()
        return out

    @classmethod
    def units(cls) -> dict[str, str]:
        """The unit of every key (SI; empty for none)."""
        return {f.name: f.metadata.get("unit", "") for f in fields(cls)}

    @classmethod
    def from_dict(cls, point: Mapping[str, Any]):
        """The typed point of a campaign point's dict: unknown and missing keys refused, every value
        given checked (:class:`InputError` naming the key)."""
        names = cls.keys()
        unknown = set(point) - set(names)
        if unknown:
            raise InputError(f"{cls.WHAT}: unknown key(s) {', '.join(sorted(unknown))}; valid: {', '.join(names)}")
        for k in cls.required():
            if k not in point:
                raise InputError(f"{cls.WHAT}: missing key {k!r}")
        for f in fields(cls):
            check = f.metadata.get("check")
            if f.name not in point or check is None:
                continue
            v = point[f.name]
            if v is None and f.default is None:
                continue
            if not check(v):
                raise InputError(f"{f.name} = {v!r}; valid: {f.metadata.get('valid', '')}")
        return cls(**dict(point))
