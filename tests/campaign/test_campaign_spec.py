"""Campaign files: schema, ranges, product order, [quick], keys and seeds."""
from __future__ import annotations

import pytest

from campaign_helpers import sdof_campaign, write
from tmpd.rig.campaign.spec import canonical, expand_range, load_campaign, plan, points
from tmpd.sim.errors import InputError

HEAD = """
[campaign]
name = "t"
task = "rig.campaign.sdof:sdof_frf"
"""
SCENE = """
[scene]
mass_kg = 1.0
stiffness_n_per_m = 1000.0
damping_ratio = 0.02
force_n = 0.1
"""


def camp(tmp_path, body, name="c.toml"):
    return write(tmp_path / name, body)


# ----------------------------------------------------------------------------- ranges


def test_float_range_includes_stop_and_reads_cleanly():
    v = expand_range("sweep.f", {"start": 4.0, "stop": 5.0, "step": 0.1})
    assert len(v) == 11 and v[0] == 4.0 and v[-1] == 5.0 and v[3] == 4.3
    assert expand_range("sweep.f", {"start": 0.18, "stop": 0.30, "step": 0.02}) == [
        0.18, 0.2, 0.22, 0.24, 0.26, 0.28, 0.3]


def test_int_range_and_single_value():
    assert expand_range("sweep.c", {"start": 1, "stop": 4, "step": 1}) == [1, 2, 3, 4]
    assert expand_range("sweep.c", {"start": 2.5, "stop": 2.5, "step": 1}) == [2.5]


@pytest.mark.parametrize("spec, msg", [
    ({"start": 5, "stop": 4, "step": 1}, r"sweep\.f\.stop = 4 < start = 5"),
    ({"start": 4, "stop": 5, "step": 0}, r"sweep\.f\.step = 0: valid: > 0"),
    ({"start": 4, "stop": 5, "step": -0.5}, r"sweep\.f\.step = -0\.5"),
    ({"start": 4, "stop": 5}, r"sweep\.f\.step: missing"),
    ({"start": 4, "stop": 5, "step": 1, "num": 3}, r"sweep\.f\.num: unknown key; valid: start, step, stop"),
    ({"start": "a", "stop": 5, "step": 1}, r"sweep\.f\.start = 'a'"),
])
def test_impossible_ranges_name_key_and_value(spec, msg):
    with pytest.raises(InputError, match=msg):
        expand_range("sweep.f", spec)


# ----------------------------------------------------------------------------- schema errors


@pytest.mark.parametrize("body, msg", [
    (HEAD + "nmae = 'x'\n" + SCENE, r"campaign\.nmae: unknown key; valid: chain, description, modules, name, replicates, seed, task"),
    (HEAD + SCENE + "[sweeps]\nfrequency_hz = [1.0]\n", r"^sweeps: unknown key; valid: campaign, fidelity, quick, scene, sweep"),
    (HEAD + SCENE + "[sweep]\nfrequency_hz = {start = 6.0, stop = 5.0, step = 0.1}\n", r"sweep\.frequency_hz\.stop = 5\.0 < start = 6\.0"),
    (HEAD + SCENE + "[sweep]\nfrequency_hz = {start = 5.0, stop = 6.0, step = 0.0}\n", r"sweep\.frequency_hz\.step = 0\.0"),
    (HEAD + SCENE + "[sweep]\nfrequency_hz = []\n", r"sweep\.frequency_hz = \[\]: empty"),
    (HEAD + SCENE + "[sweep]\nfrequency_hz = 5.0\n", r"sweep\.frequency_hz = 5\.0: valid: a list"),
    (HEAD + SCENE + "[sweep]\nforce_n = [0.1]\nfrequency_hz = [5.0]\n", r"sweep\.force_n: sets 'force_n', which scene\.force_n also sets"),
    (HEAD + SCENE + "[quick]\nsweeps = {}\n", r"quick\.sweeps: unknown key; valid: campaign, fidelity, scene, sweep"),
    (HEAD + SCENE + "[quick]\ncampaign = {name = 'q'}\n", r"quick\.campaign\.name: unknown key; valid: replicates"),
    ("[campaign]\ntask = 'rig.campaign.sdof:sdof_frf'\n", r"campaign\.name: missing"),
    ("[campaign]\nname = 'a b'\ntask = 'rig.campaign.sdof:sdof_frf'\n", r"campaign\.name = 'a b'"),
    ("[campaign]\nname = 't'\ntask = 'sdof_frq'\n", r"campaign\.task = 'sdof_frq': unknown task kind; valid: .*sdof_frf"),
    ("[campaign]\nname = 't'\ntask = 'no.such.module:k'\n", r"campaign\.task: cannot import module 'no\.such\.module'"),
    ("[campaign]\nname = 't'\ntask = 'x'\nmodules = ['no_such_mod']\n", r"campaign\.modules: cannot import module 'no_such_mod'"),
    ("[campaign]\nname = 't'\ntask = 'rig.campaign.sdof:sdof_frf'\nseed = -1\n", r"campaign\.seed = -1"),
    ("[campaign]\nname = 't'\ntask = 'rig.campaign.sdof:sdof_frf'\nreplicates = 0\n", r"campaign\.replicates = 0"),
    (HEAD + SCENE + "when = 2024-01-01\n", r"scene\.when = .*dates and times"),
    ("[campaign\nname = 't'\n", r"not valid TOML"),
])
def test_bad_files_name_the_key(tmp_path, body, msg):
    with pytest.raises(InputError, match=msg):
        load_campaign(camp(tmp_path, body))


def test_missing_campaign_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_campaign(tmp_path / "nope.toml")


def test_missing_referenced_file_names_the_key(tmp_path):
    c = load_campaign(camp(tmp_path, HEAD + SCENE + "mode_file = 'modes.csv'\n"))
    with pytest.raises(InputError, match=r"scene\.mode_file = 'modes\.csv': file not found"):
        points(c)
    c = load_campaign(camp(tmp_path, HEAD + SCENE + "[sweep]\nband = [{table_path = 'a.csv'}]\n"))
    with pytest.raises(InputError, match=r"sweep\.band\[0\]\.table_path = 'a\.csv': file not found"):
        points(c)


def test_task_validate_hook_runs_on_every_point_before_anything(tmp_path):
    body = HEAD + SCENE.replace("mass_kg = 1.0", "") + "[sweep]\nmass_kg = [1.0, -2.0]\nfrequency_hz = [5.0]\n"
    c = load_campaign(camp(tmp_path, body))
    with pytest.raises(InputError, match=r"point 1 \(mass_kg=-2\.0 frequency_hz=5\.0 r=0\): mass_kg = -2\.0"):
        plan(c)
    c = load_campaign(camp(tmp_path, HEAD + SCENE + "colour = 'red'\n[sweep]\nfrequency_hz = [5.0]\n"))
    with pytest.raises(InputError, match=r"colour: unknown key; valid: .*frequency_hz"):
        plan(c)


# ----------------------------------------------------------------------------- expansion


def test_product_in_file_order_replicate_innermost(tmp_path):
    c = load_campaign(sdof_campaign(tmp_path / "c.toml", freqs=(5.0, 6.0, 7.0), dampings=(0.01, 0.05),
                                    replicates=2))
    pts = plan(c)
    assert len(pts) == c.n_points() == 12
    assert [p.index for p in pts] == list(range(12))
    assert [(p.labels["damping_ratio"], p.labels["frequency_hz"], p.replicate) for p in pts[:5]] == [
        (0.01, 5.0, 0), (0.01, 5.0, 1), (0.01, 6.0, 0), (0.01, 6.0, 1), (0.01, 7.0, 0)]
    assert pts[0].task_input() == {"mass_kg": 1.0, "stiffness_n_per_m": 1388.3, "force_n": 0.1,
                                   "noise_rel": 0.01, "sleep_s": 0.0, "damping_ratio": 0.01,
                                   "frequency_hz": 5.0, "fidelity": {}}


def test_ranges_and_values_mix_and_bundles(tmp_path):
    body = HEAD.replace("sdof_frf", "sdof_peak") + SCENE.replace("force_n = 0.1", "") + """
[sweep]
force_n = [{start = 0.01, stop = 0.03, step = 0.01}, 0.1]
band = [{f_lo_hz = 4.0, f_hi_hz = 6.0}, {f_lo_hz = 9.0, f_hi_hz = 11.0}]
"""
    pts = plan(load_campaign(camp(tmp_path, body)))
    assert len(pts) == 8
    assert pts[1].labels == {"force_n": 0.01, "band": 1, "f_lo_hz": 9.0, "f_hi_hz": 11.0}
    assert "band" not in pts[1].inputs and pts[1].inputs["f_lo_hz"] == 9.0


def test_quick_overrides(tmp_path):
    p = sdof_campaign(tmp_path / "c.toml", replicates=3, extra="""
        [quick]
        campaign = {replicates = 1}
        sweep = {frequency_hz = [5.5]}
        scene = {force_n = 0.2}
        """)
    full, quick = load_campaign(p), load_campaign(p, quick=True)
    assert full.n_points() == 24 and quick.n_points() == 2
    assert quick.table_name == "t-quick" and full.table_name == "t"
    q = plan(quick)
    assert q[0].inputs["force_n"] == 0.2 and q[0].inputs["frequency_hz"] == 5.5


# ----------------------------------------------------------------------------- keys and seeds


def test_keys_stable_and_local_to_changed_inputs(tmp_path):
    a = plan(load_campaign(sdof_campaign(tmp_path / "a.toml", freqs=(5.0, 5.5, 6.0))))
    again = plan(load_campaign(sdof_campaign(tmp_path / "a.toml", freqs=(5.0, 5.5, 6.0))))
    b = plan(load_campaign(sdof_campaign(tmp_path / "b.toml", freqs=(5.0, 5.75, 6.0), name="other")))
    assert [p.key for p in a] == [p.key for p in again]
    ka, kb = {p.key for p in a}, {p.key for p in b}
    assert len(ka) == 6 and len(ka & kb) == 4  # only the 5.5 -> 5.75 points changed
    assert len({p.seed for p in a}) == 6


def test_key_ignores_number_spelling_but_not_value(tmp_path):
    one = plan(load_campaign(camp(tmp_path, HEAD + SCENE + "[sweep]\nfrequency_hz = [5.0]\n", "1.toml")))
    two = plan(load_campaign(camp(tmp_path, HEAD + SCENE.replace("1.0", "1") + "[sweep]\nfrequency_hz = [5]\n",
                                  "2.toml")))
    three = plan(load_campaign(camp(tmp_path, HEAD + SCENE + "[sweep]\nfrequency_hz = [5.000001]\n", "3.toml")))
    assert one[0].key == two[0].key != three[0].key
    assert canonical({"a": 1.0, "b": [2.5, -0.0]}) == {"a": 1, "b": [2.5, 0]}


def test_campaign_seed_and_replicates_change_seeds(tmp_path):
    base = sdof_campaign(tmp_path / "a.toml", replicates=2)
    a = plan(load_campaign(base))
    write(tmp_path / "b.toml", base.read_text().replace("seed = 7", "seed = 8"))
    b = plan(load_campaign(tmp_path / "b.toml"))
    assert a[0].seed != a[1].seed  # two replicates of one point
    assert not {p.key for p in a} & {p.key for p in b}


def test_files_enter_the_key_by_content(tmp_path):
    for d, content in (("x", "1,2\n"), ("y", "1,2\n"), ("z", "1,3\n")):
        write(tmp_path / d / "m.csv", content)
        camp(tmp_path / d, HEAD + SCENE + "mode_file = 'm.csv'\n[sweep]\nfrequency_hz = [5.0]\n")
    x, y, z = (points(load_campaign(tmp_path / d / "c.toml"))[0] for d in "xyz")
    assert x.key == y.key != z.key
    assert x.inputs["mode_file"] == str((tmp_path / "x" / "m.csv").resolve())


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=200, deadline=None)
@given(start=st.floats(-100, 100), span=st.floats(0, 50), step=st.floats(1e-3, 10))
def test_range_properties(start, span, step):
    stop = start + span
    v = expand_range("sweep.f", {"start": start, "stop": stop, "step": step})
    assert len(v) >= 1 and all(b > a for a, b in zip(v, v[1:]))
    assert v[0] == pytest.approx(start, abs=1e-9 * max(1, abs(start)))
    assert v[-1] <= stop + 1e-6 * step + 1e-9 * max(1, abs(stop))
    assert stop - v[-1] < step * (1 + 1e-6)  # no value of the grid left out


def test_nan_input_keeps_its_stored_point(tmp_path):
    import io

    from tmpd.rig.campaign.runner import run_campaign

    f = camp(tmp_path, "[campaign]\nname = 'n'\ntask = 'flaky'\nmodules = ['campaign_helpers']\n"
                       "[sweep]\nx = [nan, 1.0]\n")
    run_campaign(f, workers=1, out=tmp_path / "o", stream=io.StringIO())
    assert run_campaign(f, workers=1, out=tmp_path / "o", stream=io.StringIO()).skipped == 2
