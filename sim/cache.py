"""The settled-bed cache folder, checked before any work (:func:`check_cache_dir`).

Settled beds are cached under :func:`sim.coupled.cache_dir` (``$TMPD_CACHE_DIR``, else
``~/.cache/tmpd``) in ``beds/``; a folder that cannot be written would fail every DEM point only
after its simulation.  Checking up front turns that into one :class:`~sim.errors.InputError`.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from tmpd.sim.coupled import cache_dir  # the simulator's own rule for where the cache is
from tmpd.sim.errors import InputError


def check_cache_dir() -> Path:
    """Create the beds folder of the cache if missing and test-write a file in it; return the folder.

    Raises
    ------
    InputError
        ``TMPD_CACHE_DIR = '...': not a writable folder (...); valid: a folder you can write, or
        unset it`` (a file in its place, no write permission, a read-only or full file system).
    """
    root = cache_dir()
    beds = root / "beds"
    try:
        beds.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmpd-write-test-", dir=beds)
        try:
            os.write(fd, b"ok")
        finally:
            os.close(fd)
            os.unlink(tmp)
    except OSError as exc:
        why = exc.strerror or str(exc)
        if exc.filename and Path(exc.filename) != beds:
            why = f"{why}: {exc.filename}"
        if os.environ.get("TMPD_CACHE_DIR"):
            raise InputError(f"TMPD_CACHE_DIR = {str(root)!r}: not a writable folder ({why}); "
                             "valid: a folder you can write, or unset it") from None
        raise InputError(f"the bed cache {str(root)!r} (default; TMPD_CACHE_DIR unset): not a writable folder "
                         f"({why}); valid: set TMPD_CACHE_DIR to a folder you can write") from None
    return beds
