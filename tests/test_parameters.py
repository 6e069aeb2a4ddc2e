"""The data files and their validating loader."""
import math
import shutil
from pathlib import Path

import pytest

from tmpd.sim.errors import InputError
from tmpd.sim.parameters import INPUT_SCHEMA, RESULT_SCHEMA, data_dir, load_inputs, load_results


@pytest.fixture
def data_copy(tmp_path):
    shutil.copytree(data_dir(), tmp_path, dirs_exist_ok=True)
    return tmp_path


def edit(path: Path, old: str, new: str):
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))


def test_loads_every_key_in_si():
    inputs = load_inputs()
    assert set(inputs) == set(INPUT_SCHEMA)
    assert inputs["host_beam.length"] == pytest.approx(0.300)
    assert inputs["tip_block.mass"] == pytest.approx(0.28616)
    assert inputs["host_beam.youngs_modulus"] == pytest.approx(68.9e9)
    assert inputs["particles.count"] == 210
    assert set(load_results()) == set(RESULT_SCHEMA)
    assert load_results()["sec4.fig10_baseline_peak"].value == pytest.approx(0.01125)


def test_every_entry_names_its_source_or_reason():
    for e in load_inputs().entries():
        assert e.note.strip(), e.key
        assert e.kind in ("stated", "assumed", "calibrated")
    for e in load_results().values():
        assert e.note.strip(), e.key


def test_calibrated_overrides_only_assumed(data_copy):
    raw = load_inputs(data_copy, calibrated=False)
    cal = load_inputs(data_copy)
    kinds = {e.key: e.kind for e in cal.entries()}
    assert "calibrated" in kinds.values()
    for key, kind in kinds.items():
        if kind == "calibrated":
            assert raw.entry(key).kind == "assumed"
    (data_copy / "calibrated.toml").write_text('[host_beam.length]\nvalue = 1.0\nunit = "m"\nreason = "x"\n')
    with pytest.raises(InputError, match="host_beam.length is not an assumed key"):
        load_inputs(data_copy)


@pytest.mark.parametrize("old,new,message", [
    ('[host_beam.length]\nvalue = 300.0', '[host_beam.lenght]\nvalue = 300.0', r"inputs.toml: host_beam.lenght: unknown key"),
    ('value = 3.175\nunit = "mm"', 'value = -3.175\nunit = "mm"', r"inputs.toml: host_beam.thickness = -3.175; valid: a number > 0 m"),
    ('value = 68.9\nunit = "GPa"', 'value = 68.9\nunit = "kg"', r"host_beam.youngs_modulus: unit 'kg' has the wrong dimension; valid: a unit of 'Pa'"),
    ('value = 286.16\nunit = "g"', 'value = 0\nunit = "g"', r"tip_block.mass = 0; valid: a number > 0 kg"),
    ('value = 210\n', 'value = 210.5\n', r"particles.count = 210.5; valid: an integer > 0"),
    ('value = 0.89\n', 'value = 1.89\n', r"particles.restitution = 1.89; valid: a number > 0 and <= 1"),
    ('value = 300.0\nunit = "mm"', 'value = "long"\nunit = "mm"', r"host_beam.length = 'long' is not a number"),
    ('value = 300.0\nunit = "mm"', 'value = 300.0\nunit = "furlong"', r"unknown unit 'furlong'"),
])
def test_bad_inputs_name_file_key_and_range(data_copy, old, new, message):
    edit(data_copy / "inputs.toml", old, new)
    with pytest.raises(InputError, match=message):
        load_inputs(data_copy)


def test_missing_key_and_malformed_file(data_copy):
    text = (data_copy / "inputs.toml").read_text()
    start = text.index("[tmpd_beam.width]")
    end = text.index("[tmpd_beam.thickness]")
    (data_copy / "inputs.toml").write_text(text[:start] + text[end:])
    with pytest.raises(InputError, match="missing input keys.*tmpd_beam.width"):
        load_inputs(data_copy)
    (data_copy / "inputs.toml").write_text("[host_beam\nvalue = 1")
    with pytest.raises(InputError, match="inputs.toml: malformed TOML"):
        load_inputs(data_copy)


def test_assumed_value_outside_its_own_range(data_copy):
    edit(data_copy / "assumed.toml", "value = 1190.0", "value = 2190.0")
    with pytest.raises(InputError, match=r"assumed.toml: particles.density = 2190.0 kg/m\^3; valid: within its own range"):
        load_inputs(data_copy)


def test_assumed_entry_needs_a_reason(data_copy):
    edit(data_copy / "assumed.toml", 'reason = "Acrylic', 'why = "Acrylic')
    with pytest.raises(InputError, match="particles.density: entry fields"):
        load_inputs(data_copy)


def test_replace_validates():
    inputs = load_inputs()
    assert inputs.replace(host_beam__length=0.25)["host_beam.length"] == 0.25
    with pytest.raises(InputError, match="host_beam.length"):
        inputs.replace(host_beam__length=-1.0)
    with pytest.raises(InputError, match="unknown input key"):
        inputs.replace(host_beam__colour=1.0)
    assert math.isinf(inputs.replace(clamp__rotational_stiffness=math.inf)["clamp.rotational_stiffness"])
