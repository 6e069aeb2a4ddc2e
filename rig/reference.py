"""The shipped reference: a full replica's result tables, kept in the repository (``tmpd reference``).

:func:`write_reference` copies from a results folder (``tmpd replicate``'s ``--out``) into
``data/reference/`` (or ``$TMPD_DATA_DIR/reference/``):

- every full-fidelity campaign table of the report (:data:`analysis.results.CAMPAIGNS`, the optional
  ones and tmpd check's, :data:`rig.check.CHECK_CAMPAIGNS`) as ``<name>/<name>.parquet``, its provenance record (the schema
  metadata the runner wrote: context hash, points, completeness) unchanged, without the columns of
  :data:`DROP_COLUMNS` (chain states the report never draws);
- the point manifests compacted into ``<name>/manifests.json`` (per point: finish time, wall time,
  code version), from which the report takes each campaign's commits, compute time and span;
- ``check.json`` (the CI bounds of the run), and the speed-vs-error benchmark's tables
  (``accuracy_summary.csv``, ``accuracy.csv``) of the folders given as ``bench``;
- ``reference.json``: when, from which commit, at which fidelity, on which machine, with which
  command, and each campaign's table, points, compute time and span (the replicate's own summary
  ``replicate.json`` when the folder holds one).

A quick table is refused: the reference is the full replica. The folder is written beside the old
one and swapped in at the end, so a failed write leaves the old reference as it was.
"""
from __future__ import annotations

import datetime as dt
import json
import os
import platform
import shutil
from pathlib import Path

import pyarrow.parquet as pq

from tmpd.analysis.jsonio import dumps
from tmpd.analysis.results import (CAMPAIGNS, OPTIONAL, find_table, load_campaign_table, point_manifests,
                                   reference_dir)
from tmpd.rig.check import CHECK_CAMPAIGNS
from tmpd.sim.errors import InputError
from tmpd.sim.provenance import code_version, model_digest

#: columns a stored table may carry that the report never reads (a chained search's final state)
DROP_COLUMNS = ("final_state",)
#: the benchmark files copied from each ``bench`` folder
BENCH_FILES = ("accuracy_summary.csv", "accuracy.csv")
#: reference.json's format tag
FORMAT = "tmpd.reference/1"


def machine() -> dict:
    """What the reference was computed on: processor, cores, memory, operating system, Python."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = None
    try:
        mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "memory_bytes": mem, "system": platform.platform(),
            "python": platform.python_version()}


def _compact_manifests(table: Path, keys) -> dict:
    """key -> {finished_utc, wall_s, code_version, status} from the point manifests of ``table``."""
    out = {}
    for k, doc in point_manifests(table, keys).items():
        cv = doc.get("code_version") or {}
        out[k] = {"finished_utc": doc.get("finished_utc"), "wall_s": doc.get("wall_s"), "status": doc.get("status"),
                  "code_version": {"git_commit": cv.get("git_commit"), "git_dirty": cv.get("git_dirty"),
                                   "package": cv.get("package")}}
    return out


def _copy_table(src: Path, dst: Path) -> int:
    """Copy the table at ``src`` to ``dst`` without :data:`DROP_COLUMNS`, its schema metadata kept; bytes."""
    table = pq.read_table(src)
    drop = [c for c in DROP_COLUMNS if c in table.column_names]
    if drop:
        table = table.drop_columns(drop)
    dst.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table.replace_schema_metadata(pq.read_schema(src).metadata), dst, compression="zstd")
    return dst.stat().st_size


def write_reference(results: str | Path, dest: str | Path | None = None, bench=(), command: str = "") -> dict:
    """Copy the full replica in ``results`` into the reference folder ``dest`` (default
    :func:`analysis.results.reference_dir`); returns what ``reference.json`` records.

    Raises :class:`InputError` (one line) when ``results`` is not a folder, holds a campaign only as a
    quick table, or holds no campaign table at all; nothing is then written.
    """
    src = Path(results)
    if not src.is_dir():
        raise InputError(f"results = {str(src)!r}: not a folder; valid: a tmpd replicate --out folder")
    dest = Path(dest) if dest is not None else reference_dir()
    names = (*CAMPAIGNS, *OPTIONAL, *CHECK_CAMPAIGNS)
    found = {}
    for name in names:
        p, _ = find_table([src], name)
        if p is None:
            continue
        if p.stem.endswith("-quick"):
            raise InputError(f"{p}: a quick table; valid: a full-fidelity run (tmpd replicate without --quick) "
                             "- the reference is the full replica")
        found[name] = p
    if not found:
        raise InputError(f"results = {str(src)!r}: no campaign table found; valid: a folder holding "
                         f"DIR/<campaign>/<campaign>.parquet for campaigns such as {', '.join(list(CAMPAIGNS)[:3])}")
    bench_dirs = [Path(b) for b in bench]
    for b in bench_dirs:
        if not (b / BENCH_FILES[0]).is_file():
            raise InputError(f"--bench {str(b)!r}: no {BENCH_FILES[0]}; valid: a tmpd bench accuracy --out folder")
    tmp = dest.with_name(dest.name + f".{os.getpid()}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        campaigns = {}
        for name, p in found.items():
            t = load_campaign_table(p, name)
            size = _copy_table(p, tmp / name / f"{name}.parquet")
            man = _compact_manifests(p, t.frame["key"] if "key" in t.frame else [])
            (tmp / name / "manifests.json").write_text(json.dumps(man, indent=0, sort_keys=True))
            rec = t.provenance or {}
            campaigns[name] = {"table": f"{name}/{name}.parquet", "bytes": size, "points": t.n_points,
                               "complete": rec.get("complete"), "context": rec.get("context"),
                               "compute_s": t.compute_s, "span_s": t.span_s}
        if (src / "check.json").is_file():
            shutil.copy2(src / "check.json", tmp / "check.json")
        benches = []
        for b in bench_dirs:
            (tmp / b.name).mkdir(exist_ok=True)
            for f in BENCH_FILES:
                if (b / f).is_file():
                    shutil.copy2(b / f, tmp / b.name / f)
            benches.append(b.name)
        summary = None
        if (src / "replicate.json").is_file():
            summary = json.loads((src / "replicate.json").read_text())
        doc = {"format": FORMAT, "written_utc": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
               "code_version": code_version(), "model": model_digest(), "machine": machine(),
               "command": command, "source": str(src.resolve()), "campaigns": campaigns, "bench": benches,
               "replicate": summary}
        (tmp / "reference.json").write_text(dumps(doc))
        old = dest.with_name(dest.name + f".{os.getpid()}.old")
        if dest.exists():
            dest.rename(old)
        tmp.rename(dest)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    doc["bytes"] = sum(f.stat().st_size for f in dest.rglob("*") if f.is_file())
    return doc
