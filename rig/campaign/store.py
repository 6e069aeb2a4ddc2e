"""The result store: one atomic Parquet file and one JSON manifest per point.

Layout under the output directory ``OUT``::

    OUT/.lock                    held (flock) by the run using OUT
    OUT/points/<key>.parquet     the point's result table
    OUT/points/<key>.json        its manifest (written last: the commit marker)
    OUT/<table>.parquet, .csv    the assembled campaign table (Parquet schema metadata ``tmpd``: what
                                 plan it holds, how complete; :func:`table_metadata`)
    OUT/stale/<table>.<utc>.*    a table of another plan, moved aside at the start of a run

Each file is written to a temporary file in the same directory, flushed and
fsynced, then moved into place with :func:`os.replace`; files get the mode the umask gives
(``0o666 & ~umask``), as if created by ``open``.  A point is *valid* only if its manifest parses, has status ``ok``,
its key, identity and seed equal the expected ones, and its Parquet file
reads and has the SHA-256 the manifest records.  Anything else (a missing,
truncated or foreign file, a failed point) is recomputed, never read.
"""
from __future__ import annotations

import datetime as _dt
import errno
import fcntl
import hashlib
import io
import json
import os
import tempfile
import threading
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Iterator

import pyarrow as pa
import pyarrow.parquet as pq

from tmpd.sim.errors import InputError
from tmpd.sim.provenance import code_version

from .faults import environment_fault
from .spec import Point, canonical, canonical_json
from .tasks import frame_to_parquet

MANIFEST_FORMAT = "tmpd.campaign.point/1"
TABLE_FORMAT = "tmpd.campaign.table/1"
#: the Parquet schema metadata key of an assembled table
TABLE_META_KEY = b"tmpd"
STALE_DIR = "stale"
_TMP_PREFIX = ".tmp-"
_UMASK_LOCK = threading.Lock()
#: errors of the file system rather than of the path given (disk full, quota, permission, read-only)
_ENVIRONMENT_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EPERM, errno.EROFS, errno.EIO}


@lru_cache(maxsize=1)
def file_mode() -> int:
    """``0o666 & ~umask``: the mode ``open()`` would give a new file (the umask read once).

    Read from ``/proc/self/status`` where there is one (no change to the process); else set and
    restored at once, under a lock.
    """
    umask = None
    try:
        with open("/proc/self/status", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    umask = int(line.split()[1], 8)
                    break
    except (OSError, ValueError, IndexError):
        umask = None
    if umask is None:
        with _UMASK_LOCK:
            umask = os.umask(0o022)
            os.umask(umask)
    return 0o666 & ~umask


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: temp file in the same directory, fsync, replace.

    The file gets :func:`file_mode` (``mkstemp`` alone would make it 0600).  The directory is
    not fsynced: after a power failure the newest renames may be missing, which only means those
    points are recomputed (a kill of the process loses nothing that was replaced).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=_TMP_PREFIX + path.name + ".", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), file_mode())
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


@lru_cache(maxsize=1)
def read_parquet_bytes(data: bytes):
    """A ``pyarrow.Table`` from Parquet bytes."""

    return pq.ParquetFile(pa.BufferReader(data)).read(use_threads=False)


class Store:
    """Point results and manifests under one output directory.

    Parameters
    ----------
    out : path
        The output directory; created if missing.
    """

    def __init__(self, out: str | Path):
        self.out = Path(out)
        self.points_dir = self.out / "points"
        try:
            self.points_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            if exc.errno in _ENVIRONMENT_ERRNOS:  # the path is fine, the file system says no
                raise environment_fault("creating the output folder", exc, self.points_dir) from exc
            raise InputError(f"--out {str(self.out)!r}: cannot create ({exc.strerror})") from None

    # ----------------------------------------------------------------- housekeeping

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Hold ``OUT/.lock`` exclusively for the run (released by the OS even on SIGKILL)."""
        try:
            fh = open(self.out / ".lock", "a+")
        except OSError as exc:
            raise environment_fault("locking the output folder", exc, self.out / ".lock") from exc
        try:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    raise InputError(f"--out {str(self.out)!r}: in use by another tmpd campaign run "
                                     "(lock held on .lock)") from None
                raise
            yield
        finally:
            fh.close()

    def clean_temps(self) -> int:
        """Remove temporary files left by a killed run (call while holding the lock)."""
        n = 0
        for directory in (self.out, self.points_dir):
            for p in directory.glob(_TMP_PREFIX + "*"):
                try:
                    p.unlink()
                    n += 1
                except OSError:
                    pass
        return n

    def parquet_path(self, key: str) -> Path:
        return self.points_dir / f"{key}.parquet"

    def manifest_path(self, key: str) -> Path:
        return self.points_dir / f"{key}.json"

    # ----------------------------------------------------------------- reading

    def check(self, point: Point):
        """The stored result of ``point`` if valid, else ``None``; with the reason.

        Returns
        -------
        (pyarrow.Table or None, str)
            The reason is ``"ok"`` or why the point must be (re)computed.
        """
        mpath = self.manifest_path(point.key)
        try:
            manifest = json.loads(mpath.read_text(encoding="utf-8"))
        except FileNotFoundError:
            return None, "not stored"
        except (OSError, ValueError, UnicodeDecodeError):
            return None, "manifest unreadable"
        if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
            return None, "manifest of unknown format"
        if manifest.get("status") != "ok":
            return None, f"stored as {manifest.get('status')!r}"
        if manifest.get("key") != point.key or manifest.get("seed") != point.seed:
            return None, "manifest of another point"
        if canonical_json(manifest.get("identity")) != canonical_json(point.identity):  # NaN-safe
            return None, "manifest inputs differ"
        try:
            data = self.parquet_path(point.key).read_bytes()
        except OSError:
            return None, "result file missing"
        if hashlib.sha256(data).hexdigest() != manifest.get("parquet_sha256"):
            return None, "result file checksum differs"
        try:
            frame = read_parquet_bytes(data)
        except Exception:
            return None, "result file unreadable"
        if frame.num_rows != manifest.get("rows"):
            return None, "result row count differs"
        return frame, "ok"

    def manifest(self, key: str) -> dict | None:
        """The parsed manifest of ``key``, or ``None``."""
        try:
            return json.loads(self.manifest_path(key).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None

    # ----------------------------------------------------------------- writing

    def save(self, campaign_name: str, task: str, point: Point, outcome: dict):
        """Store one outcome of :func:`rig.campaign.tasks.evaluate`; return its table or ``None``.

        The Parquet file is written first, the manifest last, each atomically,
        so a kill at any moment leaves either a valid point or one that will
        be recomputed.
        """
        ok = outcome.get("status") == "ok" and outcome.get("parquet") is not None
        frame = None
        sha = None
        if ok:
            data = outcome["parquet"]
            try:
                frame = read_parquet_bytes(data)
            except Exception as exc:  # pragma: no cover - worker wrote bad bytes
                ok = False
                outcome = {**outcome, "status": "failed", "error": f"unreadable result: {exc}"}
            else:
                sha = hashlib.sha256(data).hexdigest()
                atomic_write_bytes(self.parquet_path(point.key), data)
        manifest = {
            "format": MANIFEST_FORMAT,
            "key": point.key,
            "campaign": campaign_name,
            "task": task,
            "index": point.index,
            "replicate": point.replicate,
            "seed": point.seed,
            "identity": canonical(point.identity),
            "inputs": canonical(point.inputs),
            "fidelity": canonical(point.fidelity),
            "status": "ok" if ok else "failed",
            "error": None if ok else outcome.get("error"),
            "traceback": None if ok else outcome.get("traceback"),
            "rows": int(frame.num_rows) if ok else 0,
            "parquet": f"{point.key}.parquet" if ok else None,
            "parquet_sha256": sha,
            "wall_s": float(outcome.get("wall_s") or 0.0),
            "worker": {"host": outcome.get("host"), "pid": outcome.get("pid")},
            "code_version": code_version(),
            "finished_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        }
        text = json.dumps(manifest, indent=1, sort_keys=True)
        atomic_write_bytes(self.manifest_path(point.key), text.encode("utf-8"))
        return frame

    def table_paths(self, stem: str) -> tuple[Path, Path]:
        """``OUT/<stem>.parquet`` and ``OUT/<stem>.csv``."""
        return self.out / f"{stem}.parquet", self.out / f"{stem}.csv"

    def write_table(self, stem: str, frame, meta: dict | None = None) -> tuple[Path, Path]:
        """Write the assembled table as ``OUT/<stem>.csv`` then ``OUT/<stem>.parquet``, each atomically.

        ``meta`` (see :func:`table_metadata`) goes into the Parquet schema metadata under
        :data:`TABLE_META_KEY` as JSON.  The Parquet file is written last: a failure part way
        leaves the previous Parquet file, which says what plan it holds.
        """
        pq_path, csv_path = self.table_paths(stem)
        data = frame_to_parquet(frame, None if meta is None else {TABLE_META_KEY: json.dumps(meta, sort_keys=True)})
        buf = io.StringIO()
        frame.to_csv(buf, index=False, float_format="%.17g", lineterminator="\n")
        for path, payload in ((csv_path, buf.getvalue().encode("utf-8")), (pq_path, data)):
            try:
                atomic_write_bytes(path, payload)
            except OSError as exc:
                raise environment_fault("writing the campaign table", exc, path) from exc
        return pq_path, csv_path

    def stale_table(self, stem: str, points_sha256: str) -> str | None:
        """Why ``OUT/<stem>.parquet`` is not a table of the plan with this ``points_sha256``
        (None: it is, or there is none)."""
        pq_path, _ = self.table_paths(stem)
        if not pq_path.exists():
            return None
        meta = read_table_metadata(pq_path)
        if meta is None:
            return "no tmpd metadata (written before tables carried it, or not by tmpd)"
        if meta.get("points_sha256") != points_sha256:
            return "a table of another plan (its points differ: inputs, model or code changed)"
        return None

    def move_aside(self, stem: str) -> list[tuple[Path, Path]]:
        """Move ``OUT/<stem>.parquet`` and ``.csv`` into ``OUT/stale/`` as ``<stem>.<when>.parquet``
        and ``.csv`` (``when``: the table's ``written_utc``, else its modification time; UTC,
        ``YYYYMMDDTHHMMSSZ``), each with one atomic rename; a name taken gets ``-1``, ``-2``, ...

        Returns the ``(from, to)`` pairs moved.
        """
        pq_path, csv_path = self.table_paths(stem)
        present = [p for p in (pq_path, csv_path) if p.exists()]
        if not present:
            return []
        meta = read_table_metadata(pq_path) if pq_path.exists() else None
        when = _stamp(meta.get("written_utc") if isinstance(meta, dict) else None, present[0])
        stale = self.out / STALE_DIR
        moved = []
        try:
            stale.mkdir(exist_ok=True)
            n = 0
            while True:
                base = f"{stem}.{when}" + (f"-{n}" if n else "")
                if not any((stale / f"{base}{p.suffix}").exists() for p in (pq_path, csv_path)):
                    break
                n += 1
            for p in (pq_path, csv_path):  # the Parquet file first: it is what says "current"
                if p.exists():
                    dest = stale / f"{base}{p.suffix}"
                    os.replace(p, dest)
                    moved.append((p, dest))
        except OSError as exc:
            raise environment_fault("moving the previous table aside", exc, exc.filename or stale) from exc
        return moved


def table_metadata(*, campaign: str, table: str, quick: bool, keys: list[str], ok: int,
                   context=None) -> dict:
    """The ``tmpd`` metadata of an assembled table (the report reads exactly these keys).

    ``points_sha256`` is the SHA-256 of the plan's point keys, in plan order, joined by newlines:
    a table whose value differs holds another plan (other inputs, model or code).
    """
    return {
        "format": TABLE_FORMAT,
        "campaign": campaign,
        "table": table,
        "quick": bool(quick),
        "points_total": len(keys),
        "points_ok": int(ok),
        "complete": int(ok) == len(keys),
        "points_sha256": points_sha256(keys),
        "context": canonical(context) if context is not None else None,
        "written_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    }


def points_sha256(keys: list[str]) -> str:
    """SHA-256 (hex) of the point keys in plan order joined by newlines."""
    return hashlib.sha256("\n".join(keys).encode("ascii")).hexdigest()


def read_table_metadata(path: str | Path) -> dict | None:
    """The ``tmpd`` metadata of an assembled table (a dict), or None if it has none or cannot be read."""
    try:
        schema = pq.read_schema(path)
        raw = (schema.metadata or {}).get(TABLE_META_KEY)
        meta = json.loads(raw) if raw is not None else None
    except Exception:
        return None
    return meta if isinstance(meta, dict) else None


def _stamp(written_utc, path: Path) -> str:
    """A file-name-safe UTC time: ``written_utc`` (ISO) if it parses, else ``path``'s mtime."""
    t = None
    if isinstance(written_utc, str):
        try:
            t = _dt.datetime.fromisoformat(written_utc)
        except ValueError:
            t = None
    if t is None:
        try:
            t = _dt.datetime.fromtimestamp(path.stat().st_mtime, _dt.timezone.utc)
        except OSError:
            t = _dt.datetime.now(_dt.timezone.utc)
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.timezone.utc)
    return t.astimezone(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
