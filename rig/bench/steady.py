"""``tmpd bench steady``: the steady-state rules against long records.

A rule only decides when a run stops: the trajectory up to that cycle is the same whatever the
rule. So each point runs once for the whole record (``--duration``, default the 20 s cap) with the
per-cycle drive-frequency phasors recorded, and every rule is applied to that one record: the cycle
at which it would stop, and the amplitude it would report, against the reference amplitude, the
mean phasor's amplitude over the record's last ``--tail`` seconds (default 5 s, about 30 cycles at
5.7 Hz: many periods of the TMPD's modulation). Rules: ``flat`` (window ``steady_window_tau`` decay
times) and ``phasor`` with a few ``steady_block_tau`` values, each at ``steady_rtol`` 1 % and 0.5 %.
Points: the speed-vs-error benchmark's five, at the default fidelity, every run from rest and the
same settled bed. Runs go to ``--workers`` processes (each point is independent).

Figures per (rule, point): ``stop_s`` (simulated time to the verdict, s; the record's length when
the rule never passes), ``steady`` (whether it passed), ``amplitude_err`` (relative).
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor

import numpy as np

from tmpd.sim.coupled import Excitation, Fidelity, Scene
from tmpd.sim.parameters import load_inputs
from tmpd.sim.steady import block_cycles, flat_steady, flat_window, replay

POINTS = (("tmpd_peak1", "tmpd", 0.11, 5.62), ("tmpd_peak2", "tmpd", 0.11, 9.95), ("pd_optimum", "pd", 0.11, 7.10),
          ("tmpd_ceiling", "tmpd", 0.30, 5.70), ("pd_low", "pd", 0.03, 7.05))
RULES = (("flat", {}), ("phasor", {"steady_block_tau": 0.3}), ("phasor", {"steady_block_tau": 0.4}),
         ("phasor", {"steady_block_tau": 0.6}))
RTOLS = (0.01, 0.005)


def record(point: tuple, duration: float, seed: int) -> dict:
    """One point's whole record: per-cycle phasors (m), the slowest decay time in cycles, CPU time."""

    name, config, level, f = point
    scene = Scene(load_inputs(), config, Excitation("force", level, f), Fidelity.load(), seed=seed)
    zs: list[complex] = []
    r = scene.run(duration=duration, steady_stop=False, progress=lambda c, t, z: zs.append(z))
    return {"point": name, "config": config, "level": level, "frequency": f, "z": [[z.real, z.imag] for z in zs],
            "tau_cycles": scene.slowest_decay_time() * f, "cpu_s": r.cpu_time, "sim_s": r.sim_time}


def verdict(z: np.ndarray, f: float, tau_cycles: float, rule: str, rtol: float, block_tau: float | None,
            window_tau: float, steady_cycles: int, min_cycles: int) -> tuple[int, bool, float]:
    """(cycles to the verdict, passed, amplitude reported) of one rule on the record ``z``, exactly as
    a run under that rule would stop (:class:`sim.steady.PhasorRule`, :func:`sim.steady.flat_steady`)."""

    if rule == "phasor":
        return replay(z, block_cycles(min(tau_cycles, 1e6), block_tau, steady_cycles), tau_cycles, rtol, min_cycles)
    W = flat_window(tau_cycles, window_tau, steady_cycles)
    for n in range(min_cycles, len(z) + 1):
        if flat_steady(np.abs(z[:n]), W, rtol):
            return n, True, abs(np.mean(z[n - steady_cycles:n]))
    return len(z), False, abs(np.mean(z[-steady_cycles:]))


def bench_steady(duration: float = 20.0, tail: float = 5.0, seed: int = 1, workers: int = 1,
                 points=POINTS) -> dict:

    fid = Fidelity.load()
    if workers > 1:
        with ProcessPoolExecutor(workers) as ex:
            recs = list(ex.map(record, points, [duration] * len(points), [seed] * len(points)))
    else:
        recs = [record(p, duration, seed) for p in points]
    rows = []
    for rec in recs:
        z = np.array([complex(a, b) for a, b in rec["z"]])
        f = rec["frequency"]
        n_tail = max(1, int(round(tail * f)))
        ref = abs(np.mean(z[-n_tail:]))
        for rule, over in RULES:
            for rtol in RTOLS:
                bt = over.get("steady_block_tau", fid.steady_block_tau)
                n, ok, amp = verdict(z, f, rec["tau_cycles"], rule, rtol, bt, fid.steady_window_tau,
                                     fid.steady_cycles, fid.min_cycles)
                label = rule if rule == "flat" else f"phasor block {bt:g} tau"
                rows.append({"rule": label, "rtol": rtol, "point": rec["point"], "stop_s": n / f, "steady": ok,
                             "amplitude": amp, "amplitude_ref": ref, "amplitude_err": abs(amp / ref - 1.0)})
    summary = {}
    for r in rows:
        k = (r["rule"], r["rtol"])
        s = summary.setdefault(k, {"rule": r["rule"], "rtol": r["rtol"], "total_stop_s": 0.0, "worst_err": 0.0,
                                   "never_steady": 0})
        s["total_stop_s"] += r["stop_s"]
        s["worst_err"] = max(s["worst_err"], r["amplitude_err"])
        s["never_steady"] += not r["steady"]
    return {"duration_s": duration, "tail_s": tail, "seed": seed,
            "records": [{k: v for k, v in rec.items() if k != "z"} for rec in recs],
            "rows": rows, "summary": list(summary.values())}
