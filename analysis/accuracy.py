"""Speed against error of the fidelity settings, from a stored table (``tmpd bench accuracy`` runs it).

For every fidelity setting at every scene point of a ``data/campaigns/bench_accuracy.toml``-like
table, :func:`compare` sets the run beside the campaign's ``reference`` setting on the same point
from the same settled bed:

* CPU time of each run (process time: the fair speed measure on a shared machine; wall time is
  kept too) and the speed-up over the reference (both measured by the same command);
* relative error of the tip amplitude, of the energy dissipated (structural + particles) and of the
  drive's work;
* the worst of those errors over all points, and the Pareto front (total wall time against worst
  error). The candidate default is the fastest setting whose worst error is within ``--tolerance``
  (1 %) at every point (:func:`choose`).

The bench (:mod:`rig.bench.accuracy`) writes, in the campaign's result folder: ``accuracy.csv`` (one row per setting and point),
``accuracy_summary.csv`` (one row per setting), ``accuracy_pareto.png``.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from tmpd.sim.errors import InputError

CAMPAIGN = "bench_accuracy"
METRICS = ("amplitude", "dissipated", "work_external")


def compare(table, reference: str = "reference"):
    """Per (setting, point) errors and speed-up against ``reference`` (pandas DataFrame in, two out)."""

    df = table.copy()
    for col in ("dissipation_particles", "dissipation_structural", "work_external"):
        if col not in df:
            df[col] = np.nan
    df["dissipated"] = df["dissipation_structural"].fillna(0.0) + df["dissipation_particles"].fillna(0.0)
    ref = df[df["setting"] == reference].set_index("point_name")
    if ref.empty:
        raise InputError(f"the table has no rows of setting {reference!r}; valid: a campaign with a reference setting")
    rows = []
    for _, r in df.iterrows():
        if r["point_name"] not in ref.index:
            continue
        q = ref.loc[r["point_name"]]
        t, tq = _time(r), _time(q)
        row = {"setting": r["setting"], "order": r.get("settings", len(rows)), "point_name": r["point_name"], "config": r["config"], "level": r["level"],
               "frequency": r["frequency"], "method": r["method"], "time": t, "wall_time": r["wall_time"],
               "speedup": tq / t if t > 0 else math.inf}
        for m in METRICS:
            row[f"{m}_ref"] = q[m]
            row[f"{m}_err"] = abs(r[m] / q[m] - 1.0) if q[m] else math.nan
        row["worst_err"] = max(row[f"{m}_err"] for m in METRICS)
        rows.append(row)
    per = pd.DataFrame(rows)
    summary = per.groupby("setting", sort=False).agg(
        time=("time", "sum"), wall_time=("wall_time", "sum"), worst_err=("worst_err", "max"),
        amplitude_err=("amplitude_err", "max"), dissipated_err=("dissipated_err", "max"),
        work_err=("work_external_err", "max"), points=("point_name", "count"), order=("order", "min")).reset_index()
    summary["speedup"] = summary.loc[summary.setting == reference, "time"].iloc[0] / summary["time"]
    summary = summary.sort_values("time").reset_index(drop=True)
    best = np.inf
    front = []
    for e in summary["worst_err"]:
        front.append(bool(e < best))
        best = min(best, e)
    summary["pareto"] = front
    return per, summary


def _time(row) -> float:
    """CPU time of a run where recorded (closed-form rows have none: their wall time), else wall time."""
    c = row.get("cpu_time", math.nan) if hasattr(row, "get") else math.nan
    return float(c) if c == c else float(row["wall_time"])


#: CPU times within this fraction of each other are a tie (run-to-run timing scatter on this machine)
TIE = 0.05


def choose(summary, tolerance: float = 0.01, reference: str = "reference", tie: float = TIE) -> str | None:
    """The fastest setting (other than the reference) within ``tolerance`` on every metric at every point.

    Settings whose CPU time is within ``tie`` of the fastest are tied; of those, the one listed first in
    the campaign (column ``order``: the campaign lists the simpler settings first) is chosen, so that a
    timing scatter of a few per cent does not pick a setting that changes more knobs for nothing."""
    ok = summary[(summary["worst_err"] <= tolerance) & (summary["setting"] != reference)]
    if ok.empty:
        return None
    tied = ok[ok["time"] <= ok["time"].min() * (1.0 + tie)]
    key = "order" if "order" in tied else "time"
    return str(tied.sort_values(key)["setting"].iloc[0])


def plot(summary, chosen: str | None, path: Path, tolerance: float) -> None:
    matplotlib.use("Agg")

    fig, ax = plt.subplots(figsize=(7, 4.5))
    err = np.maximum(summary["worst_err"].to_numpy(), 1e-6)
    ax.scatter(summary["time"], err, c=["C3" if p else "C0" for p in summary["pareto"]], zorder=3)
    for s, w, e in zip(summary["setting"], summary["time"], err):
        ax.annotate(s + (" (chosen)" if s == chosen else ""), (w, e), fontsize=7, xytext=(3, 3),
                    textcoords="offset points")
    ax.axhline(tolerance, color="k", lw=0.8, ls="--", label=f"tolerance {100 * tolerance:g} %")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("CPU time over all points (s)")
    ax.set_ylabel("worst relative error over points and metrics")
    ax.set_title("Speed against error of the fidelity settings (red: Pareto front)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
