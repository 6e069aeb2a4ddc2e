"""The task registry: how a campaign point is turned into a result.

The runner knows nothing of beams or particles.  A module that can evaluate a
campaign point registers a *task kind*::

    from tmpd.rig.campaign.tasks import register_task

    def _check(point):            # optional: raise InputError naming the key
        ...

    @register_task("steady_point", validate=_check)
    def steady_point(point: dict, seed: int) -> pandas.DataFrame:  # or a dict of scalars
        ...

A campaign file names the kind as ``task = "package.module:kind"`` (the module
is imported, which registers the kind) or as a bare ``task = "kind"`` with the
registering modules listed in ``[campaign] modules``.  Worker processes import
the same modules before their first point, so registration is the same in the
parent, in local worker processes and on Dask workers.

``point`` holds the scene inputs and the swept values of one point, plus the
reserved key ``"fidelity"`` (a dict, possibly empty), and, in a campaign whose points form chains
(``[campaign] chain``, a kind registered with ``chains=True``), the reserved key ``"previous"``: the
result rows of the point before it in its chain (a list of dicts), or None for a chain's first point.  ``seed`` is the point's
own seed (see :func:`rig.campaign.spec.derive_seed`), never a worker's.
"""
from __future__ import annotations

import importlib
import io
import os
import socket
import time
import traceback
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from tmpd.sim.errors import InputError

TaskFn = Callable[[dict, int], Any]
ValidateFn = Callable[[dict], None]
WarmupFn = Callable[[], None]


@dataclass(frozen=True)
class TaskKind:
    """A registered task kind.

    Attributes
    ----------
    name : str
        The kind's name, used in campaign files and in every point key.
    fn : callable
        ``fn(point: dict, seed: int) -> pandas.DataFrame | dict`` of scalars.
    validate : callable or None
        ``validate(point) -> None``; raises :class:`InputError` naming the key.
        Called on every point before anything runs.
    warmup : callable or None
        Called once per worker process before its first point of this kind
        (e.g. to load numba's cache), outside the point's wall time.
    module : str
        The module that registered the kind.
    context : callable or None
        ``context() -> JSON-able`` : everything the kind's results depend on besides the point
        (e.g. hashes of its data files and code). Called once per campaign in the parent; it
        enters every point's key, not its seed, so a changed model reruns the points from the
        same seeds.
    chains : bool
        The kind accepts the reserved input ``previous`` (a chained campaign's predecessor result).
    replicates : bool
        The kind accepts the reserved input ``replicate`` (the point's replicate number, handed to it
        only in a campaign with ``replicates > 1``), e.g. to draw each replicate's own initial bed.
    """

    name: str
    fn: TaskFn
    validate: ValidateFn | None = None
    warmup: WarmupFn | None = None
    module: str = ""
    context: Callable[[], Any] | None = None
    chains: bool = False
    replicates: bool = False


@dataclass(frozen=True)
class TaskRef:
    """A picklable reference to a task kind: the modules to import and the kind's name."""

    kind: str
    modules: tuple[str, ...] = ()


_REGISTRY: dict[str, TaskKind] = {}
_WARMED: set[str] = set()


def register_task(name: str, *, validate: ValidateFn | None = None,
                  warmup: WarmupFn | None = None,
                  context: Callable[[], Any] | None = None,
                  chains: bool = False, replicates: bool = False) -> Callable[[TaskFn], TaskFn]:
    """Decorator: register ``fn`` as task kind ``name``.

    Registering the same function again (a module imported twice) is harmless;
    registering a different function under a taken name is a :class:`ValueError`.
    """
    if not isinstance(name, str) or not name or ":" in name:
        raise ValueError(f"task kind name {name!r}: valid: a non-empty string without ':'")

    def decorate(fn: TaskFn) -> TaskFn:
        kind = TaskKind(name=name, fn=fn, validate=validate, warmup=warmup,
                        module=getattr(fn, "__module__", ""), context=context, chains=bool(chains),
                        replicates=bool(replicates))
        old = _REGISTRY.get(name)
        if old is not None and (old.module, getattr(old.fn, "__qualname__", None)) != (
                kind.module, getattr(fn, "__qualname__", None)):
            raise ValueError(f"task kind {name!r} is already registered by {old.module}")
        _REGISTRY[name] = kind
        return fn

    return decorate


def registered() -> list[str]:
    """Names of the task kinds registered so far in this process, sorted."""
    return sorted(_REGISTRY)


def parse_task_ref(text: Any, modules: Iterable[str] = (), *, field: str = "campaign.task") -> TaskRef:
    """Parse ``"module:kind"`` or ``"kind"`` into a :class:`TaskRef` (no import yet)."""
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"{field} = {text!r}; valid: a task kind name or 'package.module:kind'")
    mods = list(modules)
    if ":" in text:
        module, _, kind = text.partition(":")
        if not module or not kind:
            raise InputError(f"{field} = {text!r}; valid: 'package.module:kind'")
        if module not in mods:
            mods.append(module)
    else:
        kind = text
    return TaskRef(kind=kind.strip(), modules=tuple(m.strip() for m in mods))


#: the project's packages, installed under the ``tmpd`` namespace
PROJECT_PACKAGES = ("sim", "rig", "analysis")


def project_module(module: str) -> str:
    """The importable name of a task module: a campaign file names the project's modules without the
    ``tmpd.`` namespace (``rig.scenes``), as the folders are named; other modules as they are."""
    return f"tmpd.{module}" if module.split(".")[0] in PROJECT_PACKAGES else module


def import_modules(modules: Iterable[str], *, field: str = "campaign.modules") -> None:
    """Import each module (which registers its kinds); a failure is an :class:`InputError`."""
    for module in modules:
        try:
            importlib.import_module(project_module(module))
        except ImportError as exc:
            raise InputError(f"{field}: cannot import module {module!r} ({exc})") from None


def resolve(ref: TaskRef, *, field: str = "campaign.task") -> TaskKind:
    """Import ``ref.modules`` and return the registered kind ``ref.kind``."""
    import_modules(ref.modules, field=field)
    try:
        return _REGISTRY[ref.kind]
    except KeyError:
        valid = ", ".join(registered()) or "none registered; name the module as 'package.module:kind'"
        raise InputError(f"{field} = {ref.kind!r}: unknown task kind; valid: {valid}") from None


def check_keys(where: str, given: Mapping[str, Any], allowed: Iterable[str],
               required: Iterable[str] = ()) -> None:
    """Refuse unknown and missing keys, naming them and the valid ones.

    Parameters
    ----------
    where : str
        Prefix for the key in the message, e.g. ``"scene"``.
    given : mapping
        The keys supplied.
    allowed : iterable of str
        Every valid key.
    required : iterable of str
        Keys that must be present (a subset of ``allowed``).
    """
    allowed = list(allowed)
    prefix = f"{where}." if where else ""
    for key in given:
        if key not in allowed:
            raise InputError(f"{prefix}{key}: unknown key; valid: {', '.join(sorted(allowed))}")
    for key in required:
        if key not in given:
            raise InputError(f"{prefix}{key}: missing; required: {', '.join(sorted(required))}")


# --------------------------------------------------------------------------- worker side


def _to_frame(result: Any):
    """A task's return value as a DataFrame with a plain RangeIndex and string columns."""

    if isinstance(result, pd.DataFrame):
        frame = result.reset_index(drop=True)
    elif isinstance(result, Mapping):
        for k, v in result.items():
            if isinstance(v, (list, tuple, dict, set)) or getattr(v, "ndim", 0):
                raise TypeError(f"task result {k!r} is not a scalar ({type(v).__name__}); "
                                "return a pandas.DataFrame for more than one row")
        frame = pd.DataFrame([dict(result)])
    else:
        raise TypeError(f"task returned {type(result).__name__}; valid: pandas.DataFrame or dict of scalars")
    bad = [c for c in frame.columns if not isinstance(c, str)]
    if bad:
        raise TypeError(f"task result column names must be strings, got {bad!r}")
    return frame


def frame_to_parquet(frame, metadata: Mapping | None = None) -> bytes:
    """Serialise a DataFrame to Parquet bytes (pyarrow, no index); ``metadata`` (bytes or str keys and
    values) is added to the schema metadata, beside pandas' own."""

    buf = io.BytesIO()
    table = pa.Table.from_pandas(frame, preserve_index=False)
    if metadata:
        extra = {(k.encode() if isinstance(k, str) else k): (v.encode() if isinstance(v, str) else v)
                 for k, v in metadata.items()}
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), **extra})
    pq.write_table(table, buf)
    return buf.getvalue()


def evaluate(ref: TaskRef, point: dict, seed: int) -> dict:
    """Evaluate one point in whatever process this runs in; never raises for a task error.

    Returns
    -------
    dict
        ``status`` ("ok" or "failed"), ``parquet`` (bytes or None), ``rows``,
        ``error`` and ``traceback`` (str or None), ``wall_s`` (s, the task call
        only), ``host`` and ``pid``.
    """
    out: dict[str, Any] = {"status": "failed", "parquet": None, "rows": 0, "error": None,
                           "traceback": None, "wall_s": 0.0, "host": socket.gethostname(),
                           "pid": os.getpid()}
    try:
        kind = resolve(ref)
        if kind.name not in _WARMED:
            if kind.warmup is not None:
                kind.warmup()
            _WARMED.add(kind.name)
        t0 = time.perf_counter()
        try:
            result = kind.fn(dict(point), int(seed))
        finally:
            out["wall_s"] = time.perf_counter() - t0
        frame = _to_frame(result)
        out["parquet"] = frame_to_parquet(frame)
        out["rows"] = int(len(frame))
        out["status"] = "ok"
    except Exception as exc:  # a failing point is recorded, not raised
        out["error"] = f"{type(exc).__name__}: {exc}"
        out["traceback"] = traceback.format_exc()
    return out
