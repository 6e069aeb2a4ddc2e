"""Peak search: the frequency of largest response inside a band, in far fewer runs than a grid.

Golden-section search on the response amplitude (it needs only that the response is unimodal
inside the band, not smooth, so it tolerates the small run-to-run scatter of a DEM response),
after a coarse bracketing pass that guards against a band holding the peak at its edge. The
frequency resolution is stated: the final bracket's half width.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from sim.errors import InputError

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


def golden_peak(evaluate: Callable[[float], tuple[float, object]], lo: float, hi: float, xtol: float,
                n_coarse: int = 5) -> PeakResult:
    """Maximise ``evaluate(f)[0]`` over ``[lo, hi]`` (Hz) to a bracket of half width <= ``xtol`` (Hz).

    ``evaluate`` returns (amplitude, anything); it is called in increasing-then-bracketing order so a
    caller can warm-start each run from the previous one. ``n_coarse`` evenly spaced points first pick
    the bracket around the largest of them.
    """
    if not (0 < lo < hi and math.isfinite(hi)):
        raise InputError(f"band = [{lo!r}, {hi!r}] Hz; valid: 0 < low < high")
    if not (xtol > 0):
        raise InputError(f"xtol = {xtol!r} Hz; valid: > 0")
    if not (isinstance(n_coarse, int) and n_coarse >= 3):
        raise InputError(f"n_coarse = {n_coarse!r}; valid: an integer >= 3")
    out = PeakResult(math.nan, -math.inf, math.inf, False)
    memo: dict[float, float] = {}

    def f(x):
        if x not in memo:
            a, extra = evaluate(x)
            memo[x] = a
            out.evaluations.append((x, a))
            out.results.append(extra)
        return memo[x]

    grid = [lo + (hi - lo) * i / (n_coarse - 1) for i in range(n_coarse)]
    vals = [f(x) for x in grid]
    i = max(range(n_coarse), key=lambda k: vals[k])
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, n_coarse - 1)]
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    while (b - a) / 2 > xtol:
        if f(c) >= f(d):
            b, d = d, c
            c = b - GOLDEN * (b - a)
        else:
            a, c = c, d
            d = a + GOLDEN * (b - a)
    best = max(memo, key=memo.get)
    out.frequency, out.amplitude, out.resolution = best, memo[best], (b - a) / 2
    out.at_edge = best in (lo, hi)
    return out
