"""Speed against error: ``tmpd bench accuracy``.

Runs ``data/campaigns/bench_accuracy.toml`` through the campaign runner (so it resumes) and, for every
fidelity setting at every scene point, compares with the campaign's ``reference`` setting run on the
same point from the same settled bed:

* CPU time of each run (process time: the fair speed measure on a shared machine; wall time is
  kept too) and the speed-up over the reference (both measured by the same command);
* relative error of the tip amplitude, of the energy dissipated (structural + particles) and of the
  drive's work;
* the worst of those errors over all points, and the Pareto front (total wall time against worst
  error). The candidate default is the fastest setting whose worst error is within ``--tolerance``
  (1 %) at every point.

Outputs in the campaign's result folder: ``accuracy.csv`` (one row per setting and point),
``accuracy_summary.csv`` (one row per setting), ``accuracy_pareto.png``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

CAMPAIGN = "bench_accuracy"
METRICS = ("amplitude", "dissipated", "work_external")


def compare(table, reference: str = "reference"):
    """Per (setting, point) errors and speed-up against ``reference`` (pandas DataFrame in, two out)."""
    import pandas as pd

    from sim.errors import InputError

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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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


def add_arguments(parser) -> None:
    parser.add_argument("--quick", action="store_true", help="the campaign's quick version (shorter runs)")
    from rig.campaign.cli import positive_int

    parser.add_argument("--workers", type=positive_int, default=None, help="local worker processes (default all cores)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="results folder (default results/)")
    parser.add_argument("--tolerance", type=float, default=0.01, help="error bound for the default (default 0.01)")
    parser.add_argument("--analyse-only", action="store_true", help="do not run; analyse the stored table")
    parser.add_argument("--campaign", type=Path, default=None, metavar="FILE",
                        help="another campaign of the same form (settings incl. 'reference' x points; default "
                             "data/campaigns/bench_accuracy.toml; bench_lowlevel.toml: the low levels)")


def run(args) -> int:
    import pandas as pd

    from analysis.jsonio import dumps
    from rig.campaign.runner import run_campaign
    from sim.errors import InputError
    from sim.parameters import data_dir

    if not 0 < args.tolerance < 1:
        raise InputError(f"--tolerance = {args.tolerance!r}; valid: a relative error in (0, 1)")
    out = Path(args.out)
    path = Path(args.campaign) if getattr(args, "campaign", None) else data_dir() / "campaigns" / f"{CAMPAIGN}.toml"
    if not path.is_file():
        raise InputError(f"--campaign = {str(path)!r}: no such file; valid: a campaign file like "
                         f"data/campaigns/{CAMPAIGN}.toml")
    from rig.campaign.spec import load_campaign

    spec = load_campaign(path, quick=args.quick)  # validated before any run
    campaign = spec.name
    table_path = out / campaign / f"{spec.table_name}.parquet"
    if not args.analyse_only:
        import sys

        summary = run_campaign(path, quick=args.quick, workers=args.workers, out=out / campaign, stream=sys.stderr)
        if getattr(summary, "failed", 0):
            print(f"tmpd bench accuracy: {summary.failed} points failed; analysing the others", file=sys.stderr)
    points = sorted((table_path.parent / "points").glob("*.parquet"))
    if table_path.exists():
        table, partial = pd.read_parquet(table_path), None
    elif points:  # an interrupted run: analyse the points stored so far
        table = pd.concat([pd.read_parquet(f) for f in points], ignore_index=True)
        table = table[table["fidelity_duration_cap"].notna()] if "fidelity_duration_cap" in table else table
        partial = len(table)
    else:
        raise InputError(f"{table_path}: no stored table; run `tmpd bench accuracy{' --quick' if args.quick else ''}"
                         f"{'' if path.stem == CAMPAIGN else ' --campaign ' + str(path)}` first")
    per, summary = compare(table)
    chosen = choose(summary, args.tolerance)
    folder = table_path.parent
    per.to_csv(folder / "accuracy.csv", index=False)
    summary.to_csv(folder / "accuracy_summary.csv", index=False)
    plot(summary, chosen, folder / "accuracy_pareto.png", args.tolerance)
    if args.json:
        print(dumps({"table": str(table_path), "partial_points": partial, "summary": summary.to_dict(orient="records"),
                     "per_point": per.to_dict(orient="records"), "chosen": chosen, "tolerance": args.tolerance,
                     "files": [str(folder / f) for f in ("accuracy.csv", "accuracy_summary.csv", "accuracy_pareto.png")]}))
        return 0
    print(f"{'setting':26s} {'CPU s':>9s} {'speed-up':>9s} {'amplitude':>10s} {'dissipated':>10s} {'work':>9s} {'worst':>9s}")
    for _, r in summary.iterrows():
        print(f"{r.setting:26s} {r.time:9.1f} {r.speedup:9.2f} {100 * r.amplitude_err:9.3f}% "
              f"{100 * r.dissipated_err:9.3f}% {100 * r.work_err:8.3f}% {100 * r.worst_err:8.3f}%{'  pareto' if r.pareto else ''}")
    if partial is not None:
        print(f"partial: {partial} stored points of an interrupted run; points analysed: "
              + ", ".join(sorted(per['point_name'].unique())))
    print(f"fastest within {100 * args.tolerance:g} % at every point: {chosen or 'none'}")
    print(f"written: {folder / 'accuracy.csv'}, {folder / 'accuracy_summary.csv'}, {folder / 'accuracy_pareto.png'}")
    return 0
