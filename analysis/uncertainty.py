"""How sure a replica number is: the interval of a mean over replicas (independent initial packings).

Pure functions over arrays; nothing here reads a file.  A headline number of the replica (a peak
amplitude, a reduction, an energy ratio) computed from each of ``n`` replicas of a campaign (the
campaign's ``replicates``: the same inputs, each replica's seed derived from its identity) is a
sample of that number's distribution over random packings.  :func:`interval` gives its mean with a
two-sided interval at ``level``:

* ``method = "t"`` (the default): Student's t interval ``mean +- t_{n-1} s / sqrt(n)``, exact for a
  normal population and close to its level for the near-normal spread of an average over many
  particles; it needs ``n >= 2``.
* ``method = "bootstrap"``: scipy's BCa bootstrap of the mean (``scipy.stats.bootstrap``, a fixed
  seed so the same values give the same interval), for a skewed spread; it under-covers at small
  ``n`` (about 0.90 for ``n = 8`` at a nominal 0.95), so the t interval stays the default.

:func:`agrees` says whether a reference value (the paper's) is consistent with the interval within
a relative tolerance: the interval widened by ``tolerance x |reference|`` on each side contains it.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

from tmpd.sim.errors import InputError

METHODS = ("t", "bootstrap")


@dataclass(frozen=True)
class Interval:
    """A mean over replicas and its interval (the values' unit).

    Attributes
    ----------
    mean, lo, hi : float
        The sample mean and the interval's ends (``lo = hi = mean`` for one replica: no interval).
    sd : float
        Sample standard deviation (``ddof = 1``; NaN for one replica): the spread of one replica.
    n : int
        Number of replicas.
    level : float
        Two-sided confidence level (1).
    method : str
        ``"t"``, ``"bootstrap"``, or ``"none"`` (one replica).
    """

    mean: float
    lo: float
    hi: float
    sd: float
    n: int
    level: float
    method: str

    @property
    def half_width(self) -> float:
        """Half the interval's width (the values' unit)."""
        return 0.5 * (self.hi - self.lo)

    def as_dict(self) -> dict:
        return asdict(self)


def interval(values, level: float = 0.95, method: str = "t") -> Interval:
    """The mean of ``values`` (one per replica; NaNs refused) and its two-sided interval at ``level``.

    One value gives ``lo = hi = mean``, ``sd = NaN`` and ``method = "none"``: a single packing says
    nothing about the spread."""
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise InputError(f"values = {values!r}; valid: one or more finite numbers (one per replica)")
    if not 0.0 < level < 1.0:
        raise InputError(f"level = {level!r}; valid: a number in (0, 1)")
    if method not in METHODS:
        raise InputError(f"method = {method!r}; valid: {' or '.join(map(repr, METHODS))}")
    n = int(x.size)
    mean = float(x.mean())
    if n == 1:
        return Interval(mean, mean, mean, math.nan, 1, level, "none")
    sd = float(x.std(ddof=1))
    if sd == 0.0:
        return Interval(mean, mean, mean, 0.0, n, level, method)
    if method == "t":
        h = float(stats.t.ppf(0.5 + 0.5 * level, n - 1)) * sd / math.sqrt(n)
        return Interval(mean, mean - h, mean + h, sd, n, level, method)
    res = stats.bootstrap((x,), np.mean, confidence_level=level, method="BCa", n_resamples=4999,
                          random_state=np.random.default_rng(0))
    return Interval(mean, float(res.confidence_interval.low), float(res.confidence_interval.high), sd, n, level,
                    method)


#: relative tolerance of "the paper's number is inside the interval": rounding only (a closed-form value's
#: zero-width interval over identical replicates)
ROUNDING = 1e-9


def agrees(iv: Interval, reference: float, tolerance: float = 0.0) -> bool:
    """Whether ``reference`` lies in ``iv`` widened by ``tolerance x |reference|`` on each side."""
    if not tolerance >= 0.0:
        raise InputError(f"tolerance = {tolerance!r}; valid: a number >= 0")
    pad = tolerance * abs(reference)
    return iv.lo - pad <= reference <= iv.hi + pad
