"""The result store: one atomic Parquet file and one JSON manifest per point.

Layout under the output directory ``OUT``::

    OUT/.lock                    held (flock) by the run using OUT
    OUT/points/<key>.parquet     the point's result table
    OUT/points/<key>.json        its manifest (written last: the commit marker)
    OUT/<table>.parquet, .csv    the assembled campaign table

Each file is written to a temporary file in the same directory, flushed and
fsynced, then moved into place with :func:`os.replace`.  A point is *valid* only if its manifest parses, has status ``ok``,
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
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Iterator

import pyarrow as pa
import pyarrow.parquet as pq

from tmpd.sim.errors import InputError
from tmpd.sim.provenance import code_version

from .spec import Point, canonical, canonical_json
from .tasks import frame_to_parquet

MANIFEST_FORMAT = "tmpd.campaign.point/1"
_TMP_PREFIX = ".tmp-"


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically: temp file in the same directory, fsync, replace.

    The directory is not fsynced: after a power failure the newest renames may
    be missing, which only means those points are recomputed (a kill of the
    process loses nothing that was replaced).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=_TMP_PREFIX + path.name + ".", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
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
            raise InputError(f"--out {str(self.out)!r}: cannot create ({exc.strerror})") from None

    # ----------------------------------------------------------------- housekeeping

    @contextmanager
    def lock(self) -> Iterator[None]:
        """Hold ``OUT/.lock`` exclusively for the run (released by the OS even on SIGKILL)."""
        fh = open(self.out / ".lock", "a+")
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

    def write_table(self, stem: str, frame) -> tuple[Path, Path]:
        """Write the assembled table as ``OUT/<stem>.parquet`` and ``.csv``, atomically."""

        pq_path = self.out / f"{stem}.parquet"
        csv_path = self.out / f"{stem}.csv"
        atomic_write_bytes(pq_path, frame_to_parquet(frame))
        buf = io.StringIO()
        frame.to_csv(buf, index=False, float_format="%.17g", lineterminator="\n")
        atomic_write_bytes(csv_path, buf.getvalue().encode("utf-8"))
        return pq_path, csv_path
