"""The Sec. 3 test plan (issue 17): adaptive stepped sine, steady-state dwell, continuation, bad plans.

* the adaptive plan finds the known peak of a linear specimen within its stated resolution;
* a steady-state dwell gives the closed-form steady state of a linear specimen within 1 % at
  every point, where a dwell that only waits for the loop does not;
* the whole DEM test, coarse grid and peak search running on from point to point, is
  bit-identical when rerun with the same seed;
* a bad plan is a one-line error before any simulation.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import tmpd.rig.sec3 as sec3
from tmpd.rig.sec3 import run_sec3
from tmpd.rig.sine_test import AdaptivePlan, PrescribedBase, SteadyDwell, run_stepped_sine
from tmpd.rig.specimen import LinearSpecimen
from tmpd.sim.errors import InputError

F0, ZETA, G = 6.0, 0.02, 0.3          # Hz, 1, m/s^2
TAU = 1.0 / (ZETA * 2 * math.pi * F0)  # decay time (s)
FAST = dict(startup_db=-2.0, anticipation_cycles=0.0, compression=30.0, settle_confirm=3)


def sdof() -> LinearSpecimen:
    # one mode, effective mass 0.5 kg of 1 kg, response at the mass (phi Gamma = 1)
    gamma = math.sqrt(0.5)
    return LinearSpecimen.from_modal([F0], ZETA, [gamma], [1.0 / gamma], 1.0, name="sdof")


def true_peak(spec: LinearSpecimen) -> float:
    f = np.linspace(5.0, 7.0, 200001)
    return float(f[np.argmax(np.abs(spec.frequency_response(f)[1]))])


def closed_form_rms(spec: LinearSpecimen, p) -> float:
    return float(abs(spec.frequency_response(p.frequency_hz)[1][0]) * p.control_amplitude / math.sqrt(2))


def test_adaptive_plan_finds_the_known_peak_within_its_resolution():
    spec = sdof()
    plan = AdaptivePlan(coarse=tuple(np.arange(4.0, 8.01, 0.5)), bands=((5.5, 6.5),), xtol=0.01, step=0.05)
    res = run_stepped_sine(PrescribedBase(), spec, plan, G, controller=None, seed=3,
                           steady=SteadyDwell(TAU, rtol=0.005, resonance_bands=((5.5, 6.5),)))
    assert res.ok, res.failure
    (pk,) = res.peaks
    assert pk["resolution"] <= 0.01 + 1e-12
    f_true = true_peak(spec)
    # within the bracket, plus the scatter of the RMS (noise, the rule's tolerance) on a flat top
    assert abs(pk["frequency"] - f_true) <= pk["resolution"] + 0.005, (pk, f_true)
    stages = {p.stage for p in res.points}
    assert stages == {"coarse", "peak1"}
    assert all(5.5 <= p.frequency_hz <= 6.5 for p in res.points if p.stage == "peak1")


def test_steady_dwell_gives_the_closed_form_steady_state_where_settling_alone_does_not():
    spec = sdof()
    freqs = [5.0, 5.7, 5.9, 6.0, 6.1, 6.4, 7.0]
    steady = run_stepped_sine(PrescribedBase(), spec, freqs, G, seed=2, measure_cycles=5,
                              steady=SteadyDwell(TAU, rtol=0.005, resonance_bands=((5.5, 6.5),)))
    short = run_stepped_sine(PrescribedBase(), sdof(), freqs, G, seed=2, measure_cycles=5)
    err = [p.response_rms / closed_form_rms(spec, p) - 1 for p in steady.points]
    err_short = [p.response_rms / closed_form_rms(spec, p) - 1 for p in short.points]
    assert all(p.dwell_stop == "steady" for p in steady.points)
    assert max(map(abs, err)) < 0.01, err
    assert max(map(abs, err_short)) > 0.01, err_short   # the transient a loop-only dwell measures
    # near the resonance the dwell lasts at least one decay time
    assert all(p.t_end - p.t_start >= TAU for p in steady.points if 5.5 <= p.frequency_hz <= 6.5)


@pytest.mark.slow
def test_adaptive_dem_test_is_bit_identical_when_rerun():
    kw = dict(frequencies=[5.4, 5.8, 6.2], plan="adaptive", dwell="steady", max_dwell_s=1.5, xtol=0.1,
              search_step=0.1, measure_cycles=3, controller=FAST,
              fidelity={"stiffness_scale": 0.001, "dem_dt_fraction": 0.05})
    a = run_sec3("tmpd", 0.30, base="ideal", seed=4, **kw)
    b = run_sec3("tmpd", 0.30, base="ideal", seed=4, **kw)
    assert (a["stage"] == "peak1").any() and a["measured"].all()
    cols = [c for c in a.columns if c != "run_wall_s"]
    pd.testing.assert_frame_equal(a[cols], b[cols], check_exact=True)


@pytest.mark.parametrize("bad, field", [
    (dict(frequencies={"start": 6.0, "stop": 5.0, "step": 0.5}), "frequencies"),
    (dict(plan="adaptive", xtol=-0.01), "xtol"),
    (dict(plan="adaptive", search_step=0.0), "search_step"),
    (dict(dwell="steady", max_dwell_s=0.1), "max_dwell_s"),
    (dict(sine="swept", sweep_rate=-1.0), "sweep_rate"),
    (dict(sine="swept", frequencies=[5.0]), "swept"),
    (dict(plan="sparse"), "plan"),
])
def test_a_bad_plan_is_a_one_line_error_before_any_simulation(monkeypatch, bad, field):
    def boom(*a, **k):
        raise AssertionError("simulation started")

    monkeypatch.setattr(sec3, "run_stepped_sine", boom)
    monkeypatch.setattr(sec3, "run_swept_sine", boom)
    point = dict(config="baseline", level=0.3, base="ideal", frequencies={"start": 4.0, "stop": 12.0, "step": 0.5})
    point.update(bad)
    with pytest.raises(InputError) as e:
        sec3._validate(point)
    msg = str(e.value)
    assert "\n" not in msg and field in msg, msg
    with pytest.raises(InputError):
        run_sec3(**point)


def test_auto_particles_split_the_plan_where_the_bed_can_lift_off():
    """Configurations 2 and 4 with particles = auto: the coarse points and bands where the glued bed
    stays below lift-off run glued, the rest with the DEM (no simulation here)."""
    f = np.arange(4.0, 12.01, 0.5)
    for cfg, level in (("tmpd", 0.15), ("pd", 0.30)):
        p = sec3.Sec3Point.from_dict(dict(config=cfg, level=level, base="ideal", frequencies=list(f), plan="adaptive",
                                          particles="auto"))
        whole = sec3._plan(p, f, None)
        parts = dict(sec3._parts(p, f, whole))
        lifts = sec3.lift_off(cfg, level, f)
        assert lifts.any() or parts[sec3.FREE].coarse == ()
        assert set(parts[sec3.GLUED].coarse) == {float(x) for x, l in zip(f, lifts) if not l}
        assert set(parts.get(sec3.FREE, whole).coarse) | set(parts[sec3.GLUED].coarse) == set(f)
        free = parts[sec3.FREE]
        assert free.bands and all(lo <= s <= hi for (lo, hi), s in zip(free.bands, free.starts))
        # every band with a lift-off frequency is searched with the DEM, from the glued model's peak there
        for (lo, hi), lab in zip(whole.bands, whole.labels):
            fine = np.arange(lo, hi + 1e-9, 0.01)
            assert (lab in free.labels) == bool(sec3.lift_off(cfg, level, fine).any())


@pytest.mark.slow  # a stepped adaptive run and two sweeps, about 15 s
def test_a_faster_sweep_drags_the_peak_further_and_lower():
    """Sweep physics on the linear absorber: an upward sweep through a lightly damped resonance logs
    its peak late (above the stepped peak) and low, the more so the faster it sweeps."""
    from tmpd.analysis.sec3 import sweep_comparison

    common = dict(config="absorber", level=0.3, base="ideal", frequencies={"start": 5.0, "stop": 11.0, "step": 0.5},
                  controller=FAST)
    stepped = run_sec3(**common, plan="adaptive", dwell="steady", xtol=0.005)
    sweeps = pd.concat([run_sec3(**common, sine="swept", sweep_rate=r) for r in (2.0, 8.0)], ignore_index=True)
    c = sweep_comparison(sweeps, stepped).set_index(["mode", "sweep_rate"])
    for mode in (1, 2):
        slow, fast = c.loc[(mode, 2.0)], c.loc[(mode, 8.0)]
        assert 0 < slow["frequency_error"] < fast["frequency_error"], c
        assert fast["rms_ratio"] < slow["rms_ratio"] < 1.0, c
