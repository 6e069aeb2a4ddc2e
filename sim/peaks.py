"""Peak search: the frequency of largest response inside a band, in far fewer runs than a grid.

A coarse pass of ``n_coarse`` evenly spaced points, run from the middle outwards, picks the bracket
around the largest of them (and flags a band whose largest response sits at an edge); the caller
learns the best amplitude so far at every run, so it may cut short a run that cannot beat it. Inside the bracket, parabolic steps on
``1 / A^2``, which near a resonance is close to a parabola in frequency (exactly so in ω² for one
linear mode), with a golden-section step whenever the parabola's vertex is unusable or the bracket
did not halve in two steps (Brent's safeguard), so the search needs only that the response is
unimodal inside the bracket and tolerates the small run-to-run scatter of a DEM response. Every new
point lies at least ``xtol / 2`` from the points it sits between, so the bracket shrinks by that
much per run at worst. The frequency resolution is stated: the final bracket's half width (<= xtol).

Given a ``start`` (continuation: the peak of a neighbouring level), the coarse pass is replaced by a
local one: the start, then ``start ± step``, stepping on outwards with doubling steps while the
largest response sits at the outermost point, until it is bracketed or a band edge is reached. It
finds the peak nearest the start, not necessarily the band's largest (a peak that jumps between
levels is followed only if the response rises towards it). The default step is ``xtol``: a peak
that has not moved from the start by more than the resolution is then found in three runs, its
bracket's half width already ``xtol``.

With ``amp_rtol`` the search also stops once the bracket's three responses lie within that fraction
of the best: the peak's amplitude is then known (on a parabola through them the vertex exceeds the
best run by at most an eighth of the larger difference, for evenly spaced points) though its
frequency only to the bracket, which is what a flat peak allows anyway; the stated resolution is
that bracket's half width.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from tmpd.sim.errors import InputError

GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


@dataclass
class PeakResult:
    """The peak found and every evaluation that found it."""

    frequency: float  # Hz
    amplitude: float  # whatever ``evaluate`` returns (m for displacement)
    resolution: float  # Hz: half width of the final bracket
    at_edge: bool  # the largest response sits at a band edge: the peak may lie outside
    evaluations: list[tuple[float, float]] = field(default_factory=list)  # (Hz, amplitude), in run order
    results: list = field(default_factory=list, repr=False)  # what ``evaluate`` returned besides the amplitude

    @property
    def n_runs(self) -> int:
        return len(self.evaluations)


def _vertex(a, fa, x, fx, b, fb) -> float:
    """Vertex of the parabola through (a, 1/fa²), (x, 1/fx²), (b, 1/fb²); nan if there is none."""
    ga, gx, gb = (1.0 / v**2 if v > 0 else math.inf for v in (fa, fx, fb))
    p = (x - a) ** 2 * (gx - gb) - (x - b) ** 2 * (gx - ga)
    q = (x - a) * (gx - gb) - (x - b) * (gx - ga)
    if not (math.isfinite(p) and math.isfinite(q)) or q == 0.0:
        return math.nan
    return x - 0.5 * p / q


def _local_pass(f, memo: dict, lo: float, hi: float, start: float, step: float) -> None:
    """The start, then start ± step (the upper side first), then on outwards from the outermost point
    with doubling steps while it holds the largest response and is not a band edge."""
    f(start)
    for v in (min(start + step, hi), max(start - step, lo)):
        if v != start:
            f(v)
    h = step
    for _ in range(60):
        xs = sorted(memo)
        best = max(xs, key=memo.get)
        if best == xs[-1] and best < hi:
            h *= 2.0
            f(min(best + h, hi))
        elif best == xs[0] and best > lo:
            h *= 2.0
            f(max(best - h, lo))
        else:
            return


def peak_search(evaluate: Callable[[float, float | None], tuple[float, object]], lo: float, hi: float,
                xtol: float, n_coarse: int = 5, start: float | None = None,
                step: float | None = None, amp_rtol: float = 0.0) -> PeakResult:
    """Maximise ``evaluate(f, best)[0]`` over ``[lo, hi]`` (Hz) to a bracket of half width <= ``xtol`` (Hz).

    ``evaluate(f, best)`` returns (amplitude, anything); ``best`` is the largest amplitude found so far
    (None at the first run), so a run that can be shown to stay below it may stop early and return
    an estimate (a pruned run is never taken for the peak, only used to place the next steps). The
    coarse pass runs from the band's middle outwards, so the runs far from the peak come last.
    With ``start`` (Hz, inside the band) the local pass replaces the coarse one, its first steps
    ``step`` (Hz, default xtol) either side. ``amp_rtol`` > 0: stop also when the bracket's
    responses are within that fraction of the best (a flat peak).
    """
    if not (0 < lo < hi and math.isfinite(hi)):
        raise InputError(f"band = [{lo!r}, {hi!r}] Hz; valid: 0 < low < high")
    if not (xtol > 0):
        raise InputError(f"xtol = {xtol!r} Hz; valid: > 0")
    if not (isinstance(n_coarse, int) and n_coarse >= 3):
        raise InputError(f"n_coarse = {n_coarse!r}; valid: an integer >= 3")
    if start is not None and not (lo <= start <= hi):
        raise InputError(f"start = {start!r} Hz; valid: inside the band [{lo!r}, {hi!r}]")
    step = xtol if step is None else step
    if not (step > 0 and math.isfinite(step)):
        raise InputError(f"step = {step!r} Hz; valid: > 0")
    if not (0.0 <= amp_rtol < 0.5):
        raise InputError(f"amp_rtol = {amp_rtol!r}; valid: 0 (off) <= amp_rtol < 0.5")
    out = PeakResult(math.nan, -math.inf, math.inf, False)
    memo: dict[float, float] = {}

    def f(x):
        if x not in memo:
            a, extra = evaluate(x, max(memo.values()) if memo else None)
            memo[x] = a
            out.evaluations.append((x, a))
            out.results.append(extra)
        return memo[x]

    if start is None:
        grid = [lo + (hi - lo) * i / (n_coarse - 1) for i in range(n_coarse)]
        for k in sorted(range(n_coarse), key=lambda k: (abs(k - (n_coarse - 1) / 2), k)):
            f(grid[k])
    else:
        _local_pass(f, memo, lo, hi, start, max(step, 0.5 * xtol))
        grid = sorted(memo)
    vals = [memo[x] for x in grid]
    i = max(range(len(grid)), key=lambda k: vals[k])
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    x = grid[i]
    n_first = len(memo)
    widths = [b - a]
    def flat() -> bool:
        return amp_rtol > 0 and a != x != b and min(memo[a], memo[b]) >= (1.0 - amp_rtol) * memo[x]

    while (b - a) / 2 > xtol * (1 + 1e-9) and len(memo) < n_first + 100 and not flat():
        gap = 0.5 * xtol
        near = 0.999 * gap  # a point exactly gap away is not "near" in floating point
        if x - a < near or b - x < near:  # the best point sits at the band's edge
            v = x + gap if x - a < near else x - gap
        else:
            v = _vertex(a, memo[a], x, memo[x], b, memo[b]) if a != x != b else math.nan
            halved = len(widths) < 3 or (b - a) <= 0.5 * widths[-3]
            if not (a + gap <= v <= b - gap) or not halved:
                # golden step into the larger side
                v = x + (1 - GOLDEN) * (b - x) if b - x >= x - a else x - (1 - GOLDEN) * (x - a)
            if abs(v - x) < near:  # too close to tell apart from the best: step off it, towards the vertex
                v = x + gap if (v >= x and b - x >= 2 * gap) or x - a < 2 * gap else x - gap
            v = min(max(v, a + gap), b - gap)
        fv = f(v)
        if fv > memo[x]:
            a, b = (a, x) if v < x else (x, b)
            x = v
        else:
            a, b = (v, b) if v < x else (a, v)
        widths.append(b - a)
    best = max(memo, key=memo.get)
    out.frequency, out.amplitude, out.resolution = best, memo[best], (b - a) / 2
    out.at_edge = best in (lo, hi)
    return out
