"""sim.signal (and the flat rule of sim.steady it applies) on synthetic signals of known amplitude,
frequency and phase; the controller's tracking filter and the analysis's fit on the same samples."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmpd.rig.controller import track
from tmpd.sim.errors import InputError
from tmpd.sim.signal import (
    UNIFORM_RTOL,
    CycleSums,
    cycle_amplitudes,
    cycle_window,
    detect_steady_state,
    harmonic_fit,
    sample_rms,
    whole_cycle_rms,
)
from tmpd.sim.steady import steady_state_start

TWO_PI = 2.0 * np.pi


def _record(f=7.15, fs=997.0, duration=12.0, amp=2.0e-3, phase=0.7, offset=-3.0e-4, t0=0.0):
    """A record whose sampling rate is not a multiple of the drive frequency."""
    t = t0 + np.arange(int(round(duration * fs)) + 1) / fs
    return t, offset + amp * np.sin(TWO_PI * f * t + phase)


# ------------------------------------------------------------------ reference values
@pytest.mark.parametrize("method, tol", [("lstsq", 1e-12), ("quadrature", 1e-6)])
def test_pure_tone_amplitude_phase_offset(method, tol):
    t, x = _record()
    fit = harmonic_fit(t, x, 7.15, method=method)
    assert fit.amplitude == pytest.approx(2.0e-3, rel=tol)
    assert fit.phase == pytest.approx(0.7, abs=tol)
    assert fit.offset == pytest.approx(-3.0e-4, rel=10 * tol, abs=1e-15)
    # RMS over whole cycles of c + A sin: sqrt(c^2 + A^2/2)
    assert fit.rms == pytest.approx(np.hypot(3.0e-4, 2.0e-3 / np.sqrt(2.0)), rel=1e-7)
    assert fit.method == method


@pytest.mark.parametrize(
    "signal, phase",
    [
        (lambda w, t: np.sin(w * t), 0.0),
        (lambda w, t: np.cos(w * t), np.pi / 2),
        (lambda w, t: -np.sin(w * t), np.pi),
        (lambda w, t: -np.cos(w * t), -np.pi / 2),
    ],
)
def test_phase_convention_is_lead_over_drive_sine(signal, phase):
    f = 10.0
    t = np.arange(0, 4.0, 1 / 1234.5)
    fit = harmonic_fit(t, signal(TWO_PI * f, t), f)
    assert fit.amplitude == pytest.approx(1.0, rel=1e-12)
    # -pi and pi are the same phase; the fit returns a value in (-pi, pi]
    assert np.angle(np.exp(1j * (fit.phase - phase))) == pytest.approx(0.0, abs=1e-10)
    assert -np.pi < fit.phase <= np.pi


def test_harmonics_are_fitted_and_kept_out_of_the_fundamental():
    f, fs = 5.7, 1500.0
    t = np.arange(0, 10.0, 1 / fs)
    x = 1.0 * np.sin(TWO_PI * f * t + 0.3) + 0.2 * np.sin(TWO_PI * 2 * f * t - 1.0) + 0.05 * np.sin(
        TWO_PI * 3 * f * t + 2.0
    )
    fit = harmonic_fit(t, x, f, harmonics=3)
    np.testing.assert_allclose(fit.harmonic_amplitudes, [1.0, 0.2, 0.05], rtol=1e-11)
    np.testing.assert_allclose(fit.harmonic_phases, [0.3, -1.0, 2.0], atol=1e-10)
    assert fit.residual_rms < 1e-12
    row = fit.to_row()
    assert row["amplitude_2"] == pytest.approx(0.2) and row["phase_3"] == pytest.approx(2.0)
    # fitting the fundamental alone: the harmonics sit in the residual, not in A_1
    # (over whole cycles they are orthogonal; the window may miss < 1 sample of a cycle)
    alone = harmonic_fit(t, x, f, harmonics=1)
    assert alone.amplitude == pytest.approx(1.0, rel=1e-4)
    quad = harmonic_fit(t, x, f, harmonics=1, method="quadrature")
    assert quad.amplitude == pytest.approx(1.0, rel=1e-5)


def test_noise_and_decaying_transient():
    """Must show (issue 7): known amplitude and phase under noise and a transient.

    Steady part 1.0 mm at 5.7 Hz, phase -1.2 rad, offset 0.2 mm (a static sag);
    start-up transient 3 mm decaying with tau = 1.0 s at the 6.1 Hz natural
    frequency; white noise 0.2 mm rms; 20 s at 2 kHz.  The default window (second
    half) leaves exp(-10) * 3 mm ~ 1e-4 mm of transient; the error must lie within
    5 white-noise standard errors.  The whole record (transient="none") is biased
    by more than that: the window rule matters.
    """
    rng = np.random.default_rng(7)
    f, fs, tau = 5.7, 2000.0, 1.0
    t = np.arange(0, 20.0, 1 / fs)
    steady = 0.2e-3 + 1.0e-3 * np.sin(TWO_PI * f * t - 1.2)
    transient = 3.0e-3 * np.exp(-t / tau) * np.sin(TWO_PI * 6.1 * t + 0.4)
    noise = 0.2e-3 * rng.standard_normal(t.size)
    x = steady + transient + noise
    for method in ("lstsq", "quadrature"):
        fit = harmonic_fit(t, x, f, method=method)
        assert fit.amplitude_se == pytest.approx(0.2e-3 * np.sqrt(2 / fit.n_samples), rel=0.05)
        assert abs(fit.amplitude - 1.0e-3) < 5 * fit.amplitude_se
        assert abs(fit.phase + 1.2) < 5 * fit.amplitude_se / 1.0e-3
        assert abs(fit.offset - 0.2e-3) < 5 * fit.amplitude_se
        assert fit.residual_rms == pytest.approx(0.2e-3, rel=0.05)
    biased = harmonic_fit(t, x, f, transient="none")
    assert abs(biased.amplitude - 1.0e-3) > 5 * biased.amplitude_se
    # steady-state detection: per-cycle amplitudes carry noise with a standard
    # error of 0.2 mm * sqrt(2 / 351 samples) = 1.5 % of 1 mm, so the tolerance is
    # 10 %.  Every cycle after the start is within 10 %; the transient's envelope
    # 3 exp(-t) mm plus 5 noise standard errors drops below 10 % at t = ln(120) = 4.8 s.
    state = detect_steady_state(t, x, f, rtol=0.10, n_consecutive=5)
    assert state.converged
    assert 1.0 < state.t_start < 4.8 + 1 / f
    settled = harmonic_fit(t, x, f, transient="steady", steady_rtol=0.10)
    assert abs(settled.amplitude - 1.0e-3) < 5 * settled.amplitude_se


def test_lstsq_and_quadrature_agree_on_a_noisy_record():
    rng = np.random.default_rng(3)
    f, fs = 10.0, 1000.0
    t = np.arange(0, 8.0, 1 / fs)
    x = 0.5 * np.sin(TWO_PI * f * t + 2.5) + 0.05 * rng.standard_normal(t.size)
    a = harmonic_fit(t, x, f, method="lstsq")
    b = harmonic_fit(t, x, f, method="quadrature")
    assert abs(a.amplitude - b.amplitude) < 0.2 * a.amplitude_se
    assert abs(a.phase - b.phase) < 0.2 * a.amplitude_se / a.amplitude


def test_rms_over_whole_cycles():
    t, x = _record(amp=1.0, offset=0.0, phase=0.123)
    assert whole_cycle_rms(t, x, 7.15) == pytest.approx(1 / np.sqrt(2), rel=1e-8)
    assert whole_cycle_rms(t, x + 0.5, 7.15) == pytest.approx(np.sqrt(0.25 + 0.5), rel=1e-8)
    assert whole_cycle_rms(t, x + 0.5, 7.15, remove_mean=True) == pytest.approx(1 / np.sqrt(2), rel=1e-8)
    # a window that is not whole cycles would be biased: check the bias is real
    # (so the test above is not passing by accident) -- 10.25 cycles of a sine
    # squared average to 1/2 + O(1/40), measurably off 1/2
    m = (t >= t[-1] - 10.25 / 7.15)
    assert abs(np.sqrt(np.mean(x[m] ** 2)) - 1 / np.sqrt(2)) > 1e-3


# ------------------------------------------------------------------ window
def test_window_is_whole_cycles_ending_at_last_sample():
    t, _ = _record(duration=10.0)
    w = cycle_window(t, 7.15)
    assert w.t_end == t[-1]
    assert w.duration == pytest.approx(w.n_cycles / 7.15)
    assert w.t_start == pytest.approx(t[-1] - w.n_cycles / 7.15)
    assert w.n_cycles == int(5.0 * 7.15)  # every whole cycle of the second half
    assert t[w.start_index] >= w.t_start - 1e-12 and t[w.start_index - 1] < w.t_start
    w2 = cycle_window(t, 7.15, transient=2.0)
    assert w2.n_cycles == int(np.floor(8.0 * 7.15)) and w2.rule == "seconds"
    w3 = cycle_window(t, 7.15, transient="none", n_cycles=3)
    assert w3.n_cycles == 3 and w3.rule == "none+n_cycles"
    assert cycle_window(t, 7.15, transient="none").n_cycles == int(10.0 * 7.15)


def test_exact_whole_cycle_record_keeps_all_cycles():
    f, fs = 10.0, 1000.0  # 100 samples per cycle, record exactly 20 cycles
    t = np.arange(2001) / fs
    assert cycle_window(t, f, transient="none").n_cycles == 20
    fit = harmonic_fit(t, np.sin(TWO_PI * f * t), f, transient="none")
    assert fit.n_cycles == 20 and fit.n_samples == 2001


def test_cycle_amplitudes_track_a_ramp():
    f, fs = 8.0, 800.0
    t = np.arange(0, 5.0, 1 / fs)
    env = 1.0 + 0.1 * t
    cyc = cycle_amplitudes(t, env * np.sin(TWO_PI * f * t + 0.5), f)
    assert list(cyc.columns) == ["cycle", "t_start", "t_end", "amplitude", "phase", "offset", "rms"]
    assert len(cyc) == 39 and cyc["t_end"].iloc[-1] == t[-1]
    mid = 0.5 * (cyc["t_start"] + cyc["t_end"])
    # one-cycle Fourier amplitude of a linearly growing sine is its envelope at mid-cycle
    np.testing.assert_allclose(cyc["amplitude"], 1.0 + 0.1 * mid, rtol=2e-3)
    np.testing.assert_allclose(cyc["phase"], 0.5, atol=2e-3)


# ------------------------------------------------------------------ steady state
def test_steady_state_start_rule():
    a = [5.0, 3.0, 1.5, 1.02, 0.99, 1.0, 1.01, 1.0, 0.995]
    s = steady_state_start(a, rtol=0.03, n_consecutive=4)
    assert s.converged and s.start_cycle == 3
    assert s.reference == pytest.approx(np.mean(a[-4:]))
    assert steady_state_start(a, rtol=0.001, n_consecutive=4).converged is False
    grow = np.linspace(1, 2, 30)  # keeps growing 3.4 % per cycle
    assert steady_state_start(grow, rtol=0.01, n_consecutive=5).converged is False
    short = steady_state_start([1.0, 1.0], n_consecutive=5)
    assert short.converged is False and short.n_cycles == 2
    zero = steady_state_start(np.zeros(10), rtol=0.01, atol=1e-9)
    assert zero.converged and zero.start_cycle == 0


def test_unsettled_record_is_reported_not_settled():
    f, fs = 6.0, 600.0
    t = np.arange(0, 6.0, 1 / fs)
    x = (1 + t) * np.sin(TWO_PI * f * t)
    assert detect_steady_state(t, x, f).converged is False
    with pytest.raises(InputError, match="never settles"):
        harmonic_fit(t, x, f, transient="steady")


# ------------------------------------------------------------------ bad input
def _msg(exc):
    return str(exc.value)


@pytest.mark.parametrize(
    "t, x, f, kwargs, words",
    [
        ([], [], 5.0, {}, ["t", "valid"]),
        (np.arange(10.0), np.arange(9.0), 5.0, {}, ["x has 9", "t has 10"]),
        (np.arange(0, 2, 0.01), np.r_[np.zeros(100), np.nan, np.zeros(99)], 5.0, {}, ["x", "index 100", "nan", "finite"]),
        (np.r_[np.arange(0, 1, 0.01), np.inf], np.zeros(101), 5.0, {}, ["t", "inf"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 0.0, {}, ["frequency = 0.0", "> 0"]),
        (np.arange(0, 2, 0.01), np.zeros(200), float("nan"), {}, ["frequency = nan"]),
        (np.arange(0, 2, 0.01), np.zeros(200), "fast", {}, ["frequency = 'fast'"]),
        (np.arange(0, 0.3, 0.01), np.zeros(30), 5.0, {}, ["less than one drive period", "0.2"]),
        (np.arange(0, 0.3, 0.01), np.zeros(30), 2.0, {"transient": "none"}, ["less than one drive period"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 5.0, {"n_cycles": 50}, ["n_cycles = 50", "1 <= n_cycles <= 4"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 5.0, {"n_cycles": 0}, ["n_cycles = 0", ">= 1"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 5.0, {"transient": -1.0}, ["transient = -1.0"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 5.0, {"transient": "start"}, ["transient = 'start'", "half"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 5.0, {"transient": True}, ["transient = True"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 5.0, {"method": "fft"}, ["method = 'fft'", "lstsq"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 5.0, {"harmonics": 0}, ["harmonics = 0"]),
        (np.arange(0, 2, 0.01), np.zeros(200), 5.0, {"harmonics": 10}, ["harmonics = 10", "Nyquist"]),
        (np.arange(0, 2, 0.01)[::-1], np.zeros(200), 5.0, {}, ["strictly increasing"]),
        (np.r_[np.arange(0, 1, 0.01), np.arange(1.02, 2, 0.01)], np.zeros(198), 5.0, {}, ["uniformly", "index 99"]),
        (np.zeros((3, 3)), np.zeros((3, 3)), 5.0, {}, ["shape (3, 3)"]),
    ],
)
def test_bad_input_names_argument_value_and_valid_range(t, x, f, kwargs, words):
    with pytest.raises(InputError) as exc:
        harmonic_fit(t, x, f, **kwargs)
    for w in words:
        assert w in _msg(exc), (w, _msg(exc))


def test_bad_input_to_rms_cycles_and_steady_state():
    t = np.arange(0, 0.1, 0.001)
    with pytest.raises(InputError, match="less than one drive period"):
        whole_cycle_rms(t, np.zeros_like(t), 5.0)
    with pytest.raises(InputError, match="less than one drive period"):
        cycle_amplitudes(t, np.zeros_like(t), 5.0)
    with pytest.raises(InputError, match="amplitudes has shape"):
        steady_state_start([])
    with pytest.raises(InputError, match=r"amplitudes\[1\] = nan"):
        steady_state_start([1.0, np.nan, 1.0])
    with pytest.raises(InputError, match="rtol = -0.1"):
        steady_state_start([1.0, 1.0], rtol=-0.1)
    with pytest.raises(InputError, match="at least one tolerance"):
        steady_state_start([1.0, 1.0], rtol=0.0)
    with pytest.raises(InputError, match="n_consecutive = 1"):
        steady_state_start([1.0, 1.0], n_consecutive=1)


def test_small_timing_jitter_is_accepted():
    t = np.arange(0, 3, 0.001)
    t = t + 0.2 * UNIFORM_RTOL * 0.001 * np.sin(np.arange(t.size))
    fit = harmonic_fit(t, np.sin(TWO_PI * 4.0 * t), 4.0)
    assert fit.amplitude == pytest.approx(1.0, rel=1e-6)


# ------------------------------------------------------------------ properties
tone = dict(
    f=st.floats(2.0, 15.0),
    fs_per_f=st.floats(20.0, 80.0),
    amp=st.floats(1e-6, 1e3),
    phase=st.floats(-np.pi, np.pi),
)


@settings(max_examples=40, deadline=None)
@given(**tone, shift=st.integers(1, 50), cycles=st.integers(1, 12))
def test_time_shift_by_whole_cycles_changes_nothing(f, fs_per_f, amp, phase, shift, cycles):
    """Shifting the whole record by an integer number of drive periods."""
    fs = fs_per_f * f
    t = np.arange(int(30 * fs / f)) / fs
    x = amp * np.sin(TWO_PI * f * t + phase) + 0.1 * amp * np.sin(TWO_PI * 2 * f * t)
    ts = t + shift / f
    xs = amp * np.sin(TWO_PI * f * ts + phase) + 0.1 * amp * np.sin(TWO_PI * 2 * f * ts)
    a = harmonic_fit(t, x, f, n_cycles=cycles)
    b = harmonic_fit(ts, xs, f, n_cycles=cycles)
    assert b.amplitude == pytest.approx(a.amplitude, rel=1e-6)
    assert np.angle(np.exp(1j * (b.phase - a.phase))) == pytest.approx(0.0, abs=1e-6)
    assert b.n_samples == a.n_samples


@settings(max_examples=40, deadline=None)
@given(**tone, extra=st.integers(1, 20))
def test_prepending_whole_cycles_with_fixed_window_changes_nothing(f, fs_per_f, amp, phase, extra):
    """Same window (same last n cycles) from a record that starts earlier."""
    fs = fs_per_f * f
    t_end = 20.0 / f
    t = t_end - np.arange(int(20 * fs / f))[::-1] / fs
    t_long = t_end - np.arange(int((20 + extra) * fs / f))[::-1] / fs
    sig = lambda tt: amp * np.sin(TWO_PI * f * tt + phase)  # noqa: E731
    a = harmonic_fit(t, sig(t), f, n_cycles=8)
    b = harmonic_fit(t_long, sig(t_long), f, n_cycles=8)
    assert b.amplitude == pytest.approx(a.amplitude, rel=1e-9)
    assert b.phase == pytest.approx(a.phase, abs=1e-9)


@settings(max_examples=40, deadline=None)
@given(**tone, alpha=st.floats(-5, 5), beta=st.floats(-5, 5), seed=st.integers(0, 2**16))
def test_fit_is_linear_in_the_signal(f, fs_per_f, amp, phase, alpha, beta, seed):
    """Complex amplitude of alpha x + beta y = alpha X + beta Y (least squares is linear)."""
    rng = np.random.default_rng(seed)
    fs = fs_per_f * f
    t = np.arange(int(12 * fs / f)) / fs
    x = amp * np.sin(TWO_PI * f * t + phase) + 0.1 * amp * rng.standard_normal(t.size)
    y = rng.standard_normal(t.size)
    for method in ("lstsq", "quadrature"):
        X = harmonic_fit(t, x, f, method=method)
        Y = harmonic_fit(t, y, f, method=method)
        Z = harmonic_fit(t, alpha * x + beta * y, f, method=method)
        expect = alpha * X.complex_amplitude + beta * Y.complex_amplitude
        scale = abs(alpha) * X.amplitude + abs(beta) * Y.amplitude + 1e-300
        assert abs(Z.complex_amplitude - expect) <= 1e-9 * scale
        assert Z.offset == pytest.approx(alpha * X.offset + beta * Y.offset, abs=1e-9 * (abs(alpha) * amp + abs(beta)))


@settings(max_examples=40, deadline=None)
@given(**tone, delay=st.floats(0.0, 1.0))
def test_delay_is_a_phase_lag_and_rms_is_amplitude_over_root_two(f, fs_per_f, amp, phase, delay):
    fs = fs_per_f * f
    t = np.arange(int(16 * fs / f)) / fs
    x = amp * np.sin(TWO_PI * f * (t - delay) + phase)
    fit = harmonic_fit(t, x, f)
    assert fit.amplitude == pytest.approx(amp, rel=1e-9)
    assert np.angle(np.exp(1j * (fit.phase - phase + TWO_PI * f * delay))) == pytest.approx(0.0, abs=1e-9)
    # trapezoid over exactly whole cycles; edges interpolated: error O((2 pi f dt)^2 / n)
    assert whole_cycle_rms(t, x, f) == pytest.approx(amp / np.sqrt(2), rel=2e-4)


# ------------------------------------------------------------------ one fit for the rig and the analysis
@pytest.mark.parametrize("cycles", [1, 2, 5])
def test_controller_tracking_and_analysis_fit_give_the_same_numbers(cycles):
    """The rig's tracking filter (rig.controller.track, at the drive phase) and the analysis's fit
    (harmonic_fit over the same last whole cycles) are one function: the same numbers, exactly."""
    rng = np.random.default_rng(11)
    t, x = _record(duration=3.0)
    x = x + 1e-4 * np.sin(TWO_PI * 2 * 7.15 * t) + 2e-5 * rng.standard_normal(t.size)
    est = track(x, 2.0 * np.pi * 7.15 * t, cycles)
    fit = harmonic_fit(t, x, 7.15, transient="none", n_cycles=cycles)
    assert (est.amplitude, est.phase, est.offset, est.n) == (fit.amplitude, fit.phase, fit.offset, fit.n_samples)
    assert est.residual_rms == fit.residual_rms
    assert abs(est.amplitude - 2.0e-3) < 1e-5 and abs(est.phase - 0.7) < 1e-2


def test_cycle_sums_of_a_record_tiling_whole_cycles():
    """The simulator's per-cycle sums (samples rule): exact for a tone on samples tiling the cycles,
    their window's RMS is the samples rule's, and the fit agrees with the least-squares one."""
    f, n_per, m = 5.7, 64, 12
    H = 1.0 / (f * n_per)
    sums = CycleSums(TWO_PI * f * H * np.arange(1, n_per + 1))
    t = H * np.arange(1, m * n_per + 1)
    x = 0.4 * np.sin(TWO_PI * f * t - 2.2) + 0.05 * np.sin(TWO_PI * 3 * f * t)
    zs = [sums.add((x[j * n_per:(j + 1) * n_per],), (x[j * n_per:(j + 1) * n_per],))[0] for j in range(m)]
    np.testing.assert_allclose(np.abs(zs), 0.4, rtol=1e-12)
    np.testing.assert_allclose(np.angle(zs), -2.2, atol=1e-12)
    amp, phase = sums.phasor(5)
    assert amp == pytest.approx(0.4, rel=1e-12) and phase == pytest.approx(-2.2, abs=1e-12)
    assert sums.rms(5) == pytest.approx(sample_rms(x[-5 * n_per:]), rel=1e-13)
    assert sums.rms(5) == pytest.approx(np.sqrt(0.4**2 / 2 + 0.05**2 / 2), rel=1e-12)
    tt = np.r_[0.0, t]
    xx = np.r_[0.4 * np.sin(-2.2), x]
    fit = harmonic_fit(tt, xx, f, transient="none", n_cycles=5)
    assert fit.amplitude == pytest.approx(amp, rel=1e-4) and fit.phase == pytest.approx(phase, abs=1e-4)


def test_rms_samples_rule():
    t, x = _record(amp=1.0, offset=0.5, phase=0.123)
    w = cycle_window(t, 7.15)
    assert whole_cycle_rms(t, x, 7.15, rule="samples") == sample_rms(x[w.start_index:])
    assert whole_cycle_rms(t, x, 7.15, rule="samples") == pytest.approx(np.sqrt(0.25 + 0.5), rel=1e-3)
    assert whole_cycle_rms(t, x, 7.15, rule="samples", remove_mean=True) == pytest.approx(1 / np.sqrt(2), rel=1e-3)
    assert np.isnan(sample_rms([]))
    with pytest.raises(InputError, match="rule = 'simpson'"):
        whole_cycle_rms(t, x, 7.15, rule="simpson")
