"""Frequency-response tables, resonance peaks, frequency shift and the Fig. 11 ratio.

A campaign yields one result per point (configuration, excitation level,
drive frequency, ...), each with the response amplitude of
:func:`sim.signal.harmonic_fit` (and its RMS, phase ...).  This module

* collects such points into a long **FRF table** (:func:`frf_table`);
* finds the **resonance peak** of each mode inside a frequency band and refines
  it between grid points (:func:`find_peak`, :func:`find_peaks`, :func:`peak_table`);
* tabulates the **peak-frequency shift** with excitation level
  (:func:`frequency_shift`, :func:`shift_trend`; Sec. 3.2: "the peak response
  frequencies of the system with particles shifting toward those without
  particles, as the excitation level increases");
* forms the **suppression ratio** :math:`\\sigma_{r0}/\\sigma_r` of Fig. 11
  (:func:`suppression_ratio`).

Column names
------------
FRF tables: the group keys (default ``config``, ``level``), ``frequency`` (Hz)
and value columns (default ``amplitude``, in the response's unit).  Peak tables
add ``mode`` and the fields of :class:`Peak`.  Frequencies are in Hz, levels in
the unit of the campaign (N for the Sec. 4 force, m/s^2 for the Sec. 3 base
acceleration).

Sub-grid peak interpolation
---------------------------
Both methods use the grid maximum and its two neighbours.

``"sdof"`` (default), a local single-degree-of-freedom fit.  Near a resonance
the response of order ``q`` (0: displacement under force; 1: velocity under
force; 2: acceleration under force, or relative displacement under base
acceleration) is :math:`A = K f^q / \\sqrt{(1 - u/u_n)^2 + 4\\zeta^2 u/u_n}` with
:math:`u = f^2`, so :math:`y = (f^q/A)^2` is a quadratic :math:`P(u)`.  The
quadratic through the three points gives the peak
(:math:`\\max_u u^q/P(u)`), the natural frequency and the damping ratio.  It is
**exact** for an SDOF curve of the stated order and any grid spacing; on other
curves (two close modes, base-excitation transmissibility) its error is what
the resolution estimate measures.

``"parabolic-log"``: a parabola through :math:`(f, \\ln A)`; exact for a
Gaussian, biased on a resonance when the grid is coarse compared with the
half-power bandwidth :math:`2\\zeta f_n` (the test suite states the bound).

Resolution estimate
-------------------
``resolution`` (Hz) is the largest disagreement between the chosen estimate
and the independent estimates on the same data: the other method on the same
three points, and the SDOF fit on the stencils shifted one point left and
right; combined in quadrature with the propagated amplitude noise
(``amplitude_rtol``).  On exact SDOF curves it bounds the ``"sdof"`` error
trivially (that error is zero) and equals the ``"parabolic-log"`` error; on
two-degree-of-freedom curves the tests find the ``"sdof"`` error below 0.34 of
the estimate.  ``amplitude_error`` is the same construction for the relative
amplitude.  A peak the band does not bracket (the band's maximum on its edge
with a higher value beyond it, or on the end of the grid) is returned
unrefined with ``at_edge=True`` and infinite resolution.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Callable, Hashable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.signal import find_peaks as _scipy_find_peaks
from scipy.stats import spearmanr

from tmpd.sim.errors import InputError

__all__ = [
    "PEAK_METHODS",
    "PEAK_COLUMNS",
    "Peak",
    "frf_table",
    "interpolate_peak",
    "find_peak",
    "find_peaks",
    "peak_table",
    "frequency_shift",
    "shift_trend",
    "suppression_ratio",
    "peak_scatter_width",
]

#: sub-grid interpolation methods of :func:`find_peak`
PEAK_METHODS = ("sdof", "parabolic-log")

Band = tuple[float, float]
Bands = Mapping[Hashable, Band] | Sequence[Band] | None


# --------------------------------------------------------------------------- helpers
def _frame(points: object, name: str) -> pd.DataFrame:
    """Accept a DataFrame, a mapping of columns, or an iterable of row dicts / Series."""
    if isinstance(points, pd.DataFrame):
        df = points.copy()
    elif isinstance(points, Mapping):
        df = pd.DataFrame(points)
    else:
        try:
            rows = list(points)  # type: ignore[arg-type]
        except TypeError:
            raise InputError(
                f"{name} = {points!r}; valid: a pandas DataFrame or an iterable of rows (dicts)"
            ) from None
        df = pd.DataFrame(rows)
    if df.empty:
        raise InputError(f"{name} is empty; valid: at least one row")
    return df


def _require_columns(df: pd.DataFrame, columns: Iterable[str], name: str) -> None:
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise InputError(
            f"{name} lacks column(s) {', '.join(map(repr, missing))}; "
            f"valid: a table with those columns (it has {', '.join(map(repr, df.columns))})"
        )


def _finite_column(df: pd.DataFrame, column: str, name: str, *, positive: bool = False,
                   nonnegative: bool = False) -> np.ndarray:
    try:
        v = pd.to_numeric(df[column], errors="raise").to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} column {column!r} is not numeric; valid: numbers") from None
    bad = ~np.isfinite(v)
    if positive:
        bad |= ~(v > 0)
        what = "finite numbers > 0"
    elif nonnegative:
        bad |= ~(v >= 0)
        what = "finite numbers >= 0"
    else:
        what = "finite numbers"
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(
            f"{name} column {column!r} = {float(v[i])!r} in row {df.index[i]!r} "
            f"({int(bad.sum())} bad value(s)); valid: {what}"
        )
    return v


def _grid(frequency: object, amplitude: object) -> tuple[np.ndarray, np.ndarray]:
    try:
        f = np.asarray(frequency, dtype=float)
        a = np.asarray(amplitude, dtype=float)
    except (TypeError, ValueError):
        raise InputError(
            f"frequency = {frequency!r}, amplitude = {amplitude!r}; valid: 1-D numeric arrays"
        ) from None
    if f.ndim != 1 or f.size == 0:
        raise InputError(f"frequency has shape {f.shape}; valid: a non-empty 1-D array (Hz)")
    if a.shape != f.shape:
        raise InputError(f"amplitude has shape {a.shape} but frequency {f.shape}; valid: one amplitude per frequency")
    for nm, arr, ok, what in (
        ("frequency", f, np.isfinite(f) & (f > 0), "finite numbers > 0 Hz"),
        ("amplitude", a, np.isfinite(a) & (a >= 0), "finite numbers >= 0"),
    ):
        if not ok.all():
            i = int(np.argmax(~ok))
            raise InputError(f"{nm}[{i}] = {float(arr[i])!r}; valid: {what}")
    if f.size > 1 and not (np.diff(f) > 0).all():
        i = int(np.argmax(~(np.diff(f) > 0)))
        raise InputError(
            f"frequency is not strictly increasing (frequency[{i}] = {float(f[i])!r}, "
            f"frequency[{i + 1}] = {float(f[i + 1])!r}); valid: a strictly increasing grid (Hz)"
        )
    return f, a


def _py(v: object) -> object:
    """A numpy scalar as the Python scalar it holds (for readable messages and dict keys)."""
    return v.item() if isinstance(v, np.generic) else v


def _level_key(v: float) -> float:
    """Levels compare equal when they agree to 10 significant digits (0.1 + 0.01 == 0.11)."""
    return float(f"{float(v):.10g}")


# --------------------------------------------------------------------------- FRF table
def frf_table(
    points: pd.DataFrame | Iterable[Mapping[str, Any]] | Mapping[str, Sequence[Any]],
    *,
    keys: Sequence[str] = ("config", "level"),
    frequency: str = "frequency",
    values: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Long FRF table from per-point results.

    Parameters
    ----------
    points : DataFrame, iterable of dicts, or mapping of columns
        One row per simulated or measured point; e.g. ``HarmonicFit.to_row()``
        merged with the point's inputs.
    keys : sequence of str, default ("config", "level")
        Columns that identify one frequency-response curve (add ``"seed"``,
        ``"gamma"`` ... as needed).
    frequency : str, default "frequency"
        Column holding the drive frequency (Hz); renamed ``frequency`` in the result.
    values : sequence of str, optional
        Value columns to keep (each finite).  Default: every numeric column other
        than the keys and the frequency.

    Returns
    -------
    pandas.DataFrame
        Columns ``[*keys, "frequency", *values]``, sorted by the keys then the
        frequency, with a fresh index.

    Raises
    ------
    sim.errors.InputError
        No rows; a missing column; a non-finite value; a frequency <= 0; two rows
        with the same keys and frequency (aggregate repeated seeds first, or add
        ``"seed"`` to ``keys``).
    """
    df = _frame(points, "points")
    keys = list(keys)
    _require_columns(df, [*keys, frequency], "points")
    if values is None:
        values = [c for c in df.columns if c not in keys and c != frequency
                  and pd.api.types.is_numeric_dtype(df[c]) and not pd.api.types.is_bool_dtype(df[c])]
    else:
        values = list(values)
        _require_columns(df, values, "points")
    df = df[[*keys, frequency, *values]].rename(columns={frequency: "frequency"})
    df["frequency"] = _finite_column(df, "frequency", "points", positive=True)
    for c in values:
        df[c] = _finite_column(df, c, "points")
    dup = df.duplicated(subset=[*keys, "frequency"], keep=False)
    if dup.any():
        row = df[dup].iloc[0]
        ident = ", ".join(f"{k} = {_py(row[k])!r}" for k in [*keys, "frequency"])
        raise InputError(
            f"points has {int(dup.sum())} rows sharing keys and frequency (first: {ident}); "
            "valid: one row per curve and frequency (aggregate repeated seeds, or add 'seed' to keys)"
        )
    return df.sort_values([*keys, "frequency"], kind="mergesort").reset_index(drop=True)


# --------------------------------------------------------------------------- interpolation
def _quadratic(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Coefficients (c0, c1, c2) of c0 + c1 x + c2 x^2 through three points (Lagrange form)."""
    x0, x1, x2 = x
    y0, y1, y2 = y
    d01, d02, d12 = x0 - x1, x0 - x2, x1 - x2
    c2 = y0 / (d01 * d02) - y1 / (d01 * d12) + y2 / (d02 * d12)
    c1 = -y0 * (x1 + x2) / (d01 * d02) + y1 * (x0 + x2) / (d01 * d12) - y2 * (x0 + x1) / (d02 * d12)
    c0 = y0 * x1 * x2 / (d01 * d02) - y1 * x0 * x2 / (d01 * d12) + y2 * x0 * x1 / (d02 * d12)
    return c0, c1, c2


def _parabolic_log(f: np.ndarray, a: np.ndarray) -> tuple[float, float, float] | None:
    fm = f[1]
    x = (f - fm) / (f[2] - f[0])
    c0, c1, c2 = _quadratic(x, np.log(a / a[1]))
    if not (c2 < 0):
        return None
    xv = -c1 / (2.0 * c2)
    return fm + xv * (f[2] - f[0]), a[1] * float(np.exp(c0 - c1 * c1 / (4.0 * c2))), float("nan")


def _sdof(f: np.ndarray, a: np.ndarray, order: int) -> tuple[float, float, float] | None:
    fm, am = f[1], a[1]
    u = (f / fm) ** 2
    y = (u ** (0.5 * order) * am / a) ** 2
    # centre and scale u for conditioning, then return to u
    s = u[2] - u[0]
    w = (u - 1.0) / s
    b0, b1, b2 = _quadratic(w, y)
    C2 = b2 / s**2
    C1 = b1 / s - 2.0 * b2 / s**2
    C0 = b0 - b1 / s + b2 / s**2
    if order == 0:
        if not (C2 > 0):
            return None
        up = -C1 / (2.0 * C2)
    elif order == 1:
        if not (C2 > 0 and C0 > 0):
            return None
        up = float(np.sqrt(C0 / C2))
    else:
        if not (C1 < 0 and C0 > 0):
            return None
        up = -2.0 * C0 / C1
    P = C0 + C1 * up + C2 * up * up
    if not (up > 0 and P > 0):
        return None
    zeta = float("nan")
    if C0 > 0 and C2 > 0 and C1 < 0:
        c = C1 * C1 / (4.0 * C0 * C2)
        if c <= 1.0:
            zeta = float(np.sqrt(0.5 * (1.0 - np.sqrt(c))))
    return fm * float(np.sqrt(up)), am * up ** (0.5 * order) / float(np.sqrt(P)), zeta


def _check_method(method: str, order: int) -> None:
    if method not in PEAK_METHODS:
        raise InputError(f"method = {method!r}; valid: one of {', '.join(PEAK_METHODS)}")
    if isinstance(order, bool) or order not in (0, 1, 2):
        raise InputError(
            f"order = {order!r}; valid: 0 (displacement under force), 1 (velocity), "
            "2 (acceleration under force, relative displacement under base acceleration)"
        )


def interpolate_peak(
    frequency: Sequence[float] | np.ndarray,
    amplitude: Sequence[float] | np.ndarray,
    *,
    method: str = "sdof",
    order: int = 0,
) -> tuple[float, float, float] | None:
    """Peak through three points around a grid maximum.

    Parameters
    ----------
    frequency : array_like, shape (3,)
        Strictly increasing frequencies (Hz), the middle one the grid maximum.
    amplitude : array_like, shape (3,)
        Amplitudes > 0 (any unit).
    method : {"sdof", "parabolic-log"}, default "sdof"
        See the module docstring.
    order : {0, 1, 2}, default 0
        Response order ``q`` of the SDOF model (``"sdof"`` only).

    Returns
    -------
    (frequency, amplitude, damping_ratio) or None
        Peak frequency (Hz), peak amplitude (unit of ``amplitude``) and the local
        SDOF damping ratio (NaN for ``"parabolic-log"`` or when the fit gives
        none); None when the interpolant has no maximum (not concave).
    """
    _check_method(method, order)
    f, a = _grid(frequency, amplitude)
    if f.size != 3:
        raise InputError(f"frequency has {f.size} points; valid: exactly 3 points around a maximum")
    if not (a > 0).all():
        raise InputError(f"amplitude = {a.tolist()!r}; valid: three amplitudes > 0")
    return _sdof(f, a, order) if method == "sdof" else _parabolic_log(f, a)


@dataclass(frozen=True)
class Peak:
    """A resonance peak found on a frequency grid.

    Attributes
    ----------
    mode : hashable
        The mode label (1, 2, ... by default).
    frequency : float
        Peak frequency (Hz), refined between grid points.
    amplitude : float
        Peak amplitude (unit of the FRF values).
    method : str
        Interpolation used: ``"sdof"``, ``"parabolic-log"``, or ``"grid"`` (no
        refinement: not bracketed, or no concave interpolant).
    resolution : float
        Estimated uncertainty of ``frequency`` (Hz); see the module docstring.
        ``inf`` when the band does not bracket the peak.
    amplitude_error : float
        Estimated relative uncertainty of ``amplitude`` (-).
    damping_ratio : float
        Damping ratio of the local SDOF fit (-); NaN if not available.
    grid_frequency, grid_amplitude : float
        The grid maximum (Hz, unit of the values).
    grid_spacing : float
        Largest spacing next to the grid maximum (Hz).
    band_low, band_high : float
        The search band (Hz).
    at_edge : bool
        The band's maximum lies on its edge with a higher value beyond it (or on
        the end of the grid): the true peak is at or outside the band.
    n_grid : int
        Grid points inside the band.
    """

    mode: Hashable
    frequency: float
    amplitude: float
    method: str
    resolution: float
    amplitude_error: float
    damping_ratio: float
    grid_frequency: float
    grid_amplitude: float
    grid_spacing: float
    band_low: float
    band_high: float
    at_edge: bool
    n_grid: int

    def to_row(self) -> dict:
        """As a flat dict (one pandas row)."""
        return asdict(self)


def _as_band(band: object, f: np.ndarray, label: object) -> Band:
    if band is None:
        return float(f[0]), float(f[-1])
    try:
        lo, hi = (float(v) for v in band)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InputError(f"band for mode {label!r} = {band!r}; valid: a pair (low, high) in Hz") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
        raise InputError(f"band for mode {label!r} = {band!r}; valid: finite 0 <= low < high (Hz)")
    return lo, hi


def find_peak(
    frequency: Sequence[float] | np.ndarray,
    amplitude: Sequence[float] | np.ndarray,
    band: Band | None = None,
    *,
    mode: Hashable = 1,
    method: str = "sdof",
    order: int = 0,
    amplitude_rtol: float = 0.0,
) -> Peak:
    """The resonance peak inside one frequency band, refined between grid points.

    Parameters
    ----------
    frequency : array_like, shape (n,)
        Strictly increasing frequency grid (Hz), n >= 1; may be coarse and non-uniform.
    amplitude : array_like, shape (n,)
        Response amplitudes >= 0 (any unit).
    band : (float, float), optional
        Search band ``(low, high)`` (Hz), inclusive.  Default: the whole grid.
        Grid points outside the band still serve as neighbours of a maximum that
        lies on its edge.
    mode : hashable, default 1
        Label stored in the result.
    method : {"sdof", "parabolic-log"}, default "sdof"
        Sub-grid interpolation (see the module docstring).  If it has no maximum
        on the data the other method is tried, then ``"grid"``.
    order : {0, 1, 2}, default 0
        Response order of the SDOF model: 0 for displacement under a force (Sec. 4),
        and a good approximation for the absolute response under base
        acceleration (Sec. 3); 1 velocity; 2 acceleration under force.
    amplitude_rtol : float, default 0.0
        Relative standard uncertainty of each amplitude (e.g. ``amplitude_se /
        amplitude`` of the harmonic fit, or the steady-state tolerance); propagated
        linearly into ``resolution`` and ``amplitude_error``.

    Returns
    -------
    Peak

    Raises
    ------
    sim.errors.InputError
        Bad arrays, band, method, order or ``amplitude_rtol``; a band with no grid point.
    """
    f, a = _grid(frequency, amplitude)
    _check_method(method, order)
    try:
        rtol = float(amplitude_rtol)
    except (TypeError, ValueError):
        raise InputError(f"amplitude_rtol = {amplitude_rtol!r}; valid: a finite number >= 0") from None
    if not (np.isfinite(rtol) and rtol >= 0):
        raise InputError(f"amplitude_rtol = {amplitude_rtol!r}; valid: a finite number >= 0")
    lo, hi = _as_band(band, f, mode)
    slack = 1e-9 * max(abs(hi), 1.0)
    inside = np.flatnonzero((f >= lo - slack) & (f <= hi + slack))
    if inside.size == 0:
        raise InputError(
            f"band for mode {mode!r} = ({lo!r}, {hi!r}) Hz holds no grid point; "
            f"valid: a band that overlaps the grid {float(f[0])!r}..{float(f[-1])!r} Hz"
        )
    i = int(inside[np.argmax(a[inside])])
    spacing = float(max(f[i] - f[i - 1] if i > 0 else 0.0, f[i + 1] - f[i] if i < f.size - 1 else 0.0))
    base = dict(mode=mode, grid_frequency=float(f[i]), grid_amplitude=float(a[i]), grid_spacing=spacing,
                band_low=lo, band_high=hi, n_grid=int(inside.size))
    bracketed = 0 < i < f.size - 1 and a[i - 1] <= a[i] >= a[i + 1]
    if not bracketed:
        return Peak(frequency=float(f[i]), amplitude=float(a[i]), method="grid", resolution=float("inf"),
                    amplitude_error=float("inf"), damping_ratio=float("nan"), at_edge=True, **base)

    def estimate(j: int, how: str, amps: np.ndarray = a) -> tuple[float, float, float] | None:
        if j < 1 or j > f.size - 2:
            return None
        ff, aa = f[j - 1: j + 2], amps[j - 1: j + 2]
        if not (aa > 0).all():
            return None
        return _sdof(ff, aa, order) if how == "sdof" else _parabolic_log(ff, aa)

    other = "parabolic-log" if method == "sdof" else "sdof"
    used, best = method, estimate(i, method)
    if best is None:
        used, best = other, estimate(i, other)
    if best is None:
        half = 0.5 * spacing
        return Peak(frequency=float(f[i]), amplitude=float(a[i]), method="grid", resolution=half,
                    amplitude_error=float("nan"), damping_ratio=float("nan"), at_edge=False, **base)
    fp, ap, zeta = best
    if used == "parabolic-log":
        fit = estimate(i, "sdof")
        zeta = fit[2] if fit is not None else float("nan")
    # independent estimates: the other method here, the SDOF fit on shifted stencils
    alternatives = [estimate(i, "parabolic-log" if used == "sdof" else "sdof"),
                    estimate(i - 1, "sdof"), estimate(i + 1, "sdof")]
    df_model, da_model = 0.0, 0.0
    for alt in alternatives:
        if alt is not None:
            df_model = max(df_model, abs(alt[0] - fp))
            da_model = max(da_model, abs(alt[1] / ap - 1.0))
    df_noise, da_noise = 0.0, 0.0
    if rtol > 0:
        eps = 1e-6
        jf, ja = [], []
        for k in (i - 1, i, i + 1):
            bumped = a.copy()
            bumped[k] *= np.exp(eps)
            alt = estimate(i, used, bumped)
            if alt is None:
                jf, ja = [np.inf], [np.inf]
                break
            jf.append((alt[0] - fp) / eps)
            ja.append((np.log(alt[1]) - np.log(ap)) / eps)
        df_noise = rtol * float(np.sqrt(np.sum(np.square(jf))))
        da_noise = rtol * float(np.sqrt(np.sum(np.square(ja))))
    return Peak(frequency=float(fp), amplitude=float(ap), method=used,
                resolution=float(np.hypot(df_model, df_noise)), amplitude_error=float(np.hypot(da_model, da_noise)),
                damping_ratio=float(zeta), at_edge=False, **base)


def _normalise_bands(bands: object) -> list[tuple[Hashable, object]]:
    if isinstance(bands, Mapping):
        return list(bands.items())
    if isinstance(bands, (str, bytes)):
        raise InputError(f"bands = {bands!r}; valid: a mapping mode -> (low, high) Hz or a sequence of bands")
    try:
        seq = list(bands)  # type: ignore[call-overload]
    except TypeError:
        raise InputError(f"bands = {bands!r}; valid: a mapping mode -> (low, high) Hz or a sequence of bands") from None
    if seq and np.ndim(seq[0]) == 0:  # a single band given as (low, high)
        seq = [seq]
    return [(k + 1, b) for k, b in enumerate(seq)]


def find_peaks(
    frequency: Sequence[float] | np.ndarray,
    amplitude: Sequence[float] | np.ndarray,
    bands: Bands = None,
    *,
    method: str = "sdof",
    order: int = 0,
    amplitude_rtol: float = 0.0,
    prominence: float = 0.05,
) -> list[Peak]:
    """One refined peak per mode.

    Parameters
    ----------
    frequency, amplitude : array_like, shape (n,)
        See :func:`find_peak`.
    bands : mapping or sequence of (low, high), optional
        ``{mode: (low, high)}`` in Hz, or a sequence of bands labelled 1, 2, ...
        (e.g. the paper's ``[(5.66, 5.93), (9.94, 10.31)]`` for the TMPD).
        Default: every local maximum of the grid with a prominence of at least
        ``prominence`` times the largest amplitude (:func:`scipy.signal.find_peaks`),
        labelled 1, 2, ... by frequency, each refined in the band between its
        neighbouring grid points.
    method, order, amplitude_rtol
        See :func:`find_peak`.
    prominence : float, default 0.05
        Relative prominence (-), used only without ``bands``.

    Returns
    -------
    list of Peak
        In the order of the bands (or of frequency).
    """
    f, a = _grid(frequency, amplitude)
    if bands is None:
        try:
            p = float(prominence)
        except (TypeError, ValueError):
            raise InputError(f"prominence = {prominence!r}; valid: a number in [0, 1]") from None
        if not (0.0 <= p <= 1.0):
            raise InputError(f"prominence = {prominence!r}; valid: a number in [0, 1]")
        idx, _ = _scipy_find_peaks(a, prominence=p * float(a.max()))
        items = [(k + 1, (float(f[j - 1]), float(f[j + 1]))) for k, j in enumerate(idx)]
    else:
        items = _normalise_bands(bands)
    return [find_peak(f, a, band, mode=m, method=method, order=order, amplitude_rtol=amplitude_rtol)
            for m, band in items]


PEAK_COLUMNS = list(Peak.__dataclass_fields__)


def peak_table(
    frf: pd.DataFrame,
    bands: Bands | Callable[[dict], Bands] = None,
    *,
    keys: Sequence[str] = ("config", "level"),
    value: str = "amplitude",
    method: str = "sdof",
    order: int = 0,
    amplitude_rtol: float | str = 0.0,
    prominence: float = 0.05,
) -> pd.DataFrame:
    """Refined peaks of every curve of an FRF table.

    Parameters
    ----------
    frf : pandas.DataFrame
        A table of :func:`frf_table` (columns ``keys``, ``frequency``, ``value``).
    bands : mapping, sequence, None, or callable
        Bands as in :func:`find_peaks`, the same for every curve; or a function
        of the curve's key values (a dict) returning them, for bands that depend
        on the configuration (the PD's band is not the TMPD's).
    keys : sequence of str, default ("config", "level")
        Columns that identify a curve.
    value : str, default "amplitude"
        Column whose peaks are sought (``"rms"`` for the paper's RMS curves).
    method, order, prominence
        See :func:`find_peaks`.
    amplitude_rtol : float or str, default 0.0
        A relative uncertainty for every point, or the name of a column holding
        each point's absolute standard error (e.g. ``"amplitude_se"``), divided
        by ``value`` and taken at the grid maximum.

    Returns
    -------
    pandas.DataFrame
        Columns ``[*keys, "mode", "frequency", "amplitude", "method", "resolution",
        "amplitude_error", "damping_ratio", "grid_frequency", "grid_amplitude",
        "grid_spacing", "band_low", "band_high", "at_edge", "n_grid"]``; the
        peak's value is always in the column ``amplitude``, whatever ``value``.
    """
    if not isinstance(frf, pd.DataFrame):
        raise InputError(f"frf = {type(frf).__name__}; valid: a DataFrame from frf_table")
    keys = list(keys)
    _require_columns(frf, [*keys, "frequency", value], "frf")
    if isinstance(amplitude_rtol, str):
        _require_columns(frf, [amplitude_rtol], "frf")
    rows = []
    for key_vals, curve in frf.groupby(keys, sort=True, dropna=False) if keys else [((), frf)]:
        key_vals = key_vals if isinstance(key_vals, tuple) else (key_vals,)
        ident = {k: _py(v) for k, v in zip(keys, key_vals)}
        curve = curve.sort_values("frequency")
        fr = curve["frequency"].to_numpy(float)
        am = curve[value].to_numpy(float)
        b = bands(dict(ident)) if callable(bands) else bands
        if isinstance(amplitude_rtol, str):
            se = curve[amplitude_rtol].to_numpy(float)
            j = int(np.argmax(am))
            rt = float(se[j] / am[j]) if am[j] > 0 else 0.0
        else:
            rt = amplitude_rtol
        try:
            peaks = find_peaks(fr, am, b, method=method, order=order, amplitude_rtol=rt, prominence=prominence)
        except InputError as exc:
            where = ", ".join(f"{k} = {v!r}" for k, v in ident.items())
            raise InputError(f"curve {where}: {exc}") from None
        rows.extend({**ident, **p.to_row()} for p in peaks)
    return pd.DataFrame(rows, columns=[*keys, *PEAK_COLUMNS])


def peak_scatter_width(frequency: object, amplitude: object, rtol: float, n_points: int = 5) -> float:
    """Half width (Hz) of the frequencies whose response lies within ``rtol`` of the peak's.

    A peak located from responses that each carry a relative scatter ``rtol`` (1; the steady-state
    rule's tolerance) cannot be placed closer than where the response falls by that much. Near a
    resonance ``g = 1/A^2`` is close to a parabola ``g0 + c (f - f0)^2`` (exactly so in f^2 for one
    linear mode; :mod:`sim.peaks`), so ``A >= (1 - rtol) A0`` for
    ``|f - f0| <= sqrt((1/(1 - rtol)^2 - 1) g0 / c)``. The parabola is fitted by least squares to
    the ``n_points`` measured points nearest the largest (at least three distinct frequencies,
    repeated frequencies averaged). Returns inf if the fit has no minimum (too few points or no
    curvature: the peak is not resolved by them).
    """
    f = np.asarray(frequency, dtype=float).reshape(-1)
    a = np.asarray(amplitude, dtype=float).reshape(-1)
    if f.shape != a.shape or not (np.all(np.isfinite(f)) and np.all(np.isfinite(a)) and np.all(a > 0)):
        raise InputError(f"frequency, amplitude of {f.size} and {a.size} values; valid: one finite amplitude > 0 "
                         "per finite frequency (Hz)")
    if not (0 < rtol < 1):
        raise InputError(f"rtol = {rtol!r}; valid: 0 < rtol < 1")
    u = pd.Series(a).groupby(f).mean()
    f, a = u.index.to_numpy(float), u.to_numpy(float)
    if f.size < 3:
        return float("inf")
    j = int(np.argmax(a))
    near = np.argsort(np.abs(f - f[j]), kind="mergesort")[: max(3, int(n_points))]
    g = 1.0 / a[near] ** 2
    x = f[near] - f[j]
    c2, c1, c0 = np.polyfit(x, g, 2)
    if not (c2 * np.ptp(x) ** 2 > 1e-9 * abs(c0)):   # no curvature the points resolve
        return float("inf")
    g0 = c0 - c1 * c1 / (4 * c2)
    if not (g0 > 0):
        return float("inf")
    return float(math.sqrt((1.0 / (1.0 - rtol) ** 2 - 1.0) * g0 / c2))


# --------------------------------------------------------------------------- shift with level
def frequency_shift(
    peaks: pd.DataFrame,
    *,
    keys: Sequence[str] = ("config", "mode"),
    level: str = "level",
    reference: str | float | Mapping[Hashable, float] = "lowest",
    limits: Mapping[Hashable, Band] | None = None,
) -> pd.DataFrame:
    """Peak frequency against excitation level, relative to a reference.

    Parameters
    ----------
    peaks : pandas.DataFrame
        A :func:`peak_table` (columns ``keys``, ``level``, ``frequency``).
    keys : sequence of str, default ("config", "mode")
        Columns that identify one series of levels.
    level : str, default "level"
        Excitation-level column (N or m/s^2).
    reference : "lowest", float, or mapping
        Reference frequency (Hz): ``"lowest"`` takes each series' peak at its
        lowest level; a number applies to all; a mapping is keyed by ``mode`` or by
        the tuple of ``keys`` values (e.g. the particles-fixed frequencies
        ``{1: 5.66, 2: 9.94}``).
    limits : mapping mode -> (f_fixed, f_free), optional
        The particles-fixed and particles-free frequencies (Hz) of each mode; adds
        ``position = (frequency - f_fixed) / (f_free - f_fixed)``, 0 with the bed
        locked to the floor and 1 with no particle in contact.

    Returns
    -------
    pandas.DataFrame
        Columns ``[*keys, level, "frequency", "reference_frequency", "shift"
        (Hz), "relative_shift" (-)]``, plus ``"resolution"`` when ``peaks`` has
        it and ``"position"`` with ``limits``; sorted by keys and level.
    """
    if not isinstance(peaks, pd.DataFrame) or peaks.empty:
        raise InputError(f"peaks = {peaks!r}; valid: a non-empty DataFrame from peak_table")
    keys = list(keys)
    _require_columns(peaks, [*keys, level, "frequency"], "peaks")
    cols = [*keys, level, "frequency"] + (["resolution"] if "resolution" in peaks.columns else [])
    out = peaks[cols].copy()
    out[level] = _finite_column(out, level, "peaks")
    out["frequency"] = _finite_column(out, "frequency", "peaks", positive=True)
    out = out.sort_values([*keys, level], kind="mergesort").reset_index(drop=True)
    if isinstance(reference, str):
        if reference != "lowest":
            raise InputError(f"reference = {reference!r}; valid: 'lowest', a frequency in Hz, or a mapping")
        out["reference_frequency"] = out.groupby(keys, sort=False)["frequency"].transform("first")
    elif isinstance(reference, Mapping):
        ref = []
        for _, row in out.iterrows():
            tup = tuple(_py(row[k]) for k in keys)
            if tup in reference:
                ref.append(float(reference[tup]))
            elif len(tup) == 1 and tup[0] in reference:
                ref.append(float(reference[tup[0]]))
            elif "mode" in row and row["mode"] in reference:
                ref.append(float(reference[row["mode"]]))
            else:
                raise InputError(
                    f"reference has no entry for {dict(zip(keys, tup))!r}; valid: keys by mode or by {tuple(keys)!r}"
                )
        out["reference_frequency"] = ref
    else:
        try:
            r = float(reference)
        except (TypeError, ValueError):
            raise InputError(f"reference = {reference!r}; valid: 'lowest', a frequency in Hz, or a mapping") from None
        if not (np.isfinite(r) and r > 0):
            raise InputError(f"reference = {reference!r}; valid: a frequency > 0 Hz")
        out["reference_frequency"] = r
    out["shift"] = out["frequency"] - out["reference_frequency"]
    out["relative_shift"] = out["shift"] / out["reference_frequency"]
    if limits is not None:
        if "mode" not in out.columns:
            raise InputError("limits are keyed by mode but peaks has no 'mode' column; valid: include 'mode' in keys")
        pos = []
        for m, fr in zip(map(_py, out["mode"]), out["frequency"]):
            if m not in limits:
                raise InputError(f"limits has no entry for mode {m!r}; valid: a mapping mode -> (f_fixed, f_free) Hz")
            f_fixed, f_free = (float(v) for v in limits[m])
            if not (np.isfinite(f_fixed) and np.isfinite(f_free) and f_free != f_fixed):
                raise InputError(f"limits[{m!r}] = {limits[m]!r}; valid: two different finite frequencies (Hz)")
            pos.append((fr - f_fixed) / (f_free - f_fixed))
        out["position"] = pos
    return out


def shift_trend(
    shifts: pd.DataFrame,
    *,
    keys: Sequence[str] = ("config", "mode"),
    level: str = "level",
) -> pd.DataFrame:
    """Summarise how each series' peak frequency moves with level.

    Parameters
    ----------
    shifts : pandas.DataFrame
        A :func:`frequency_shift` or :func:`peak_table` table.
    keys : sequence of str, default ("config", "mode")
    level : str, default "level"

    Returns
    -------
    pandas.DataFrame
        One row per series: ``[*keys, "n_levels", "level_min", "level_max",
        "frequency_at_min", "frequency_at_max" (Hz), "total_shift" (Hz),
        "slope" (Hz per unit level, least squares), "spearman_rho" (-, rank
        correlation of frequency with level; NaN below 3 levels or for a constant
        series), "monotonic_increasing"]``.  ``monotonic_increasing`` allows each
        step to fall by the sum of the two peaks' ``resolution`` when that column
        exists.
    """

    if not isinstance(shifts, pd.DataFrame) or shifts.empty:
        raise InputError(f"shifts = {shifts!r}; valid: a non-empty DataFrame from frequency_shift")
    keys = list(keys)
    _require_columns(shifts, [*keys, level, "frequency"], "shifts")
    rows = []
    for key_vals, s in shifts.groupby(keys, sort=True):
        key_vals = key_vals if isinstance(key_vals, tuple) else (key_vals,)
        s = s.sort_values(level)
        x = s[level].to_numpy(float)
        y = s["frequency"].to_numpy(float)
        slope = float(np.polyfit(x, y, 1)[0]) if np.unique(x).size >= 2 else float("nan")
        rho = float("nan")
        if x.size >= 3 and np.ptp(y) > 0:
            rho = float(spearmanr(x, y).statistic)
        tol = np.zeros(max(x.size - 1, 0))
        if "resolution" in s.columns:
            res = np.nan_to_num(s["resolution"].to_numpy(float), nan=0.0, posinf=np.inf)
            tol = res[1:] + res[:-1]
        rows.append({
            **{k: _py(v) for k, v in zip(keys, key_vals)},
            "n_levels": int(x.size),
            "level_min": float(x[0]),
            "level_max": float(x[-1]),
            "frequency_at_min": float(y[0]),
            "frequency_at_max": float(y[-1]),
            "total_shift": float(y[-1] - y[0]),
            "slope": slope,
            "spearman_rho": rho,
            "monotonic_increasing": bool(np.all(np.diff(y) >= -tol)),
        })
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- Fig. 11
def suppression_ratio(
    peaks: pd.DataFrame,
    *,
    baseline: Hashable = "baseline",
    value: str = "amplitude",
    baseline_mode: Hashable | Mapping[Hashable, Hashable] | None = None,
    config: str = "config",
    level: str = "level",
    mode: str = "mode",
) -> pd.DataFrame:
    """Fig. 11's :math:`\\sigma_{r0}/\\sigma_r`: baseline peak over each configuration's peak.

    Sec. 4.1: "The ratio of the RMS value of the peak response amplitudes of
    the primary structure without any damper to that with various damping
    devices, :math:`\\sigma_{r0}/\\sigma_r`"; 1 for the baseline, > 1 where a
    device suppresses the peak.  For a sinusoidal response the RMS is the
    amplitude over :math:`\\sqrt 2` and the ratio is the same with either.

    Parameters
    ----------
    peaks : pandas.DataFrame
        A :func:`peak_table` with columns ``config``, ``level``, ``mode``, ``value``.
    baseline : hashable, default "baseline"
        The ``config`` label of configuration 1 (empty enclosure).
    value : str, default "amplitude"
        Peak-value column.
    baseline_mode : hashable or mapping, optional
        Which baseline mode a configuration's mode is compared with.  Default:
        the same mode label.  The baseline (one resonance in 4-12 Hz) has no
        second peak; to compare both TMPD peaks with its only one, pass
        ``baseline_mode=1`` (the paper does not say which it did).
    config, level, mode : str
        Column names.

    Returns
    -------
    pandas.DataFrame
        Columns ``[config, level, mode, value, "baseline_" + value, "ratio"]``,
        plus ``"ratio_error"`` (relative, the two ``amplitude_error`` in
        quadrature) when ``peaks`` has ``amplitude_error``.

    Raises
    ------
    sim.errors.InputError
        Missing columns, a non-positive or non-finite peak value, no baseline
        rows, or a level or mode the baseline lacks.
    """
    if not isinstance(peaks, pd.DataFrame) or peaks.empty:
        raise InputError(f"peaks = {peaks!r}; valid: a non-empty DataFrame from peak_table")
    _require_columns(peaks, [config, level, mode, value], "peaks")
    vals = _finite_column(peaks, value, "peaks", positive=True)
    lv = _finite_column(peaks, level, "peaks")
    has_err = "amplitude_error" in peaks.columns
    base_mask = (peaks[config] == baseline).to_numpy()
    if not base_mask.any():
        raise InputError(
            f"baseline = {baseline!r} has no rows in peaks; valid: one of {sorted(map(str, peaks[config].unique()))}"
        )
    lookup: dict[tuple[float, Hashable], tuple[float, float]] = {}
    for j in np.flatnonzero(base_mask):
        k = (_level_key(lv[j]), _py(peaks[mode].iloc[j]))
        if k in lookup:
            raise InputError(
                f"baseline {baseline!r} has two peaks at {level} = {float(lv[j])!r}, {mode} = {k[1]!r}; "
                "valid: one per level and mode"
            )
        lookup[k] = (float(vals[j]), float(peaks["amplitude_error"].iloc[j]) if has_err else float("nan"))
    rows = []
    for j in range(len(peaks)):
        m = _py(peaks[mode].iloc[j])
        if baseline_mode is None:
            bm = m
        elif isinstance(baseline_mode, Mapping):
            if m not in baseline_mode:
                raise InputError(f"baseline_mode has no entry for mode {m!r}; valid: a mapping over every mode")
            bm = baseline_mode[m]
        else:
            bm = baseline_mode
        k = (_level_key(lv[j]), bm)
        if k not in lookup:
            raise InputError(
                f"baseline {baseline!r} has no peak at {level} = {float(lv[j])!r}, {mode} = {_py(bm)!r} "
                f"(needed by {config} = {_py(peaks[config].iloc[j])!r}, {mode} = {m!r}); "
                "valid: a baseline peak at every level and mode compared (see baseline_mode)"
            )
        b, be = lookup[k]
        row = {config: _py(peaks[config].iloc[j]), level: float(lv[j]), mode: m, value: float(vals[j]),
               f"baseline_{value}": b, "ratio": b / float(vals[j])}
        if has_err:
            row["ratio_error"] = float(np.hypot(be, float(peaks["amplitude_error"].iloc[j])))
        rows.append(row)
    return pd.DataFrame(rows)
