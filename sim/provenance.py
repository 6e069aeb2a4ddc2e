"""Where a result came from: the package version and the git commit of the code that made it."""
from __future__ import annotations

import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any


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
