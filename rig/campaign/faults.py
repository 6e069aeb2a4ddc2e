"""Environment faults: the file system or the OS refused (disk full, no permission, read-only).

Not the user's input and not a failed point: the console prints them as one line
``tmpd <cmd>: environment fault: <what> (<path>): <strerror>`` and exits 4.  An
:class:`OSError` raised here carries ``what`` (the operation, in words) as an attribute;
the console formats any other :class:`OSError` the same way without it.
"""
from __future__ import annotations

import os
from pathlib import Path

from tmpd.sim.errors import describe_os_error


def environment_fault(what: str, exc: OSError, path: str | Path | None = None) -> OSError:
    """An :class:`OSError` like ``exc`` (same errno, hence same subclass) naming ``what`` was being
    done and the path (``path``, else the one in ``exc``); raise it ``from exc``."""
    where = path if path is not None else exc.filename
    strerror = exc.strerror or (os.strerror(exc.errno) if exc.errno else str(exc))
    if exc.errno is not None:
        new = OSError(exc.errno, strerror, None if where is None else str(where))
    else:
        new = OSError(strerror)
        new.filename = None if where is None else str(where)
    new.what = what
    return new


describe = describe_os_error  # one description of an OSError, shared with the console (sim.errors)
