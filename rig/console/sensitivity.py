"""``tmpd sensitivity FILE``: a Morris or Sobol' study over uncertain inputs (:func:`rig.sensitivity.run_study`;
resumes). Prints the indices per metric; ``--json`` the whole result (keys in docs/json.md)."""
from __future__ import annotations

import argparse

from tmpd.analysis.jsonio import dumps
from tmpd.analysis.sensitivity import METRIC_SETS
from tmpd.rig.console.common import positive_int
from tmpd.rig.sensitivity import run_study


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="study TOML file (data/sensitivity/*.toml)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output directory (default ./results/<study name>): design.csv, campaign.toml, "
                             "the campaign's table, metrics.csv, indices.csv, study.json")
    parser.add_argument("--workers", type=positive_int, metavar="N", default=None,
                        help="local worker processes (default: all cores; 1 = in this process)")
    parser.add_argument("--scheduler", metavar="ADDR", default=None,
                        help="run on Dask: 'local' for a LocalCluster on loopback, or tcp://HOST:PORT")
    parser.add_argument("--dry-run", action="store_true", help="validate the study and its points; run nothing")
    parser.add_argument("--stored", action="store_true",
                        help="run nothing: derive the metrics and indices from the stored table as it is (its flags, "
                             "such as stale: computed by another model, are printed and kept in study.json)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args: argparse.Namespace) -> int:
    res = run_study(args.file, args.out, args.workers, args.scheduler, args.dry_run, stored=args.stored)
    if args.json:
        print(dumps(res.to_dict()))
        return 0 if not res.missing and res.campaign.get("failed", 0) == 0 else 1
    c = res.campaign
    print(f"tmpd sensitivity: {res.study.name}: {res.study.method}, {len(res.study.factors)} factors, "
          f"{res.rows} design rows, {c['total']} points ({c['skipped']} stored, {c.get('run', 0)} run, "
          f"{c.get('failed', 0)} failed); {res.wall_s:.1f} s; out {res.out}")
    for f in res.flags:
        print(f"tmpd sensitivity: stored table flagged: {f}")
    if res.edge_searches:
        print(f"tmpd sensitivity: {res.edge_searches} searches peaked at their band's edge: "
              + ("kept as lower bounds of the peak (study.edge_peaks = 'keep')" if res.study.edge_peaks == "keep"
                 else "their metrics dropped (study.edge_peaks = 'drop')"))
    if args.dry_run:
        return 0
    units = METRIC_SETS[res.study.metrics][1]
    if res.indices is not None:
        for m, g in res.indices.groupby("metric", sort=False):
            u = units.get(m, "")
            print(f"\n{m} ({u}):")
            if res.study.method == "morris":
                print(f"  {'factor':32s} {'mu*':>11s} {'+-95%':>10s} {'mu':>11s} {'sigma':>11s}")
                for _, r in g.iterrows():
                    print(f"  {r['factor']:32s} {r['mu_star']:11.4g} {r['mu_star_conf']:10.3g} {r['mu']:11.4g} "
                          f"{r['sigma']:11.4g}")
            else:
                print(f"  {'factor':32s} {'S1':>8s} {'+-95%':>7s} {'ST':>8s} {'+-95%':>7s}")
                for _, r in g.iterrows():
                    print(f"  {r['factor']:32s} {r['S1']:8.3f} {r['S1_conf']:7.3f} {r['ST']:8.3f} {r['ST_conf']:7.3f}")
    for m, why in res.missing.items():
        print(f"{m}: no indices: {why}")
    return 0 if not res.missing and c.get("failed", 0) == 0 else 1
