"""Where points are evaluated: in-process, in local worker processes, or on Dask.

Every executor yields ``(job, outcome)`` pairs as points finish, in whatever
order they finish; the outcome is the dict of
:func:`rig.campaign.tasks.evaluate`.  The parent writes each result as it
arrives, so a kill loses only the points in flight.  Results do not depend on
the executor: a point's inputs and seed are fixed before it is submitted.

``SerialExecutor``
    In this process, one point after another (``--workers 1``).
``ProcessExecutor``
    ``concurrent.futures.ProcessPoolExecutor`` with the *forkserver* start
    method (*spawn* where there is none).  Workers ignore SIGINT (the parent
    handles Ctrl-C), exit by themselves when the parent dies (even by
    SIGKILL), and import the task's modules at start.  A worker that dies
    (segfault, out of memory) breaks the pool: the points in flight are run
    again one at a time on a fresh pool, and the one that kills a worker
    alone is retried ``retries`` times, then recorded as failed.
``DaskExecutor``
    ``distributed.Client`` on an existing scheduler (``tcp://HOST:PORT``) or
    on a ``LocalCluster`` (``"local"``: loopback, one thread per worker
    process).  Tasks are submitted with Dask's ``retries``; a task whose
    worker is lost is rescheduled by the scheduler (its ``allowed-failures``
    setting) and, past that, recorded as failed with the ``KilledWorker``
    error.
"""
from __future__ import annotations

import logging
import math
import multiprocessing as mp
import os
import signal
import threading
import traceback
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Iterator, Sequence

from distributed import Client, LocalCluster, as_completed

from tmpd.sim.errors import InputError

from .tasks import TaskRef, evaluate, import_modules


@dataclass(frozen=True)
class Job:
    """One point to evaluate: its key, the task input dict, its seed, a label, the key of the job
    whose result it waits for (a chained campaign's predecessor; None: ready at once), its own task
    (None: the run's), and its group (the campaign it belongs to when several share one run)."""

    key: str
    point: dict
    seed: int
    label: str
    after: str | None = None
    ref: TaskRef | None = None
    group: str = ""


class JobQueue:
    """The jobs still to submit; a job waiting for another's result joins the ready ones when
    :meth:`release` hands it that result (as its input ``previous``).

    Executors take jobs with :meth:`popleft` (put one back with :meth:`appendleft`) while the queue
    is true (a job is ready); the runner calls :meth:`release` or :meth:`fail` for each outcome
    before the executor goes on, so a waiting job's predecessor is always queued, in flight or
    released, and an executor with nothing ready and nothing in flight is done.

    Order: without chains, the order given. With chains the ready job that goes first is the one
    whose chain has the most work left, estimated as the jobs left in the chain (this one and those
    waiting on it) times the chain's mean cost per job so far (the ``cost`` given to
    :meth:`release`, s), or where it has none yet the mean over its group's jobs (its campaign's,
    when several campaigns share the queue), or else over every job; ties keep the order given. A key given twice is a :class:`ValueError`. The longest chain sets a chained campaign's wall time, so it should never wait behind a
    shorter one (:attr:`prioritised`; the local process executor then keeps no more jobs submitted
    than it has workers, else the submitted ones would run in submission order; Dask's keeps its
    window, its scheduler orders what is submitted).
    """

    def __init__(self, jobs: Sequence[Job] = (), results: dict | None = None):
        self._ready: list[tuple[int, Job]] = []  # (order given, job)
        self._waiting: dict[str, list[Job]] = {}
        self._order: dict[str, int] = {}
        results = results or {}
        self._group: dict[str, str] = {}  # job key -> its group
        for n, job in enumerate(jobs):
            if job.key in self._order:  # the executors key jobs (and Dask its futures) by job key
                raise ValueError(f"job key {job.key!r} given twice (jobs {self._order[job.key]} and {n}: "
                                 f"{job.label}); every job needs its own key (the campaign's plan refuses "
                                 "duplicate points)")
            self._order[job.key] = n
            self._group[job.key] = job.group
            if job.after is None:
                self._ready.append((n, job))
            elif job.after in results:
                self._ready.append((n, self._with(job, results[job.after])))
            else:
                self._waiting.setdefault(job.after, []).append(job)
        #: whether jobs wait on others (a chained campaign): then the order is by work left
        self.prioritised = bool(self._waiting)
        self._chain: dict[str, str] = {}  # job key -> its chain's first job still to run here
        self._left: dict[str, int] = {}  # job key -> jobs left in its chain from it on
        for _, job in self._ready:
            self._walk(job.key, job.key)
        self._cost: dict[str, list[float]] = {}  # chain -> [total cost (s), jobs]
        self._group_cost: dict[str, list[float]] = {}  # group -> [total cost (s), jobs]
        self._all_cost = [0.0, 0]

    def _walk(self, key: str, chain: str) -> None:
        """Label ``key`` and the jobs waiting on it (transitively) with ``chain`` and count each one's
        jobs left."""
        stack, order = [key], []
        while stack:
            k = stack.pop()
            order.append(k)
            self._chain[k] = chain
            stack.extend(j.key for j in self._waiting.get(k, []))
        for k in reversed(order):  # successors first
            self._left[k] = 1 + sum(self._left[j.key] for j in self._waiting.get(k, []))

    @staticmethod
    def _with(job: Job, previous) -> Job:
        return Job(job.key, {**job.point, "previous": previous}, job.seed, job.label, job.after, job.ref, job.group)

    def __bool__(self) -> bool:
        return bool(self._ready)

    def __len__(self) -> int:
        return len(self._ready)

    @property
    def waiting(self) -> int:
        """Jobs waiting for a result."""
        return sum(len(v) for v in self._waiting.values())

    def work_left(self, job: Job) -> float:
        """The estimate :meth:`popleft` orders by (s; 0 before any cost is known)."""
        chain = self._chain.get(job.key, job.key)
        total, n = self._cost.get(chain, (0.0, 0))
        if n == 0:
            total, n = self._group_cost.get(job.group, (0.0, 0))
        if n == 0:
            total, n = self._all_cost if self._all_cost[1] else (0.0, 1)
        return self._left.get(job.key, 1) * total / n

    def popleft(self) -> Job:
        if not self.prioritised:
            return self._ready.pop(0)[1]
        k = max(range(len(self._ready)), key=lambda i: (self.work_left(self._ready[i][1]), -self._ready[i][0]))
        return self._ready.pop(k)[1]

    def appendleft(self, job: Job) -> None:
        self._ready.insert(0, (min((n for n, _ in self._ready), default=0) - 1, job))

    def release(self, key: str, previous, cost: float | None = None) -> None:
        """Job ``key`` succeeded with result rows ``previous``, having taken ``cost`` (s, if given):
        the jobs waiting for it become ready."""
        chain = self._chain.get(key, key)
        if cost is not None and math.isfinite(cost) and cost >= 0:
            for c in (self._cost.setdefault(chain, [0.0, 0]),
                      self._group_cost.setdefault(self._group.get(key, ""), [0.0, 0]), self._all_cost):
                c[0] += float(cost)
                c[1] += 1
        for j in self._waiting.pop(key, []):
            self._ready.append((self._order.get(j.key, len(self._order)), self._with(j, previous)))

    def fail(self, key: str) -> list[Job]:
        """Job ``key`` failed: remove and return every job that waits for it, directly or not."""
        out, todo = [], [key]
        while todo:
            for j in self._waiting.pop(todo.pop(), []):
                out.append(j)
                todo.append(j.key)
        return out


def _queue(jobs) -> JobQueue:
    return jobs if isinstance(jobs, JobQueue) else JobQueue(jobs)


def failure(exc: BaseException, what: str = "") -> dict:
    """An outcome recording an error raised outside the task (lost worker, broken pool)."""
    return {"status": "failed", "parquet": None, "rows": 0,
            "error": f"{what}{type(exc).__name__}: {exc}",
            "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)),
            "wall_s": 0.0, "host": None, "pid": None}


class Executor:
    """Base class: ``run(ref, jobs)`` yields ``(job, outcome)``; ``in_flight`` holds running jobs."""

    name = "executor"

    def __init__(self) -> None:
        self.in_flight: dict[str, Job] = {}
        self.workers = 1
        #: called with the oldest job in flight whenever a job starts (progress display)
        self.on_start = None

    def _started(self, job: Job) -> None:
        self.in_flight[job.key] = job
        if self.on_start is not None:
            self.on_start(next(iter(self.in_flight.values())))

    def describe(self) -> str:
        return f"{self.name} ({self.workers} worker{'s' if self.workers != 1 else ''})"

    def run(self, ref: TaskRef, jobs: Sequence[Job]) -> Iterator[tuple[Job, dict]]:  # pragma: no cover
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class SerialExecutor(Executor):
    """Evaluate points in this process, in order."""

    name = "serial"

    def run(self, ref: TaskRef, jobs: Sequence[Job] | JobQueue) -> Iterator[tuple[Job, dict]]:
        queue = _queue(jobs)
        while queue:
            job = queue.popleft()
            self.in_flight = {}
            self._started(job)
            outcome = evaluate(job.ref or ref, job.point, job.seed)
            self.in_flight = {}
            yield job, outcome


# --------------------------------------------------------------------------- local processes


def _watch_parent(lifeline) -> None:
    """Exit this worker when the parent's end of ``lifeline`` closes (the parent died)."""
    try:
        lifeline.poll(None)  # readable only at EOF: the parent never writes
    except (OSError, EOFError):
        pass
    os._exit(3)


#: the environment variables that choose the model's data and the bed cache (sim.parameters.data_dir,
#: sim.coupled.cache_dir): a worker takes the parent's values at the pool's start, since a *forkserver*
#: worker otherwise inherits the fork server's environment, which is the parent's when the server started
#: (a later change in the parent, e.g. another data folder, would silently not reach the workers)
WORKER_ENV = ("TMPD_DATA_DIR", "TMPD_CACHE_DIR")


def _init_worker(modules: tuple[str, ...], lifeline, env: dict | None = None) -> None:
    """Worker start: take the parent's :data:`WORKER_ENV`, ignore SIGINT, exit when the parent dies,
    import the task's modules.

    The parent holds the only write end of the ``lifeline`` pipe; when the
    parent dies, by SIGKILL or otherwise, the worker sees EOF and exits.
    (The parent pid is not watched: with *forkserver* a worker's parent is the
    fork server, which outlives the runner while its workers live.)
    """
    for k, v in (env or {}).items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(lifeline,), daemon=True, name="tmpd-lifeline").start()
    try:
        import_modules(modules)
    except InputError:
        pass  # reported per point by evaluate()


def _mp_context():
    methods = mp.get_all_start_methods()
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")


class ProcessExecutor(Executor):
    """Local worker processes.

    Parameters
    ----------
    workers : int
        Number of worker processes (>= 1).
    retries : int
        Times a point that killed its worker while running alone is tried again.
    """

    name = "processes"

    def __init__(self, workers: int, retries: int = 1):
        super().__init__()
        self.workers = int(workers)
        self.retries = int(retries)
        self._pool: ProcessPoolExecutor | None = None
        self._ctx = _mp_context()
        self._lifeline_r, self._lifeline_w = self._ctx.Pipe(duplex=False)

    def _new_pool(self, modules: tuple[str, ...]) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx,
                                   initializer=_init_worker,
                                   initargs=(modules, self._lifeline_r, {k: os.environ.get(k) for k in WORKER_ENV}))

    def run(self, ref: TaskRef, jobs: Sequence[Job] | JobQueue) -> Iterator[tuple[Job, dict]]:
        """Yield ``(job, outcome)`` as points finish.

        When a worker dies, every point then in flight becomes a *suspect*.
        Suspects run one at a time on a fresh pool, so a further death is the
        fault of the one point running; that point is tried ``retries`` more
        times alone, then recorded as failed.  The other points are unaffected.
        """
        queue = _queue(jobs)
        suspects: deque = deque()
        deaths: dict[str, int] = {}
        pending: dict = {}
        # with priorities, submit only what the workers can start: a queued one runs in submit order
        window = self.workers if queue.prioritised else 2 * self.workers
        restarts = 0
        self._pool = self._new_pool(ref.modules)

        def submit(source: deque) -> bool:
            job = source.popleft()
            try:
                fut = self._pool.submit(evaluate, job.ref or ref, job.point, job.seed)
            except BrokenProcessPool:  # a worker died since the last wait: it is noticed below
                source.appendleft(job)
                return False
            pending[fut] = job
            self._started(job)
            return True

        while queue or suspects or pending:
            if suspects:
                if not pending:
                    submit(suspects)
            else:
                while queue and len(pending) < window:
                    if not submit(queue):
                        break
            if not pending:  # broken with nothing in flight: the dead worker's job was reported
                restarts += 1
                if restarts > 10:
                    raise RuntimeError("the local process pool keeps breaking before any point runs")
                self._shutdown(kill=True)
                self._pool = self._new_pool(ref.modules)
                continue
            restarts = 0
            isolated = len(pending) == 1  # a death now is this job's doing
            done, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            broken = None
            for fut in [f for f in pending if f in done]:
                try:
                    outcome = fut.result()
                except BrokenProcessPool as exc:
                    broken = exc
                    continue  # handled with the others below
                except Exception as exc:  # pickling errors and the like
                    outcome = failure(exc)
                job = pending.pop(fut)
                self.in_flight.pop(job.key, None)
                yield job, outcome
            if broken is None:
                continue
            lost = list(pending.values())
            pending.clear()
            self._shutdown(kill=True)
            if isolated and len(lost) == 1:
                job = lost[0]
                deaths[job.key] = deaths.get(job.key, 0) + 1
                if deaths[job.key] > self.retries:
                    self.in_flight.pop(job.key, None)
                    yield job, failure(broken, "worker process died: ")
                else:
                    suspects.appendleft(job)
            else:
                suspects.extend(lost)
            if queue or suspects:
                self._pool = self._new_pool(ref.modules)
        self._shutdown(kill=False)

    def _shutdown(self, kill: bool) -> None:
        pool, self._pool = self._pool, None
        if pool is None:
            return
        if kill:
            procs = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                try:
                    p.terminate()
                except Exception:
                    pass
            for p in procs:
                try:
                    p.join(5)
                except Exception:
                    pass
        else:
            pool.shutdown(wait=True)

    def close(self) -> None:
        self._shutdown(kill=True)
        self.in_flight = {}
        for conn in (self._lifeline_w, self._lifeline_r):
            try:
                conn.close()
            except OSError:
                pass


# --------------------------------------------------------------------------- Dask


class DaskExecutor(Executor):
    """Dask distributed: an existing scheduler, or a LocalCluster on loopback.

    Parameters
    ----------
    address : str
        ``"local"`` for a LocalCluster, else a scheduler address such as
        ``tcp://10.0.0.5:8786``.
    workers : int or None
        LocalCluster worker processes (default: all cores); ignored for a
        remote scheduler.
    retries : int
        Dask's ``retries`` for each task.
    """

    name = "dask"

    def __init__(self, address: str, workers: int | None = None, retries: int = 2):
        super().__init__()


        self.address = address
        self.retries = int(retries)
        self.cluster = None
        try:
            if address == "local":
                self.cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                            processes=True, host="127.0.0.1", dashboard_address=None,
                                            silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
            else:
                if "://" not in address:
                    raise InputError(f"--scheduler {address!r}: valid: 'local' or an address like tcp://HOST:PORT")
                self.client = Client(address, timeout="15s")
        except InputError:
            raise
        except (OSError, TimeoutError) as exc:
            self.close()
            raise InputError(f"--scheduler {address!r}: cannot connect ({exc})") from None
        self.workers = max(1, sum(self.client.nthreads().values()))
        self.scheduler_address = self.client.scheduler.address

    def describe(self) -> str:
        where = "LocalCluster" if self.cluster is not None else self.scheduler_address
        return f"dask {where} ({self.workers} thread{'s' if self.workers != 1 else ''})"

    def run(self, ref: TaskRef, jobs: Sequence[Job] | JobQueue) -> Iterator[tuple[Job, dict]]:
        queue = _queue(jobs)
        window = max(32, 4 * self.workers)  # queued, not running: a kill loses no work on them
        pending: dict = {}
        ac = as_completed()

        def submit(job: Job) -> None:
            fut = self.client.submit(evaluate, job.ref or ref, job.point, job.seed, key=f"tmpd-point-{job.key}",
                                     pure=False, retries=self.retries)
            pending[fut.key] = (fut, job)
            self._started(job)
            ac.add(fut)

        while queue and len(pending) < window:
            submit(queue.popleft())
        while pending:
            fut = next(ac)
            _, job = pending.pop(fut.key)
            try:
                outcome = fut.result()
            except Exception as exc:  # KilledWorker, lost connection, ...
                outcome = failure(exc)
            fut.release()
            self.in_flight.pop(job.key, None)
            while queue and len(pending) < window:
                submit(queue.popleft())
            yield job, outcome
            while queue and len(pending) < window:  # the jobs its result released
                submit(queue.popleft())

    def close(self) -> None:
        client = getattr(self, "client", None)
        if client is not None:
            try:
                client.close()
            except Exception:
                pass
            self.client = None
        if self.cluster is not None:
            try:
                self.cluster.close()
            except Exception:
                pass
            self.cluster = None
        self.in_flight = {}


def make_executor(workers: int | None = None, scheduler: str | None = None) -> Executor:
    """Choose the executor: Dask when ``scheduler`` is given, else local processes.

    ``workers`` defaults to the cores this process may use; ``1`` runs in this
    process.
    """
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers = {workers!r}: valid: an integer >= 1")
    if scheduler:
        return DaskExecutor(scheduler, workers)
    if workers is None:
        workers = default_workers()
    return SerialExecutor() if workers == 1 else ProcessExecutor(workers)


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)
