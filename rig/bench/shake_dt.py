"""The shaken box's answer against the DEM step: ``tmpd bench shake-dt``.

The standalone DEM scene (:func:`sim.dem.shake.shake`, the paper's bed and enclosure) at several drive
levels, each from the same settled bed for the same simulated time, at DEM steps of given fractions of
the Hertz contact time (at the scene's largest expected impact speed, as the engine sizes its step)
and at a fifth of the Rayleigh time (the rule LAMMPS and LIGGGHTS users apply to granular beds). For
each: the mean dissipated power, the loss factor and the effective mass, their relative errors against
the smallest step, the CPU time and its speed-up over the engine's own default step. The bed's second
seed at the default step gives the seed-to-seed scatter the errors are to be read against (a shaken
bed is chaotic: two steps give two trajectories).
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

from tmpd.sim.coupled import settled_positions
from tmpd.sim.dem import DemConfig
from tmpd.sim.dem.shake import Drive, shake
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs

#: DEM steps as fractions of the Hertz contact time; the first is the reference, 0.02 the engine's default
FRACTIONS = (0.01, 0.02, 0.05, 0.0667, 0.0833, 0.1, 0.125)
#: the LAMMPS/LIGGGHTS users' rule: this fraction of the Rayleigh time
RAYLEIGH_FRACTION = 0.2


def rayleigh_time(inputs) -> float:
    """Rayleigh time (s) of the particles: ``pi R sqrt(rho / G) / (0.1631 nu + 0.8766)``, shear modulus
    ``G = E / (2 (1 + nu))`` from the assumed Young's modulus and Poisson ratio (data/assumed.toml)."""
    r = 0.5 * inputs["particles.diameter"]
    nu = inputs["particles.poisson_ratio"]
    shear = inputs["particles.youngs_modulus"] / (2.0 * (1.0 + nu))
    return math.pi * r * math.sqrt(inputs["particles.density"] / shear) / (0.1631 * nu + 0.8766)


def shake_dt(levels=(0.5, 1.0, 3.0, 5.0), freq: float = 20.0, duration: float = 1.0, fractions=FRACTIONS,
             transient_cycles: int = 4, seed: int = 1, scatter_seed: int = 2, friction_model: str = "coulomb",
             stream=None) -> list[dict]:
    """Rows ``{level_g, rule, fraction, dt_s, steps_per_contact, power_w, loss_factor, mass_ratio, cpu_s,
    err_power, err_loss, err_mass, speedup, validity}``, per level: the reference (smallest fraction)
    first, then the other fractions, the Rayleigh rule, and the default step from the second bed seed
    (``rule = "scatter"``). Errors are relative to the reference; the speed-up is over the default step
    (the ``dt_fraction`` of data/dem_numerics.toml)."""
    if not fractions or sorted(fractions) != list(fractions):
        raise InputError(f"fractions = {fractions!r}; valid: increasing fractions of the contact time")
    inputs = load_inputs()
    base = DemConfig.from_inputs(inputs, friction_model=friction_model)
    default = base.numerics.dt_fraction
    cfg = replace(base, numerics=replace(base.numerics, dt_limit_fraction=max(base.numerics.dt_limit_fraction,
                                                                             max(fractions))))
    g = math.hypot(*cfg.gravity)
    beds = {s: settled_positions(base, s) for s in (seed, scatter_seed)}  # cached on disk, as the campaigns' beds
    t_r = rayleigh_time(inputs)
    rows = []
    for level in levels:
        drive = Drive.from_acceleration(freq, level, g)
        v_imp = cfg.numerics.impact_speed_margin * (2.0 * drive.velocity + math.sqrt(2.0 * g * cfg.enclosure.height))
        t_c = cfg.contact_time(v_imp)
        runs = [("contact", f, f * t_c, seed) for f in fractions]
        runs.append(("rayleigh", RAYLEIGH_FRACTION * t_r / t_c, RAYLEIGH_FRACTION * t_r, seed))
        runs.append(("scatter", default, default * t_c, scatter_seed))
        ref = None
        level_rows = []
        for rule, frac, dt, s in runs:
            c0 = time.process_time()
            res = shake(cfg, drive, duration, seed=s, transient_cycles=transient_cycles, positions=beds[s], dt=dt)
            cpu = time.process_time() - c0
            row = {"level_g": level, "rule": rule, "fraction": frac, "dt_s": dt, "steps_per_contact": 1.0 / frac,
                   "power_w": res.mean_power, "loss_factor": res.loss_factor,
                   "mass_ratio": res.effective_mass.real / res.bed_mass, "cpu_s": cpu, "validity": res.validity}
            ref = ref or row
            for k, name in (("power_w", "err_power"), ("loss_factor", "err_loss"), ("mass_ratio", "err_mass")):
                row[name] = row[k] / ref[k] - 1.0 if ref[k] else math.nan
            level_rows.append(row)
            if stream is not None:
                print(f"  {level:g} g {rule:8s} dt {dt * 1e6:.3g} us (1/{1 / frac:.3g} of contact): power "
                      f"{res.mean_power * 1e3:.5g} mW ({100 * row['err_power']:+.2f} %), loss factor "
                      f"{res.loss_factor:.4g} ({100 * row['err_loss']:+.2f} %), CPU {cpu:.1f} s", file=stream, flush=True)
        cpu_default = next((r["cpu_s"] for r in level_rows if r["rule"] == "contact" and r["fraction"] == default),
                           level_rows[-1]["cpu_s"])  # else the scatter run's: the default step, the other bed
        for r in level_rows:
            r["speedup"] = cpu_default / r["cpu_s"]
        rows += level_rows
    return rows
