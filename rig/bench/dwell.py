"""``tmpd bench dwell``: Sec. 3's steady-state dwell against the 20-s-dwell-from-rest reference.

Runs ``data/campaigns/bench_sec3_dwell.toml`` through the campaign runner (so it resumes and scales
out like any campaign), then pairs every reference point with the plan's point at the same
configuration, level and frequency (:func:`analysis.sec3.dwell_comparison`) and writes
``dwell.csv`` into the campaign's result folder.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from tmpd.analysis.sec3 import dwell_comparison
from tmpd.rig.campaign.runner import run_campaign
from tmpd.rig.campaign.spec import load_campaign
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import data_dir

CAMPAIGN = "bench_sec3_dwell"


def bench_dwell(workers: int | None = None, out: str | Path = "results", analyse_only: bool = False,
                stream=None) -> dict:
    """Run (unless ``analyse_only``) and analyse the dwell benchmark; ``table`` (path), ``rows``
    (the comparison DataFrame), ``file`` (the CSV written), ``failed`` (points that failed)."""
    stream = stream if stream is not None else sys.stderr
    path = data_dir() / "campaigns" / f"{CAMPAIGN}.toml"
    spec = load_campaign(path)
    out = Path(out)
    table_path = out / spec.name / f"{spec.table_name}.parquet"
    failed = 0
    if not analyse_only:
        summary = run_campaign(path, workers=workers, out=out / spec.name, stream=stream)
        failed = int(getattr(summary, "failed", 0))
    if not table_path.exists():
        raise InputError(f"{table_path}: no stored table; run `tmpd bench dwell` first")
    rows = dwell_comparison(pd.read_parquet(table_path))
    file = table_path.parent / "dwell.csv"
    rows.to_csv(file, index=False)
    return {"table": table_path, "rows": rows, "file": file, "failed": failed}
