"""``tmpd shake``: the shaken-box DEM scene (:func:`sim.dem.shake.shake`): dissipated power,
the energy ledger, effective mass and loss factor."""
from __future__ import annotations

import argparse
import json
import math
import sys

from tmpd.rig.console.common import finite_float
from tmpd.sim.dem.bodies import DemConfig
from tmpd.sim.dem.shake import Drive, shake
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--freq", type=finite_float, required=True, metavar="HZ", help="drive frequency (Hz)")
    amp = parser.add_mutually_exclusive_group(required=True)
    amp.add_argument("--accel", type=finite_float, metavar="G", help="acceleration amplitude, in units of the scene's gravity (data/: gravity)")
    amp.add_argument("--disp", type=finite_float, metavar="MM", help="displacement amplitude (mm)")
    parser.add_argument("--duration", type=finite_float, required=True, metavar="S", help="simulated time after settling (s)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the initial positions (default: data/dem_numerics.toml)")
    parser.add_argument("--friction-model", default="coulomb", choices=("coulomb", "mindlin"),
                        help="tangential contact model (default coulomb)")
    parser.add_argument("--transient-cycles", type=int, default=2, metavar="N",
                        help="drive cycles left out of the steady window (default 2)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args: argparse.Namespace) -> int:
    if args.transient_cycles < 0:
        raise InputError(f"--transient-cycles = {args.transient_cycles}; valid: an integer >= 0")
    if args.seed is not None and args.seed < 0:  # before the bed is settled, not after
        raise InputError(f"--seed = {args.seed}; valid: an integer >= 0")
    cfg = DemConfig.from_inputs(load_inputs(), friction_model=args.friction_model)
    g = math.hypot(*cfg.gravity)
    if args.accel is not None and args.freq > 0 and (2 * math.pi * args.freq) ** 2 == 0.0:
        raise InputError(f"--freq = {args.freq:g} Hz is too low for --accel: the displacement amplitude "
                         "accel x g / (2 pi f)^2 overflows; valid: a frequency > 1e-150 Hz")
    drive = (Drive.from_acceleration(args.freq, args.accel, g) if args.accel is not None
             else Drive(args.freq, args.disp * 1e-3))
    if not (math.isfinite(drive.velocity) and math.isfinite(drive.acceleration)):
        amp = f"--accel = {args.accel:g} g" if args.accel is not None else f"--disp = {args.disp:g} mm"
        raise InputError(f"--freq = {args.freq:g} Hz, {amp}: the drive's velocity or acceleration amplitude "
                         "overflows; valid: a smaller drive")
    cycles = args.freq * args.duration
    if args.duration > 0 and cycles < args.transient_cycles + 1:  # shake() refuses it too, after checks that
        # divide by frequency x DEM step (0.0 when it underflows: ZeroDivisionError in sim/validity.py)
        raise InputError(f"--duration = {args.duration:g} s at --freq = {args.freq:g} Hz holds {cycles:.3g} drive cycles; "
                         f"valid: at least {args.transient_cycles + 1} (--transient-cycles {args.transient_cycles} + 1)")
    res = shake(cfg, drive, args.duration, seed=args.seed, transient_cycles=args.transient_cycles)
    invalid = res.validity != "ok"
    if invalid:  # the numbers are printed, never as if they were fine: stderr names the limit, exit 1
        print(f"tmpd shake: outside the model's validity: {res.validity}", file=sys.stderr)
    if args.json:
        print(json.dumps(res.as_dict(), indent=2))
        return 1 if invalid else 0
    led = res.ledger_window
    print(f"shaken box: {res.n_particles} particles ({res.bed_mass * 1e3:.3f} g), {res.frequency:g} Hz, "
          f"{res.accel_amplitude / res.gravity:.3g} g ({res.displacement_amplitude * 1e3:.4g} mm), "
          f"{res.duration:g} s, dt = {res.dt * 1e6:.4g} us, seed {res.seed}, {res.friction_model}")
    print(f"  steady window {res.window[0]:.4g}-{res.window[1]:.4g} s")
    print(f"  mean dissipated power   {res.mean_power * 1e3:10.4f} mW   (fundamental: {res.fundamental_power * 1e3:.4f} mW)")
    print(f"    from the drive        {res.drive_power * 1e3:10.4f} mW   from stored energy {res.stored_power * 1e3:.4f} mW "
          f"(the drive fed {100 * res.driven_fraction:.4g} % of it)")
    print(f"  off the floor           {100 * res.off_floor_fraction:10.2f} %")
    print(f"  effective mass          {res.effective_mass.real * 1e3:10.4f} g   "
          f"({res.effective_mass.real / res.bed_mass:.3f} x bed), loss factor {res.loss_factor:.4f}")
    print("  ledger over the window (mJ):")
    print(f"    work of the enclosure  {led.work_enclosure * 1e3:12.5f}")
    print(f"    stored change          {led.stored_change * 1e3:12.5f}")
    for c in led.damping:
        print(f"    damping  {c:14s}{led.damping[c] * 1e3:12.5f}    friction {led.friction[c] * 1e3:12.5f}")
    print(f"    residual               {led.residual * 1e3:12.5f}   ({100 * led.relative_residual:.4f} % of "
          f"{led.gross * 1e3:.4g} exchanged)")
    print(f"  contacts/step {res.contacts_per_step:.1f}, list rebuilds per 1000 steps {res.rebuilds_per_1000:.2f}, "
          f"wall time {res.wall_time:.1f} s")
    print(f"  validity: {'ok' if not invalid else 'OUTSIDE THE MODEL: ' + res.validity}")
    return 1 if invalid else 0
