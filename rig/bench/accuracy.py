"""``tmpd bench accuracy``: speed against error of the fidelity settings.

Runs a campaign of the form of ``data/campaigns/bench_accuracy.toml`` (settings including
``reference``, times scene points) through the campaign runner (so it resumes), then compares every
setting with the reference on the same point (:func:`analysis.accuracy.compare`), picks the fastest
setting within the tolerance everywhere (:func:`analysis.accuracy.choose`) and writes
``accuracy.csv``, ``accuracy_summary.csv`` and ``accuracy_pareto.png`` into the campaign's result
folder.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from tmpd.analysis.accuracy import CAMPAIGN, choose, compare, plot
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.campaign.spec import load_campaign
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import data_dir


def bench_accuracy(campaign: str | Path | None = None, quick: bool = False, workers: int | None = None,
                   out: str | Path = "results", tolerance: float = 0.01, analyse_only: bool = False,
                   stream=None) -> dict:
    """Run (unless ``analyse_only``) and analyse the speed-vs-error campaign.

    ``tolerance`` is the relative error bound of the default (-).  Returns ``table`` (path),
    ``partial_points`` (rows of an interrupted run analysed, or None), ``per_point`` and ``summary``
    (DataFrames), ``chosen`` (setting or None), ``tolerance``, ``files`` (written) and ``campaign``
    (the file).
    """
    stream = stream if stream is not None else sys.stderr
    if not 0 < tolerance < 1:
        raise InputError(f"--tolerance = {tolerance!r}; valid: a relative error in (0, 1)")
    out = Path(out)
    path = Path(campaign) if campaign else data_dir() / "campaigns" / f"{CAMPAIGN}.toml"
    if not path.is_file():
        raise InputError(f"--campaign = {str(path)!r}: no such file; valid: a campaign file like "
                         f"data/campaigns/{CAMPAIGN}.toml")
    spec = load_campaign(path, quick=quick)  # validated before any run
    table_path = out / spec.name / f"{spec.table_name}.parquet"
    if not analyse_only:
        summary = run_campaign(path, quick=quick, workers=workers, out=out / spec.name, stream=stream)
        if getattr(summary, "failed", 0):
            print(f"tmpd bench accuracy: {summary.failed} points failed; analysing the others", file=stream)
    points = sorted((table_path.parent / "points").glob("*.parquet"))
    if table_path.exists():
        table, partial = pd.read_parquet(table_path), None
    elif points:  # an interrupted run: analyse the points stored so far
        table = pd.concat([pd.read_parquet(f) for f in points], ignore_index=True)
        table = table[table["fidelity_duration_cap"].notna()] if "fidelity_duration_cap" in table else table
        partial = len(table)
    else:
        raise InputError(f"{table_path}: no stored table; run `tmpd bench accuracy{' --quick' if quick else ''}"
                         f"{'' if path.stem == CAMPAIGN else ' --campaign ' + str(path)}` first")
    per, summary = compare(table)
    chosen = choose(summary, tolerance)
    folder = table_path.parent
    files = [folder / f for f in ("accuracy.csv", "accuracy_summary.csv", "accuracy_pareto.png")]
    per.to_csv(files[0], index=False)
    summary.to_csv(files[1], index=False)
    plot(summary, chosen, files[2], tolerance)
    return {"table": table_path, "partial_points": partial, "per_point": per, "summary": summary, "chosen": chosen,
            "tolerance": tolerance, "files": files, "campaign": path}
