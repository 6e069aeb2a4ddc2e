"""Where a result came from: the package version and the git commit of the code that made it."""
from __future__ import annotations

import hashlib
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from tmpd.sim.parameters import data_dir


def code_version() -> dict:
    """Package version and, when the package sits in a git work tree, commit and dirty flag."""
    try:
        pkg = version("tmpd")
    except PackageNotFoundError:
        pkg = None
    info: dict[str, Any] = {"package": pkg, "git_commit": None, "git_dirty": None}
    root = Path(__file__).resolve().parents[1]
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                                text=True, timeout=10)
        if commit.returncode == 0:
            info["git_commit"] = commit.stdout.strip()
            status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                                    capture_output=True, text=True, timeout=30)
            if status.returncode == 0:
                info["git_dirty"] = bool(status.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        pass
    return info


def _digest(files) -> str:
    h = hashlib.sha256()
    for f in sorted(files):
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


#: the data files a simulation reads (``data/``, or ``$TMPD_DATA_DIR``): what :func:`model_digest` hashes.
#: Not the files that judge a result (``paper_results.toml``, ``check_bounds.toml``, ``deviations.toml``):
#: a changed bound or attribution must not make every stored result stale
MODEL_FILES = ("inputs.toml", "assumed.toml", "calibrated.toml", "fidelity.toml", "dem_numerics.toml",
               "validity.toml", "shaker.toml")


def model_digest() -> dict:
    """What every simulated result depends on besides its inputs: hashes of the data files of
    :data:`MODEL_FILES` (inputs, assumptions, calibration, fidelity defaults, the DEM's numerics, the
    validity envelope, the shaker; ``$TMPD_DATA_DIR`` if set) and of the simulator's sources
    (``sim/**/*.py``).

    A stored result whose digest differs was computed by another model. The campaign tasks add
    their own module's hash (:func:`file_digest`) to make the point keys' context.
    """
    sim_dir = Path(__file__).resolve().parent
    d = data_dir()
    return {"data": _digest(p for p in (d / n for n in MODEL_FILES) if p.is_file()), "sim": _digest(sim_dir.rglob("*.py"))}


def file_digest(path: str | Path) -> str:
    """The 16-hex-digit hash of one file (name and bytes), as :func:`model_digest` hashes each group."""
    return _digest([Path(path).resolve()])


def files_digest(paths) -> str:
    """The 16-hex-digit hash of several files (names and bytes, in name order), as one group of
    :func:`model_digest`; e.g. the rig modules a campaign task simulates with."""
    return _digest([Path(p).resolve() for p in paths])
