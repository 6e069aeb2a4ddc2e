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
from contextlib import ExitStack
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
from .tasks import TaskRef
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
    run = CampaignRun(path, quick=quick, out=out, replicates=replicates, dry_run=dry_run)
    return run_campaigns([run], workers=workers, scheduler=scheduler, stream=stream, tty=tty)[0]


def check_workers(workers) -> None:
    """``workers`` is None or an integer >= 1, else an :class:`InputError`."""
    if workers is not None and (not isinstance(workers, int) or isinstance(workers, bool) or workers < 1):
        raise InputError(f"--workers = {workers!r}: valid: an integer >= 1")


class CampaignRun:
    """One campaign of a run: its file loaded and planned, its store, and what it has done.

    Building one loads and validates the file and every point (an :class:`InputError` for anything
    wrong, before any point runs); :func:`run_campaigns` then opens, evaluates and finishes it.
    """

    def __init__(self, path: str | Path, *, quick: bool = False, out: str | Path | None = None,
                 replicates: int | None = None, dry_run: bool = False):
        self.t0 = time.monotonic()
        self.campaign: Campaign = load_campaign(path, quick=quick, replicates=replicates)
        self.points = plan(self.campaign)
        self.keys = [p.key for p in self.points]
        out_dir = Path(out) if out is not None else Path.cwd() / "results" / self.campaign.name
        check_cache_dir()  # a DEM point would fail only after its simulation; cheap, so for every kind
        self.store = Store(out_dir)
        self.dry_run = dry_run
        self.summary = Summary(campaign=self.campaign.name, file=str(self.campaign.path),
                               out=str(out_dir.resolve()), table=None, csv=None, quick=quick, executor="none",
                               workers=0, total=len(self.points), code_version=code_version(), dry_run=dry_run)
        self.frames: dict[str, Any] = {}
        self.todo: list[Point] = []
        self.by_key: dict[str, Point] = {}
        self.recorded: set[str] = set()
        self.progress: Progress | None = None
        self.prefix = ""  # the job keys' prefix when several campaigns share one queue

    def open(self, stream: IO[str], tty: bool | None) -> None:
        """Under the store's lock (held by the caller): clean temporary files, check every stored
        point, move another plan's table aside (not on a dry run)."""
        self.t0 = time.monotonic()
        self.store.clean_temps()
        reasons: dict[str, int] = {}
        for p in self.points:
            frame, reason = self.store.check(p)
            if frame is None:
                self.todo.append(p)
                reasons[reason] = reasons.get(reason, 0) + 1
            else:
                self.frames[p.key] = frame
        self.by_key = {p.key: p for p in self.todo}
        self.summary.skipped = len(self.points) - len(self.todo)
        self.summary.recomputed = {k: v for k, v in reasons.items() if k != "not stored"}
        if not self.dry_run:
            _move_stale_table(self.store, self.campaign.table_name, self.keys, self.summary)
            self.progress = Progress(self.campaign.table_name, len(self.points), self.summary.skipped,
                                     stream=stream, tty=tty, named=bool(self.prefix))

    def jobs(self) -> list[Job]:
        """The points to run as jobs (keys prefixed by :attr:`prefix`), the campaign's task on each."""
        pre = self.prefix
        return [Job(pre + p.key, p.task_input(), p.seed, p.label(), pre + p.after if p.after else None,
                    self.campaign.task, self.campaign.name) for p in self.todo]

    def results(self) -> dict:
        """The stored results a chained campaign's waiting points start from, by (prefixed) job key."""
        if not self.campaign.chain:
            return {}
        return {self.prefix + k: _records(f) for k, f in self.frames.items()}

    def fail(self, point: Point, error: str, environment: bool = False) -> None:
        self.recorded.add(point.key)
        self.summary.failed += 1
        entry = {"index": point.index, "key": point.key, "label": point.label(), "error": error}
        if environment:
            entry["environment"] = True
        self.summary.failures.append(entry)

    def record(self, point: Point, outcome: dict, queue: JobQueue) -> None:
        """Store one point's outcome; release (or fail) the points of its chain waiting for it."""
        summary, progress = self.summary, self.progress
        summary.run += 1
        if summary.environment_fault is not None:  # stopped: nothing more is stored
            self.fail(point, f"not stored: environment fault: {summary.environment_fault}", True)
            return
        try:
            frame = self.store.save(self.campaign.name, self.campaign.kind.name, point, outcome)
        except OSError as exc:  # the output folder refuses (disk full, permission, read-only)
            fault = environment_fault("storing a point's result", exc)
            summary.environment_fault = describe(fault)
            self.fail(point, f"not stored: environment fault: {summary.environment_fault}", True)
            progress.point_done(point.key, point.label(), "failed", float(outcome.get("wall_s") or 0.0),
                                summary.failures[-1]["error"])
            return
        self.recorded.add(point.key)
        if frame is not None:
            self.frames[point.key] = frame
            queue.release(self.prefix + point.key, _records(frame), float(outcome.get("wall_s") or 0.0))
        else:
            self.fail(point, outcome.get("error"))
        progress.point_done(point.key, point.label(), "ok" if frame is not None else "failed",
                            float(outcome.get("wall_s") or 0.0), None if frame is not None
                            else outcome.get("error"))
        if frame is None:  # the points of its chain after it cannot run
            for job in queue.fail(self.prefix + point.key):
                self.record(self.by_key[job.key[len(self.prefix):]], _not_run(
                    f"the point before it in its chain ({point.label()}) failed"), queue)

    def stop(self, fault: str) -> None:
        """The run stopped at an environment fault: every point not recorded failed as not run."""
        for p in self.todo:
            if p.key not in self.recorded:
                self.fail(p, f"not run: the run stopped at an environment fault: {fault}", True)

    def finish(self, shared: bool = False) -> Summary:
        """Assemble and write the table from the stored results (not on a dry run); the summary. Its
        ``wall_s`` runs to now, or in a ``shared`` run to its own last point (set by :func:`run_campaigns`)."""
        summary = self.summary
        if not self.dry_run:
            table = assemble(self.points, self.frames)
            context = self.points[0].identity.get("context") if self.points else None
            meta = table_metadata(campaign=self.campaign.name, table=self.campaign.table_name,
                                  quick=self.campaign.quick, keys=self.keys,
                                  ok=sum(1 for k in self.keys if k in self.frames), context=context)
            pq_path, csv_path = self.store.write_table(self.campaign.table_name, table, meta)
            summary.table, summary.csv = str(pq_path.resolve()), str(csv_path.resolve())
            summary.complete = meta["complete"]
        summary.failures.sort(key=lambda f: f["index"])
        if not (shared and self.todo):
            summary.wall_s = time.monotonic() - self.t0
        return summary


def run_campaigns(runs: list[CampaignRun], *, workers: int | None = None, scheduler: str | None = None,
                  stream: IO[str] | None = None, tty: bool | None = None) -> list[Summary]:
    """Run (or resume) several campaigns on one executor, so the workers are shared between them.

    Every campaign's points go into one :class:`~rig.campaign.executor.JobQueue` (keys prefixed by
    the campaign's position when there are several): a worker that one campaign leaves idle (its
    chains waiting, its last points running) takes another's; with chains anywhere the chain with the
    most work left goes first, its cost estimated from its own campaign's points. Each campaign keeps
    its own store, lock, progress lines, table and :class:`Summary`; its ``wall_s`` runs from the
    shared start to its own last point.  An environment fault storing any point stops the run.

    Returns the summaries in the order of ``runs``.
    """
    stream = stream if stream is not None else sys.stderr
    check_workers(workers)
    if len(runs) > 1:
        for i, r in enumerate(runs):
            r.prefix = f"{i}/"
    by_prefix = {r.prefix: r for r in runs}

    def owner(key: str) -> CampaignRun:
        return by_prefix[key[:key.index("/") + 1]] if len(runs) > 1 else runs[0]

    with ExitStack() as stack:
        for r in runs:
            stack.enter_context(r.store.lock())
            r.open(stream, tty if len(runs) == 1 else False)  # several campaigns: lines, not bars
        if all(r.dry_run for r in runs):
            return [r.finish() for r in runs]
        todo = sum(len(r.todo) for r in runs)
        if todo:
            n_workers = workers
            if scheduler is None and n_workers is None:
                n_workers = default_workers()
            if scheduler is None:
                n_workers = min(n_workers, todo)
            executor = make_executor(n_workers, scheduler)
            jobs = [j for r in runs for j in r.jobs()]
            results = {k: v for r in runs for k, v in r.results().items()}
            queue = JobQueue(jobs, results if any(r.campaign.chain for r in runs) else None)
            modules = tuple(dict.fromkeys(m for r in runs for m in r.campaign.task.modules))
            default_ref = runs[0].campaign.task if len(runs) == 1 else TaskRef("", modules)
            for r in runs:
                r.summary.executor, r.summary.workers = executor.name, executor.workers
            executor.on_start = lambda job: owner(job.key).progress.set_current(job.label)
            for r in runs:
                r.progress.start(len(r.todo), executor.describe())
            fault = None
            try:
                with executor:
                    for job, outcome in executor.run(default_ref, queue):
                        r = owner(job.key)
                        r.record(r.by_key[job.key[len(r.prefix):]], outcome, queue)
                        r.summary.wall_s = time.monotonic() - r.t0
                        if r.summary.environment_fault is not None:
                            fault = r.summary.environment_fault
                            break  # the rest could not be stored either: stop (closing the executor)
                        flying = [j for j in executor.in_flight.values() if owner(j.key) is r]
                        r.progress.set_current(flying[0].label if flying else "")
            finally:
                for r in runs:
                    r.progress.close()
            if fault is not None:
                for r in runs:
                    r.stop(fault)
        return [r.finish(shared=len(runs) > 1) for r in runs]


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
