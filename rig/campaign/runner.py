"""Run a campaign: plan, skip what is stored, evaluate the rest, assemble the table.

Order of one run (:func:`run_campaign`)::

    load + validate the file        (spec.load_campaign: schema, ranges, files, task kind)
    expand + validate every point   (spec.plan: duplicates, the task's validate hook)
    check the bed cache folder      (sim.cache.check_cache_dir: writable, before any work)
    lock OUT, remove stale temp files
    check every stored point        (store.check: manifest, identity, checksum, Parquet)
    move a table of another plan    (OUT/<table>.parquet whose metadata names other points, or none,
      aside into OUT/stale/          with its .csv; not on a dry run)
    evaluate the others             (executor; the parent stores each result as it arrives and
                                     hands it to the points of its chain waiting for it)
    assemble OUT/<table>.parquet + .csv from the stored results, in point order, with the
      table's metadata               (Parquet schema metadata ``tmpd``: store.table_metadata)
    summary                         (run, skipped, failed, wall time)

So a run that stops part way (an error, a full disk, a kill) leaves no table that looks like the
current plan's unless it is: the table at ``OUT/<table>.parquet`` is either this plan's (its
``points_sha256``; ``complete`` false when points failed) or absent.

A point whose result cannot be stored (the output folder's file system refuses: disk full,
quota, permission, read-only) is an *environment fault*: the run stops submitting points, the
rest are listed as not run, and the summary's ``environment_fault`` says what happened; the
console exits 4 when every failure of the run is one.

The assembled table has one block of rows per successful point, in point
order; each block is the task's frame with, in front, the columns ``point``
(position), ``replicate``, ``seed``, ``key`` and the swept values (a column
the task returns itself is not added again).  Failed points are left out
and listed in the summary.
"""
from __future__ import annotations

import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd
import pyarrow as pa

from tmpd.sim.cache import check_cache_dir
from tmpd.sim.errors import InputError
from tmpd.sim.provenance import code_version

from .executor import Job, JobQueue, default_workers, make_executor
from .faults import describe, environment_fault
from .progress import Progress
from .spec import Campaign, Point, load_campaign, plan
from .store import Store, points_sha256, table_metadata


@dataclass
class Summary:
    """What a run did; ``to_dict()`` is the ``--json`` output."""

    campaign: str
    file: str
    out: str
    table: str | None
    csv: str | None
    quick: bool
    executor: str
    workers: int
    total: int
    run: int = 0
    skipped: int = 0
    failed: int = 0
    recomputed: dict = field(default_factory=dict)
    wall_s: float = 0.0
    failures: list = field(default_factory=list)
    code_version: dict = field(default_factory=dict)
    dry_run: bool = False
    #: the previous table moved aside (another plan's): ``{"reason", "moved": [[from, to], ...]}``
    stale: dict | None = None
    #: the first environment fault storing a point (``what (path): strerror``), else None
    environment_fault: str | None = None
    #: the assembled table holds every point of the plan (None: no table written)
    complete: bool | None = None

    @property
    def ok(self) -> bool:
        return self.failed == 0

    @property
    def environment_only(self) -> bool:
        """Some point failed and every failure is an environment fault of the output folder."""
        return self.failed > 0 and all(f.get("environment") for f in self.failures)

    def to_dict(self) -> dict:
        return asdict(self)

    def text(self) -> str:
        lines = [f"tmpd campaign: {self.campaign}: {self.total} points: run {self.run}, "
                 f"skipped {self.skipped}, failed {self.failed}, wall {self.wall_s:.2f} s"]
        if self.stale:
            moved = ", ".join(str(to) for _, to in self.stale["moved"])
            lines.append(f"tmpd campaign: moved the previous table aside ({self.stale['reason']}): {moved}")
        if self.table:
            lines.append(f"tmpd campaign: table {self.table} (+ .csv)"
                         + ("" if self.complete else f", incomplete: {self.total - self.failed} of "
                            f"{self.total} points"))
        if self.environment_fault:
            lines.append(f"tmpd campaign: environment fault: {self.environment_fault}; the run stopped")
        for f in self.failures[:10]:
            lines.append(f"tmpd campaign: failed point {f['index']} {f['key'][:12]} ({f['label']}): {f['error']}")
        if len(self.failures) > 10:
            lines.append(f"tmpd campaign: ... and {len(self.failures) - 10} more failures (see the manifests)")
        return "\n".join(lines)


def assemble(points: list[Point], tables: dict[str, Any]):
    """The campaign table (a DataFrame) from per-point results, in point order.

    Parameters
    ----------
    points : list of Point
        Every point of the campaign, in order.
    tables : dict
        ``key -> pyarrow.Table`` (or DataFrame) for the points that succeeded.
    """

    fronts, rows, bodies = [], [], []
    for p in points:
        t = tables.get(p.key)
        if t is None:
            continue
        if isinstance(t, pd.DataFrame):
            t = pa.Table.from_pandas(t, preserve_index=False)
        front = {"point": p.index, "replicate": p.replicate, "seed": p.seed, "key": p.key}
        for k, v in p.labels.items():
            front.setdefault(k, v)
        fronts.append(front)
        rows.append(t.num_rows)
        bodies.append(t)
    if not bodies:
        return pd.DataFrame({"point": pd.Series(dtype="int64"), "replicate": pd.Series(dtype="int64"),
                             "seed": pd.Series(dtype="int64"), "key": pd.Series(dtype="object")})
    body = pa.concat_tables(bodies, promote_options="permissive").to_pandas()
    front = pd.DataFrame(fronts)
    front = front.drop(columns=[c for c in front.columns if c in body.columns])
    for c in front.columns:  # a swept key with values of mixed kinds: keep them as text
        if front[c].dtype == object and len({type(v) for v in front[c]}) > 1:
            front[c] = front[c].map(str)
    front = front.iloc[np.repeat(np.arange(len(front)), rows)].reset_index(drop=True)
    return pd.concat([front, body], axis=1)


def _records(frame) -> list[dict]:
    """A stored result (pyarrow Table or DataFrame) as a list of row dicts of plain Python values."""
    if hasattr(frame, "to_pylist"):
        return frame.to_pylist()

    return pa.Table.from_pandas(frame, preserve_index=False).to_pylist()


def _not_run(reason: str) -> dict:
    """The outcome of a point that was not run (see :func:`rig.campaign.tasks.evaluate`)."""
    return {"status": "failed", "parquet": None, "rows": 0, "error": f"not run: {reason}",
            "traceback": None, "wall_s": 0.0, "host": None, "pid": None}


def run_campaign(path: str | Path, *, quick: bool = False, workers: int | None = None,
                 scheduler: str | None = None, out: str | Path | None = None,
                 stream: IO[str] | None = None, tty: bool | None = None,
                 dry_run: bool = False, replicates: int | None = None) -> Summary:
    """Run (or resume) the campaign in ``path``.

    Parameters
    ----------
    path : path
        The campaign TOML file.
    quick : bool
        Apply the file's ``[quick]`` overrides; the table is ``<name>-quick``.
    workers : int, optional
        Local worker processes (default all cores; 1 = in this process), or
        the LocalCluster's worker count with ``scheduler="local"``.
    scheduler : str, optional
        ``"local"`` or ``tcp://HOST:PORT`` to run on Dask.
    out : path, optional
        Output directory (default ``./results/<campaign name>``).
    stream : file, optional
        Progress output (default ``sys.stderr``); ``tty`` forces bar or lines.
    dry_run : bool
        Validate and count stored points, run nothing, write no table.
    replicates : int, optional
        Override the file's ``campaign.replicates`` (independent packings of every DEM point;
        replicate 0 is the one-replicate campaign's point).

    Returns
    -------
    Summary

    Raises
    ------
    InputError
        For anything wrong in the file or the options, before any point runs.
    """
    t0 = time.monotonic()
    stream = stream if stream is not None else sys.stderr
    campaign: Campaign = load_campaign(path, quick=quick, replicates=replicates)
    pts = plan(campaign)
    out_dir = Path(out) if out is not None else Path.cwd() / "results" / campaign.name
    if workers is not None and (not isinstance(workers, int) or isinstance(workers, bool) or workers < 1):
        raise InputError(f"--workers = {workers!r}: valid: an integer >= 1")
    check_cache_dir()  # a DEM point would fail only after its simulation; cheap, so for every kind
    store = Store(out_dir)
    summary = Summary(campaign=campaign.name, file=str(campaign.path), out=str(out_dir.resolve()),
                      table=None, csv=None, quick=quick, executor="none", workers=0, total=len(pts),
                      code_version=code_version(), dry_run=dry_run)
    keys = [p.key for p in pts]
    with store.lock():
        store.clean_temps()
        frames: dict[str, Any] = {}
        todo: list[Point] = []
        reasons: dict[str, int] = {}
        for p in pts:
            frame, reason = store.check(p)
            if frame is None:
                todo.append(p)
                reasons[reason] = reasons.get(reason, 0) + 1
            else:
                frames[p.key] = frame
        summary.skipped = len(pts) - len(todo)
        summary.recomputed = {k: v for k, v in reasons.items() if k != "not stored"}
        if dry_run:
            summary.wall_s = time.monotonic() - t0
            return summary
        _move_stale_table(store, campaign.table_name, keys, summary)
        progress = Progress(campaign.table_name, len(pts), summary.skipped, stream=stream, tty=tty)
        by_key = {p.key: p for p in todo}
        recorded: set[str] = set()
        if todo:
            n_workers = workers
            if scheduler is None and n_workers is None:
                n_workers = default_workers()
            if scheduler is None:
                n_workers = min(n_workers, len(todo))
            executor = make_executor(n_workers, scheduler)
            summary.executor = executor.name
            summary.workers = executor.workers
            queue = JobQueue([Job(p.key, p.task_input(), p.seed, p.label(), p.after) for p in todo],
                             {k: _records(f) for k, f in frames.items()} if campaign.chain else None)
            executor.on_start = lambda job: progress.set_current(job.label)
            progress.start(len(todo), executor.describe())

            def fail(point: Point, error: str, environment: bool = False) -> None:
                recorded.add(point.key)
                summary.failed += 1
                entry = {"index": point.index, "key": point.key, "label": point.label(), "error": error}
                if environment:
                    entry["environment"] = True
                summary.failures.append(entry)

            def record(point: Point, outcome: dict) -> None:
                summary.run += 1
                if summary.environment_fault is not None:  # stopped: nothing more is stored
                    fail(point, f"not stored: environment fault: {summary.environment_fault}", True)
                    return
                try:
                    frame = store.save(campaign.name, campaign.kind.name, point, outcome)
                except OSError as exc:  # the output folder refuses (disk full, permission, read-only)
                    fault = environment_fault("storing a point's result", exc)
                    summary.environment_fault = describe(fault)
                    fail(point, f"not stored: environment fault: {summary.environment_fault}", True)
                    progress.point_done(point.key, point.label(), "failed", float(outcome.get("wall_s") or 0.0),
                                        summary.failures[-1]["error"])
                    return
                recorded.add(point.key)
                if frame is not None:
                    frames[point.key] = frame
                    queue.release(point.key, _records(frame), float(outcome.get("wall_s") or 0.0))
                else:
                    fail(point, outcome.get("error"))
                progress.point_done(point.key, point.label(), "ok" if frame is not None else "failed",
                                    float(outcome.get("wall_s") or 0.0), None if frame is not None
                                    else outcome.get("error"))
                if frame is None:  # the points of its chain after it cannot run
                    for job in queue.fail(point.key):
                        record(by_key[job.key], _not_run(f"the point before it in its chain "
                                                         f"({point.label()}) failed"))

            try:
                with executor:
                    for job, outcome in executor.run(campaign.task, queue):
                        point = by_key[job.key]
                        record(point, outcome)
                        if summary.environment_fault is not None:
                            break  # the rest could not be stored either: stop (closing the executor)
                        if executor.in_flight:
                            progress.set_current(next(iter(executor.in_flight.values())).label)
                        else:
                            progress.set_current("")
            finally:
                progress.close()
            if summary.environment_fault is not None:
                for p in todo:
                    if p.key not in recorded:
                        fail(p, f"not run: the run stopped at an environment fault: {summary.environment_fault}",
                             True)
        table = assemble(pts, frames)
        context = pts[0].identity.get("context") if pts else None
        meta = table_metadata(campaign=campaign.name, table=campaign.table_name, quick=campaign.quick, keys=keys,
                              ok=sum(1 for k in keys if k in frames), context=context)
        pq_path, csv_path = store.write_table(campaign.table_name, table, meta)
        summary.table, summary.csv = str(pq_path.resolve()), str(csv_path.resolve())
        summary.complete = meta["complete"]
    summary.failures.sort(key=lambda f: f["index"])
    summary.wall_s = time.monotonic() - t0
    return summary


def _move_stale_table(store: Store, stem: str, keys: list[str], summary: Summary) -> None:
    """Move ``OUT/<stem>.parquet`` (+ .csv) aside into ``OUT/stale/`` unless it is this plan's table
    (its metadata's ``points_sha256``); a lone .csv goes too.  Recorded in ``summary.stale``."""
    pq_path, csv_path = store.table_paths(stem)
    reason = store.stale_table(stem, points_sha256(keys))
    if reason is None and not pq_path.exists() and csv_path.exists():
        reason = "a .csv without its .parquet"
    if reason is None:
        return
    moved = store.move_aside(stem)
    if moved:
        summary.stale = {"reason": reason, "moved": [[str(a), str(b)] for a, b in moved]}
