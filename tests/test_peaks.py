"""The peak search (sim/peaks.py) on resonance curves of known peak."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmpd.sim.errors import InputError
from tmpd.sim.peaks import peak_search


def sdof(fn, zeta):
    """|H| of one mode (m/N scale is irrelevant): peak at fn sqrt(1 - 2 zeta^2)."""
    return lambda f, best=None: (1.0 / math.hypot(1 - (f / fn) ** 2, 2 * zeta * f / fn), None)


@settings(max_examples=150, deadline=None)
@given(fn=st.floats(4.0, 12.0), zeta=st.floats(0.003, 0.1), lo_off=st.floats(0.005, 0.05),
       hi_off=st.floats(0.005, 0.05), xtol=st.sampled_from([0.002, 0.005, 0.01]))
def test_peak_of_one_mode_within_the_stated_resolution(fn, zeta, lo_off, hi_off, xtol):
    fpk = fn * math.sqrt(1 - 2 * zeta**2)
    lo, hi = fpk * (1 - lo_off), fpk * (1 + hi_off)
    r = peak_search(sdof(fn, zeta), lo, hi, xtol)
    assert r.resolution <= xtol * (1 + 1e-9) and not r.at_edge  # the bracket to rounding
    assert abs(r.frequency - fpk) <= 2 * r.resolution
    assert r.amplitude <= sdof(fn, zeta)(fpk)[0] * (1 + 1e-12)
    assert r.n_runs <= 5 + 12


def test_fewer_runs_than_golden_section_on_the_study_bands():
    """On a lightly damped peak (the PD at low levels, zeta = 0.63 %) and a flat one (the TMPD, 4 %)
    in bands like the study's, the parabolic steps need at most 6 runs after the coarse pass, where
    golden section alone needs 7-8 for the same 0.005 Hz."""
    for fn, zeta, lo, hi in ((7.10, 0.0063, 6.95, 7.28), (5.70, 0.04, 5.56, 6.04)):
        r = peak_search(sdof(fn, zeta), lo, hi, 0.005)
        assert r.n_runs - 5 <= 6, r.evaluations
        assert abs(r.frequency - fn * math.sqrt(1 - 2 * zeta**2)) <= 0.01


def test_noisy_flat_peak_is_found_within_its_noise():
    """A DEM-like scatter of 0.2 % on a flat peak: the search still ends, within its resolution of
    a point whose true response is within the scatter of the true peak."""
    rng = np.random.default_rng(4)
    fn, zeta = 5.7, 0.04
    true = sdof(fn, zeta)
    noisy = lambda f, best=None: (true(f)[0] * (1 + 0.002 * rng.standard_normal()), None)  # noqa: E731
    r = peak_search(noisy, 5.56, 6.04, 0.005)
    assert r.resolution <= 0.005 * (1 + 1e-9) and r.n_runs <= 20
    assert true(r.frequency)[0] >= true(fn * math.sqrt(1 - 2 * zeta**2))[0] * (1 - 0.01)


def test_peak_beyond_the_band_is_flagged_at_its_edge():
    r = peak_search(sdof(7.5, 0.01), 6.9, 7.2, 0.005)
    assert r.at_edge and r.frequency == 7.2 and r.resolution <= 0.005 * (1 + 1e-9)


@pytest.mark.parametrize("args,words", [((6.0, 5.0, 0.01), "band"), ((5.0, 6.0, 0.0), "xtol"),
                                        ((5.0, 6.0, 0.01, 2), "n_coarse")])
def test_bad_search_input(args, words):
    with pytest.raises(InputError, match=words):
        peak_search(sdof(5.5, 0.01), *args)


def test_pruned_runs_guide_but_are_never_the_peak():
    """The search tells each run the best amplitude so far (None first), runs the coarse pass from the
    middle out, and a run that returns a mere estimate because it cannot beat the best (here: 10 %
    low) still leads to the true peak, never reported as it."""
    true = sdof(7.10, 0.0063)
    seen, pruned = [], set()

    def pruning(f, best):
        seen.append((f, best))
        a = true(f)[0]
        if best is not None and a < 0.98 * best:
            pruned.add(f)
            return 0.9 * a, None
        return a, None

    r = peak_search(pruning, 6.95, 7.28, 0.005)
    grid = [6.95 + (7.28 - 6.95) * i / 4 for i in range(5)]
    assert [f for f, _ in seen[:5]] == [grid[2], grid[1], grid[3], grid[0], grid[4]]
    assert seen[0][1] is None and all(b == max(a for g, a in r.evaluations[:i]) for i, (_, b) in enumerate(seen) if i)
    assert pruned and r.frequency not in pruned
    assert abs(r.frequency - 7.10 * math.sqrt(1 - 2 * 0.0063**2)) <= 2 * r.resolution


@settings(max_examples=150, deadline=None)
@given(fn=st.floats(4.0, 12.0), zeta=st.floats(0.003, 0.05), off=st.floats(-0.03, 0.03),
       xtol=st.sampled_from([0.002, 0.005, 0.01]))
def test_local_pass_from_a_nearby_start_finds_the_peak(fn, zeta, off, xtol):
    """Continuation: from a start up to 3 % off the peak, the local pass brackets it (stepping out with
    doubling steps) and the refinement meets the stated resolution, as from the coarse pass."""
    fpk = fn * math.sqrt(1 - 2 * zeta**2)
    lo, hi = fpk * 0.95, fpk * 1.05
    r = peak_search(sdof(fn, zeta), lo, hi, xtol, start=fpk * (1 + off))
    assert r.resolution <= xtol * (1 + 1e-9) and not r.at_edge  # the bracket to rounding
    assert abs(r.frequency - fpk) <= 2 * r.resolution
    assert r.evaluations[0][0] == fpk * (1 + off)


def test_local_pass_needs_few_runs_from_the_last_levels_peak():
    """The study's drift between levels is 0.003-0.012 Hz: from there the local pass with its default
    step of xtol takes at most 6 runs, fewer than the coarse pass and refinement (7-10 here); a peak
    that stayed within a fraction of xtol of the start is found in three runs to the full resolution."""
    for fn, zeta, lo, hi, drift in ((7.10, 0.0063, 6.95, 7.28, 0.004), (5.70, 0.04, 5.56, 6.04, -0.012),
                                    (9.95, 0.03, 9.75, 10.5, 0.008)):
        fpk = fn * math.sqrt(1 - 2 * zeta**2)
        local = peak_search(sdof(fn, zeta), lo, hi, 0.005, start=fpk + drift)
        full = peak_search(sdof(fn, zeta), lo, hi, 0.005)
        assert local.n_runs <= 6 and local.n_runs < full.n_runs, (local.evaluations, full.n_runs)
        assert abs(local.frequency - fpk) <= 2 * local.resolution
        still = peak_search(sdof(fn, zeta), lo, hi, 0.005, start=fpk + 0.001)
        assert still.n_runs == 3 and still.resolution == pytest.approx(0.005) and still.frequency == fpk + 0.001


def test_local_pass_reaches_a_band_edge_and_flags_it():
    f = lambda x, best=None: (x, None)  # rising everywhere: the peak is past the upper edge
    r = peak_search(f, 5.0, 6.0, 0.005, start=5.2)
    assert r.at_edge and r.frequency == 6.0 and r.n_runs < 15


def test_local_pass_refuses_a_start_outside_the_band():
    with pytest.raises(InputError, match="start = 7.0 Hz; valid: inside the band"):
        peak_search(sdof(5.7, 0.04), 5.5, 6.0, 0.005, start=7.0)


def test_amplitude_stop_on_a_flat_peak_keeps_the_amplitude_and_states_the_wider_bracket():
    """On a flat peak (zeta 4 %) the amplitude stop ends the search once the bracket's responses are
    within 0.5 % of the best: fewer runs, the amplitude within 0.1 % of the true peak's (the bound is
    an eighth of 0.5 %), the true peak inside the stated resolution; a sharp peak is unaffected."""
    for fn, zeta, lo, hi in ((5.70, 0.04, 5.56, 6.04), (7.10, 0.0063, 6.95, 7.28)):
        fpk = fn * math.sqrt(1 - 2 * zeta**2)
        true = sdof(fn, zeta)(fpk)[0]
        plain = peak_search(sdof(fn, zeta), lo, hi, 0.005, start=fpk + 0.012)
        flat = peak_search(sdof(fn, zeta), lo, hi, 0.005, start=fpk + 0.012, amp_rtol=0.005)
        assert flat.amplitude >= true * (1 - 1e-3)
        assert abs(flat.frequency - fpk) <= 2 * flat.resolution
        if zeta > 0.01:
            assert flat.n_runs < plain.n_runs and flat.resolution > 0.005
        else:
            assert flat.evaluations == plain.evaluations
    with pytest.raises(InputError, match="amp_rtol = 0.7"):
        peak_search(sdof(5.7, 0.04), 5.5, 6.0, 0.005, amp_rtol=0.7)
