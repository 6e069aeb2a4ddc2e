"""Typed campaign points (rig.points, rig.scenes.ScenePoint/PeakPoint, rig.sec3.Sec3Point): every key,
its default and check in one place; unknown keys refused naming them."""
import inspect
import re

import pytest

import tmpd.rig.scenes as scenes
import tmpd.rig.sec3 as sec3
from tmpd.rig.scenes import PeakPoint, ScenePoint
from tmpd.rig.sec3 import Sec3Point, run_sec3
from tmpd.sim.errors import InputError

POINT = {"config": "pd", "excitation": "force", "level": 0.11, "frequency": 7.0}
PEAK = {"config": "tmpd", "excitation": "force", "level": 0.11, "band": {"mode": 1, "margin": 0.02}}
SEC3 = {"config": "baseline", "level": 0.15, "frequencies": [8.0, 9.0], "base": "rig"}


def _doc_keys(doc: str, start: str, stop: str) -> set[str]:
    """The keys a module docstring lists, one ````key```` at the start of a line, between two headings."""
    part = doc[doc.index(start):doc.index(stop)]
    return set(re.findall(r"^``(\w+)``", part, flags=re.M))


def test_the_docstrings_list_the_keys_the_points_take():
    doc = _doc_keys(scenes.__doc__, "A point's keys", "Configurations without DEM")
    assert doc == set(ScenePoint.keys()) | set(PeakPoint.keys())
    assert set(ScenePoint.keys()) ^ set(PeakPoint.keys()) == {"frequency", "band", "xtol", "n_coarse", "prune",
                                                              "chain_step", "amp_rtol"}
    assert _doc_keys(sec3.__doc__, "Point keys", "A hardware limit") == set(Sec3Point.keys())


@pytest.mark.parametrize("cls,point,what", [(ScenePoint, POINT, "scene point"), (PeakPoint, PEAK, "scene point"),
                                            (Sec3Point, SEC3, "sec3 point")])
def test_unknown_and_missing_keys_are_refused_naming_them(cls, point, what):
    with pytest.raises(InputError, match=rf"^{what}: unknown key\(s\) colour; valid: {', '.join(cls.keys())}$"):
        cls.from_dict({**point, "colour": "red"})
    for k in cls.required():
        with pytest.raises(InputError, match=rf"^{what}: missing key '{k}'$"):
            cls.from_dict({q: v for q, v in point.items() if q != k})
    assert set(cls.required()) == set(point)


def test_a_scene_point_refuses_the_search_keys_and_a_peak_the_frequency():
    with pytest.raises(InputError, match="scene point: unknown key.s. xtol; valid"):
        ScenePoint.from_dict({**POINT, "xtol": 0.01})
    with pytest.raises(InputError, match="scene point: unknown key.s. frequency; valid"):
        PeakPoint.from_dict({**PEAK, "frequency": 7.0})


def test_a_point_with_only_the_required_keys_gets_the_documented_defaults():
    p = ScenePoint.from_dict(POINT)
    assert (p.particles, p.duration, p.steady_stop, p.history, p.warm_start, p.linear_start) == (
        "free", None, True, False, True, True)
    assert (p.gamma, p.fill_ratio, p.inputs, p.fidelity, p.fidelity_overrides, p.setting, p.point_name) == (
        None, None, None, {}, None, None, None)
    assert p.bed_seed is None and p.bed_seed_for(7) == 7 and p.previous is None and not p.chained and p.linear
    q = PeakPoint.from_dict(PEAK)
    assert (q.xtol, q.n_coarse, q.prune, q.chain_step, q.step, q.amp_rtol) == (0.005, 5, True, None, 0.005, 0.0)
    s = Sec3Point.from_dict(SEC3)
    assert (s.particles, s.specimen, s.measure_cycles, s.min_dwell_s, s.fixed_min_dwell_s, s.fixed_drive_at,
            s.n_sub, s.controller, s.shaker, s.bed_seed, s.inputs, s.fidelity) == (
        "free", "auto", 10, 0.0, 10.0, None, 1, None, None, 0, None, None)
    for cls in (ScenePoint, PeakPoint, Sec3Point):
        assert {k: getattr(cls.from_dict(dict(POINT if cls is ScenePoint else PEAK if cls is PeakPoint else SEC3)), k)
                for k in cls.defaults()} == cls.defaults()
    # run_sec3 takes its defaults from Sec3Point, not from keyword defaults of its own
    params = inspect.signature(run_sec3).parameters
    assert [k for k, v in params.items() if v.default is not inspect.Parameter.empty] == ["base", "seed"]


def test_values_are_checked_once_at_the_boundary():
    for point, msg in (({**POINT, "steady_stop": "yes"}, r"^steady_stop = 'yes'; valid: true or false$"),
                       ({**POINT, "particles": "fixed"}, r"^particles = 'fixed'; valid: free, glued, auto$"),
                       ({**POINT, "config": "tmd"}, r"^config = 'tmd'; valid: baseline, pd, absorber, tmpd$"),
                       ({**POINT, "frequency": 0}, r"^frequency = 0; valid: a frequency > 0 Hz$"),
                       ({**POINT, "bed_seed": -1}, r"^bed_seed = -1; valid: an integer >= 0$"),
                       ({**POINT, "gamma": 1.0, "fill_ratio": 0.5}, r"^gamma and fill_ratio both given"),
                       ({**POINT, "gamma": 200}, r"^gamma = 200; valid: an enclosure height/length ratio in \(0, 100\)$")):
        with pytest.raises(InputError, match=msg):
            ScenePoint.from_dict(point)
    with pytest.raises(InputError, match=r"^band = \{'mode': 1, 'low': 5\}; valid: \{mode = k, margin = m\}"):
        PeakPoint.from_dict({**PEAK, "band": {"mode": 1, "low": 5}})
    with pytest.raises(InputError, match=r"^measure_cycles = 2\.5; valid: an integer >= 1$"):
        Sec3Point.from_dict({**SEC3, "measure_cycles": 2.5})
    with pytest.raises(InputError, match=r"^frequencies = \[5\.0, 4\.0\]; valid: increasing"):
        Sec3Point.from_dict({**SEC3, "frequencies": [5.0, 4.0]})
    with pytest.raises(InputError, match=r"^sec3 point: unknown key\(s\) colour"):
        run_sec3("baseline", 0.15, [8.0], colour="red")


def test_the_validate_hooks_use_the_points():
    with pytest.raises(InputError, match="scene point: unknown key.s. colour"):
        scenes._validate_point({**POINT, "colour": 1})
    with pytest.raises(InputError, match="history = 1; valid: true or false"):
        scenes._validate_peak({**PEAK, "history": 1})
    with pytest.raises(InputError, match="specimen = 'dem'; valid: 'auto' or 'coupled'"):
        sec3._validate({**SEC3, "specimen": "dem"})
    scenes._validate_point(POINT)
    scenes._validate_peak(PEAK)
    sec3._validate(SEC3)


def test_previous_marks_a_chain():
    first = ScenePoint.from_dict({**POINT, "previous": None})
    assert first.chained and first.previous == () and first.previous_row is None
    row = {"frequency": 6.9, "level": 0.11}
    second = PeakPoint.from_dict({**PEAK, "previous": [row]})
    assert second.chained and second.previous_row == row
