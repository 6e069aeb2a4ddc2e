"""``tmpd bench``: timing benchmarks (they print figures; they are not pass/fail tests).

``tmpd bench dem [--json] [--steps N]``: the paper's bed (Table 2: 210 spheres
of 3.2 mm in the 34.04 x 24.64 x 19.30 mm enclosure, from ``data/``), settled
from the default seed, shaken at 10 Hz at 0.5 g and at 3 g.  For each level:
microseconds per step, particle-steps per second, contacts per step,
neighbour-list rebuilds per 1000 steps.  The numba compile (or cache load)
time is measured apart, on a one-step run before the timed ones.  Each level
first runs one drive cycle untimed (so the bed is in its shaken regime), then
times the next cycle (or ``--steps`` steps), best of ``--repeat``, as CPU time
of this process (``us_per_step_wall`` is the wall-clock figure); also the
particle-particle and wall contacts per step and the neighbour-list size.

``tmpd bench accuracy [--quick] [--json] [--workers N] [--out DIR] [--tolerance T]
[--analyse-only]``: speed against error of the fidelity settings (:mod:`analysis.accuracy`).
"""
from __future__ import annotations

import argparse
import json

BENCHES = ("dem", "accuracy")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from analysis import accuracy

    parser.add_argument("which", choices=BENCHES,
                        help="what to benchmark: dem (the DEM engine), accuracy (fidelity settings: speed against error)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.add_argument("--steps", type=int, default=None,
                        help="timed steps per level (default: one whole drive cycle)")
    parser.add_argument("--repeat", type=int, default=2, help="timed repeats per level, best taken (default 2)")
    parser.add_argument("--freq", type=float, default=10.0, help="drive frequency (Hz, default 10)")
    parser.add_argument("--levels", type=float, nargs="+", default=[0.5, 3.0], metavar="G",
                        help="acceleration amplitudes in g (default 0.5 3)")
    group = parser.add_argument_group("bench accuracy")
    accuracy.add_arguments(group)


def bench_dem(steps: int | None = None, repeat: int = 2, freq: float = 10.0, levels=(0.5, 3.0)) -> dict:
    """Time the DEM kernel on the paper's bed; returns the figures (see the module docstring)."""
    import math
    import time

    import numpy as np

    from sim.dem import DemConfig, DemState, advance
    from sim.dem import kernel as K
    from sim.dem.initial import random_positions, settle
    from sim.dem.shake import Drive
    from sim.errors import InputError
    from sim.parameters import load_inputs

    if (steps is not None and steps < 1000) or repeat < 1:
        raise InputError(f"--steps = {steps}, --repeat = {repeat}; valid: steps >= 1000, repeat >= 1")
    cfg = DemConfig.from_inputs(load_inputs())
    g = math.hypot(*cfg.gravity)
    out = {"scene": {"particles": cfg.particles.count, "diameter_m": cfg.particles.diameter,
                     "enclosure_m": [cfg.enclosure.length, cfg.enclosure.width, cfg.enclosure.height],
                     "friction_model": cfg.contact.friction_model, "frequency_hz": freq},
           "levels": []}
    t0 = time.perf_counter()
    probe = DemState.create(cfg, random_positions(cfg, cfg.numerics.seed), dt=cfg.time_step(1.0), impact_speed=1.0)
    advance(probe, np.zeros((1, 3)), np.zeros((1, 3)))
    out["compile_or_cache_load_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    bed = settle(cfg)
    out["settle"] = {"simulated_s": bed.settle_time, "steps": bed.steps, "wall_s": time.perf_counter() - t0}
    for level in levels:
        drive = Drive.from_acceleration(freq, level, g)
        v_imp = cfg.numerics.impact_speed_margin * (2 * drive.velocity + math.sqrt(2 * g * cfg.enclosure.height))
        dt = cfg.time_step(v_imp)
        state = DemState.create(cfg, bed.positions, dt=dt, impact_speed=v_imp)
        warm = int(round(1.0 / freq / dt))
        bp, bv, _ = drive.path(np.arange(warm) * dt)
        advance(state, bp, bv)
        n_t = warm if steps is None else int(steps)
        bp, bv, _ = drive.path((warm + np.arange(n_t)) * dt)
        best = math.inf
        best_wall = math.inf
        for _ in range(repeat):
            s = state.copy()
            c0, r0 = int(s.counters[6] + s.counters[8]), s.rebuilds
            w0, p0 = time.perf_counter(), time.process_time()
            advance(s, bp, bv)
            p1, w1 = time.process_time(), time.perf_counter()
            best = min(best, p1 - p0)
            best_wall = min(best_wall, w1 - w0)
            contacts = (int(s.counters[6] + s.counters[8]) - c0) / n_t
            pp = (int(s.counters[6]) - int(state.counters[6])) / n_t
            wall = (int(s.counters[K.C_SUM_WALL]) - int(state.counters[K.C_SUM_WALL])) / n_t
            listed = int(s.counters[K.C_NPAIRS])
            rebuilds = 1000.0 * (s.rebuilds - r0) / n_t
        us = 1e6 * best / n_t
        out["levels"].append({
            "accel_g": level, "dt_s": dt, "steps": n_t,
            "us_per_step": us, "us_per_step_wall": 1e6 * best_wall / n_t,
            "particle_steps_per_s": cfg.particles.count * n_t / best,
            "contacts_per_step": contacts, "pp_contacts_per_step": pp,
            "wall_contacts_per_step": wall, "listed_pairs_at_end": listed,
            "rebuilds_per_1000_steps": rebuilds,
            "simulated_s_per_wall_s": n_t * dt / best,
        })
    return out


def run(args: argparse.Namespace) -> int:
    if args.which == "accuracy":
        from analysis import accuracy

        return accuracy.run(args)
    if args.which == "dem":
        res = bench_dem(args.steps, args.repeat, args.freq, tuple(args.levels))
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
        return 0
    return 2  # pragma: no cover - argparse restricts the choice
