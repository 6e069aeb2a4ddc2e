"""Plain regression tests of what the fuzz tier (tests/fuzz) found: each case as the fuzz met it, and
the one-line error naming the field, its value and what is valid that it gets now.

In the default suite (tier ``invariant``): milliseconds each, no simulation.
"""
from __future__ import annotations

import shutil

import pytest

from fuzz_helpers import DATA, call, judge, no_long_work
from tmpd.rig.campaign.spec import load_campaign, plan


def _error(capsys, argv, *, up_front=False, guard=True) -> str:
    if guard:
        with no_long_work(refused_up_front=up_front):
            o = call(capsys, argv)
    else:
        o = call(capsys, argv)
    judge(o, argv[0])
    assert o.code == 2, (o.code, o.err)
    return o.err.strip()


@pytest.mark.parametrize("argv,message", [
    # np.zeros of a (2n)^2 FE matrix too big: a ValueError traceback
    (["modes", "--elements", "1000000000"], "--elements = 1000000000; valid: an integer from 1 to 1000"),
    # the exact modal analysis: "a natural frequency lies below 4.74e+14 rad/s; check that every stiffness
    # is positive", naming no option
    (["modes", "--modes", "799198731"], "--modes = 799198731; valid: an integer from 1 to 20"),
])
def test_modes_bounds(capsys, argv, message):
    assert message in _error(capsys, argv)


def test_shake_negative_seed_is_refused_before_settling(capsys):
    # was: a bed settled, then numpy's "expected non-negative integer" traceback
    err = _error(capsys, ["shake", "--freq", "10", "--accel", "1", "--duration", "1", "--seed", "-5"], up_front=True)
    assert "--seed = -5; valid: an integer >= 0" in err


def test_shake_frequency_whose_square_underflows(capsys):
    # was: ZeroDivisionError in Drive.from_acceleration (w * w == 0.0)
    err = _error(capsys, ["shake", "--freq", "1e-308", "--accel", "1", "--duration", "1"], up_front=True)
    assert "--freq = 1e-308 Hz is too low for --accel" in err and "valid: a frequency > 1e-150 Hz" in err


def test_auto_particles_under_an_overflowing_base_drive(capsys):
    # was: "RuntimeWarning: overflow encountered in scalar multiply" (Scene.enclosure_accel_amplitude, the
    # lift-off test of particles = auto) before the one-line refusal
    err = _error(capsys, ["run", "--config=pd", "--base-accel=1.2422241985811658e+308", "--freq=4", "--full-duration",
                          "--march", "--particles=auto"], up_front=True)
    assert "DEM steps" in err and "valid: at most 1e+10 steps" in err


@pytest.mark.parametrize("item,message", [
    # was: numpy.linalg.LinAlgError: Singular matrix (n_modes = 1e20), or the misleading "a natural
    # frequency lies below 863 rad/s" (n_modes = 1000)
    ("n_modes=99999999999999999999", "--fidelity n_modes = 99999999999999999999; valid: an integer from 1 to 20"),
    ("n_modes=1000", "--fidelity n_modes = 1000; valid: an integer from 1 to 20"),
    # was taken: a bool is an int, so liftoff_fraction = true ran at 1.0 (stiffness_scale = true at the
    # paper's stiffness), silently
    ("liftoff_fraction=true", "--fidelity liftoff_fraction = true; valid: a number (true/false only for the switches"),
    ("stiffness_scale=true", "--fidelity stiffness_scale = true; valid: a number"),
    ("steps_per_cycle=true", "--fidelity steps_per_cycle = true; valid: a number"),
])
def test_run_fidelity_overrides(capsys, item, message):
    err = _error(capsys, ["run", "--config", "tmpd", "--force", "0.11", "--freq", "5.7", "--fidelity", item],
                 up_front=True)
    assert message in err


def test_run_fidelity_switch_still_takes_true(capsys):
    with no_long_work():
        o = call(capsys, ["run", "--config", "baseline", "--force", "0.11", "--freq", "7.14", "--fidelity",
                          "enclosure_rotation=true", "--json"])
    assert o.code == 0, o.err


def test_overflow_names_the_numbers_given(capsys):
    # was: "a value out of range (cannot convert float infinity to integer); valid: finite numbers of a
    # sensible size", naming no option
    err = _error(capsys, ["run", "--config", "baseline", "--force", "1", "--freq", "7", "--duration", "1e308"],
                 guard=False)  # the march's length is refused before its cycle count can overflow
    assert "duration = 1e+308 s needs inf macro steps" in err


def _campaign(tmp_path, text: str):
    f = tmp_path / "c.toml"
    f.write_text(text)
    return f


def test_error_with_a_line_break_in_a_key_is_one_line(tmp_path, capsys):
    # was: a key holding a newline, form feed or U+2028 printed as it is: two or three stderr lines
    f = _campaign(tmp_path, '[campaign]\nname = "x"\ntask = "rig.campaign.sdof:sdof_frf"\n'
                            '"a\\nb\\fc\\u2028d" = 1979-05-27\n')
    with no_long_work():
        o = call(capsys, ["campaign", str(f), "--dry-run", "--out", str(tmp_path / "out")])
    judge(o, "campaign")
    assert o.code == 2 and "a\\nb\\x0cc\\u2028d" in o.err


@pytest.mark.parametrize("band", ["{mode = 1, margin = {}}", "{mode = {}, margin = 0.02}", "{mode = 1.5}",
                                  "{mode = true}", "{mode = 0}", "{mode = 1000000000}", "{low = 5.0, high = 'x'}",
                                  "{low = 6.0, high = 5.0}", "{low = -1.0, high = 5.0}", "{mode = 1, margin = -0.5}"])
def test_scene_peak_band_values_are_checked(tmp_path, band):
    # was: TypeError from float() in band_of ({margin = {}}), or a band taken as another ({mode = 1.5} as
    # mode 1, {mode = true} as mode 1)
    f = _campaign(tmp_path, f'[campaign]\nname = "x"\ntask = "rig.scenes:scene_peak"\n[scene]\nexcitation = "force"\n'
                            f'particles = "glued"\nconfig = "pd"\nlevel = 0.1\nband = {band}\n')
    with pytest.raises(Exception) as exc:
        plan(load_campaign(f))
    assert type(exc.value).__name__ == "InputError"
    assert "band = " in str(exc.value) and "valid: {mode = k, margin = m} (k an integer from 1 to 20" in str(exc.value)


def test_scene_point_fidelity_bool_for_a_number(tmp_path):
    f = _campaign(tmp_path, '[campaign]\nname = "x"\ntask = "rig.scenes:scene_point"\n[scene]\nexcitation = "force"\n'
                            'particles = "glued"\nconfig = "pd"\nlevel = 0.1\nfrequency = 7.0\n'
                            '[fidelity]\nstiffness_scale = true\n')
    with pytest.raises(Exception, match="fidelity stiffness_scale = true; valid: a number"):
        plan(load_campaign(f))


@pytest.mark.parametrize("unit", ["[{}, {}]", "[false]", "3", "{a = 1}"])
def test_data_file_unit_of_another_type(tmp_path, monkeypatch, capsys, unit):
    # was: TypeError: unhashable type: 'list' (sim.parameters.convert: unit not in UNITS)
    for p in DATA.glob("*.toml"):
        shutil.copy(p, tmp_path / p.name)
    f = tmp_path / "paper_results.toml"
    f.write_text(f.read_text().replace('unit = "Hz"', f"unit = {unit}", 1))
    monkeypatch.setenv("TMPD_DATA_DIR", str(tmp_path))
    err = _error(capsys, ["modes", "--modes", "2", "--elements", "4"])
    assert "paper_results.toml: modal." in err and "unknown unit" in err


@pytest.mark.parametrize("argv", [["modes", "--modes=--", "--elements=12"],
                                  ["run", "--config=pd", "--force=0.45", "--freq=5", "--particles=glued", "--seed=--"]])
def test_an_option_given_two_dashes(capsys, argv):
    # was: argparse (3.11) read --modes=-- as [] without calling int: TypeError '>' between list and int
    with no_long_work():
        o = call(capsys, argv)
    judge(o, argv[0])
    assert o.usage and o.code == 2 and "expected one argument" in o.err


def test_a_dem_scene_at_a_frequency_whose_products_underflow(capsys):
    # was: ZeroDivisionError in sim/validity.py check_dem_resolution (frequency x DEM step == 0.0)
    err = _error(capsys, ["run", "--config=pd", "--base-accel=0.15", "--freq=1e-308", "--particles=free"], up_front=True)
    assert "--freq = 1e-308 Hz, --base-accel = 0.15: the model's checks of this drive overflow" in err


def test_a_campaign_point_whose_checks_overflow(tmp_path):
    f = _campaign(tmp_path, '[campaign]\nname = "x"\ntask = "rig.scenes:scene_point"\n[scene]\nexcitation = "base"\n'
                            'config = "pd"\nlevel = 0.15\nfrequency = 1e-308\n')
    with pytest.raises(Exception, match=r"frequency = 1e-308 Hz, level = 0.15, duration = None: the model's checks"):
        plan(load_campaign(f))


def test_shake_drive_whose_velocity_overflows(capsys):
    # was: "DemConfig.contact_time.impact_speed = inf", naming none of the options
    err = _error(capsys, ["shake", "--freq=1e5", "--disp=1.7976931348623157e308", "--duration=1"], up_front=True)
    assert "--freq = 100000 Hz, --disp = 1.79769e+308 mm: the drive's velocity or acceleration amplitude overflows" in err


def test_shake_drive_of_less_than_a_cycle_at_a_tiny_frequency(capsys):
    # was: ZeroDivisionError in sim/validity.py check_dem_resolution (frequency x DEM step == 0.0)
    err = _error(capsys, ["shake", "--freq=1e-300", "--disp=2.6", "--duration=1.2"], up_front=True)
    assert "--duration = 1.2 s at --freq = 1e-300 Hz holds 1.2e-300 drive cycles; valid: at least 3" in err


# --------------------------------------------------------------------------- found, then fixed in the physics
def test_a_fidelity_entry_without_a_value_is_named(capsys, tmp_path, monkeypatch):
    d = tmp_path / "data"
    shutil.copytree(DATA, d)
    text = (d / "fidelity.toml").read_text()
    (d / "fidelity.toml").write_text(text.replace("[duration_cap]\nvalue = 20.0\n", "[duration_cap]\n"))
    monkeypatch.setenv("TMPD_DATA_DIR", str(d))
    err = _error(capsys, ["run", "--config", "baseline", "--force", "0.11", "--freq", "7.14"])
    assert "fidelity.toml: [duration_cap]" in err and "valid: a table with a value" in err


def test_a_bool_or_too_many_modes_in_the_fidelity_is_refused():
    from tmpd.sim.coupled import Fidelity
    from tmpd.sim.errors import InputError

    with pytest.raises(InputError, match="fidelity.stiffness_scale = True"):
        Fidelity.load(stiffness_scale=True)
    with pytest.raises(InputError, match="fidelity.n_modes = 21; valid: an integer from 1 to 20"):
        Fidelity.load(n_modes=21)


@pytest.mark.parametrize("key, value", [("startup_db", [False]), ("settle_confirm", "x"), ("tracking_cycles", 2.5)])
def test_a_controller_value_that_is_not_a_number_is_named(key, value):
    from tmpd.rig.controller import ControllerSettings
    from tmpd.sim.errors import InputError

    with pytest.raises(InputError, match=rf"^{key} = "):
        ControllerSettings(**{key: value})


def test_a_march_of_a_day_or_more_is_refused_and_an_overflowing_drive_is_flagged_quietly(capsys):
    err = _error(capsys, ["run", "--config", "baseline", "--force", "0.11", "--freq", "7", "--duration", "1e300",
                          "--full-duration"], guard=False)
    assert "macro steps" in err and "max_dem_steps" in err
    o = call(capsys, ["run", "--config", "absorber", "--force", "1.7976931348623157e308", "--freq", "4", "--march"])
    assert o.code == 1 and "overflow:" in o.err and not o.warned and "Traceback" not in o.err
