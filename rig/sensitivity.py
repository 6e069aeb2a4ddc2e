"""Sensitivity studies: a Morris or Sobol' design over uncertain inputs, run as a campaign (``tmpd sensitivity``).

A study file (``data/sensitivity/*.toml``)::

    [study]
    name = "morris_fig10"        # names the output folder's files
    method = "morris"            # or "sobol"
    trajectories = 4             # morris: trajectories (rows: trajectories x (factors + 1))
    levels = 4                   # morris: grid levels (even)
    base = 8                     # sobol: base sample (rows: base x (factors + 2)), a power of two
    seed = 21                    # the design's seed and the campaign's
    metrics = "fig10"            # the metric set (analysis.sensitivity.METRIC_SETS)

    [scene]                      # scene_peak keys passed to every point (excitation, level, xtol, bed_seed...)
    [fidelity]                   # fidelity overrides of every point

    [factors."particles.density"]
    range = "assumed"            # data/assumed.toml's plausible [min, max] (SI)
    [factors."particles.restitution"]
    lo = 0.86                    # or an explicit range, SI, with its reason
    hi = 0.92
    reason = "..."
    [factors."clamp.rotational_stiffness"]
    range = "assumed"
    scale = "inverse"            # sampled uniformly in 1/value (a compliance; inf allowed at the top)
    [factors."particles.count"]
    lo = 206
    hi = 214
    integer = true
    [factors."fidelity.friction_model"]
    levels = ["coulomb", "mindlin"]

A factor named ``fidelity.KEY`` is a fidelity override (a modelling choice such as the friction law);
``enclosure.inner_size`` is an offset (m) added to all three inner dimensions; any other name is an
input key of ``data/inputs.toml`` or ``data/assumed.toml`` (SI) overriding the calibrated value.

:func:`run_study` writes the design (``design.csv``: the factors' values per row), a campaign file
(``campaign.toml``: one bundle of overrides per distinct row, times the metric set's peak searches) into the
output folder, runs it with the campaign runner (resumable, ``--workers``, ``--scheduler`` on Dask),
then derives each row's metrics (``metrics.csv``) and the indices per metric (``indices.csv``) with
:mod:`analysis.sensitivity`.  Rerunning resumes: stored points are not run again.
"""
from __future__ import annotations

import json
import math
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from tmpd.analysis.jsonio import dumps
from tmpd.analysis.sensitivity import (METRIC_SETS, SIZE, Factor, metric_cases, morris_design, morris_indices, row_metrics,
                                       sobol_design, sobol_indices)
from tmpd.analysis.results import load_campaign_table, table_flags
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.campaign.spec import check_keys
from tmpd.sim.coupled import Fidelity
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import INPUT_SCHEMA, load_inputs
from tmpd.sim.provenance import model_digest

STUDY_KEYS = ("name", "method", "trajectories", "levels", "base", "seed", "metrics", "description", "edge_peaks")
FACTOR_KEYS = ("range", "lo", "hi", "scale", "integer", "levels", "reason")
_DIMS = ("enclosure.inner_length", "enclosure.inner_width", "enclosure.inner_height")


@dataclass(frozen=True)
class StudyFactor:
    """A factor of a study: the design's :class:`analysis.sensitivity.Factor` (``lo``/``hi`` in the
    sampled quantity: the value, or its inverse with ``scale = "inverse"``) and how a sample becomes
    an override."""

    factor: Factor
    scale: str = "linear"
    integer: bool = False
    reason: str = ""

    @property
    def name(self) -> str:
        return self.factor.name

    def value(self, sample):
        """The override value of a sampled design value (SI)."""
        if self.factor.discrete:
            return sample
        v = float(sample)
        if self.scale == "inverse":
            v = math.inf if v == 0 else 1.0 / v
        return int(round(v)) if self.integer else v


@dataclass
class Study:
    """A validated study file."""

    path: Path
    name: str
    method: str
    seed: int
    metrics: str
    factors: list[StudyFactor]
    scene: dict
    fidelity: dict
    trajectories: int = 4
    levels: int = 4
    base: int = 8
    description: str = ""
    edge_peaks: str = "drop"

    def design(self) -> tuple[pd.DataFrame, np.ndarray]:
        """The design (sampled values per row, in the factors' sampled quantities) and its unit coordinates."""
        fs = [f.factor for f in self.factors]
        if self.method == "morris":
            return morris_design(fs, self.trajectories, self.levels, self.seed)
        return sobol_design(fs, self.base, self.seed)

    def overrides(self, row: pd.Series, nominal=None) -> dict:
        """One design row as a scene bundle: ``inputs`` and ``fidelity_overrides`` (SI); ``nominal``: the
        model's inputs (loaded when not given)."""
        inputs, fid = {}, {}
        nominal = nominal if nominal is not None else load_inputs()
        for f in self.factors:
            v = f.value(row[f.name])
            if isinstance(v, np.generic):
                v = v.item()
            if f.name.startswith("fidelity."):
                fid[f.name.split(".", 1)[1]] = v
            elif f.name == SIZE:
                for d in _DIMS:
                    inputs[d] = float(nominal[d]) + v
            else:
                inputs[f.name] = v
        out = {"inputs": inputs}
        if fid:
            out["fidelity_overrides"] = fid
        return out


def _num(where: str, v, integer: bool = False):
    ok = isinstance(v, (int, float)) and not isinstance(v, bool) and (math.isfinite(v) or v == math.inf)
    if not ok or (integer and not float(v).is_integer()):
        raise InputError(f"{where} = {v!r}; valid: {'an integer' if integer else 'a number'}")
    return v


def _factor(name: str, doc: dict, inputs) -> StudyFactor:
    where = f"factors.{name}"
    if not isinstance(doc, dict):
        raise InputError(f"{where} = {doc!r}; valid: a table (range = 'assumed', lo/hi, or levels)")
    check_keys(where, doc, FACTOR_KEYS)
    fid_keys = {f.name for f in Fidelity.__dataclass_fields__.values()}
    if name.startswith("fidelity."):
        if name.split(".", 1)[1] not in fid_keys:
            raise InputError(f"{where}: unknown fidelity key; valid: {', '.join(sorted(fid_keys))}")
    elif name != SIZE and name not in INPUT_SCHEMA:
        raise InputError(f"{where}: unknown input key; valid: an input key, {SIZE} or fidelity.KEY")
    reason = doc.get("reason", "")
    if "levels" in doc:
        levels = doc["levels"]
        if not isinstance(levels, list) or set(doc) - {"levels", "reason"}:
            raise InputError(f"{where}.levels = {levels!r}; valid: a list of choices, without lo/hi/range")
        return StudyFactor(Factor(name, levels=tuple(levels)), reason=reason)
    scale = doc.get("scale", "linear")
    if scale not in ("linear", "inverse"):
        raise InputError(f"{where}.scale = {scale!r}; valid: 'linear' or 'inverse'")
    integer = doc.get("integer", False)
    if not isinstance(integer, bool):
        raise InputError(f"{where}.integer = {integer!r}; valid: true or false")
    if doc.get("range") is not None:
        if doc["range"] != "assumed" or "lo" in doc or "hi" in doc:
            raise InputError(f"{where}.range = {doc['range']!r}; valid: 'assumed' (without lo/hi)")
        e = inputs.entry(name) if name in inputs else None
        if e is None or e.bounds is None:
            raise InputError(f"{where}: range = 'assumed', but {name} has no plausible range in data/assumed.toml")
        lo, hi = e.bounds
        reason = reason or f"data/assumed.toml's plausible range [{lo:g}, {hi:g}] {e.unit}"
    elif "lo" in doc and "hi" in doc:
        lo, hi = _num(f"{where}.lo", doc["lo"], integer), _num(f"{where}.hi", doc["hi"], integer)
    else:
        raise InputError(f"{where}: no range; valid: range = 'assumed', lo and hi (SI), or levels")
    if not lo < hi:
        raise InputError(f"{where}: range [{lo!r}, {hi!r}]; valid: lo < hi")
    if scale == "inverse":
        if lo <= 0:
            raise InputError(f"{where}: scale = 'inverse' with lo = {lo!r}; valid: lo > 0")
        lo, hi = 1.0 / hi, 1.0 / lo
    elif not math.isfinite(hi):
        raise InputError(f"{where}: hi = inf; valid: a finite range (or scale = 'inverse')")
    return StudyFactor(Factor(name, lo=float(lo), hi=float(hi)), scale, integer, reason)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file (module docstring); every error is one line naming the key."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError:
        raise InputError(f"study file {str(path)!r}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"study file {str(path)!r}: is a directory; valid: a study TOML file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"study file {str(path)!r}: not valid TOML text: {exc}") from None
    check_keys("", doc, ("study", "scene", "fidelity", "factors"))
    st = doc.get("study", {})
    check_keys("study", st, STUDY_KEYS, required=("name", "method", "metrics"))
    method = st["method"]
    if method not in ("morris", "sobol"):
        raise InputError(f"study.method = {method!r}; valid: 'morris' or 'sobol'")
    if st["metrics"] not in METRIC_SETS:
        raise InputError(f"study.metrics = {st['metrics']!r}; valid: {', '.join(METRIC_SETS)}")
    seed = st.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed < 2**32:
        raise InputError(f"study.seed = {seed!r}; valid: an integer, 0 <= seed < 2**32")
    for k, lo in (("trajectories", 2), ("levels", 2), ("base", 2)):
        v = st.get(k, 4 if k != "base" else 8)
        if not isinstance(v, int) or isinstance(v, bool) or v < lo:
            raise InputError(f"study.{k} = {v!r}; valid: an integer >= {lo}")
    edge = st.get("edge_peaks", "drop")
    if edge not in ("drop", "keep"):
        raise InputError(f"study.edge_peaks = {edge!r}; valid: 'drop' (a search whose peak is at its band's edge "
                         "gives no value) or 'keep' (its best run: a lower bound of the peak)")
    inputs = load_inputs()
    facs = doc.get("factors", {})
    if not isinstance(facs, dict) or len(facs) < 2:
        raise InputError(f"factors: {len(facs) if isinstance(facs, dict) else facs!r}; valid: two or more factor tables")
    factors = [_factor(n, d, inputs) for n, d in facs.items()]
    for sec in ("scene", "fidelity"):
        if not isinstance(doc.get(sec, {}), dict):
            raise InputError(f"{sec}: valid: a table")
    study = Study(path=path.resolve(), name=st["name"], method=method, seed=seed, metrics=st["metrics"],
                  factors=factors, scene=dict(doc.get("scene", {})), fidelity=dict(doc.get("fidelity", {})),
                  trajectories=st.get("trajectories", 4), levels=st.get("levels", 4), base=st.get("base", 8),
                  description=st.get("description", ""), edge_peaks=edge)
    study.design()  # the design's own checks (levels even, base a power of two), before anything runs
    return study


# ----------------------------------------------------------------------------------------- TOML out
def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            raise InputError("a study override is NaN; valid: a number")
        return "inf" if v == math.inf else ("-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml(x)}" for k, x in v.items()) + "}"
    raise InputError(f"a study override {v!r}: valid: a number, string, boolean, list or table")


def unique_rows(study: Study, design: pd.DataFrame) -> tuple[list[dict], list[int]]:
    """The design's distinct rows as scene bundles, and each design row's position among them (a Morris
    design can visit a point twice: one trajectory's end another's start; it runs once)."""
    bundles, index, where = [], {}, []
    nominal = load_inputs()
    for _, r in design.iterrows():
        b = study.overrides(r, nominal)
        k = _toml(b)
        if k not in index:
            index[k] = len(bundles)
            bundles.append(b)
        where.append(index[k])
    return bundles, where


def campaign_text(study: Study, design: pd.DataFrame, bundles: list[dict]) -> str:
    """The campaign file of a study: a ``row`` bundle per distinct design row (``bundles``, from
    :func:`unique_rows`), times the metric set's cases."""
    lines = [f"# generated by tmpd sensitivity from {study.path.name}: {study.method} design, "
             f"{len(design)} rows ({len(bundles)} distinct) x {len(metric_cases(study.metrics))} peak searches",
             "[campaign]", f"name = {_toml(study.name)}", 'task = "rig.scenes:scene_peak"', f"seed = {study.seed}",
             "", "[scene]"]
    lines += [f"{k} = {_toml(v)}" for k, v in study.scene.items()]
    lines += ["", "[sweep]", "row = ["]
    lines += [f"    {_toml(b)}," for b in bundles]
    lines += ["]", "case = ["] + [f"    {_toml(c)}," for c in metric_cases(study.metrics)] + ["]", "", "[fidelity]"]
    lines += [f"{k} = {_toml(v)}" for k, v in study.fidelity.items()]
    return "\n".join(lines) + "\n"


@dataclass
class StudyResult:
    """What :func:`run_study` did: the campaign summary, the metrics per row and the indices per metric."""

    study: Study
    out: Path
    rows: int
    campaign: dict
    metrics: pd.DataFrame | None = None
    indices: pd.DataFrame | None = None
    missing: dict = field(default_factory=dict)
    wall_s: float = 0.0
    flags: list = field(default_factory=list)  # the stored table's flags (stale, incomplete, ...), text
    edge_searches: int = 0  # searches whose peak is at their band's edge (kept as lower bounds, or dropped)
    span_s: float = math.nan  # s, the stored points' first start to last finish (their manifests)

    def to_dict(self) -> dict:
        return {"study": self.study.name, "file": str(self.study.path), "method": self.study.method,
                "trajectories": self.study.trajectories, "levels": self.study.levels, "base": self.study.base,
                "seed": self.study.seed,
                "metrics_set": self.study.metrics, "out": str(self.out), "factors": [
                    {"name": f.name, "lo": None if f.factor.discrete else f.factor.lo,
                     "hi": None if f.factor.discrete else f.factor.hi, "scale": f.scale,
                     "levels": list(f.factor.levels) or None, "reason": f.reason} for f in self.study.factors],
                "rows": self.rows, "campaign": self.campaign,
                "indices": None if self.indices is None else self.indices.to_dict(orient="records"),
                "missing": self.missing, "wall_s": self.wall_s, "flags": self.flags,
                "edge_peaks": self.study.edge_peaks, "edge_searches": self.edge_searches,
                "span_s": None if math.isnan(self.span_s) else self.span_s}


def run_study(path: str | Path, out: str | Path | None = None, workers: int | None = None,
              scheduler: str | None = None, dry_run: bool = False, stream=None, stored: bool = False) -> StudyResult:
    """Run (or resume) a study (module docstring) into ``out`` (default ``results/<name>``).

    ``stored``: run nothing; derive the metrics and indices from the stored table as it is, its
    flags (a table computed by another model is ``stale``) kept in the result and printed."""
    t0 = time.monotonic()
    stream = stream if stream is not None else sys.stderr
    study = load_study(path)
    design, unit = study.design()
    out = Path(out) if out is not None else Path.cwd() / "results" / study.name
    out.mkdir(parents=True, exist_ok=True)
    shown = design.copy()
    for f in study.factors:
        shown[f.name] = [f.value(v) for v in design[f.name]]
    bundles, where = unique_rows(study, design)
    shown.insert(0, "row", range(len(design)))
    shown.insert(1, "point_row", where)
    shown.to_csv(out / "design.csv", index=False)
    cfile = out / "campaign.toml"
    cfile.write_text(campaign_text(study, design, bundles))
    table_path = out / f"{study.name}.parquet"
    if stored:
        if not table_path.is_file():
            raise InputError(f"--stored: no table {table_path}; valid: a folder where this study ran "
                             f"(tmpd sensitivity {path} --out {out})")
        n = len(pd.read_parquet(table_path, columns=["key"]))
        res = StudyResult(study, out.resolve(), len(design), {"total": n, "skipped": n, "run": 0, "failed": 0,
                                                                "table": str(table_path)})
    else:
        summary = run_campaign(cfile, workers=workers, scheduler=scheduler, out=out, stream=stream, dry_run=dry_run)
        res = StudyResult(study, out.resolve(), len(design), summary.to_dict())
        table_path = Path(summary.table) if summary.table else None
    if not dry_run and table_path is not None and table_path.is_file():
        t = load_campaign_table(table_path, study.name, lambda _n: cfile)
        res.flags = [f.text for f in table_flags(t, model_digest())]
        res.span_s = float(t.span_s)
        table = t.frame
        distinct = row_metrics(table, study.metrics, max(where) + 1, keep_edge=study.edge_peaks == "keep")
        res.edge_searches = int(distinct["edge_searches"].sum())  # each distinct point's searches once
        metrics = distinct.drop(columns="edge_searches").iloc[where].reset_index(drop=True)
        metrics["row"] = np.arange(len(design))
        metrics.to_csv(out / "metrics.csv", index=False)
        res.metrics = metrics
        parts = []
        fs = [f.factor for f in study.factors]
        for m in metrics.columns.drop("row"):
            y = metrics[m].to_numpy(float)
            bad = int((~np.isfinite(y)).sum())
            if bad:
                res.missing[m] = f"{bad} of {len(y)} rows without a value (failed or unbracketed points)"
                continue
            idx = (morris_indices(fs, unit, y, study.levels, study.seed) if study.method == "morris"
                   else sobol_indices(fs, y, study.seed))
            idx.insert(0, "metric", m)
            parts.append(idx)
        if parts:
            res.indices = pd.concat(parts, ignore_index=True)
            res.indices.to_csv(out / "indices.csv", index=False)
    res.wall_s = time.monotonic() - t0
    (out / "study.json").write_text(dumps(res.to_dict()))
    return res
