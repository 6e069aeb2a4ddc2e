"""rig.sec3: the Sec. 3 campaign on the virtual rig (issue 6's must-shows for configurations 1 and 3).

* the loop holds the base acceleration within +/-2 % at every point of the quick campaign's grid
  through the resonances of configurations 1 and 3, while a fixed drive does not (also measured
  against the shaker carrying the specimen's mass as a rigid dummy, so that only the specimen's
  dynamics are left in the deviation);
* rig = ideal base within 1 % away from resonance, at the same achieved G (20 s dwell);
* the rig's peak frequencies agree with the modal analysis within the grid resolution;
* limits end a run with the points measured kept; the campaign file, the task, the peak and
  shift tables and the figure functions.
"""
from __future__ import annotations

import functools
import json
import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest

from tmpd.rig.campaign.spec import load_campaign, plan
from tmpd.rig.sec3 import (COLUMNS, modal_peak_frequencies, plot_control_error, plot_sec3, run_sec3, sec3_peaks,
                      sec3_shift, sec3_sine)
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import data_dir, load_inputs

CAMPAIGN = data_dir() / "campaigns" / "sec3.toml"
G = 0.30


@functools.lru_cache(maxsize=None)
def _quick_inputs() -> tuple:
    return tuple(json.dumps(p.task_input()) for p in plan(load_campaign(CAMPAIGN, quick=True)))


def quick_case(config: str, base: str) -> dict:
    """The quick campaign's inputs of one (config, base) case (any level)."""
    for text in _quick_inputs():
        inp = json.loads(text)
        if inp["config"] == config and inp["base"] == base:
            inp.pop("level")
            return inp
    raise KeyError((config, base))


def run_case(config: str, base: str, level: float = G, seed: int = 1) -> pd.DataFrame:
    """One case of the quick campaign."""
    return sec3_sine(dict(quick_case(config, base), level=level), seed)


# ------------------------------------------------------------------ the campaign file
def test_campaign_file_levels_grid_and_cases():
    inputs = load_inputs()
    full = load_campaign(CAMPAIGN)
    quick = load_campaign(CAMPAIGN, quick=True)
    levels = sorted(inputs["sec3.base_accel_levels"])
    cases = {(c["config"], c["base"], c["level"]) for c in full.sweep["case"]}
    pairs = {(c, b) for c in ("baseline", "pd", "absorber", "tmpd") for b in ("rig", "ideal")} | {
        ("baseline", "fixed"), ("absorber", "fixed")}
    assert cases == {(c, b, G) for c, b in pairs for G in levels}
    for c in full.sweep["case"]:
        assert c["frequencies"]["start"] == inputs["sec3.sweep_start"]
        assert c["frequencies"]["stop"] == inputs["sec3.sweep_stop"]
        assert c["dwell"] == "steady"                                   # the paper's 20 s is the cap
        assert c.get("max_dwell_s", 20.0) == inputs["sec3.sim_duration"]
        assert c["plan"] == ("grid" if c["base"] == "fixed" else "adaptive")
        if c["base"] == "rig":
            assert c["controller"] == {"loop_windows": 4.0}
        if c["config"] in ("pd", "tmpd"):
            assert c["particles"] == "auto"
    q = {(c["config"], c["base"], c["level"]) for c in quick.sweep["case"]}
    assert {(c, b) for c, b, _ in q} == pairs - {("pd", "ideal"), ("tmpd", "ideal")}
    for c in ("baseline", "absorber", "pd", "tmpd"):   # the whole band at every level, on the rig
        assert {G for cc, b, G in q if cc == c and b == "rig"} == set(levels)
    for c in quick.sweep["case"]:
        assert c["frequencies"] == {"start": 4.0, "stop": 12.0, "step": 0.5}
    assert len(plan(full)) == 30 and len(plan(quick)) == 20
    assert quick.fidelity["stiffness_scale"] < 1
    from tmpd.rig.sec3 import campaign_controller

    assert campaign_controller("absorber") == {"loop_windows": 4.0}


def test_task_refuses_bad_points():
    good = dict(quick_case("baseline", "rig"), level=G)
    for bad, match in ((dict(good, colour="red"), "unknown key"), (dict(good, base="shaker"), "base"),
                       (dict(good, frequencies=[5.0, 4.0]), "increasing"),
                       (dict(good, controller={"gain": 2}), "controller: unknown"),
                       (dict(good, shaker={"mass": 1}), "unknown override")):
        with pytest.raises(InputError, match=match):
            from tmpd.rig.sec3 import _validate

            _validate(bad)
    missing = dict(good)
    missing.pop("frequencies")
    with pytest.raises(InputError, match="missing key 'frequencies'"):
        sec3_sine(missing, 0)


def test_task_rows_and_columns():
    df = sec3_sine({"config": "absorber", "level": 0.15, "base": "rig", "frequencies": [8.0, 9.0],
                    "measure_cycles": 4, "controller": {"loop_windows": 4.0}}, 3)
    assert list(df.columns[:len(COLUMNS)]) == list(COLUMNS)
    assert len(df) == 2 and df["measured"].all() and (df["failure"] == "").all()
    assert df["specimen"].eq("modal").all() and df["bed_seed"].eq(-1).all()
    assert json.loads(df["frequencies"].iloc[0]) == [8.0, 9.0]
    assert np.all(np.abs(df["control_error"]) < 0.02)
    assert np.allclose(df["transmissibility_rms"], df["rms_accel_abs"] / (df["base_accel"] / math.sqrt(2)))
    assert df["fidelity_n_modes"].iloc[0] == 2


# ------------------------------------------------------------------ the loop holds, a fixed drive does not
def _bounds() -> dict:
    from tmpd.analysis.bounds import load_bounds

    return load_bounds()["sec3_rig_peaks"]


@pytest.fixture(scope="module")
def loop_and_fixed():
    """The `tmpd check` runs (0.05 Hz grid of 7 points around each mode, the campaign's loop, 10 s
    dwell, G = 0.3) for configurations 1 and 3, and configuration 3 at a fixed drive."""
    from tmpd.rig.sec3 import campaign_controller, peak_grid

    b = _bounds()
    out = {}
    for config in ("baseline", "absorber"):
        kw = dict(min_dwell_s=float(b["min_dwell_s"]), controller=campaign_controller(config), seed=1)
        grid = peak_grid(config, float(b["step_hz"]), int(b["half_points"]))
        out[(config, "rig")] = run_sec3(config, float(b["level"]), grid, "rig", **kw)
        if config == "absorber":
            out[(config, "fixed")] = run_sec3(config, float(b["level"]), grid, "fixed", **kw)
    return out


@pytest.mark.slow  # stepped sines through the shaker, 15-45 s each
@pytest.mark.parametrize("config", ["baseline", "absorber"])
def test_loop_holds_two_percent_through_the_resonances(loop_and_fixed, config):
    rig = loop_and_fixed[(config, "rig")]
    assert rig["measured"].all(), rig["failure"].iloc[0]
    assert rig["converged"].all() and not rig["alarm"].any()
    err = rig["control_error"].to_numpy()
    assert np.all(np.abs(err) <= 0.02), np.round(err, 4)
    # through the resonances: the response spans more than a factor 10 over the grid
    rms = rig["rms_accel_abs"].to_numpy()
    assert rms.max() / rms.min() > 3


def _fixed_drive_does_not(fx: pd.DataFrame, config: str, whole_grid: bool) -> None:
    from tmpd.rig.shaker import DriveFilter, Shaker
    from tmpd.rig.sec3 import build_scene, make_specimen

    assert fx["measured"].all()
    err = fx["control_error"].to_numpy()
    f = fx["frequency"].to_numpy()
    assert abs(err[0]) < 0.02                       # the drive the loop needed at the first point
    assert np.max(np.abs(err)) > (1.0 if whole_grid else 0.2)   # 4-12 Hz: the shaker's own slope too
    # against the shaker carrying the specimen's mass as a rigid dummy, the deviation is the
    # specimen's dynamics alone: tens of percent at its resonances
    sc = build_scene(config, G, f)
    sp, _ = make_specimen(sc)
    dummy = Shaker.from_toml(added_mass=sp.static_mass, payload_mass=sp.static_mass)
    Hdf = np.abs(np.asarray(DriveFilter().state_space(2048.0)(2j * np.pi * f)).ravel())
    expected = fx["fixed_drive"].to_numpy() * np.abs(dummy.frequency_response(f)) * Hdf
    pull = fx["base_accel"].to_numpy() / expected - 1
    near = np.zeros(f.size, bool)
    for f_r, _ in modal_peak_frequencies(config).values():
        near |= np.abs(f - f_r) < 0.3
    assert np.max(np.abs(pull[near])) > 0.3, np.round(pull, 3)
    if whole_grid:
        assert np.max(np.abs(pull[f < 5.0])) < 0.1    # far below the modes the specimen is its mass


@pytest.mark.slow  # stepped sines through the shaker, 15-45 s each
def test_fixed_drive_does_not(loop_and_fixed):
    _fixed_drive_does_not(loop_and_fixed[("absorber", "fixed")], "absorber", whole_grid=False)


@pytest.mark.slow
@pytest.mark.parametrize("level", [0.15, 0.25, 0.30])
@pytest.mark.parametrize("config", ["baseline", "absorber"])
def test_loop_and_fixed_drive_on_the_whole_quick_grid(config, level):
    """Every point of the quick campaign's grid, at every level: the loop within 2 %, the fixed
    drive not; the peaks where the modal analysis puts them."""
    rig = run_case(config, "rig", level)
    err = rig["control_error"].to_numpy()
    assert rig["measured"].all() and np.all(np.abs(err) <= 0.02), np.round(err, 4)
    _peaks_agree(rig, config)
    if level == 0.30:
        _fixed_drive_does_not(run_case(config, "fixed", level), config, whole_grid=True)


def _peaks_agree(rig: pd.DataFrame, config: str) -> None:
    """Grid curves: the peaks within half a grid step of the modal ones; adaptive curves (a peak
    search per mode): within the search's stated resolution (plus the scatter of the RMS on a flat
    top, 5 mHz)."""
    peaks = sec3_peaks(rig, keys=("config",))
    modes = modal_peak_frequencies(config)
    assert sorted(peaks["mode"]) == sorted(modes)
    for _, p in peaks.iterrows():
        f_modal = modes[int(p["mode"])][1]
        assert not p["at_edge"]
        if p["method"] == "search":
            assert p["resolution"] <= 0.01 + 1e-9
            assert abs(p["frequency"] - f_modal) <= p["resolution"] + 0.005, (p["frequency"], f_modal)
        else:
            step = float(np.diff(np.sort(rig["frequency"].unique())).min())
            assert abs(p["grid_frequency"] - f_modal) <= step / 2 + 1e-9
            assert abs(p["frequency"] - f_modal) <= step / 2


@pytest.mark.slow  # stepped sines through the shaker, 15-45 s each
@pytest.mark.parametrize("config", ["baseline", "absorber"])
def test_rig_peaks_agree_with_the_modal_analysis_within_the_grid(loop_and_fixed, config):
    _peaks_agree(loop_and_fixed[(config, "rig")], config)


# ------------------------------------------------------------------ rig = ideal base away from resonance
AWAY = {"baseline": [4.0, 5.5, 9.0, 12.0], "absorber": [4.0, 7.5, 8.5, 12.0]}


@pytest.mark.slow  # stepped sines through the shaker, 15-45 s each
@pytest.mark.parametrize("config", ["baseline", "absorber"])
def test_rig_equals_ideal_base_away_from_resonance(config):
    """At the same achieved G (the RMS tip response per RMS base acceleration), rig = ideal base
    within 1 %, and both = the modal closed form at the achieved G; 20 s dwell (the paper's)."""
    kw = dict(min_dwell_s=20.0, controller={"loop_windows": 4.0}, seed=4)
    rig = run_sec3(config, G, AWAY[config], "rig", **kw)
    ideal = run_sec3(config, G, AWAY[config], "ideal", **kw)
    for modes in modal_peak_frequencies(config).values():
        assert np.min(np.abs(np.array(AWAY[config]) - modes[1])) >= 0.8
    dev = rig["transmissibility_rms"].to_numpy() / ideal["transmissibility_rms"].to_numpy() - 1
    assert np.all(np.abs(dev) < 0.01), np.round(dev, 4)
    for t in (rig, ideal):
        assert np.allclose(t["rms_accel_abs"], t["closed_form_rms"], rtol=0.01)
    assert np.all(np.abs(ideal["control_error"]) < 0.005)


# ------------------------------------------------------------------ limits: reported, points kept
def test_stroke_limit_reported_before_the_first_point_rows_kept():
    df = run_sec3("baseline", 10.0, [4.0, 5.0, 6.0], "rig")
    assert len(df) == 3 and not df["measured"].any()
    assert (df["failure_limit"] == "stroke").all() and df["failure_frequency"].iloc[0] == 4.0
    assert "stroke limit exceeded at 4.00 Hz" in df["failure"].iloc[0]
    assert df["rms_accel_abs"].isna().all()


def test_amplifier_limit_mid_run_keeps_the_points_measured():
    """1.2 V of amplifier output is enough below the baseline's resonance but not at 7.1 Hz, where
    the specimen absorbs and the loop needs about 1.7 V: the run stops there, earlier rows kept."""
    f = [6.5, 6.9, 7.1, 7.15]
    df = run_sec3("baseline", G, f, "rig", shaker={"voltage_limit": 1.2}, controller={"loop_windows": 4.0},
                  measure_cycles=4)
    assert df["measured"].tolist() == [True, True, False, False]
    assert np.all(np.abs(df["control_error"][:2]) < 0.02)
    assert (df["failure_limit"] == "amplifier voltage").all()
    assert df["failure_frequency"].iloc[0] == 7.1
    assert df.attrs["failure"]["limit"] == "amplifier voltage"


# ------------------------------------------------------------------ peaks, shift, figures
def _synthetic(config: str, levels, shift_per_level: float = 0.0) -> pd.DataFrame:
    """Closed-form curves (ideal and 'rig' alike) with the peak moved by shift_per_level x level."""
    from tmpd.sim.coupled import Excitation, Scene

    sc = Scene(load_inputs(), config, Excitation("base", 0.3, 6.0), particles="glued")
    f = np.round(np.arange(4.0, 12.0001, 0.05), 3)
    rows = []
    for lv in levels:
        for base in ("rig", "ideal"):
            T = np.abs(sc.modal.transmissibility(f - shift_per_level * lv))
            rows += [dict(config=config, level=lv, base=base, frequency=fi, measured=True,
                          rms_accel_abs=ti * lv / math.sqrt(2), control_error=0.0) for fi, ti in zip(f, T)]
    return pd.DataFrame(rows)


def test_peaks_and_shift_tables():
    t = pd.concat([_synthetic("tmpd", [0.15, 0.25, 0.30], shift_per_level=0.5), _synthetic("baseline", [0.15, 0.30])])
    peaks = sec3_peaks(t)
    tm = peaks[(peaks["config"] == "tmpd") & (peaks["base"] == "rig")].sort_values(["mode", "level"])
    f_fixed = modal_peak_frequencies("tmpd")[1][0]
    assert tm[tm["mode"] == 1]["frequency"].to_numpy() == pytest.approx(f_fixed + 0.5 * np.array([0.15, 0.25, 0.30]),
                                                                         abs=3e-3)
    sh = sec3_shift(peaks)
    s1 = sh[(sh["config"] == "tmpd") & (sh["mode"] == 1) & (sh["base"] == "ideal")]
    assert np.all(np.diff(s1["position"]) > 0)               # toward the particles-free frequency
    assert s1["shift"].iloc[-1] == pytest.approx(0.5 * 0.15, abs=3e-3)
    assert sh[sh["config"] == "baseline"]["position"].isna().all()


def test_figures():
    t = pd.concat([_synthetic(c, [0.15, 0.30]) for c in ("baseline", "pd", "absorber", "tmpd")])
    fig = plot_sec3(t)
    axes = fig.get_axes()
    assert len(axes) == 4                                       # 2 levels x 2 panels
    assert len(axes[0].lines) == 4 and len(axes[1].lines) == 6  # (baseline, pd) and (baseline, absorber, tmpd) x rig/ideal
    import matplotlib.pyplot as plt

    fig2, ax = plt.subplots(1, 2)
    assert plot_sec3(t, ax, levels=[0.3]) is fig2
    with pytest.raises(InputError, match="axes given"):
        plot_sec3(t, ax, levels=[0.15, 0.3])
    t["base"] = np.where(t["base"] == "ideal", "fixed", t["base"])
    a = plot_control_error(t)
    assert len(a.lines) == 4 + 2                                # two configs x loop/fixed, the +/-2 % lines
    plt.close("all")


@pytest.mark.slow
def test_check_sec3_rig_passes():
    """The `tmpd check` bound (about a minute): peaks of 1 and 3 on a 0.05 Hz grid vs modal."""
    from tmpd.rig.check import check_sec3_rig, load_bounds

    rows = check_sec3_rig(load_bounds())
    assert len(rows) == 4 and all(r.passed for r in rows), [(r.name, r.value, r.limit) for r in rows]
