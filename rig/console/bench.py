"""``tmpd bench``: timing benchmarks (they print figures; they are not pass/fail tests).

``tmpd bench dem [--json] [--steps N] [--lammps]``: the DEM kernel on the paper's bed
(:func:`rig.bench.dem.bench_dem`, beside LAMMPS with ``--lammps``).  ``tmpd bench accuracy``:
speed against error of the fidelity settings (:func:`rig.bench.accuracy.bench_accuracy`).
``tmpd bench steady``: the steady-state rules against long records
(:func:`rig.bench.steady.bench_steady`).  ``tmpd bench dwell``: Sec. 3's steady-state dwell against
the 20-s-dwell-from-rest reference (:func:`rig.bench.dwell.bench_dwell`).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from tmpd.analysis.jsonio import dumps
from tmpd.rig.bench.accuracy import bench_accuracy
from tmpd.rig.bench.dem import BENCHES, REFERENCE_FRACTION, bench_dem, lammps_executable
from tmpd.rig.bench.dwell import bench_dwell
from tmpd.rig.bench.shake_dt import FRACTIONS, shake_dt
from tmpd.rig.bench.steady import bench_steady
from tmpd.rig.console.common import finite_float, positive_int
from tmpd.sim.errors import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("which", choices=BENCHES,
                        help="what to benchmark: dem (the DEM engine), accuracy (fidelity settings: speed against error), "
                             "steady (the steady-state rules against long records), dwell (Sec. 3's steady-state dwell against "
                             "the 20 s dwell from rest), shake-dt (the shaken box's power and loss factor against the DEM step)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--steps", type=int, default=None,
                        help="timed steps per level (default: one whole drive cycle)")
    parser.add_argument("--repeat", type=int, default=2, help="timed repeats per level, best taken (default 2)")
    parser.add_argument("--freq", type=finite_float, default=None,
                        help="drive frequency (Hz; default 10, bench shake-dt 20)")
    parser.add_argument("--levels", type=finite_float, nargs="+", default=None, metavar="G",
                        help="acceleration amplitudes in g (default 0.5 3; bench shake-dt 0.5 1 3 5)")
    parser.add_argument("--lammps", action="store_true",
                        help="bench dem: also run the same scene in LAMMPS and print its time per step beside ours")
    parser.add_argument("--lmp", default="lmp", metavar="PATH", help="the LAMMPS executable (default lmp)")
    parser.add_argument("--friction-model", default="coulomb", choices=("coulomb", "mindlin"),
                        help="bench shake-dt: the tangential law (default coulomb, the paper's Eq. 17)")
    parser.add_argument("--fractions", type=finite_float, nargs="+", default=None, metavar="F",
                        help="bench shake-dt: DEM steps as increasing fractions of the contact time, the first the "
                             f"reference (default {' '.join(f'{f:g}' for f in FRACTIONS)})")
    _accuracy_arguments(parser.add_argument_group("bench accuracy"))
    _steady_arguments(parser.add_argument_group("bench steady"))


def _accuracy_arguments(parser) -> None:
    parser.add_argument("--quick", action="store_true", help="the campaign's quick version (shorter runs)")
    parser.add_argument("--workers", type=positive_int, default=None, help="local worker processes (default all cores)")
    parser.add_argument("--out", type=Path, default=Path("results"), help="results folder (default results/)")
    parser.add_argument("--tolerance", type=finite_float, default=0.01, help="error bound for the default (default 0.01)")
    parser.add_argument("--analyse-only", action="store_true", help="do not run; analyse the stored table")
    parser.add_argument("--campaign", type=Path, default=None, metavar="FILE",
                        help="another campaign of the same form (settings incl. 'reference' x points; default "
                             "data/campaigns/bench_accuracy.toml; bench_lowlevel.toml: the low levels)")


def _steady_arguments(group) -> None:
    group.add_argument("--duration", type=finite_float, default=None,
                       help="bench steady: record length (s, default 20); bench shake-dt: simulated time per run (s, default 1)")
    group.add_argument("--tail", type=finite_float, default=5.0,
                       help="bench steady: the reference is the mean phasor over the record's last TAIL s (default 5)")
    group.add_argument("--seed", type=int, default=1, help="bench steady: the settled bed's seed (default 1)")


def run(args: argparse.Namespace) -> int:
    if args.which == "steady":
        return _run_steady(args)
    if args.which == "accuracy":
        return _run_accuracy(args)
    if args.which == "dwell":
        return _run_dwell(args)
    if args.which == "shake-dt":
        return _run_shake_dt(args)
    return _run_dem(args)


def _run_dem(args: argparse.Namespace) -> int:
    exe = lammps_executable(args.lmp) if args.lammps else None  # before the long part
    res = bench_dem(args.steps, args.repeat, 10.0 if args.freq is None else args.freq,
                    tuple(args.levels or (0.5, 3.0)), exe)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    sc = res["scene"]
    print(f"DEM benchmark: {sc['particles']} spheres of {sc['diameter_m'] * 1e3:g} mm in "
          + " x ".join(f"{v * 1e3:g}" for v in sc["enclosure_m"]) + f" mm, {sc['frequency_hz']:g} Hz, "
          f"{sc['friction_model']}")
    print(f"  compile / cache load {res['compile_or_cache_load_s']:.2f} s; settling "
          f"{res['settle']['simulated_s']:.3f} s simulated in {res['settle']['wall_s']:.1f} s")
    print(f"  {'level':>6} {'dt (us)':>8} {'us/step':>8} {'(wall)':>8} {'particle-steps/s':>17} "
          f"{'contacts/step':>14} {'rebuilds/1000':>14} {'sim s / s':>10}")
    for lv in res["levels"]:
        print(f"  {lv['accel_g']:5.2g}g {lv['dt_s'] * 1e6:8.4f} {lv['us_per_step']:8.2f} "
              f"{lv['us_per_step_wall']:8.2f} {lv['particle_steps_per_s']:17.3e} {lv['contacts_per_step']:14.1f} "
              f"{lv['rebuilds_per_1000_steps']:14.2f} {lv['simulated_s_per_wall_s']:10.4f}")
    for lv in res["levels"]:
        print(f"  {lv['accel_g']:5.2g}g: {lv['pp_contacts_per_step']:.1f} particle-particle + "
              f"{lv['wall_contacts_per_step']:.1f} wall contacts per step, {lv['listed_pairs_at_end']} listed pairs")
    for lm in res.get("lammps", []):
        ours = next(lv for lv in res["levels"] if lv["accel_g"] == lm["accel_g"])
        print(f"  {lm['accel_g']:g} g, equal step {lm['dt_s'] * 1e6:.4g} us: LAMMPS ({lm['version']}) "
              f"{lm['us_per_step_wall']:.2f} us/step (wall), {lm['particle_steps_per_s']:.3e} particle-steps/s; here "
              f"{ours['us_per_step_wall']:.2f}: {lm['us_per_step_wall'] / ours['us_per_step_wall']:.2f}x per step")
        us = lm["usual_step"]
        print(f"    each code at its own step, simulated s per wall s over one drive cycle "
              f"(error = dissipated energy of the cycle against this engine at 1/{1 / REFERENCE_FRACTION:g} of the "
              f"contact time, from the same state):")
        print(f"      LAMMPS at {us['rule']} ({us['dt_s'] * 1e6:.3g} us, 1/{1 / us['fraction_of_contact_time']:.3g} of "
              f"the contact time): {us['simulated_s_per_wall_s']:.4g}")
        for r in ours["own_steps"]:
            print(f"      here, {r['rule']:<20s} ({r['dt_s'] * 1e6:.3g} us, 1/{1 / r['fraction_of_contact_time']:.3g}): "
                  f"{r['simulated_s_per_wall_s']:.4g}, error {100 * r['dissipated_error']:+.2f} %, "
                  f"{r['simulated_s_per_wall_s'] / us['simulated_s_per_wall_s']:.2f}x LAMMPS's")
        d = ours["default_fidelity"]
        print(f"      here, the coupled default (stiffness x {d['stiffness_scale']:g}, {d['dt_s'] * 1e6:.3g} us): "
              f"{d['simulated_s_per_wall_s']:.4g}, {d['simulated_s_per_wall_s'] / us['simulated_s_per_wall_s']:.2f}x "
              f"LAMMPS's (its error on the coupled metrics: tmpd bench accuracy)")
    return 0


def _run_accuracy(args: argparse.Namespace) -> int:
    res = bench_accuracy(args.campaign, args.quick, args.workers, args.out, args.tolerance, args.analyse_only)
    per, summary, chosen, partial = res["per_point"], res["summary"], res["chosen"], res["partial_points"]
    if args.json:
        print(dumps({"table": str(res["table"]), "partial_points": partial, "summary": summary.to_dict(orient="records"),
                     "per_point": per.to_dict(orient="records"), "chosen": chosen, "tolerance": args.tolerance,
                     "files": [str(f) for f in res["files"]]}))
        return 0
    print(f"{'setting':26s} {'CPU s':>9s} {'speed-up':>9s} {'amplitude':>10s} {'dissipated':>10s} {'work':>9s} {'worst':>9s}")
    for _, r in summary.iterrows():
        print(f"{r.setting:26s} {r.time:9.1f} {r.speedup:9.2f} {100 * r.amplitude_err:9.3f}% "
              f"{100 * r.dissipated_err:9.3f}% {100 * r.work_err:8.3f}% {100 * r.worst_err:8.3f}%{'  pareto' if r.pareto else ''}")
    if partial is not None:
        print(f"partial: {partial} stored points of an interrupted run; points analysed: "
              + ", ".join(sorted(per['point_name'].unique())))
    print(f"fastest within {100 * args.tolerance:g} % at every point: {chosen or 'none'}")
    print("written: " + ", ".join(str(f) for f in res["files"]))
    return 0


def _run_dwell(args: argparse.Namespace) -> int:
    res = bench_dwell(args.workers, args.out, args.analyse_only)
    rows = res["rows"]
    if args.json:
        print(dumps({"table": str(res["table"]), "file": str(res["file"]), "failed": res["failed"],
                     "rows": rows.to_dict(orient="records")}))
        return 0
    print("Sec. 3 dwell: the plan (steady-state rule, from the previous point's state) against 20 s from rest")
    print(f"  {'config':6s} {'G':>5s} {'Hz':>6s} {'plan':>7s} {'reference':>10s} {'plan/ref-1':>10s} {'dwell s':>8s} stop")
    for r in rows.itertuples():
        print(f"  {r.config:6s} {r.level:5.2f} {r.frequency:6.2f} {r.particles:>7s} {r.reference_rms:10.4f} "
              f"{100 * r.error:+9.2f}% {r.plan_dwell_s:8.1f} {r.dwell_stop}")
    if len(rows):
        print(f"  worst |error| {100 * rows['error'].abs().max():.2f} % over {len(rows)} points")
    if res["failed"]:
        print(f"  {res['failed']} points failed")
    print(f"written: {res['file']}")
    return 0


def _run_steady(args: argparse.Namespace) -> int:
    if args.duration is None:
        args.duration = 20.0
    if not (args.duration > 0 and math.isfinite(args.duration)):
        raise InputError(f"--duration = {args.duration!r} s; valid: a finite number > 0")
    if not (0 < args.tail < args.duration):
        raise InputError(f"--tail = {args.tail!r} s; valid: 0 < tail < duration ({args.duration:g} s)")
    workers = getattr(args, "workers", None) or os.cpu_count() or 1
    res = bench_steady(args.duration, args.tail, args.seed, int(workers))
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"Steady-state rules on {args.duration:g} s records (default fidelity, seed {args.seed}, from rest); "
          f"reference: the mean phasor over the last {args.tail:g} s")
    for rec in res["records"]:
        print(f"  {rec['point']:13s} {rec['config']:4s} {rec['level']:.2f} N {rec['frequency']:.2f} Hz: "
              f"decay time {rec['tau_cycles']:.1f} cycles, record {rec['cpu_s']:.0f} s CPU")
    pts = [r["point"] for r in res["records"]]
    print(f"  {'rule':22s} {'rtol':>5s} " + " ".join(f"{p:>20s}" for p in pts) + f" {'total s':>8s} {'worst':>7s}")
    for s in res["summary"]:
        cells = []
        for p in pts:
            r = next(r for r in res["rows"] if r["rule"] == s["rule"] and r["rtol"] == s["rtol"] and r["point"] == p)
            cells.append(f"{r['stop_s']:5.1f} s{'' if r['steady'] else '*'} {100 * r['amplitude_err']:6.2f} %")
        print(f"  {s['rule']:22s} {s['rtol']:5.3f} " + " ".join(f"{c:>20s}" for c in cells)
              + f" {s['total_stop_s']:8.1f} {100 * s['worst_err']:6.2f} %")
    print("  (* never steady within the record: the stop is the record's end)")
    return 0


def _run_shake_dt(args: argparse.Namespace) -> int:
    levels = tuple(args.levels or (0.5, 1.0, 3.0, 5.0))
    freq = 20.0 if args.freq is None else args.freq
    duration = 1.0 if args.duration is None else args.duration
    for name, v in (("--freq", freq), ("--duration", duration), *(("--levels", lv) for lv in levels)):
        if not v > 0:
            raise InputError(f"{name} = {v!r}; valid: a number > 0")
    print(f"shaken box against the DEM step: {', '.join(f'{lv:g}' for lv in levels)} g at {freq:g} Hz, "
          f"{duration:g} s each, {args.friction_model} friction (errors against 1/{1 / (args.fractions or FRACTIONS)[0]:g} "
          "of the contact time)", file=sys.stderr)
    fractions = tuple(args.fractions or FRACTIONS)
    if not all(0 < f <= 0.2 for f in fractions) or sorted(fractions) != list(fractions):
        raise InputError(f"--fractions = {' '.join(f'{f:g}' for f in fractions)}; valid: increasing numbers in (0, 0.2]")
    rows = shake_dt(levels, freq, duration, fractions=fractions, friction_model=args.friction_model,
                    stream=None if args.json else sys.stderr)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"{'level':>6} {'rule':9s} {'dt (us)':>8} {'steps/contact':>13} {'power (mW)':>11} {'err':>7} "
          f"{'loss f.':>8} {'err':>7} {'M1/m':>6} {'err':>7} {'CPU s':>7} {'speed-up':>8}")
    for r in rows:
        print(f"{r['level_g']:5.3g}g {r['rule']:9s} {r['dt_s'] * 1e6:8.4f} {r['steps_per_contact']:13.1f} "
              f"{r['power_w'] * 1e3:11.5f} {100 * r['err_power']:+6.2f}% {r['loss_factor']:8.4f} "
              f"{100 * r['err_loss']:+6.2f}% {r['mass_ratio']:6.3f} {100 * r['err_mass']:+6.2f}% {r['cpu_s']:7.1f} "
              f"{r['speedup']:8.2f}" + ("" if r["validity"] == "ok" else f"  {r['validity'][:60]}"))
    return 0
