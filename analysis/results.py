r"""The stored results the report reads: campaign tables, their manifests, ``check.json``, the benchmarks.

Everything here reads files and nothing else: no derivation beyond putting a table in shape
(the ``mode`` column of a peak search), no simulation.  The report
(:mod:`analysis.report`) loads with these functions, :mod:`analysis.derived` derives from
what they return, and the pages (:mod:`analysis.figures`) draw.

A campaign is found in any of the result directories as ``DIR/<name>/<name>.parquet`` (or
``<name>-quick.parquet``), or ``DIR/<name>.parquet`` when ``DIR`` is the campaign's own folder.
A table that cannot be read, lacks a column of :data:`REQUIRED` or whose provenance record names
another campaign is *unusable* (:attr:`ResultSet.failed`, with why); every usable one carries its
provenance record (the Parquet schema metadata under ``b"tmpd"``, written by the campaign runner)
and :func:`table_flags`, what the reader must know about it: incomplete, stale (computed by another
model, :func:`tmpd.sim.provenance.model_digest`), renamed, points flagged by their ``validity``
column, or no provenance record at all.
The project's own files read here: ``data/campaigns/<name>.toml`` (the campaign specs),
``data/fidelity.toml`` (the full-fidelity defaults), ``data/calibrated.toml`` (the calibration
readings), ``data/paper_results.toml`` (the paper's numbers) and the CI bounds file.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import pandas as pd
import pyarrow.parquet as pq

from tmpd.analysis.bounds import load_bounds
from tmpd.sim.coupled import Fidelity
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import data_dir, load_results
from tmpd.sim.provenance import model_digest

#: campaign name -> what it replicates; the order of the report
CAMPAIGNS: dict[str, str] = {
    "sec3": "Sec. 3 rig campaign (Figs. 7-9): shaker, sine controller, base excitation",
    "sec3_sweep": "Sec. 3 swept sine at three rates beside the stepped sine, G = 0.30 m/s^2",
    "fig10": "Fig. 10: frequency responses of the four configurations, A = 0.11 N",
    "fig11": "Fig. 11: suppression ratio per force level, modes 1 and 2",
    "table3": "Table 3, Figs. 12-13: energies over the first 10 s at the response peaks",
    "fig14": "Fig. 14, Table 4: enclosure aspect ratio at constant volume and width",
    "table4": "Table 4: energies over the first 10 s at the TMPD's peaks per aspect ratio, 0.24 N",
    "fig15": "Fig. 15: volumetric filling ratio through the enclosure height",
}

#: campaigns the report uses when stored and does not miss when not: the ensembles of "How sure"
OPTIONAL: dict[str, str] = {
    "ensemble_fig10": "Fig. 10's peaks at 0.11 N over independent packings (the headline numbers' intervals)",
    "attribution_fig10": "Fig. 10's PD and TMPD peaks at 0.11 N at the particle-side extreme and per modelling choice",
}

#: campaign name -> the columns its pages and derivations read (checked when the table is loaded; ``mode``
#: is made from ``band`` or ``band_low``/``band_high`` by :func:`mode_column`)
REQUIRED: dict[str, tuple[str, ...]] = {
    "sec3": ("config", "level", "frequency", "rms_accel_abs"),
    "sec3_sweep": ("config", "level", "frequency", "rms_accel_abs", "sweep_rate"),
    "fig10": ("config", "frequency", "amplitude"),
    "fig11": ("config", "level", "mode", "peak_amplitude", "peak_frequency"),
    "table3": ("config", "level", "mode", "work_external", "energy_primary"),
    "fig14": ("config", "level", "mode", "gamma", "peak_amplitude", "peak_frequency"),
    "table4": ("config", "level", "mode", "gamma", "peak_amplitude", "peak_frequency"),
    "fig15": ("config", "level", "mode", "fill_ratio", "peak_amplitude", "peak_frequency"),
}
#: the ``format`` of the provenance record a campaign table carries (rig/campaign/store.py writes it)
PROVENANCE_FORMAT = "tmpd.campaign.table/1"
#: the parts of :func:`tmpd.sim.provenance.model_digest` a table's record is checked against, in words
MODEL_PARTS = {"data": "data files", "sim": "simulator sources"}

#: the speed-vs-error benchmarks the report's bench page reads, by result-folder name, with the command
#: that produces each: the general one, the adaptive-step one, and the time-step policy the default DEM
#: step was chosen by (data/fidelity.toml); the first stored wins, in this order
BENCHMARKS = {"bench_accuracy": "tmpd bench accuracy --quick",
              "bench_adaptive": "tmpd bench accuracy --campaign data/campaigns/bench_adaptive.toml --quick",
              "bench_dtpolicy": "tmpd bench accuracy --campaign data/campaigns/bench_dtpolicy.toml --quick"}


def _project_root() -> Path:
    return Path(__file__).resolve().parent.parent


def reference_dir() -> Path:
    """The shipped reference's folder (``data/reference/``, or ``$TMPD_DATA_DIR/reference/``;
    :mod:`rig.reference` writes it)."""
    return data_dir() / "reference"


def load_reference_info(dirs: Sequence[Path]) -> dict | None:
    """The first ``reference.json`` in ``dirs`` (a shipped reference's record: when, commit, machine,
    fidelity, the replicate's summary), or None; one that does not parse is ``{"problem": why}``."""
    for d in dirs:
        p = Path(d) / "reference.json"
        if p.is_file():
            try:
                doc = json.loads(p.read_text())
            except (OSError, ValueError) as exc:
                return {"problem": f"{p} does not parse ({exc})", "path": str(p)}
            if not isinstance(doc, dict):
                return {"problem": f"{p} is not a JSON object", "path": str(p)}
            return {**doc, "path": str(p)}
    return None


def campaign_file(name: str) -> Path:
    """``data/campaigns/<name>.toml`` of the project."""
    return _project_root() / "data" / "campaigns" / f"{name}.toml"


def campaign_command(name: str, quick: bool = True) -> str:
    """The command that produces a campaign's table."""
    return f"tmpd campaign data/campaigns/{name}.toml{' --quick' if quick else ''}"


# ----------------------------------------------------------------------------------------- campaign tables
class TableError(ValueError):
    """A stored table the report cannot use: unreadable, lacking a column it needs, or another campaign's."""


@dataclass(frozen=True)
class Flag:
    """What the reader must know about a usable table.

    ``level`` is ``"bad"`` (drawn red: incomplete, stale, renamed, flagged points, an unreadable
    provenance record) or ``"unknown"`` (drawn amber: no provenance record, so nothing can be
    checked); ``details`` are lines for the page notes (the flagged points, the hashes)."""

    kind: str  # incomplete, stale, renamed, validity, provenance, no_provenance
    level: str
    text: str
    details: tuple = ()

    def to_dict(self) -> dict:
        return {"kind": self.kind, "level": self.level, "text": self.text, "details": list(self.details)}


@dataclass
class CampaignTable:
    """One stored campaign table and what the report needs to know about it."""

    name: str
    path: Path
    quick: bool
    frame: Any  # pandas.DataFrame, every row of the table
    spec: dict | None = None  # the campaign TOML, if the project has it
    commits: list = field(default_factory=list)  # code versions that produced the points
    span_s: float = math.nan  # s, first point's start to last point's finish (the manifests)
    provenance: dict | None = None  # the table's provenance record (schema metadata b"tmpd"), None without one
    provenance_problem: str = ""  # why a record that is present cannot be used ('' if none)
    flags: list = field(default_factory=list)  # Flag, from table_flags (set by load_results_dirs)

    @property
    def runs(self):
        """One row per point: the last cycle of a history table, else the rows themselves."""
        df = self.frame
        if "cycle" in df.columns and "key" in df.columns:
            df = df.sort_values(["key", "cycle"], kind="mergesort").groupby("key", sort=False).tail(1)
            df = df.sort_values("point" if "point" in df.columns else "key", kind="mergesort")
        return df.reset_index(drop=True)

    @property
    def n_points(self) -> int:
        return int(self.frame["key"].nunique()) if "key" in self.frame.columns else len(self.frame)

    @property
    def compute_s(self) -> float:
        """Summed wall time of every stored point (s): the peak search's (``wall_time_search``) or the
        Sec. 3 run's (``run_wall_s``) whole time where there is one, else the run's ``wall_time``."""
        df = self.frame
        col = next((c for c in ("wall_time_search", "run_wall_s", "wall_time") if c in df.columns), None)
        if col is None:
            return float("nan")
        if "key" in df.columns:  # one value per point, whatever its number of rows
            return float(df.groupby("key", sort=False)[col].first().fillna(0.0).sum())
        return float(df[col].fillna(0.0).sum())

    @property
    def seed(self):
        return (self.spec or {}).get("campaign", {}).get("seed")

    def fidelity(self) -> dict:
        """``{setting: sorted distinct values}`` from the ``fidelity_*`` columns."""
        out = {}
        for c in self.frame.columns:
            if c.startswith("fidelity_"):
                vals = sorted({_plain(v) for v in self.frame[c].dropna()})
                out[c[len("fidelity_"):]] = vals
        return out

    def dem_runs(self):
        r = self.runs
        if "method" in r.columns:
            return r[r["method"] == "coupled_dem"]
        return r.iloc[0:0]


def _plain(v):
    return v.item() if hasattr(v, "item") else v


def find_table(dirs: Sequence[Path], name: str, prefer_quick: bool = False) -> tuple[Path | None, list[str]]:
    """The stored table of campaign ``name`` in ``dirs``; also where point files were seen."""
    stems = [f"{name}-quick", name] if prefer_quick else [name, f"{name}-quick"]
    seen = []
    for stem in stems:
        for d in dirs:
            for p in (d / name / f"{stem}.parquet", d / f"{stem}.parquet"):
                if p.is_file():
                    return p, seen
    for d in dirs:
        for pts in (d / name / "points", d / "points" if d.name == name else None):
            if pts is not None and pts.is_dir():
                n = len(list(pts.glob("*.parquet")))
                if n:
                    seen.append(f"{n} point files in {pts}")
    return None, seen


def point_manifests(path: Path, keys) -> dict[str, dict]:
    """The point manifests of the table at ``path``, by key (``keys`` in order, those found): each
    ``points/<key>.json`` beside it, or, in a shipped reference, its ``manifests.json`` (rig.reference)."""
    pts = path.parent / "points"
    if not pts.is_dir() and (path.parent / "manifests.json").is_file():
        try:
            compact = json.loads((path.parent / "manifests.json").read_text())
        except (OSError, ValueError):
            return {}
        return {k: compact[k] for k in dict.fromkeys(keys) if isinstance(compact.get(k), dict)}
    out = {}
    for k in dict.fromkeys(keys):
        try:
            out[k] = json.loads((pts / f"{k}.json").read_text())
        except (OSError, ValueError):
            continue
    return out


def _manifests(path: Path, keys) -> tuple[list, float]:
    """From the point manifests (:func:`point_manifests`): the distinct code versions that produced the
    points, and the span (s) from the first point's start (its finish less its wall time) to the
    last one's finish, the campaign's elapsed time if it ran in one go (a resumed one's includes
    its pauses); nan without manifests."""
    out, starts, ends = {}, [], []
    for doc in point_manifests(path, keys).values():
        cv = doc.get("code_version") or {}
        tag = (cv.get("git_commit") or "unknown")[:10] + ("+dirty" if cv.get("git_dirty") else "")
        out[tag] = out.get(tag, 0) + 1
        try:
            end = _dt.datetime.fromisoformat(doc["finished_utc"]).timestamp()
            starts.append(end - float(doc.get("wall_s") or 0.0))
            ends.append(end)
        except (KeyError, TypeError, ValueError):
            pass
    span = max(ends) - min(starts) if ends else math.nan
    return [{"commit": k, "points": v} for k, v in out.items()], span


def read_provenance(path: Path) -> tuple[dict | None, str]:
    """The provenance record of the table at ``path`` (its Parquet schema metadata under ``b"tmpd"``):
    ``(record, '')``, ``(None, '')`` without one, or ``(None, why)`` for a record that does not parse
    or has another format.  Raises :class:`TableError` if the file is not a readable Parquet file."""
    try:
        meta = pq.read_schema(path).metadata or {}
    except Exception as exc:  # noqa: BLE001 - pyarrow raises several kinds for a damaged file
        raise TableError(f"{path} cannot be read as a Parquet table ({type(exc).__name__}: {exc}); "
                         "it is damaged or was cut short") from exc
    raw = meta.get(b"tmpd")
    if raw is None:
        return None, ""
    try:
        doc = json.loads(raw)
    except ValueError as exc:
        return None, f"provenance record unreadable ({exc})"
    if not isinstance(doc, dict) or doc.get("format") != PROVENANCE_FORMAT:
        fmt = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        return None, f"provenance record of unknown format {fmt!r} (expected {PROVENANCE_FORMAT!r})"
    return doc, ""


def load_campaign_table(path: Path, name: str, spec_file: Callable[[str], Path] = campaign_file) -> CampaignTable:
    """The table at ``path`` with its provenance record, campaign spec (``spec_file(name)``, if it exists)
    and manifests.

    Raises :class:`TableError` (the file and what is wrong) when the file cannot be read, when its
    provenance record says it is another campaign's table, or when it lacks a column of
    :data:`REQUIRED` (``name``'s pages read them).
    """
    record, problem = read_provenance(path)
    if record is not None and record.get("campaign") not in (None, name):
        raise TableError(f"{path} holds campaign {record['campaign']}'s table (its provenance record: campaign "
                         f"{record['campaign']!r}, table {record.get('table')!r}), not {name}'s; refused")
    try:
        frame = pd.read_parquet(path)
    except Exception as exc:  # noqa: BLE001 - as read_provenance
        raise TableError(f"{path} cannot be read as a Parquet table ({type(exc).__name__}: {exc})") from exc
    spec = None
    f = spec_file(name)
    if f.is_file():
        try:
            spec = tomllib.loads(f.read_text())
        except tomllib.TOMLDecodeError:
            spec = None
    quick = path.stem.endswith("-quick")
    if record is not None and isinstance(record.get("quick"), bool):
        quick = record["quick"]  # what the runner wrote, whatever the file is called now
    commits, span = _manifests(path, frame["key"]) if "key" in frame.columns else ([], math.nan)
    t = CampaignTable(name, path, quick, frame, spec, commits, span, record, problem)
    if len(frame) and ("band" in frame.columns or "band_low" in frame.columns):
        t.frame = frame.assign(mode=mode_column(frame))
    lack = [c for c in REQUIRED.get(name, ()) if c not in t.frame.columns]
    if len(frame) and lack:
        how = " (made from the band column)" if "mode" in lack else ""
        raise TableError(f"{path} lacks the column{'s' if len(lack) > 1 else ''} {', '.join(lack)}{how} that the "
                         f"{name} pages need (it has {len(frame.columns)}: {', '.join(map(str, frame.columns[:12]))}"
                         f"{', ...' if len(frame.columns) > 12 else ''}); it is not a {name} result table, or one "
                         "written by an older runner")
    return t


def table_flags(t: CampaignTable, model: dict | None) -> list[Flag]:
    """Everything the reader must know about table ``t`` (the one place a table's flags are made).

    ``model`` is the current :func:`tmpd.sim.provenance.model_digest`; a record's ``context`` whose
    ``data`` or ``sim`` differ from it marks the table stale (the ``task`` part
    cannot be checked from here).  A table that carries a ``validity`` column and has a point
    whose value is neither empty nor ``"ok"`` is flagged with that count and the first reason.
    """
    out: list[Flag] = []
    rec = t.provenance
    if t.provenance_problem:
        out.append(Flag("provenance", "bad", t.provenance_problem + ": cannot tell whether it is current"))
    elif rec is None:
        out.append(Flag("no_provenance", "unknown", "no provenance record: cannot tell whether it is current"))
    else:
        n, total = rec.get("points_ok"), rec.get("points_total")
        if rec.get("complete") is False:
            out.append(Flag("incomplete", "bad", f"incomplete: {n} of {total} points"))
        if rec.get("table") not in (None, t.path.stem):
            out.append(Flag("renamed", "bad", f"renamed: written as {rec['table']}.parquet, stored as {t.path.name}"))
        ctx = rec.get("context")
        if isinstance(ctx, dict) and model:
            changed = [k for k in MODEL_PARTS if ctx.get(k) is not None and ctx.get(k) != model.get(k)]
            if changed:
                out.append(Flag("stale", "bad", "stale: computed by another model ("
                                + ", ".join(f"{k}: {MODEL_PARTS[k]}" for k in changed) + " changed)",
                                tuple(f"{k}: table {ctx[k]}, now {model.get(k)}" for k in changed)))
    if "validity" in t.frame.columns:
        df = t.frame
        v = df["validity"]
        bad = df[v.notna() & (v.astype(str).str.strip() != "") & (v.astype(str) != "ok")]
        if "key" in bad.columns:
            bad = bad.drop_duplicates("key")
        if len(bad):
            first = str(bad["validity"].iloc[0])
            cols = [c for c in ("config", "base", "level", "mode", "frequency", "gamma", "fill_ratio") if c in bad.columns]
            rows = tuple("validity: " + ", ".join(f"{c}={_plain(r[c])}" for c in cols if not _isna(r[c]))
                         + f": {r['validity']}" for _, r in bad.iterrows())
            out.append(Flag("validity", "bad", f"{len(bad)} of {t.n_points} points flagged by their validity "
                            f"check (first: {first})", rows))
    return out


def _isna(v) -> bool:
    try:
        return bool(pd.isna(v))
    except (TypeError, ValueError):
        return False


def mode_column(df) -> list:
    """The mode a peak-search row sits on: its band's ``mode``, else from the band's centre.

    The campaign table keeps the swept ``band`` (a dict, or its text where kinds were mixed);
    a band without a mode (explicit ``low``/``high``, in Hz) is mode 1 below 8 Hz, else mode 2
    (the integrated system's first two modes lie near 5.7–7.2 Hz and 10 Hz).
    """
    out = []
    for i in range(len(df)):
        m = None
        if "band" in df.columns:
            b = df["band"].iloc[i]
            if isinstance(b, dict) and b.get("mode") is not None:
                m = int(b["mode"])
            elif isinstance(b, str):
                hit = re.search(r"mode\W+(\d+)", b)
                m = int(hit.group(1)) if hit else None
        if m is None and "band_low" in df.columns:
            mid = 0.5 * (float(df["band_low"].iloc[i]) + float(df["band_high"].iloc[i]))
            m = 1 if mid < 8.0 else 2
        out.append(m if m is not None else 1)
    return out


@dataclass
class Unusable:
    """A stored campaign table the report cannot use: the file and what is wrong with it."""

    path: Path
    why: str


@dataclass
class ResultSet:
    """The campaign tables found in the result directories, what is missing and what is unusable."""

    dirs: list[Path]
    tables: dict[str, CampaignTable]
    missing: dict[str, str]  # name -> why (what was seen instead)
    bench: list[Path]  # the BENCHMARKS' files or folders (results/bench_accuracy*, ...)
    failed: dict[str, Unusable] = field(default_factory=dict)  # name -> the stored table that cannot be used
    model: dict = field(default_factory=dict)  # the current model_digest() the tables were checked against
    studies: list = field(default_factory=list)  # StoredStudy: the sensitivity studies found (load_studies)
    reference: dict | None = None  # reference.json of a shipped reference among the dirs (load_reference_info)

    def get(self, name: str) -> CampaignTable | None:
        return self.tables.get(name)

    def command(self, name: str) -> str:
        """The command that produces campaign ``name``'s table here: its quick campaign, or, in a shipped
        reference, its full campaign and then ``tmpd reference``."""
        if self.reference:
            return campaign_command(name, quick=False) + " --out results/" + name + ", then tmpd reference results"
        return campaign_command(name)

    def absent(self, name: str) -> str:
        """Why campaign ``name`` has no usable table, with the command that produces it."""
        if name in self.failed:
            return f"campaign {name}'s table is unusable: {self.failed[name].why}; rerun {self.command(name)}"
        return f"campaign {name} missing: {self.command(name)}"


def load_results_dirs(dirs: Sequence[str | Path], prefer_quick: bool = False,
                      spec_file: Callable[[str], Path] = campaign_file, model: dict | None = None) -> ResultSet:
    """Find every replica campaign's table in ``dirs`` (the first directory that has it wins).

    ``spec_file`` maps a campaign name to its TOML (default: the project's ``data/campaigns/``);
    ``model`` is what the tables' provenance is checked against (default: the current
    :func:`tmpd.sim.provenance.model_digest`).  A table that cannot be used is in
    :attr:`ResultSet.failed` (the report goes on without it); every usable one has its
    :func:`table_flags`.
    """
    paths = [Path(d) for d in dirs]
    bad = [str(p) for p in paths if not p.is_dir()]
    if bad:
        raise InputError(f"results directory {bad[0]!r} does not exist; valid: a folder holding "
                         f"campaign results (tmpd campaign ... --out DIR, or results/)")
    model = model_digest() if model is None else model
    tables, missing, failed = {}, {}, {}
    for name in (*CAMPAIGNS, *OPTIONAL):
        p, seen = find_table(paths, name, prefer_quick)
        if p is None and name in OPTIONAL:
            continue
        if p is None:
            why = "no table " + " or ".join(f"{name}{s}.parquet" for s in ("", "-quick"))
            if seen:
                why += "; " + "; ".join(seen) + " (campaign unfinished or still running)"
            if not spec_file(name).is_file():
                why += f"; data/campaigns/{name}.toml does not exist yet"
            missing[name] = why
        else:
            try:
                t = load_campaign_table(p, name, spec_file)
                if len(t.frame):
                    t.flags = table_flags(t, model)
            except TableError as exc:
                failed[name] = Unusable(p, str(exc))
                continue
            except Exception as exc:  # noqa: BLE001 - one odd table must not stop the report
                failed[name] = Unusable(p, f"{p} could not be loaded ({type(exc).__name__}: {exc})")
                continue
            if len(t.frame) == 0:
                missing[name] = (f"{p} holds no result rows (every point failed: see the manifests in "
                                 f"{p.parent / 'points'}); rerun the campaign")
            else:
                tables[name] = t
    bench = list(dict.fromkeys(q for name in BENCHMARKS for d in paths for q in sorted(d.glob(f"{name}*"))))
    return ResultSet(paths, tables, missing, bench, failed, model, load_studies(paths), load_reference_info(paths))


# ----------------------------------------------------------------------------------------- sensitivity studies
@dataclass
class StoredStudy:
    """A sensitivity study's stored results (``tmpd sensitivity``'s folder: study.json, indices.csv,
    metrics.csv, design.csv)."""

    path: Path
    doc: dict
    indices: Any  # pandas.DataFrame (None if not stored: the study's campaign did not finish)
    metrics: Any
    design: Any
    mtime: str = ""


def load_studies(paths: Sequence[Path]) -> list[StoredStudy]:
    """Every readable ``study.json`` one level below the result directories (or in them), in order;
    an unreadable one is skipped."""
    out, seen = [], set()
    for d in paths:
        for f in [*sorted(d.glob("*/study.json")), *sorted(d.glob("study.json"))]:
            try:
                doc = json.loads(f.read_text())
                name = doc["study"]
            except (OSError, ValueError, KeyError, TypeError):
                continue
            if name in seen:
                continue
            seen.add(name)
            csv = [_read_csv(f.with_name(n)) for n in ("indices.csv", "metrics.csv", "design.csv")]
            mtime = _dt.datetime.fromtimestamp(f.stat().st_mtime, _dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
            out.append(StoredStudy(f.parent, doc, *csv, mtime))
    return out


def _read_csv(path: Path):
    try:
        return pd.read_csv(path) if path.is_file() else None
    except Exception:  # noqa: BLE001 - a damaged csv is as good as none
        return None


# ----------------------------------------------------------------------------------------- benchmarks
@dataclass
class BenchFiles:
    """What the benchmark folders hold: the first ``accuracy_summary.csv`` (with its ``accuracy.csv``)
    or else every readable campaign table of a :data:`BENCHMARKS` name, in order."""

    first: Path | None  # the first file found (the page names it when nothing is usable)
    summary_csv: Path | None = None
    summary: Any = None  # pandas.DataFrame of accuracy_summary.csv
    per: Any = None  # pandas.DataFrame of accuracy.csv, if stored
    tables: list = field(default_factory=list)  # [(path, pandas.DataFrame)] of the stored parquet tables


def load_bench(paths: Sequence[Path]) -> BenchFiles:
    """Read the speed-vs-error benchmark files under ``paths`` (files or folders)."""
    files = []
    for p in paths:
        files += sorted(p.rglob("*")) if p.is_dir() else [p]
    out = BenchFiles(files[0] if files else None)
    summ = [f for f in files if f.name == "accuracy_summary.csv"]
    if summ:
        per = summ[0].with_name("accuracy.csv")
        out.summary_csv, out.summary = summ[0], pd.read_csv(summ[0])
        out.per = pd.read_csv(per) if per.exists() else None
        return out
    for f in files:
        if f.suffix == ".parquet" and f.name.startswith(tuple(BENCHMARKS)):
            try:
                out.tables.append((f, pd.read_parquet(f)))
            except Exception:  # noqa: BLE001 - an unreadable table is skipped, as one that does not analyse
                continue
    return out


# ----------------------------------------------------------------------------------------- check.json, bounds
@dataclass
class StoredCheck:
    """The first ``check.json`` in the result directories (``tmpd check --json``, or ``tmpd replicate``'s)."""

    path: Path
    doc: Any = None  # the parsed document; None if unreadable
    mtime: str = ""  # the file's modification time, UTC, for a document without a date


def load_check(dirs: Sequence[Path]) -> StoredCheck | None:
    """The first ``check.json`` in ``dirs``, parsed (``doc`` None if it does not parse); None without one."""
    for d in dirs:
        p = Path(d) / "check.json"
        if not p.is_file():
            continue
        try:
            doc = json.loads(p.read_text())
        except (OSError, ValueError):
            return StoredCheck(p)
        when = _dt.datetime.fromtimestamp(p.stat().st_mtime, _dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        return StoredCheck(p, doc, when)
    return None


def load_bounds_config() -> tuple[dict | None, list[str]]:
    """The CI bounds file (:func:`analysis.bounds.load_bounds`), or None and why it does not load."""
    try:
        return load_bounds(), []
    except InputError as exc:  # a malformed bounds file: the page says so, the report goes on
        return None, [f"the bounds file does not load: {exc}"]


# ----------------------------------------------------------------------------------------- project data
def fidelity_defaults() -> dict:
    """The full-fidelity settings of ``data/fidelity.toml`` (:class:`sim.coupled.Fidelity`)."""
    return Fidelity.load().as_dict()


def calibration_info() -> dict:
    """The ``[calibration]`` table of ``data/calibrated.toml`` (empty if there is none)."""
    p = data_dir() / "calibrated.toml"
    if not p.is_file():
        return {}
    return tomllib.loads(p.read_text()).get("calibration", {})


def paper_results() -> dict:
    """The paper's numbers, ``key -> sim.parameters.Entry`` in SI (``data/paper_results.toml``)."""
    return load_results()


def paper_units() -> dict:
    """``key -> unit`` as ``data/paper_results.toml`` states it (the paper's units)."""
    raw = tomllib.loads((data_dir() / "paper_results.toml").read_text())
    out = {}

    def walk(d, pre=""):
        for k, v in d.items():
            if isinstance(v, dict) and "value" in v:
                out[pre + k] = v["unit"]
            elif isinstance(v, dict):
                walk(v, pre + k + ".")

    walk(raw)
    return out
