"""Campaign files: the TOML schema, its validation and its expansion into points.

A campaign file::

    [campaign]
    name = "sdof_demo"                      # names the output files: [A-Za-z0-9._-]
    task = "rig.campaign.sdof:sdof_frf"     # 'package.module:kind', or a kind name
    description = "FRF of a damped oscillator"
    modules = []                            # extra modules to import (they register kinds)
    seed = 2024                             # campaign seed, 0 <= seed < 2**63 (default 0)
    replicates = 1                          # repeated points, each with its own seed
    chain = "force_n"                       # optional: continuation along a swept key (below)

    [scene]                                 # base inputs, passed to every point
    mass_kg = 1.0
    mode_file = "modes.csv"                 # keys ending _file/_path: resolved, must exist

    [sweep]                                 # combined as a product, in file order
    damping_ratio = [0.01, 0.05]            # an explicit list
    frequency_hz = {start = 4.0, stop = 12.0, step = 0.5}           # a range (stop included)
    force_n = [{start = 0.01, stop = 0.16, step = 0.01}, 0.2, 0.3]  # ranges and values
    band = [{f_lo_hz = 5.6, f_hi_hz = 5.9}, {f_lo_hz = 9.9, f_hi_hz = 10.3}]  # bundles

    [fidelity]                              # passed to the task as point["fidelity"]

    [quick]                                 # overrides for --quick
    campaign = {replicates = 1}
    sweep = {frequency_hz = [5.0, 6.0]}

Every table and key of the runner's own schema is checked: an unknown key, an
impossible range or a missing file is an :class:`~sim.errors.InputError`
naming the key.  The task's inputs (``[scene]``, ``[sweep]``, ``[fidelity]``)
are checked by the task's own ``validate`` hook, point by point, before
anything runs (:func:`plan`).

A bundle (a table in a sweep list that is not a range) sets several inputs
together; the table gets a column named for the sweep key with the bundle's
0-based position.

Chains (continuation)
---------------------
With ``chain = "KEY"`` (a swept key of scalars, a task kind registered with ``chains=True``), the
points that differ only in KEY form a chain, in KEY's sweep order (one chain per replicate). A
point runs after the one before it in its chain and is handed that point's result rows as the
reserved input ``previous`` (None for a chain's first point): a study along a level can start each
point from the last one's answer. A point whose predecessor failed fails without running; the
others run as they become ready, so every worker stays busy while there are more chains than
workers.

Point identity
--------------
Each point's *identity* is the canonical form of (task kind, inputs,
fidelity, replicate); numbers are canonical (``1.0`` and ``1`` are the same
input) and a referenced file enters by its SHA-256, not its path.  The point's
seed is derived from the campaign seed and the identity (:func:`derive_seed`),
and its key is a hash of identity and seed (:func:`point_key`); a chained point's identity also
holds the chain's key name and its predecessor's key, so a change upstream reruns the chain from
there on.  Worker count,
executor and output directory never enter, so changing one input
invalidates only the points whose inputs changed.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tmpd.sim.errors import InputError

from .faults import environment_fault
from .tasks import TaskKind, TaskRef, check_keys, import_modules, parse_task_ref, resolve

TOP_KEYS = ("campaign", "scene", "sweep", "fidelity", "quick")
CAMPAIGN_KEYS = ("name", "task", "description", "modules", "seed", "replicates", "chain")
QUICK_KEYS = ("campaign", "scene", "sweep", "fidelity")
QUICK_CAMPAIGN_KEYS = ("replicates",)
RANGE_KEYS = ("start", "stop", "step")
FILE_SUFFIXES = ("_file", "_path")
RESERVED_INPUTS = ("fidelity", "previous", "replicate")
MAX_POINTS = 1_000_000
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


# --------------------------------------------------------------------------- identity


def canonical(value: Any) -> Any:
    """The canonical JSON-able form of an input value (used for keys and comparisons).

    Integral floats become ints (``1.0 == 1``), ``-0.0`` becomes ``0``, mapping
    keys become strings; lists keep their order.
    """
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if math.isfinite(value) and value.is_integer() and abs(value) < 2.0**53:
            return int(value)
        return float(value)
    if isinstance(value, dict):
        return {str(k): canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [canonical(v) for v in value]
    raise InputError(f"value {value!r} of type {type(value).__name__} is not a valid input")


def canonical_json(value: Any) -> str:
    """Canonical JSON text: sorted keys, no whitespace, shortest float repr."""
    return json.dumps(canonical(value), sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def derive_seed(campaign_seed: int, identity: dict) -> int:
    """The point's seed: 63 bits of SHA-256 over the campaign seed and the point identity."""
    digest = hashlib.sha256(f"tmpd-seed\0{int(campaign_seed)}\0{canonical_json(identity)}".encode()).digest()
    return int.from_bytes(digest[:8], "big") >> 1


def point_key(identity: dict, seed: int) -> str:
    """The point's stable key: 24 hex digits of SHA-256 over identity and seed."""
    text = canonical_json({"identity": identity, "seed": int(seed)})
    return hashlib.sha256(text.encode()).hexdigest()[:24]


# --------------------------------------------------------------------------- data classes


@dataclass(frozen=True)
class Point:
    """One campaign point.

    Attributes
    ----------
    index : int
        Position in the campaign's deterministic order (sweep product in file
        order, replicate innermost).
    replicate : int
        0-based replicate number.
    labels : dict
        The swept values of this point (table columns).
    inputs : dict
        Every input passed to the task (scene and swept), files as absolute paths.
    fidelity : dict
        The ``[fidelity]`` table.
    identity : dict
        Canonical identity (task, inputs with files by SHA-256, fidelity, replicate).
    seed : int
        Derived seed, :func:`derive_seed`.
    key : str
        Stable key, :func:`point_key`.
    chained : bool
        The point belongs to a chain (``[campaign] chain``).
    after : str or None
        The key of the point before it in its chain (None for a chain's first point).
    replicate_input : bool
        The task is handed ``"replicate"`` (a kind registered with ``replicates=True``, in a campaign
        with more than one replicate).
    """

    index: int
    replicate: int
    labels: dict
    inputs: dict
    fidelity: dict
    identity: dict
    seed: int
    key: str
    chained: bool = False
    after: str | None = None
    replicate_input: bool = False

    def task_input(self, previous=None) -> dict:
        """The dict handed to the task function: inputs plus ``"fidelity"`` (and, for a chained
        point, ``"previous"``: the predecessor's result rows, None for a chain's first point; for a
        kind registered with ``replicates=True`` in a campaign with more than one replicate,
        ``"replicate"``: the replicate number)."""
        out = {**self.inputs, "fidelity": dict(self.fidelity)}
        if self.chained:
            out["previous"] = previous
        if self.replicate_input:
            out["replicate"] = self.replicate
        return out

    def label(self) -> str:
        """Short text for progress lines, e.g. ``frequency_hz=5.5 force_n=0.1 r=0``."""
        parts = [f"{k}={v}" for k, v in self.labels.items()]
        parts.append(f"r={self.replicate}")
        return " ".join(parts)


@dataclass(frozen=True)
class Campaign:
    """A validated campaign file (with ``[quick]`` applied when asked)."""

    path: Path
    name: str
    description: str
    task: TaskRef
    kind: TaskKind
    seed: int
    replicates: int
    scene: dict
    sweep: dict  # key -> list of values (scalars) or of bundles (dicts)
    fidelity: dict
    quick: bool = False
    bundle_keys: tuple[str, ...] = field(default=())
    chain: str | None = None

    @property
    def table_name(self) -> str:
        """Stem of the assembled table: ``name`` or ``name-quick``."""
        return f"{self.name}-quick" if self.quick else self.name

    def n_points(self) -> int:
        """Number of points (product of sweep lengths times replicates)."""
        n = self.replicates
        for values in self.sweep.values():
            n *= len(values)
        return n


# --------------------------------------------------------------------------- parsing


def _no_datetimes(where: str, value: Any) -> None:
    if isinstance(value, (_dt.date, _dt.time, _dt.datetime)):
        raise InputError(f"{where} = {value!r}: TOML dates and times are not valid inputs")
    if isinstance(value, dict):
        for k, v in value.items():
            _no_datetimes(f"{where}.{k}", v)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _no_datetimes(f"{where}[{i}]", v)


class _Overflowed(float):
    """A TOML float literal too large for a double (``1e999``): read as inf, remembered as written."""

    text = ""

    def __new__(cls, text: str):
        self = super().__new__(cls, "-inf" if text.lstrip().startswith("-") else "inf")
        self.text = text
        return self


def _parse_float(text: str) -> float:
    """``tomllib``'s float parser, except that a finite literal that overflows (``1e999``) is marked
    (:class:`_Overflowed`) so that :func:`_no_overflow` can refuse it naming its key; the literals
    ``inf`` and ``nan`` stay valid inputs."""
    x = float(text)
    if math.isinf(x) and text.lstrip("+-") != "inf":
        return _Overflowed(text)
    return x


def _no_overflow(where: str, value: Any) -> None:
    """Refuse a float literal beyond a double's range and an integer beyond 64 bits (TOML's own range)."""
    if isinstance(value, _Overflowed):
        raise InputError(f"{where} = {value.text}: overflows a float (it would read as inf); "
                         "valid: a finite number, |x| < 1.8e308")
    if isinstance(value, int) and not isinstance(value, bool) and not -2**63 <= value < 2**63:
        raise InputError(f"{where} = {value}: beyond a 64-bit integer; valid: |n| < 2**63")
    if isinstance(value, dict):
        for k, v in value.items():
            _no_overflow(f"{where}.{k}", v)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _no_overflow(f"{where}[{i}]", v)


def _table(doc: dict, key: str, where: str = "") -> dict:
    value = doc.get(key, {})
    name = f"{where}.{key}" if where else key
    if not isinstance(value, dict):
        raise InputError(f"{name} = {value!r}: valid: a table")
    return value


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def range_count(where: str, spec: dict) -> int:
    """The number of values of ``{start, stop, step}`` (checked like :func:`expand_range`, nothing built)."""
    check_keys(where, spec, RANGE_KEYS, required=RANGE_KEYS)
    for k in RANGE_KEYS:
        v = spec[k]
        if not _is_number(v) or (isinstance(v, float) and not math.isfinite(v)):
            raise InputError(f"{where}.{k} = {v!r}: valid: a finite number")
    start, stop, step = spec["start"], spec["stop"], spec["step"]
    if step <= 0:
        raise InputError(f"{where}.step = {step!r}: valid: > 0")
    if stop < start:
        raise InputError(f"{where}.stop = {stop!r} < start = {start!r}: valid: stop >= start")
    if all(isinstance(spec[k], int) for k in RANGE_KEYS):
        return (stop - start) // step + 1
    try:
        span = (stop - start) / step
    except OverflowError:
        span = math.inf
    if not math.isfinite(span):
        raise InputError(f"{where}: (stop - start) / step overflows; valid: at most {MAX_POINTS} values")
    return int(math.floor(span + 1e-9)) + 1


def expand_range(where: str, spec: dict) -> list:
    """Values of ``{start, stop, step}``, stop included (within 1e-9 of a step).

    Integer ``start``, ``stop`` and ``step`` give ints; otherwise floats rounded
    to 12 significant decimals so that ``0.1 + 2*0.1`` reads as ``0.3``.  The count is
    checked against :data:`MAX_POINTS` before any value is built.
    """
    n = range_count(where, spec)
    if n > MAX_POINTS:
        raise InputError(f"{where}: {n} values; valid: at most {MAX_POINTS}")
    start, stop, step = spec["start"], spec["stop"], spec["step"]
    if all(isinstance(spec[k], int) for k in RANGE_KEYS):
        return list(range(start, stop + 1, step))
    return [float(f"{start + i * step:.12g}") for i in range(n)]


def expand_sweep(where: str, spec: Any) -> list:
    """One sweep entry as a list of values, or of bundles (dicts of inputs)."""
    form = "valid: a list of values, a range {start, stop, step}, or a list of ranges, values or tables"
    if isinstance(spec, dict):
        if "start" not in spec and "stop" not in spec and "step" not in spec:
            raise InputError(f"{where} = {spec!r}: a table here must be a range {{start, stop, step}}; {form}")
        return expand_range(where, spec)
    if not isinstance(spec, list):
        raise InputError(f"{where} = {spec!r}: {form}")
    if not spec:
        raise InputError(f"{where} = []: empty; {form}")
    values: list = []
    bundles = [isinstance(item, dict) and not (set(item) & set(RANGE_KEYS)) for item in spec]
    if any(bundles) and not all(bundles):
        raise InputError(f"{where}: mixes tables of inputs with values or ranges; valid: one or the other")
    for i, item in enumerate(spec):
        here = f"{where}[{i}]"
        if isinstance(item, dict):
            if bundles[i]:
                if not item:
                    raise InputError(f"{here} = {{}}: empty table of inputs")
                for k in item:
                    if k in RESERVED_INPUTS:
                        raise InputError(f"{here}.{k}: reserved name; set fidelity in [fidelity]")
                values.append(dict(item))
            else:
                n = range_count(here, item)
                if len(values) + n > MAX_POINTS:
                    raise InputError(f"{where}: {len(values) + n} values or more; valid: at most {MAX_POINTS}")
                values.extend(expand_range(here, item))
        elif isinstance(item, list):
            raise InputError(f"{here} = {item!r}: nested list; {form}")
        else:
            values.append(item)
    if len(values) > MAX_POINTS:
        raise InputError(f"{where}: {len(values)} values; valid: at most {MAX_POINTS}")
    return values


def _merge_quick(doc: dict) -> dict:
    quick = _table(doc, "quick")
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in doc.items() if k != "quick"}
    for section in QUICK_KEYS:
        if section in quick:
            out.setdefault(section, {})
            if not isinstance(out[section], dict):
                raise InputError(f"{section}: valid: a table")
            out[section].update(_table(quick, section, "quick"))
    return out


def _check_quick(doc: dict) -> None:
    quick = _table(doc, "quick")
    check_keys("quick", quick, QUICK_KEYS)
    for section in QUICK_KEYS:
        _table(quick, section, "quick")
    check_keys("quick.campaign", quick.get("campaign", {}), QUICK_CAMPAIGN_KEYS)


def load_campaign(path: str | Path, *, quick: bool = False, replicates: int | None = None) -> Campaign:
    """Read and validate a campaign file; resolve its task kind (importing its modules).

    ``replicates`` (an integer >= 1) overrides the file's ``campaign.replicates`` (after ``[quick]``):
    ``tmpd campaign --replicates N`` and the ensemble of ``tmpd replicate --replicates N``.

    Raises
    ------
    InputError
        Naming the key, for any unknown key, bad value, impossible range,
        missing file, unknown task kind or unimportable module.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh, parse_float=_parse_float)
    except FileNotFoundError:
        raise InputError(f"campaign file {str(path)!r}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"campaign file {str(path)!r}: is a directory") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"campaign file {str(path)!r}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"campaign file {str(path)!r}: not UTF-8 text (byte {exc.start}: {exc.reason}); "
                         "valid: a TOML text file") from None
    except OSError as exc:
        raise environment_fault("reading the campaign file", exc, path) from exc
    check_keys("", doc, TOP_KEYS)
    for k, v in doc.items():
        _no_datetimes(k, v)
        _no_overflow(k, v)
    _check_quick(doc)
    if quick:
        doc = _merge_quick(doc)

    camp = _table(doc, "campaign")
    check_keys("campaign", camp, CAMPAIGN_KEYS, required=("name", "task"))
    name = camp["name"]
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise InputError(f"campaign.name = {name!r}: valid: letters, digits, '.', '_', '-' (used in file names)")
    description = camp.get("description", "")
    if not isinstance(description, str):
        raise InputError(f"campaign.description = {description!r}: valid: a string")
    modules = camp.get("modules", [])
    if isinstance(modules, str):
        modules = [modules]
    if not isinstance(modules, list) or not all(isinstance(m, str) and m for m in modules):
        raise InputError(f"campaign.modules = {modules!r}: valid: a list of module paths")
    seed = camp.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed < 2**63:
        raise InputError(f"campaign.seed = {seed!r}: valid: an integer, 0 <= seed < 2**63")
    if replicates is not None:
        if not isinstance(replicates, int) or isinstance(replicates, bool) or replicates < 1:
            raise InputError(f"--replicates = {replicates!r}: valid: an integer >= 1")
        camp = {**camp, "replicates": replicates}
    replicates = camp.get("replicates", 1)
    if not isinstance(replicates, int) or isinstance(replicates, bool) or replicates < 1:
        raise InputError(f"campaign.replicates = {replicates!r}: valid: an integer >= 1")
    ref = parse_task_ref(camp["task"], modules)
    import_modules(modules, field="campaign.modules")
    kind = resolve(ref)

    scene = dict(_table(doc, "scene"))
    fidelity = dict(_table(doc, "fidelity"))
    for k in RESERVED_INPUTS:
        if k in scene:
            raise InputError(f"scene.{k}: reserved name; " + ("set fidelity in [fidelity]" if k == "fidelity" else
                                                                "the runner sets it"))
    sweep_doc = _table(doc, "sweep")
    sweep: dict[str, list] = {}
    bundle_keys: list[str] = []
    set_by: dict[str, str] = {k: f"scene.{k}" for k in scene}
    for key, spec in sweep_doc.items():
        where = f"sweep.{key}"
        if key in RESERVED_INPUTS:
            raise InputError(f"{where}: reserved name; set fidelity in [fidelity]")
        values = expand_sweep(where, spec)
        if values and isinstance(values[0], dict):
            bundle_keys.append(key)
            names = {k for b in values for k in b}
            if key in names:
                raise InputError(f"{where}: a table of inputs may not set {key!r} itself")
            new = {key} | names
        else:
            new = {key}
        for k in sorted(new):
            if k in set_by:
                raise InputError(f"{where}: sets {k!r}, which {set_by[k]} also sets; set it in one place")
            set_by[k] = where
        sweep[key] = values
        n = replicates * math.prod(len(v) for v in sweep.values())
        if n > MAX_POINTS:  # refused before the next key is expanded, and before any point is
            raise InputError(f"sweep: {n} points up to {where} ({' x '.join(str(len(v)) for v in sweep.values())}"
                             f" x {replicates} replicates); valid: at most {MAX_POINTS}")
    chain = camp.get("chain")
    if chain is not None:
        if not isinstance(chain, str) or chain not in sweep or chain in bundle_keys:
            valid = ", ".join(k for k in sweep if k not in bundle_keys) or "none (no swept key of values)"
            raise InputError(f"campaign.chain = {chain!r}: valid: a swept key of values ({valid})")
        if not kind.chains:
            raise InputError(f"campaign.chain = {chain!r}: task kind {kind.name!r} does not take a "
                             "predecessor's result (registered without chains=True)")
    campaign = Campaign(path=path.resolve(), name=name, description=description, task=ref, kind=kind,
                        seed=seed, replicates=replicates, scene=scene, sweep=sweep, fidelity=fidelity,
                        quick=quick, bundle_keys=tuple(bundle_keys), chain=chain)
    n = campaign.n_points()
    if n > MAX_POINTS:
        raise InputError(f"sweep: {n} points in all; valid: at most {MAX_POINTS}")
    return campaign


# --------------------------------------------------------------------------- points


class _Files:
    """Resolves ``*_file`` / ``*_path`` inputs relative to the campaign file, hashing each once."""

    def __init__(self, base: Path):
        self.base = base
        self._sha: dict[Path, str] = {}

    def resolve(self, where: str, value: Any) -> tuple[Any, Any]:
        """Return (value passed to the task, value entering the identity)."""
        if not isinstance(value, str):
            raise InputError(f"{where} = {value!r}: valid: a file path (string)")
        p = Path(value).expanduser()
        if not p.is_absolute():
            p = self.base / p
        p = p.resolve()
        if not p.is_file():
            raise InputError(f"{where} = {value!r}: file not found (looked for {p})")
        if p not in self._sha:
            h = hashlib.sha256()
            try:
                with open(p, "rb") as fh:
                    for chunk in iter(lambda: fh.read(1 << 20), b""):
                        h.update(chunk)
            except OSError as exc:
                raise environment_fault(f"reading the file of {where}", exc, p) from exc
            self._sha[p] = h.hexdigest()
        return str(p), {"file_sha256": self._sha[p]}


def _is_file_key(key: str) -> bool:
    return key.endswith(FILE_SUFFIXES)


def points(campaign: Campaign) -> list[Point]:
    """Expand the campaign into its points, in deterministic order (no task validation)."""
    files = _Files(campaign.path.parent)
    fixed: dict[str, Any] = {}
    fixed_id: dict[str, Any] = {}
    for k, v in campaign.scene.items():
        if _is_file_key(k):
            fixed[k], fixed_id[k] = files.resolve(f"scene.{k}", v)
        else:
            fixed[k], fixed_id[k] = v, v
    keys = list(campaign.sweep)
    out: list[Point] = []
    fidelity = dict(campaign.fidelity)
    context = canonical(campaign.kind.context()) if campaign.kind.context is not None else None
    last_in_chain: dict = {}  # (the other swept indices, replicate) -> key of the chain's latest point
    chain_at = keys.index(campaign.chain) if campaign.chain is not None else None
    for combo in itertools.product(*(range(len(campaign.sweep[k])) for k in keys)):
        inputs = dict(fixed)
        ident = dict(fixed_id)
        labels: dict[str, Any] = {}
        for key, i in zip(keys, combo):
            value = campaign.sweep[key][i]
            if isinstance(value, dict):
                labels[key] = i
                items = [(k, v, f"sweep.{key}[{i}].{k}") for k, v in value.items()]
            else:
                items = [(key, value, f"sweep.{key}")]
            for k, v, where in items:
                labels[k] = v
                if _is_file_key(k):
                    inputs[k], ident[k] = files.resolve(where, v)  # label keeps the path as written
                else:
                    inputs[k], ident[k] = v, v
        for r in range(campaign.replicates):
            identity = canonical({"task": campaign.kind.name, "inputs": ident, "fidelity": fidelity,
                                  "replicate": r})
            seed = derive_seed(campaign.seed, identity)
            if context is not None:  # the model behind the task: enters the key, not the seed
                identity = {**identity, "context": context}
            after = None
            if chain_at is not None:  # product order: a chain's points come in its key's sweep order
                group = (combo[:chain_at] + combo[chain_at + 1:], r)
                after = last_in_chain.get(group)
                identity = {**identity, "chain": campaign.chain, "after": after}
            key = point_key(identity, seed)
            if chain_at is not None:
                last_in_chain[group] = key
            out.append(Point(index=len(out), replicate=r, labels=dict(labels), inputs=dict(inputs),
                             fidelity=fidelity, identity=identity, seed=seed, key=key,
                             chained=chain_at is not None, after=after,
                             replicate_input=campaign.replicates > 1 and campaign.kind.replicates))
    return out


def _combo(campaign: Campaign, index: int) -> tuple[int, ...]:
    """The sweep positions (one per swept key, in file order) of the point at ``index``."""
    rest = index // campaign.replicates
    out = []
    for key in reversed(list(campaign.sweep)):
        n = len(campaign.sweep[key])
        out.append(rest % n)
        rest //= n
    return tuple(reversed(out))


def check_unique(campaign: Campaign, pts: list[Point]) -> None:
    """Refuse two points with the same key (the same inputs twice: ``[5.0, 5.0]``, ``[5, 5.0]``, two
    files of the same content), naming the sweep key, the value and the positions.

    They would run twice and give duplicate rows (and the executors key their jobs by point key)."""
    seen: dict[str, Point] = {}
    for p in pts:
        q = seen.setdefault(p.key, p)
        if q is p:
            continue
        a, b = _combo(campaign, q.index), _combo(campaign, p.index)
        diff = [(k, i, j) for k, i, j in zip(campaign.sweep, a, b) if i != j]
        if diff:
            k, i, j = diff[0]
            what = (f"sweep.{k}[{i}] = {campaign.sweep[k][i]!r} and sweep.{k}[{j}] = {campaign.sweep[k][j]!r} "
                    "are the same input")
        else:  # pragma: no cover - the replicate enters the key
            what = "the same inputs"
        raise InputError(f"{what}: points {q.index} and {p.index} ({p.label()}) would be the same point, "
                         f"run twice; valid: each value once")


def plan(campaign: Campaign) -> list[Point]:
    """Expand and validate every point with the task's ``validate`` hook, before anything runs.

    Raises
    ------
    InputError
        Two points with the same key (:func:`check_unique`), or the first point the task refuses,
        with the point's position and label.
    """
    pts = points(campaign)
    check_unique(campaign, pts)
    hook = campaign.kind.validate
    if hook is not None:
        for p in pts:
            try:
                hook(p.task_input())
            except InputError as exc:
                raise InputError(f"point {p.index} ({p.label()}): {exc}") from None
    return pts
