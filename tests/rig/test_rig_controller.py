"""rig.controller: tracking filter, loop law, bands, and convergence without overshoot at the
hardest points for every compression setting offered."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tmpd.rig.controller import (COMPRESSION_SETTINGS, OVERSHOOT_BOUND, AmplitudeLoop, ControlAbort,
                            ControllerSettings, db, demodulate, last_cycles, track)
from tmpd.rig.sine_test import run_stepped_sine
from tmpd.sim.errors import InputError

import rig_helpers as H


# ------------------------------------------------------------------ tracking filter
def test_demodulate_pure_tone_exact_off_grid():
    """Exact for a tone plus offset, whatever the ratio of sample rate to frequency."""
    fs, f = 997.0, 7.15
    t = np.arange(int(3.3 * fs)) / fs
    th = 2 * np.pi * f * t
    est = demodulate(0.01 + 0.25 * np.sin(th + 0.7), th)
    assert est.amplitude == pytest.approx(0.25, rel=1e-12)
    assert est.phase == pytest.approx(0.7, abs=1e-12)
    assert est.offset == pytest.approx(0.01, abs=1e-12)


def test_track_rejects_harmonics_over_whole_cycles():
    fs, f = 2048.0, 6.0
    t = np.arange(int(5 * fs)) / fs
    th = 2 * np.pi * f * t
    y = 0.3 * np.sin(th) + 0.05 * np.sin(3 * th + 1.0) + 0.02 * np.sin(2 * th)
    est = track(y, th, 4)
    assert est.cycles == pytest.approx(4, abs=1e-2)
    assert est.amplitude == pytest.approx(0.3, rel=1e-4)
    assert track(y[:100], th[:100], 4) is None
    i = last_cycles(th, 2)
    assert th[-1] - th[i] <= 2 * 2 * np.pi + 1e-9 and th[-1] - th[i - 1] > 2 * 2 * np.pi


def test_track_follows_a_sweep():
    """The least-squares fit uses the sweep's own phase, so it stays exact for a pure swept tone."""
    from tmpd.rig.sine_test import sweep_phase

    t = np.arange(20000) / 2048
    f, th = sweep_phase(t, 4.0, 2.0, "log")
    est = track(0.3 * np.sin(th - 0.4), th, 2)
    assert est.amplitude == pytest.approx(0.3, rel=1e-10) and est.phase == pytest.approx(-0.4, abs=1e-10)


# ------------------------------------------------------------------ loop law and bands
def test_loop_slew_proportional_then_clipped():
    s = ControllerSettings(compression=3.0, anticipation_cycles=0)
    f = 6.0
    tau = s.loop_time_constant(f)
    assert tau == pytest.approx(max(1.0 / 3.0, 2 * 2 / 6.0))
    loop = AmplitudeLoop(s, 0.1)
    loop.update(0.3 * 10 ** (-0.5 / 20), 0.3, 0.0, f)           # 0.5 dB low: proportional
    assert loop.slew == pytest.approx(0.5 / tau)
    loop.update(0.3 * 10 ** (-12 / 20), 0.3, 0.1, f)            # 12 dB low: clipped at 3 dB/s
    assert loop.slew == pytest.approx(3.0)
    # the drive ramps continuously in dB from the level at the last update
    assert loop.drive(0.6) == pytest.approx(loop.drive(0.1) * 10 ** (1.5 / 20))


def test_anticipation_only_lowers_the_gain():
    s = ControllerSettings(compression=30.0, anticipation_cycles=16)
    loop = AmplitudeLoop(s, 0.1)
    loop.update(0.20, 0.3, 0.0, 6.0)
    free = loop.slew
    loop.update(0.25, 0.3, 0.2, 6.0)       # rising fast toward the target: hold
    assert loop.slew == 0.0
    loop.update(0.24, 0.3, 0.4, 6.0)       # falling away: full correction again
    assert loop.slew == pytest.approx(db(0.3 / 0.24) / s.loop_time_constant(6.0))
    assert free > 0


def test_bands():
    s = ControllerSettings(alarm_db=3.0, abort_db=6.0)
    loop = AmplitudeLoop(s, 0.1)
    loop.update(0.1, 0.3, 0.0, 6.0)                             # -9.5 dB, not locked yet: no abort
    loop.update(0.3, 0.3, 0.1, 6.0)                             # locks
    assert loop.locked
    loop.update(0.1, 0.3, 0.2, 6.0, check_bands=False)          # settling a new step: not checked
    with pytest.raises(ControlAbort, match=r"abort band limit exceeded at 6\.00 Hz: 9\.54\d* dB > 6 dB"):
        loop.update(0.1, 0.3, 0.3, 6.0)
    assert loop.alarm(10 ** (3.5 / 20) - 1) and not loop.alarm(0.2)


@pytest.mark.parametrize("kw, match", [
    (dict(compression=0.0), "compression"),
    (dict(alarm_db=6.0, abort_db=3.0), "abort_db"),
    (dict(settle_tolerance=0.5), "settle_tolerance"),
    (dict(tracking_cycles=0), "tracking_cycles"),
    (dict(startup_db=3.0), "startup_db"),
    (dict(anticipation_cycles=-1.0), "anticipation_cycles"),
])
def test_settings_validation(kw, match):
    with pytest.raises(InputError, match=match):
        ControllerSettings(**kw)


# ------------------------------------------------------------------ convergence at the hardest points
@pytest.fixture(scope="module")
def rig():
    sh, sp = H.shaker(), H.specimen()
    return sh, sp, H.coupled_mode_hz(sh, sp)


@pytest.mark.parametrize("compression", COMPRESSION_SETTINGS)
@pytest.mark.parametrize("where", ["coupled mode", "specimen resonance"])
def test_converges_without_overshoot_at_the_hardest_points(rig, compression, where):
    """From the start-up (pre-test, ramp, loop) at the rig's coupled mode (the table peaks at
    fixed drive and builds up slowly: an integrating loop overshoots here unless it waits) and at
    the specimen's fixed-base resonance (the table dips: the specimen absorbs)."""
    sh, sp, fc = rig
    f = round(fc, 3) if where == "coupled mode" else H.F1
    res = run_stepped_sine(sh, sp, [f], H.G_TARGET, controller=ControllerSettings(compression=compression))
    assert res.ok, res.failure
    p = res.points[0]
    assert p.converged and math.isfinite(p.time_to_converge)
    assert p.overshoot <= OVERSHOOT_BOUND
    amp = res.trace["amplitude"]
    assert amp.max() <= H.G_TARGET * (1 + OVERSHOOT_BOUND)
    assert abs(p.control_error) < 0.01


@pytest.mark.slow
def test_lighter_damping_needs_a_longer_anticipation():
    """With 0.5 % modal damping the coupled mode decays over ~24 cycles, longer than the default
    16-cycle horizon: the loop then overshoots at the coupled mode (by up to ~7 % at 30 dB/s);
    a 32-cycle horizon brings it back within the bound for compressions up to 10 dB/s."""
    sh, sp = H.shaker(), H.specimen(zeta=0.005)
    f = round(H.coupled_mode_hz(sh, sp), 3)
    over = {}
    for horizon in (16.0, 32.0):
        for r in COMPRESSION_SETTINGS:
            res = run_stepped_sine(sh, sp, [f], H.G_TARGET,
                                   controller=ControllerSettings(compression=r, anticipation_cycles=horizon))
            over[horizon, r] = res.points[0].overshoot
    assert max(over[16.0, r] for r in COMPRESSION_SETTINGS) > OVERSHOOT_BOUND
    assert all(over[32.0, r] <= OVERSHOOT_BOUND for r in COMPRESSION_SETTINGS if r <= 10.0)
