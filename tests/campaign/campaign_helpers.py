"""Helpers for the campaign tests: test-only task kinds and campaign-file writers.

Imported by the tests (pytest puts this directory on ``sys.path``) and, by
module path ``campaign_helpers``, by worker processes.
"""
from __future__ import annotations

import os
import sys
import textwrap
from pathlib import Path

import numpy as np

from tmpd.rig.campaign.tasks import check_keys, register_task
from tmpd.sim.errors import InputError

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
PYTHON = sys.executable


def _check_flaky(point: dict) -> None:
    check_keys("", {k: v for k, v in point.items() if k != "fidelity"}, ("x", "fail_at", "crash_at", "rows"),
               required=("x",))
    if not isinstance(point["x"], (int, float)):
        raise InputError(f"x = {point['x']!r}: valid: a number")


@register_task("flaky", validate=_check_flaky)
def flaky(point: dict, seed: int):
    """y = x^2 plus a seeded uniform draw; raises at ``fail_at``, kills its process at ``crash_at``."""
    x = point["x"]
    if x == point.get("crash_at"):
        os._exit(7)
    if x == point.get("fail_at"):
        raise ValueError(f"x = {x} is where this task fails")
    u = float(np.random.default_rng(seed).uniform())
    rows = int(point.get("rows", 1))
    if rows == 1:
        return {"y": float(x) ** 2, "u": u}
    import pandas as pd

    return pd.DataFrame({"j": np.arange(rows), "y": float(x) ** 2 + np.arange(rows), "u": u})


def _check_running_sum(point: dict) -> None:
    check_keys("", {k: v for k, v in point.items() if k not in ("fidelity", "previous")}, ("x", "g", "fail_at"),
               required=("x", "g"))


@register_task("running_sum", validate=_check_running_sum, chains=True)
def running_sum(point: dict, seed: int):
    """y = g * x + the previous point's y in its chain (a chain's running sum); raises at ``fail_at``."""
    if point["x"] == point.get("fail_at"):
        raise ValueError(f"x = {point['x']} is where this task fails")
    prev = point["previous"]
    return {"y": point["g"] * point["x"] + (prev[0]["y"] if prev else 0.0), "links": (prev[0]["links"] + 1) if prev else 1}


def write(path: Path, text: str) -> Path:
    """Write dedented ``text`` to ``path`` and return it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).lstrip(), encoding="utf-8")
    return path


def sdof_campaign(path: Path, *, name: str = "t", freqs=(5.0, 5.5, 6.0, 6.5), dampings=(0.01, 0.05),
                  sleep_s: float = 0.0, replicates: int = 1, extra: str = "") -> Path:
    """A small sdof_frf campaign file with 1 % seeded noise (so seeds matter)."""
    return write(path, f"""
        [campaign]
        name = "{name}"
        task = "rig.campaign.sdof:sdof_frf"
        seed = 7
        replicates = {replicates}

        [scene]
        mass_kg = 1.0
        stiffness_n_per_m = 1388.3
        force_n = 0.1
        noise_rel = 0.01
        sleep_s = {sleep_s!r}

        [sweep]
        damping_ratio = {list(dampings)!r}
        frequency_hz = {list(freqs)!r}
        {extra}
        """)


def subprocess_env() -> dict:
    """Environment for ``python -m tmpd.rig.console campaign`` in a subprocess: repo and helpers importable."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(HERE), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


WARMUPS = {"count": 0}


def _warm() -> None:
    WARMUPS["count"] += 1


@register_task("warm", warmup=_warm)
def warm(point: dict, seed: int) -> dict:
    """Reports how often this process ran the warmup hook, and its pid."""
    return {"x": point["x"], "warmups": WARMUPS["count"], "pid": os.getpid()}


@register_task("env_probe")
def env_probe(point: dict, seed: int):
    """The data folder the worker's model would read (sim.parameters.data_dir)."""
    from tmpd.sim.parameters import data_dir

    return {"data_dir": str(data_dir())}


#: a chained campaign file of the running_sum task (3 chains along x of 4 points); ``{scene}`` and
#: ``{extra}`` (campaign keys) to fill
CHAIN_FILE = """
[campaign]
name = "ch"
task = "running_sum"
modules = ["campaign_helpers"]
chain = "x"
{extra}

[scene]
{scene}

[sweep]
g = [1, 10, 100]
x = [1, 2, 3, 4]
"""

#: a campaign file of the flaky task (6 points); ``{scene}`` to fill
FLAKY_FILE = """
[campaign]
name = "fl"
task = "flaky"
modules = ["campaign_helpers"]
seed = 3

[scene]
{scene}

[sweep]
x = [1, 2, 3, 4, 5, 6]
"""
