"""``tmpd run``: one scene point, a configuration under a force or base excitation
(:class:`sim.coupled.Scene`); prints the steady result, the energy ledger, the DEM's steps and the
result's validity (``sim.validity``: a result outside the model's envelope exits 1 and says why)."""
from __future__ import annotations

import math
import sys

from tmpd.analysis.jsonio import dumps
from tmpd.rig.console.common import finite_float, parse_fidelity
from tmpd.rig.points import check_fidelity_overrides
from tmpd.sim.coupled import Excitation, Fidelity, Scene
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs


def add_arguments(parser) -> None:
    parser.add_argument("--config", required=True, choices=("baseline", "pd", "absorber", "tmpd"))
    drive = parser.add_mutually_exclusive_group(required=True)
    drive.add_argument("--force", type=finite_float, metavar="A", help="point force amplitude at x = L1 (N), Sec. 4")
    drive.add_argument("--base-accel", type=finite_float, metavar="G", help="base acceleration amplitude (m/s^2), Sec. 3")
    parser.add_argument("--freq", type=finite_float, required=True, metavar="F", help="drive frequency (Hz)")
    parser.add_argument("--duration", type=finite_float, default=None, metavar="S",
                        help="simulated-time cap (s); default the fidelity's duration_cap (20 s)")
    parser.add_argument("--full-duration", action="store_true", help="do not stop at steady state")
    parser.add_argument("--particles", choices=("free", "glued", "auto"), default="free",
                        help="free: DEM; glued: rigid mass on the floor (no DEM); auto: glued where the "
                             "bed cannot lift off (fidelity liftoff_fraction)")
    parser.add_argument("--march", action="store_true",
                        help="march in time even where a closed form exists (configurations 1, 3, glued)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the particles' initial positions")
    parser.add_argument("--fidelity", action="append", default=[], metavar="KEY=VALUE",
                        help="override a data/fidelity.toml entry (repeatable)")
    parser.add_argument("--json", action="store_true", help="print JSON (keys: docs/json.md)")


def run(args) -> int:
    kind, level = ("force", args.force) if args.force is not None else ("base", args.base_accel)
    overrides = parse_fidelity(args.fidelity)
    check_fidelity_overrides(overrides, "--fidelity")
    fid = Fidelity.load(**overrides)
    ex = Excitation(kind, level, args.freq)
    if args.seed is not None and args.seed < 0:
        raise InputError(f"--seed = {args.seed}; valid: an integer >= 0")
    try:
        scene = Scene(load_inputs(), args.config, ex, fid, args.particles, seed=args.seed)
    except (OverflowError, ZeroDivisionError) as exc:  # the envelope's up-front checks of an absurd drive
        raise InputError(f"--freq = {args.freq:g} Hz, --{'force' if kind == 'force' else 'base-accel'} = {level:g}: "
                         f"the model's checks of this drive overflow ({type(exc).__name__}: {exc}); valid: a drive "
                         "of a sensible size") from None
    cycle_z: list[complex] = []
    if not scene.uses_dem and not args.march and args.duration is None and not args.full_duration:
        r = scene.steady_state()
    else:
        r = scene.run(duration=args.duration, steady_stop=not args.full_duration,
                      progress=lambda cycle, t, z: cycle_z.append(z))
    out = {"config": r.config, "particles": r.particles, "excitation": kind, "level": level,
           "frequency": args.freq, "seed": r.seed, "method": r.method, "amplitude_m": r.amplitude,
           "phase_rad": r.phase, "rms_displacement_m": r.rms_displacement, "rms_accel_abs_m_s2": r.rms_accel_abs,
           "enclosure_amplitude_m": r.enclosure_amplitude, "steady": r.steady, "cycles": r.cycles,
           "sim_time_s": r.sim_time, "wall_time_s": r.wall_time, "cycle_amplitudes_m": [abs(z) for z in cycle_z],
           "cycle_phases_rad": [math.atan2(z.imag, z.real) for z in cycle_z],
           "ledger_j": r.ledger, "dem_steps": r.dem_steps, "validity": r.validity,
           "fidelity": fid.as_dict()}
    invalid = r.validity != "ok"
    if invalid:  # the number is printed, but never as if it were fine: stderr names the limit, exit 1
        print(f"tmpd run: outside the model's validity: {r.validity}", file=sys.stderr)
    if args.json:
        print(dumps(out))
        return 1 if invalid else 0
    unit = "N" if kind == "force" else "m/s^2"
    print(f"{r.config} (particles {r.particles}), {kind} {level:g} {unit} at {args.freq:g} Hz: {r.method}, "
          f"{'steady' if r.steady else 'not steady'} after {r.cycles} cycles ({r.sim_time:.3g} s simulated, "
          f"{r.wall_time:.3g} s wall)")
    print(f"  tip amplitude {1e3 * r.amplitude:.6g} mm, phase {math.degrees(r.phase):.1f} deg, RMS {1e3 * r.rms_displacement:.6g} mm, "
          f"absolute acceleration RMS {r.rms_accel_abs:.4g} m/s^2; enclosure amplitude {1e3 * r.enclosure_amplitude:.6g} mm")
    for k, v in r.ledger.items():
        print(f"  {k:36s} {v:.6g}")
    if r.dem_steps is not None:
        d = r.dem_steps
        print(f"  DEM: {d['steps']} steps of {1e6 * d['dt_min']:.4g}-{1e6 * d['dt_max']:.4g} us "
              f"({d['changes']} step changes)")
    print("  fidelity: " + ", ".join(f"{k}={v}" for k, v in fid.as_dict().items()))
    print(f"  validity: {'ok' if not invalid else 'OUTSIDE THE MODEL: ' + r.validity}")
    return 1 if invalid else 0
