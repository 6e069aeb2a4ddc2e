"""analysis.frf: FRF tables, peak interpolation error on known resonance curves,
frequency shift and the Fig. 11 ratio.

The measured interpolation errors are printed by::

    .venv/bin/python tests/analysis/test_frf_peaks.py

Notation: ``h = grid spacing / half-power bandwidth (2 zeta f_n)``; ``h = 1``
puts about three grid points inside the resonance's half-power band, ``h = 2``
one or two.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmpd.analysis.frf import (
    find_peak,
    find_peaks,
    frequency_shift,
    frf_table,
    interpolate_peak,
    peak_table,
    shift_trend,
    suppression_ratio,
)
from tmpd.sim.errors import InputError
from tmpd.sim.signal import harmonic_fit

ZETAS = (0.005, 0.01, 0.02, 0.05)
H_VALUES = (0.25, 0.5, 1.0, 2.0)
OFFSETS = np.linspace(-0.5, 0.5, 21)  # peak position relative to the grid, in spacings

#: stated bound of the parabolic-log error on an exact SDOF curve of order 0-2:
#: h -> (max |df| / grid spacing, max |dA| / A).  Measured worst cases (print
#: with this file's __main__): 0.25: 0.049, 0.0080; 0.5: 0.108, 0.056;
#: 1: 0.196, 0.227; 2: 0.305, 0.499.
PARABOLIC_LOG_BOUND = {0.25: (0.05, 0.0085), 0.5: (0.11, 0.057), 1.0: (0.20, 0.23), 2.0: (0.31, 0.50)}
#: stated bound of the "sdof" error on an exact SDOF curve of the fitted order
#: (any h): relative frequency and amplitude error, i.e. round-off
SDOF_BOUND = 1e-9


def sdof_curve(f, fn, zeta, order=0):
    """|response| of an SDOF oscillator: order 0 receptance, 1 mobility, 2 accelerance (normalised)."""
    r = np.asarray(f, dtype=float) / fn
    return r**order / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)


def sdof_peak(fn, zeta, order=0):
    """Exact peak (frequency Hz, amplitude) of :func:`sdof_curve`."""
    if order == 1:
        return fn, 1 / (2 * zeta)
    a = 1 / (2 * zeta * np.sqrt(1 - zeta**2))
    fp = fn * np.sqrt(1 - 2 * zeta**2)
    return (fp, a) if order == 0 else (fn / np.sqrt(1 - 2 * zeta**2), a)


def transmissibility(f, fn, zeta):
    """|absolute response / base motion| of a base-excited SDOF oscillator (Sec. 3's kind of curve)."""
    r = np.asarray(f, dtype=float) / fn
    return np.sqrt(1 + (2 * zeta * r) ** 2) / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)


def two_dof(f, zeta1=0.005, zeta2=0.02, mu=0.35, f0=7.0):
    """|X1/F| of a primary mass with a tuned absorber: two resonances (a TMPD-like curve), m/N."""
    w = 2 * np.pi * np.atleast_1d(np.asarray(f, dtype=float))
    w0 = 2 * np.pi * f0
    m1, m2 = 1.0, mu
    k1, k2 = m1 * w0**2, m2 * w0**2
    c1, c2 = 2 * zeta1 * np.sqrt(k1 * m1), 2 * zeta2 * np.sqrt(k2 * m2)
    d11 = k1 + k2 - w**2 * m1 + 1j * w * (c1 + c2)
    d12 = -k2 - 1j * w * c2
    d22 = k2 - w**2 * m2 + 1j * w * c2
    return np.abs(d22 / (d11 * d22 - d12**2))


def _exact_max(fun, lo, hi):
    from scipy.optimize import minimize_scalar

    ff = np.linspace(lo, hi, 20001)
    i = int(np.argmax(fun(ff)))
    res = minimize_scalar(lambda x: -np.atleast_1d(fun(x))[0], bracket=(ff[i - 1], ff[i], ff[i + 1]), tol=1e-14)
    return float(res.x), float(-res.fun)


def _grid_around(fp, spacing, offset, half_width=6):
    g = fp + (np.arange(-half_width, half_width + 1) + offset) * spacing
    return g[g > 0]


def measure_sdof_errors(method, order, curve_order=None):
    """Worst errors over ZETAS x OFFSETS for each h: DataFrame (h, df/grid, dA/A, error <= resolution)."""
    curve_order = order if curve_order is None else curve_order
    rows = []
    for h in H_VALUES:
        worst_f = worst_a = 0.0
        covered = n = 0
        for zeta in ZETAS:
            fn = 7.0
            fp, ap = sdof_peak(fn, zeta, curve_order)
            spacing = h * 2 * zeta * fn
            for off in OFFSETS:
                g = _grid_around(fp, spacing, off)
                p = find_peak(g, sdof_curve(g, fn, zeta, curve_order), method=method, order=order)
                assert p.method == method, p
                ef, ea = abs(p.frequency - fp), abs(p.amplitude / ap - 1)
                worst_f, worst_a = max(worst_f, ef / spacing), max(worst_a, ea)
                covered += ef <= p.resolution * (1 + 1e-6) + 1e-12 * fp
                n += 1
        rows.append({"h": h, "df_over_grid": worst_f, "dA_over_A": worst_a, "covered": covered / n})
    return pd.DataFrame(rows)


def measure_two_dof_errors(spacings=(0.005, 0.01, 0.02, 0.05, 0.1)):
    """sdof errors on both peaks of :func:`two_dof` against the resolution estimate."""
    rows = []
    for lo, hi in ((4.5, 6.0), (8.5, 10.5)):
        fp, ap = _exact_max(two_dof, lo, hi)
        for spacing in spacings:
            worst_f = worst_a = worst_ratio = worst_ratio_a = 0.0
            for off in OFFSETS:
                g = _grid_around(fp, spacing, off)
                p = find_peak(g, two_dof(g))
                ef, ea = abs(p.frequency - fp), abs(p.amplitude / ap - 1)
                worst_f, worst_a = max(worst_f, ef / spacing), max(worst_a, ea)
                worst_ratio = max(worst_ratio, ef / p.resolution)
                worst_ratio_a = max(worst_ratio_a, ea / p.amplitude_error)
            rows.append({"peak_hz": fp, "spacing_hz": spacing, "df_over_grid": worst_f, "dA_over_A": worst_a,
                         "err_over_resolution": worst_ratio, "dA_over_amplitude_error": worst_ratio_a})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ interpolation error
@pytest.mark.parametrize("order", [0, 1, 2])
def test_sdof_fit_is_exact_on_an_sdof_curve(order):
    """Bound: relative error <= 1e-9 (round-off) for zeta 0.005-0.05 and h up to 2."""
    for zeta in ZETAS:
        fp, ap = sdof_peak(7.0, zeta, order)
        for h in (*H_VALUES, 4.0):
            for off in OFFSETS[::4]:
                g = _grid_around(fp, h * 2 * zeta * 7.0, off)
                p = find_peak(g, sdof_curve(g, 7.0, zeta, order), order=order)
                assert p.method == "sdof" and not p.at_edge
                assert abs(p.frequency / fp - 1) <= SDOF_BOUND
                assert abs(p.amplitude / ap - 1) <= SDOF_BOUND
                assert p.damping_ratio == pytest.approx(zeta, rel=1e-7)


@pytest.mark.parametrize("order", [0, 1, 2])
def test_parabolic_log_error_on_an_sdof_curve_is_within_the_stated_bound(order):
    table = measure_sdof_errors("parabolic-log", order)
    for row in table.itertuples():
        bound_f, bound_a = PARABOLIC_LOG_BOUND[row.h]
        assert row.df_over_grid <= bound_f, row
        assert row.dA_over_A <= bound_a, row
        # its resolution estimate (disagreement with the exact sdof fit) covers its error
        assert row.covered == 1.0, row
    # and the sdof fit beats it by orders of magnitude on the same grids
    exact = measure_sdof_errors("sdof", order)
    assert (exact["df_over_grid"] < 1e-6).all() and (exact["dA_over_A"] < SDOF_BOUND).all()


def test_two_mode_curve_error_is_within_the_resolution_estimate():
    """Two close modes (primary + tuned absorber, zeta 0.005 / 0.02; peaks 5.23 Hz and
    9.37 Hz with half-power bandwidths 0.081 Hz and 0.37 Hz): the local SDOF fit is
    no longer exact.  Spacings 0.005-0.1 Hz, i.e. h = 0.06-1.2 on the first peak.
    Bound: frequency error <= 0.5 x resolution (measured <= 0.34) and <= 0.035 grid
    spacings (measured 0.031); amplitude error <= amplitude_error (measured <= 0.64 of it)."""
    table = measure_two_dof_errors()
    assert (table["err_over_resolution"] <= 0.5).all(), table
    assert (table["df_over_grid"] <= 0.035).all(), table
    assert (table["dA_over_amplitude_error"] <= 1.0).all(), table


def test_transmissibility_curve_with_order_zero():
    """Sec. 3's curves (absolute response under base motion) are not exactly order 0;
    bound: |df| <= 0.003 spacing, |dA|/A <= 1.5 % for h <= 2, error <= resolution."""
    for zeta in ZETAS:
        fp, ap = _exact_max(lambda f: transmissibility(f, 7.0, zeta), 7 * (1 - 6 * zeta), 7 * (1 + 6 * zeta))
        for h in H_VALUES:
            spacing = h * 2 * zeta * 7.0
            for off in OFFSETS[::2]:
                g = _grid_around(fp, spacing, off)
                p = find_peak(g, transmissibility(g, 7.0, zeta))
                ef = abs(p.frequency - fp)
                assert ef <= 0.003 * spacing
                assert abs(p.amplitude / ap - 1) <= 0.015
                assert ef <= p.resolution + 1e-9 * fp


@settings(max_examples=60, deadline=None)
@given(
    zeta=st.floats(0.005, 0.05),
    h=st.floats(0.1, 2.0),
    offset=st.floats(-0.5, 0.5),
    fn=st.floats(4.0, 12.0),
    order=st.sampled_from([0, 1, 2]),
)
def test_interpolation_error_property(zeta, h, offset, fn, order):
    fp, ap = sdof_peak(fn, zeta, order)
    spacing = h * 2 * zeta * fn
    g = _grid_around(fp, spacing, offset)
    a = sdof_curve(g, fn, zeta, order)
    exact = find_peak(g, a, order=order)
    assert abs(exact.frequency / fp - 1) <= SDOF_BOUND and abs(exact.amplitude / ap - 1) <= SDOF_BOUND
    pl = find_peak(g, a, method="parabolic-log")
    bound_f, bound_a = PARABOLIC_LOG_BOUND[min(b for b in PARABOLIC_LOG_BOUND if b >= h)]
    assert abs(pl.frequency - fp) <= bound_f * spacing
    assert abs(pl.amplitude / ap - 1) <= bound_a


def test_noise_propagation_matches_monte_carlo():
    """amplitude_rtol propagates to a frequency spread that matches a Monte Carlo run."""
    rng = np.random.default_rng(11)
    zeta, fn, rtol = 0.02, 7.0, 0.005
    fp, _ = sdof_peak(fn, zeta)
    g = _grid_around(fp, 0.5 * 2 * zeta * fn, 0.2)
    a = sdof_curve(g, fn, zeta)
    clean = find_peak(g, a)
    noisy = find_peak(g, a, amplitude_rtol=rtol)
    predicted = np.sqrt(noisy.resolution**2 - clean.resolution**2)
    draws = [find_peak(g, a * np.exp(rtol * rng.standard_normal(a.size))).frequency for _ in range(600)]
    assert np.std(draws) == pytest.approx(predicted, rel=0.15)
    assert noisy.amplitude_error > rtol * 0.5


# ------------------------------------------------------------------ bands and edges
def test_bands_select_modes_and_edges_are_flagged():
    g = np.arange(4.0, 12.0 + 1e-9, 0.05)
    a = two_dof(g)
    peaks = find_peaks(g, a, [(4.5, 6.0), (8.5, 10.5)])
    assert [p.mode for p in peaks] == [1, 2]
    f1, _ = _exact_max(two_dof, 4.5, 6.0)
    f2, _ = _exact_max(two_dof, 8.5, 10.5)
    assert abs(peaks[0].frequency - f1) <= peaks[0].resolution and not peaks[0].at_edge
    assert abs(peaks[1].frequency - f2) <= peaks[1].resolution
    # no bands: scipy finds both local maxima
    auto = find_peaks(g, a)
    assert [p.mode for p in auto] == [1, 2]
    assert auto[0].frequency == pytest.approx(peaks[0].frequency, abs=1e-12)
    # a band whose maximum is its upper edge with higher values beyond: not bracketed
    edge = find_peak(g, a, (4.5, f1 - 0.2), mode="m1")
    assert edge.at_edge and edge.method == "grid" and edge.resolution == np.inf
    # a band ending just after the peak's grid maximum: neighbours outside the band are used
    i = int(np.argmax(np.where(g < 6, a, 0)))
    inner = find_peak(g, a, (4.5, g[i]))
    assert not inner.at_edge and inner.frequency == pytest.approx(peaks[0].frequency, abs=1e-12)
    # the end of the grid
    rising = find_peak(g[:10], a[:10])
    assert rising.at_edge


def test_parabolic_log_fallback_and_flat_data():
    f = np.array([1.0, 2.0, 3.0])
    assert interpolate_peak(f, [1.0, 2.0, 1.0], method="parabolic-log")[0] == pytest.approx(2.0)
    assert interpolate_peak(f, [1.0, 1.0, 1.0], method="parabolic-log") is None
    # a plateau: neither interpolant has a maximum, the grid point is returned
    p = find_peak(np.arange(5.0) + 1, [2.0, 2.0, 2.0, 1.0, 1.0], (2.0, 5.0))
    assert p.method == "grid" and not p.at_edge and p.resolution == pytest.approx(0.5)
    # the first point of a flat grid is its end: not bracketed
    assert find_peak(np.arange(5.0) + 1, np.ones(5)).at_edge


@pytest.mark.parametrize(
    "args, kwargs, words",
    [
        (([], []), {}, ["frequency has shape (0,)"]),
        (([1.0, 2.0], [1.0]), {}, ["amplitude has shape (1,)"]),
        (([1.0, np.nan, 3.0], [1, 2, 1]), {}, ["frequency[1] = nan", "> 0 Hz"]),
        (([1.0, 2.0, 3.0], [1, -2, 1]), {}, ["amplitude[1] = -2.0", ">= 0"]),
        (([1.0, 3.0, 2.0], [1, 2, 1]), {}, ["strictly increasing", "frequency[1] = 3.0"]),
        (([1.0, 2.0, 3.0], [1, 2, 1], (5.0, 6.0)), {}, ["holds no grid point", "(5.0, 6.0)"]),
        (([1.0, 2.0, 3.0], [1, 2, 1], (6.0, 5.0)), {}, ["low < high"]),
        (([1.0, 2.0, 3.0], [1, 2, 1]), {"method": "spline"}, ["method = 'spline'", "sdof"]),
        (([1.0, 2.0, 3.0], [1, 2, 1]), {"order": 3}, ["order = 3"]),
        (([1.0, 2.0, 3.0], [1, 2, 1]), {"amplitude_rtol": -1}, ["amplitude_rtol = -1"]),
    ],
)
def test_bad_peak_input(args, kwargs, words):
    with pytest.raises(InputError) as exc:
        find_peak(*args, **kwargs)
    for w in words:
        assert w in str(exc.value), (w, str(exc.value))


# ------------------------------------------------------------------ tables
def _points():
    rows = []
    for config, zeta in (("baseline", 0.01), ("pd", 0.03)):
        for level in (0.05, 0.11):
            for f in np.arange(6.6, 7.41, 0.1):
                rows.append({"config": config, "level": level, "frequency": f,
                             "amplitude": level * sdof_curve(f, 7.0, zeta), "seed": 1})
    return rows


def test_frf_table_shape_and_validation():
    rows = _points()
    frf = frf_table(rows[::-1])
    assert list(frf.columns) == ["config", "level", "frequency", "amplitude", "seed"]
    assert frf["frequency"].is_monotonic_increasing is False  # sorted within curves only
    first = frf[(frf.config == "baseline") & (frf.level == 0.05)]
    assert first["frequency"].is_monotonic_increasing and len(first) == 9
    assert list(frf_table(pd.DataFrame(rows), values=["amplitude"]).columns)[-1] == "amplitude"
    renamed = frf_table([{**r, "f": r["frequency"]} for r in rows], frequency="f", values=["amplitude"])
    assert "frequency" in renamed.columns
    with pytest.raises(InputError, match="lacks column"):
        frf_table([{"config": "x", "frequency": 1.0}])
    with pytest.raises(InputError, match="sharing keys and frequency"):
        frf_table(rows + rows[:1])
    with pytest.raises(InputError, match=r"'amplitude' = nan in row"):
        frf_table(rows[:3] + [{**rows[3], "amplitude": np.nan}])
    with pytest.raises(InputError, match=r"'frequency' = -1.0"):
        frf_table(rows[:3] + [{**rows[3], "frequency": -1.0}])
    with pytest.raises(InputError, match="is empty"):
        frf_table([])


def test_peak_table_and_suppression_ratio_from_synthetic_time_series():
    """End to end on synthetic records: fit each point, tabulate, find peaks, Fig. 11 ratio.

    Baseline zeta = 0.01, "pd" zeta = 0.03 at the same natural frequency, driven
    at two levels; each point a 6 s record with a decaying transient and noise.
    Exact ratio = zeta_pd sqrt(1 - zeta_pd^2) / (zeta_b sqrt(1 - zeta_b^2)) = 2.9986.
    """
    rng = np.random.default_rng(5)
    fs, fn = 400.0, 7.0
    t = np.arange(0, 6.0, 1 / fs)
    rows = []
    for config, zeta in (("baseline", 0.01), ("pd", 0.03)):
        for level in (0.05, 0.11):
            for f in np.arange(6.7, 7.31, 0.1):
                r = f / fn
                h = level / ((1 - r**2) + 2j * zeta * r)
                x = (np.abs(h) * np.sin(2 * np.pi * f * t + np.angle(h))
                     + 0.5 * abs(h) * np.exp(-t / 0.3) * np.sin(2 * np.pi * fn * t)
                     + 1e-4 * abs(h) * rng.standard_normal(t.size))
                fit = harmonic_fit(t, x, f)
                rows.append({"config": config, "level": level, "frequency": f, **fit.to_row()})
    frf = frf_table(rows, values=["amplitude", "amplitude_se", "phase", "rms"])
    peaks = peak_table(frf, [(6.6, 7.4)], amplitude_rtol="amplitude_se")
    assert list(peaks.columns[:4]) == ["config", "level", "mode", "frequency"]
    assert len(peaks) == 4 and not peaks["at_edge"].any()
    for row in peaks.itertuples():
        zeta = 0.01 if row.config == "baseline" else 0.03
        fp, ap = sdof_peak(fn, zeta)
        assert abs(row.frequency - fp) <= max(row.resolution, 1e-4 * fp)
        assert row.amplitude == pytest.approx(row.level * ap, rel=max(row.amplitude_error, 1e-3))
        assert row.damping_ratio == pytest.approx(zeta, rel=0.02)
    ratio = suppression_ratio(peaks)
    assert list(ratio.columns) == ["config", "level", "mode", "amplitude", "baseline_amplitude", "ratio", "ratio_error"]
    base = ratio[ratio.config == "baseline"]
    np.testing.assert_allclose(base["ratio"], 1.0)
    exact = 0.03 * np.sqrt(1 - 0.03**2) / (0.01 * np.sqrt(1 - 0.01**2))
    pd_rows = ratio[ratio.config == "pd"]
    np.testing.assert_allclose(pd_rows["ratio"], exact, rtol=2e-3)
    # the same on RMS curves: a sinusoid's RMS is amplitude / sqrt(2), the ratio does not change
    rms_peaks = peak_table(frf, [(6.6, 7.4)], value="rms")
    np.testing.assert_allclose(suppression_ratio(rms_peaks)["ratio"], ratio["ratio"], rtol=2e-3)


def test_bands_per_configuration_and_errors_name_the_curve():
    frf = frf_table(_points(), values=["amplitude"])
    bands = lambda key: {1: (6.6, 7.4)} if key["config"] == "baseline" else [(6.8, 7.2)]  # noqa: E731
    peaks = peak_table(frf, bands)
    assert set(peaks["band_low"]) == {6.6, 6.8}
    with pytest.raises(InputError, match=r"curve config = 'baseline', level = 0.05: band .* holds no grid point"):
        peak_table(frf, [(20.0, 30.0)])


def _peaks_for_shift():
    rows = []
    for mode, (f_fixed, f_free) in {1: (5.66, 5.93), 2: (9.94, 10.31)}.items():
        for level in (0.02, 0.05, 0.11, 0.2, 0.3):
            frac = level / 0.3
            rows.append({"config": "tmpd", "mode": mode, "level": level,
                         "frequency": f_fixed + frac * (f_free - f_fixed), "resolution": 1e-3,
                         "amplitude": 1e-3 / (1 + level), "amplitude_error": 0.01})
    return pd.DataFrame(rows)


def test_frequency_shift_and_trend():
    peaks = _peaks_for_shift()
    limits = {1: (5.66, 5.93), 2: (9.94, 10.31)}
    sh = frequency_shift(peaks, limits=limits)
    assert list(sh.columns) == ["config", "mode", "level", "frequency", "resolution",
                                "reference_frequency", "shift", "relative_shift", "position"]
    first = sh[sh["mode"] == 1]
    assert first["shift"].iloc[0] == 0.0
    np.testing.assert_allclose(first["position"], first["level"] / 0.3)
    fixed = frequency_shift(peaks, reference={1: 5.66, 2: 9.94})
    np.testing.assert_allclose(fixed.loc[fixed["mode"] == 2, "shift"].iloc[-1], 0.37)
    const = frequency_shift(peaks, reference=5.0)
    assert (const["reference_frequency"] == 5.0).all()
    trend = shift_trend(sh)
    assert list(trend.columns) == ["config", "mode", "n_levels", "level_min", "level_max", "frequency_at_min",
                                   "frequency_at_max", "total_shift", "slope", "spearman_rho",
                                   "monotonic_increasing"]
    assert trend["monotonic_increasing"].all()
    np.testing.assert_allclose(trend["spearman_rho"], 1.0)
    np.testing.assert_allclose(trend["slope"], [0.27 / 0.3, 0.37 / 0.3])
    # a dip smaller than the two resolutions still counts as monotonic; a larger one does not
    wobble = peaks.copy()
    wobble.loc[2, "frequency"] = wobble.loc[1, "frequency"] - 1.5e-3
    assert bool(shift_trend(wobble)["monotonic_increasing"].iloc[0]) is True
    wobble.loc[2, "frequency"] = wobble.loc[1, "frequency"] - 5e-3
    assert bool(shift_trend(wobble)["monotonic_increasing"].iloc[0]) is False
    with pytest.raises(InputError, match="reference = 'highest'"):
        frequency_shift(peaks, reference="highest")
    with pytest.raises(InputError, match="limits has no entry for mode 2"):
        frequency_shift(peaks, limits={1: (5.66, 5.93)})
    with pytest.raises(InputError, match="reference has no entry"):
        frequency_shift(peaks, reference={1: 5.66})


def test_suppression_ratio_baseline_mode_and_errors():
    rows = [
        {"config": "baseline", "level": 0.11, "mode": 1, "amplitude": 11.25e-3},
        {"config": "pd", "level": 0.11, "mode": 1, "amplitude": 6.89e-3},
        {"config": "tmpd", "level": 0.1 + 0.01, "mode": 1, "amplitude": 2.01e-3},
        {"config": "tmpd", "level": 0.11, "mode": 2, "amplitude": 1.5e-3},
    ]
    peaks = pd.DataFrame(rows)
    with pytest.raises(InputError, match="no peak at level = 0.11, mode = 2"):
        suppression_ratio(peaks)
    r = suppression_ratio(peaks, baseline_mode=1)
    # the paper's Fig. 10 numbers: 38.76 % and 82.13 % reductions
    assert 1 - 1 / r["ratio"].iloc[1] == pytest.approx(0.3876, abs=1e-4)
    assert 1 - 1 / r["ratio"].iloc[2] == pytest.approx(0.8213, abs=1e-4)
    assert "ratio_error" not in r.columns
    r2 = suppression_ratio(peaks, baseline_mode={1: 1, 2: 1})
    np.testing.assert_allclose(r2["ratio"], r["ratio"])
    with pytest.raises(InputError, match="baseline = 'none' has no rows"):
        suppression_ratio(peaks, baseline="none")
    with pytest.raises(InputError, match="'amplitude' = 0.0"):
        suppression_ratio(peaks.assign(amplitude=[1.0, 0.0, 1.0, 1.0]), baseline_mode=1)
    with pytest.raises(InputError, match="two peaks"):
        suppression_ratio(pd.concat([peaks, peaks.iloc[:1]]), baseline_mode=1)


if __name__ == "__main__":  # print the measured interpolation errors
    pd.set_option("display.width", 160)
    for method in ("sdof", "parabolic-log"):
        for order in (0, 1, 2):
            print(f"\n{method}, exact SDOF curve of order {order}, zeta in {ZETAS}, 21 grid offsets:")
            print(measure_sdof_errors(method, order).to_string(index=False, float_format="%.3g"))
    print("\nsdof (order 0) on a two-mode curve (primary + tuned absorber, zeta 0.005 / 0.02):")
    print(measure_two_dof_errors().to_string(index=False, float_format="%.3g"))


def test_peak_scatter_width_is_where_the_response_falls_by_the_scatter():
    """On a response with 1/A^2 = g0 + c (f - f0)^2 the width is exact: A >= (1 - rtol) A0 within
    sqrt(((1 - rtol)^-2 - 1) g0 / c) of f0; repeated frequencies are averaged; no curvature: inf."""
    from tmpd.analysis.frf import peak_scatter_width

    g0, c, f0, rtol = 4.0, 900.0, 7.1, 0.01
    f = np.array([7.0, 7.05, 7.1, 7.1, 7.12, 7.2, 7.3])
    a = 1.0 / np.sqrt(g0 + c * (f - f0) ** 2)
    want = math.sqrt(((1 - rtol) ** -2 - 1) * g0 / c)
    assert peak_scatter_width(f, a, rtol) == pytest.approx(want, rel=1e-9)
    # the half width at (1 - rtol) of the peak, checked on the curve itself
    assert 1.0 / math.sqrt(g0 + c * want**2) == pytest.approx((1 - rtol) / math.sqrt(g0), rel=1e-12)
    assert peak_scatter_width([7.0, 7.1, 7.2], [1.0, 1.0, 1.0], rtol) == math.inf
    assert peak_scatter_width([7.0, 7.1], [1.0, 2.0], rtol) == math.inf
    with pytest.raises(InputError):
        peak_scatter_width([7.0, 7.1, 7.2], [1.0, -1.0, 1.0], rtol)
