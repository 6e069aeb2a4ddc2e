"""The DEM kernel benchmark (``tmpd bench dem``; it prints figures, it is not a pass/fail test).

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

``tmpd bench dem --lammps``: also runs the same scene in LAMMPS (its GRANULAR package, ``lmp`` on the
PATH or ``--lmp PATH``), the established C++ code nearest to this engine's contact model: the same
settled bed, Hertz springs with the same coefficients (``pair granular hertz``: ``F = k sqrt(R_eff)
delta^1.5``), Tsuji damping from the same restitution, Coulomb friction on the tangential velocity
(``linear_nohistory``), the same step, skin and drive (floor and ceiling wiggling at the drive; the
side walls stay still, the one difference), one MPI task and one thread. Its loop time of the timed
cycle (wall clock) is set beside this engine's wall figure from the same command.

``tmpd bench accuracy [--quick] [--json] [--workers N] [--out DIR] [--tolerance T]
[--analyse-only]``: speed against error of the fidelity settings (:mod:`rig.bench.accuracy`).

``tmpd bench steady [--duration S] [--tail S] [--seed N] [--workers N] [--json]``: the steady-state
rules against long records (:mod:`rig.bench.steady`).
"""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
import time

import numpy as np

from tmpd.rig.bench.shake_dt import RAYLEIGH_FRACTION, rayleigh_time
from tmpd.sim.coupled import Fidelity, fidelity_dem_config
from tmpd.sim.dem import DemConfig, DemState, advance
from tmpd.sim.dem import kernel as K
from tmpd.sim.dem.initial import random_positions, settle
from tmpd.sim.dem.shake import Drive
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs

BENCHES = ("dem", "accuracy", "steady", "dwell", "shake-dt")


#: the reference step of the in-command accuracy figures, a fraction of the contact time
REFERENCE_FRACTION = 0.01


def bench_dem(steps: int | None = None, repeat: int = 2, freq: float = 10.0, levels=(0.5, 3.0),
              lammps: str | None = None) -> dict:
    """Time the DEM kernel on the paper's bed; returns the figures (see the module docstring). With
    ``lammps`` (a LAMMPS binary, :func:`lammps_executable`) each level also runs there (key ``lammps``)
    at the same step and at its users' usual step, and this engine at its own steps (key ``own_steps``)."""

    if (steps is not None and steps < 1000) or repeat < 1:
        raise InputError(f"--steps = {steps}, --repeat = {repeat}; valid: steps >= 1000, repeat >= 1")
    inputs = load_inputs()
    cfg = DemConfig.from_inputs(inputs)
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
    if lammps is not None:
        fid = Fidelity.load()
        soft_cfg = fidelity_dem_config(inputs, fid)
    for level in levels:
        drive = Drive.from_acceleration(freq, level, g)
        v_imp = cfg.numerics.impact_speed_margin * (2 * drive.velocity + math.sqrt(2 * g * cfg.enclosure.height))
        dt = cfg.time_step(v_imp)
        state = DemState.create(cfg, bed.positions, dt=dt, impact_speed=v_imp)
        warm = int(round(1.0 / freq / dt))
        bp, bv, _ = drive.path(np.arange(warm) * dt)
        advance(state, bp, bv)
        n_t = warm if steps is None else int(steps)
        fig = _timed(state, drive, warm * dt, dt, n_t, repeat)
        fig["particle_steps_per_s"] = cfg.particles.count * n_t / fig["cpu_s"]
        out["levels"].append({"accel_g": level, "dt_s": dt, "steps": n_t, **fig})
        if lammps is None:
            continue
        # one drive cycle from the same state at every step: the engine's own steps and their error
        # against the smallest step (the dissipated energy of the cycle)
        t_c = cfg.contact_time(v_imp)
        t_r = rayleigh_time(inputs)
        own = [("reference", REFERENCE_FRACTION * t_c), ("engine default", dt),
               ("coupled policy", fid.dem_dt_fraction * t_c), ("LAMMPS users' rule", RAYLEIGH_FRACTION * t_r)]
        rows = []
        for rule, step in own:
            r = _timed(state, drive, warm * dt, step, int(round(1.0 / freq / step)), 1 if rule == "reference" else repeat,
                       v_imp)
            rows.append({"rule": rule, "dt_s": step, "fraction_of_contact_time": step / t_c, **r})
        for r in rows:
            r["dissipated_error"] = r["dissipated_j"] / rows[0]["dissipated_j"] - 1.0
        soft = _default_fidelity_level(soft_cfg, fid, bed.positions, drive, repeat)
        out["levels"][-1]["own_steps"] = rows
        out["levels"][-1]["default_fidelity"] = soft
        same = lammps_level(lammps, cfg, bed.positions, dt, drive, level, warm, n_t)
        n_u = int(round(1.0 / freq / (RAYLEIGH_FRACTION * t_r)))
        usual = lammps_level(lammps, cfg, bed.positions, RAYLEIGH_FRACTION * t_r, drive, level,
                             int(round(1.0 / freq / (RAYLEIGH_FRACTION * t_r))), n_u)
        usual.update(rule=f"{RAYLEIGH_FRACTION:g} x the Rayleigh time", dt_s=RAYLEIGH_FRACTION * t_r,
                     fraction_of_contact_time=RAYLEIGH_FRACTION * t_r / t_c)
        same.update(dt_s=dt, usual_step=usual)
        out.setdefault("lammps", []).append(same)
    return out


def _timed(state, drive, t0: float, dt: float, n: int, repeat: int, impact_speed: float | None = None) -> dict:
    """Best of ``repeat`` runs of ``n`` steps of ``dt`` (s) from a copy of ``state`` at time ``t0`` (s): its
    figures, and the energy dissipated over them (J). The state is not changed."""
    best, best_wall = math.inf, math.inf
    for _ in range(repeat):
        s = state.copy()
        if impact_speed is not None:
            s.set_time_step(dt, impact_speed)
        bp, bv, _ = drive.path(t0 + np.arange(n) * dt)
        c0, r0, snap = int(s.counters[6] + s.counters[8]), s.rebuilds, s.snapshot()
        w0, p0 = time.perf_counter(), time.process_time()
        advance(s, bp, bv)
        p1, w1 = time.process_time(), time.perf_counter()
        best, best_wall = min(best, p1 - p0), min(best_wall, w1 - w0)
    return {"cpu_s": best, "us_per_step": 1e6 * best / n, "us_per_step_wall": 1e6 * best_wall / n,
            "contacts_per_step": (int(s.counters[6] + s.counters[8]) - c0) / n,
            "pp_contacts_per_step": (int(s.counters[6]) - int(state.counters[6])) / n,
            "wall_contacts_per_step": (int(s.counters[K.C_SUM_WALL]) - int(state.counters[K.C_SUM_WALL])) / n,
            "listed_pairs_at_end": int(s.counters[K.C_NPAIRS]), "rebuilds_per_1000_steps": 1000.0 * (s.rebuilds - r0) / n,
            "simulated_s_per_wall_s": n * dt / best, "dissipated_j": s.ledger_since(snap).dissipated}


def _default_fidelity_level(cfg, fid, positions, drive, repeat: int) -> dict:
    """One timed drive cycle of the coupled default's DEM (softened contacts, its fixed step at the
    level's impact speed; the coupled run's adaptive step is longer where the bed rests), from the bed
    ``positions`` (m) settled at the paper's stiffness, as a coupled run starts."""
    g = math.hypot(*cfg.gravity)
    v_imp = cfg.numerics.impact_speed_margin * (2 * drive.velocity + math.sqrt(2 * g * cfg.enclosure.height))
    dt = cfg.time_step(v_imp)
    state = DemState.create(cfg, positions, dt=dt, impact_speed=v_imp)
    n = int(round(1.0 / drive.frequency / dt))
    bp, bv, _ = drive.path(np.arange(n) * dt)
    advance(state, bp, bv)
    r = _timed(state, drive, n * dt, dt, n, repeat)
    return {"stiffness_scale": fid.stiffness_scale, "dt_s": dt, "fraction_of_contact_time": fid.dem_dt_fraction, **r}


_LAMMPS_IN = """# tmpd bench dem --lammps: the paper's bed shaken at {freq:g} Hz, {level:g} g (written by rig.bench.dem)
units si
atom_style sphere
dimension 3
boundary f f f
atom_modify map array
read_data bed.data
pair_style granular
pair_coeff * * hertz {kpp:.6g} {e:g} damping tsuji tangential linear_nohistory 1.0 {mu:g}
comm_modify vel yes
neighbor {skin:.6g} bin
neigh_modify delay 0 every 1 check yes
fix grav all gravity {g:.6g} vector 0 0 -1
fix integ all nve/sphere
fix wz all wall/gran granular hertz {kpw:.6g} {e:g} damping tsuji tangential linear_nohistory 1.0 {mu:g} zplane 0.0 {h:.6g} wiggle z {amp:.6g} {period:.6g}
fix wx all wall/gran granular hertz {kpw:.6g} {e:g} damping tsuji tangential linear_nohistory 1.0 {mu:g} xplane {xl:.6g} {xh:.6g}
fix wy all wall/gran granular hertz {kpw:.6g} {e:g} damping tsuji tangential linear_nohistory 1.0 {mu:g} yplane {yl:.6g} {yh:.6g}
timestep {dt:.10g}
thermo {warm}
run {warm}
run {steps}
"""


def lammps_executable(lmp: str) -> str:
    """The LAMMPS binary ``lmp`` resolved on the PATH, or an InputError naming it."""

    exe = shutil.which(lmp)
    if exe is None:
        raise InputError(f"--lmp {lmp!r}: no such executable; valid: a LAMMPS binary with the GRANULAR package "
                         "(Debian: apt install lammps, which provides lmp)")
    return exe


def lammps_level(exe: str, cfg, positions, dt: float, drive, level: float, warm: int, steps: int) -> dict:
    """The scene of one level in LAMMPS (``exe``): the bed ``positions`` (m), step ``dt`` (s), the
    ``drive``; ``warm`` untimed then ``steps`` timed steps. Its figures (see the module docstring)."""

    law, enc, par = cfg.contact, cfg.enclosure, cfg.particles
    L, W, H = enc.length, enc.width, enc.height
    amp = drive.displacement
    with tempfile.TemporaryDirectory(prefix="tmpd-lammps-") as d:
        lines = ["tmpd bed for LAMMPS", "", f"{len(positions)} atoms", "1 atom types",
                 f"{-L:.6g} {L:.6g} xlo xhi", f"{-W:.6g} {W:.6g} ylo yhi", f"{-2 * amp - H:.6g} {2 * H + 2 * amp:.6g} zlo zhi",
                 "", "Atoms # sphere", ""]
        lines += [f"{i + 1} 1 {par.diameter:.10g} {par.density:.10g} {x:.12g} {y:.12g} {z:.12g}"
                  for i, (x, y, z) in enumerate(positions)]
        with open(os.path.join(d, "bed.data"), "w") as fh:
            fh.write("\n".join(lines) + "\n")
        with open(os.path.join(d, "in.bed"), "w") as fh:
            fh.write(_LAMMPS_IN.format(freq=drive.frequency, level=level, kpp=law.kn_pp_coeff, kpw=law.kn_pw_coeff,
                                       e=law.restitution, mu=law.friction, skin=cfg.numerics.skin_fraction * par.diameter,
                                       g=math.hypot(*cfg.gravity), h=H, amp=amp, period=1.0 / drive.frequency,
                                       xl=-L / 2, xh=L / 2, yl=-W / 2, yh=W / 2, dt=dt, warm=warm, steps=steps))
        p = subprocess.run([exe, "-in", "in.bed", "-log", "log.lammps", "-screen", "none"], cwd=d,
                           capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
        log = open(os.path.join(d, "log.lammps")).read() if os.path.exists(os.path.join(d, "log.lammps")) else ""
    if p.returncode != 0:
        tail = (log or p.stderr or p.stdout).strip().splitlines()[-3:]
        raise RuntimeError(f"LAMMPS ({exe}) failed with exit code {p.returncode}: {' | '.join(tail)}")
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log)
    if len(loops) < 2:
        raise RuntimeError(f"LAMMPS ({exe}): no loop times in its log; the last lines: {log.strip().splitlines()[-3:]}")
    t, _, nst, atoms = loops[-1]
    version = re.search(r"LAMMPS \((.*?)\)", log)
    return {"accel_g": level, "steps": int(nst), "atoms_at_end": int(atoms),
            "us_per_step_wall": 1e6 * float(t) / int(nst), "particle_steps_per_s": int(atoms) * int(nst) / float(t),
            "simulated_s_per_wall_s": int(nst) * dt / float(t), "version": version.group(1) if version else None}
