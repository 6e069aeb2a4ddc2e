"""Print the rig's headline figures (not a test; about a minute on one core).

    .venv/bin/python tests/rig/rig_figures.py
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import rig_helpers as H  # noqa: E402
from tmpd.rig.controller import COMPRESSION_SETTINGS, ControllerSettings  # noqa: E402
from tmpd.rig.sine_test import PrescribedBase, run_stepped_sine, run_swept_sine  # noqa: E402


def main() -> None:
    sh, sp = H.shaker(), H.specimen()
    fc = H.coupled_mode_hz(sh, sp)
    print(f"shaker: {sh.exciter.name} on {sh.amplifier.name}")
    print(f"  bare suspension resonance sqrt(k/m)/2pi = {sh.suspension_frequency_hz:.2f} Hz")
    for f in (4.0, 6.0, 12.0):
        print(f"  |a/u| bare at {f:4.1f} Hz = {abs(sh.frequency_response(f)[0]):.3f} (m/s^2)/V")
    ev = np.linalg.eigvals(np.asarray(sh.coupled_state_space(sp).A))
    ev = ev[(ev.imag > 0) & (abs(ev) < 100)]
    for e in sorted(ev, key=abs):
        print(f"  coupled mode {abs(e) / 2 / math.pi:.3f} Hz, damping {-e.real / abs(e) * 100:.2f} %")

    t = time.perf_counter()
    freqs = np.round(np.arange(5.0, 7.001, 0.1), 3)
    cl = run_stepped_sine(sh, sp, freqs, H.G_TARGET, seed=11)
    ol = run_stepped_sine(sh, sp, freqs, H.G_TARGET, open_loop_drive=cl.points[0].drive_voltage,
                          min_dwell_s=8.0, seed=11)
    e_cl, e_ol = cl.column("control_error"), ol.column("control_error")
    print(f"stepped sine 5.0-7.0 Hz / 0.1 Hz at {H.G_TARGET} m/s^2 ({time.perf_counter() - t:.1f} s wall):")
    print(f"  closed loop: max |control error| {np.abs(e_cl).max() * 100:.2f} %, drive "
          f"{cl.column('drive_voltage').min():.3f}-{cl.column('drive_voltage').max():.3f} V, "
          f"time to converge {cl.column('time_to_converge').min():.1f}-{cl.column('time_to_converge').max():.1f} s")
    print(f"  fixed drive {ol.points[0].drive_voltage:.4f} V: control error {e_ol.min() * 100:+.1f} % "
          f"at {freqs[np.argmin(e_ol)]:.1f} Hz to {e_ol.max() * 100:+.1f} % at {freqs[np.argmax(e_ol)]:.1f} Hz")

    print(f"convergence from start-up at the hardest points (overshoot %, time to converge s):")
    for r in COMPRESSION_SETTINGS:
        row = []
        for f in (round(fc, 3), H.F1):
            p = run_stepped_sine(sh, sp, [f], H.G_TARGET, controller=ControllerSettings(compression=r)).points[0]
            row.append(f"{f:.3f} Hz: {p.overshoot * 100:.2f} %, {p.time_to_converge:.1f} s")
        print(f"  {r:4.0f} dB/s  " + ";  ".join(row))

    away = [4.0, 4.5, 5.0, 7.0, 8.0, 9.0, 12.0]
    rig = run_stepped_sine(sh, sp, away, H.G_TARGET, min_dwell_s=15.0, seed=5)
    f, A = rig.column("frequency_hz"), rig.column("control_amplitude")
    dev = rig.column("response_rms") / (np.abs(sp.frequency_response(f)[1]) * A / math.sqrt(2)) - 1
    print("rig vs ideal prescribed base (RMS tip acceleration at the achieved base amplitude), %:")
    print("  " + ", ".join(f"{fi:g} Hz {d * 100:+.2f}" for fi, d in zip(f, dev)))
    ideal = run_stepped_sine(PrescribedBase(), sp, away, H.G_TARGET, min_dwell_s=15.0, seed=5)
    tr = (rig.column("response_rms") / A) / (ideal.column("response_rms") / ideal.column("control_amplitude")) - 1
    print("  same pipeline with PrescribedBase: " + ", ".join(f"{d * 100:+.2f}" for d in tr))

    for rate in (0.25, 1.0):
        t = time.perf_counter()
        sw = run_swept_sine(sh, sp, 4.0, 12.0, H.G_TARGET, rate, law="log")
        fs, es = sw.column("frequency_hz"), np.abs(sw.column("control_error"))
        ok = (abs(fs - H.F1) > 0.6) & (abs(fs - H.F2) > 0.8)
        print(f"swept 4-12 Hz at {rate} oct/min ({time.perf_counter() - t:.1f} s wall): max |error| "
              f"{es.max() * 100:.1f} % at {fs[np.argmax(es)]:.2f} Hz, away from the modes {es[ok].max() * 100:.2f} %")

    for label, kw in (("stroke", dict(freqs=[4.0, 5.0], target=10.0)),
                      ("amplifier at resonance", dict(freqs=[H.F1, 6.5], target=3.0))):
        r = run_stepped_sine(sh, sp, kw["freqs"], kw["target"])
        print(f"limit ({label}): {len(r.points)} points kept; {r.failure['message']}")


if __name__ == "__main__":
    main()
