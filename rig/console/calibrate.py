"""``tmpd calibrate``: fit the inputs the paper does not state to its reported frequencies
(:func:`sim.calibration.calibrate`) and write ``data/calibrated.toml``."""
from __future__ import annotations

from pathlib import Path

from tmpd.analysis.jsonio import dumps
from tmpd.sim.calibration import calibrate, write_calibrated


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--dry-run", action="store_true", help="fit and print, but do not write data/calibrated.toml")
    parser.add_argument("--data-dir", type=Path, default=None, help="data directory (default: the project's data/)")


def run(args) -> int:
    report = calibrate(args.data_dir)
    path = None if args.dry_run else write_calibrated(report, args.data_dir)
    if args.json:
        print(dumps({**report, "written": str(path) if path else None}))
        return 0
    names = ("free f1", "free f2", "fixed f1", "fixed f2")
    print("Target (paper, Sec. 4.1): " + ", ".join(f"{n} {v:.2f} Hz" for n, v in zip(names, report["data"].values())))
    print(f"{'reading':36s} {'rms %':>7s} {'max %':>7s}  plausible  fitted values")
    for r in report["readings"]:
        vals = ", ".join(f"{k}={v:.4g}" for k, v in r["parameters"].items())
        flag = "yes" if r["plausible"] else "no"
        print(f"{r['reading']:36s} {100 * r['rms_error']:7.2f} {100 * r['max_error']:7.2f}  {flag:9s}  {vals}")
        for why in r["at_bound"]:
            print(f"{'':36s} {'':17s}  at its bound: {why}")
        for why in r["problems"]:
            print(f"{'':36s} {'':17s}  {why}")
    print(f"chosen: {report['chosen']}")
    d = report["damping"]
    print(f"damping ratio zeta = {d['zeta']:.5f} (baseline peak {1e3 * d['model_peak_m']:.3f} mm at "
          f"{d['peak_frequency_hz']:.3f} Hz, A = {d['data']['sec4.fig10_force']} N)")
    v = report["validation"]
    print(f"check, not fitted: configuration 2 first mode {v['pd_fixed_f1_hz']:.3f} Hz (particles fixed) to "
          f"{v['pd_free_f1_hz']:.3f} Hz (free); the paper's PD peak {v['sec4.pd_peak_frequency_hz']:.2f} Hz")
    if path:
        print(f"written: {path}")
    return 0
