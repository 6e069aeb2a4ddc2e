"""Accelerometer channels: sensitivity, noise, anti-alias filter, sampling.

A channel turns the true acceleration, given at the co-simulation rate :math:`f_{sim}`,
into the samples an acquisition front end delivers at its sample rate
:math:`f_s = f_{sim}/q` (:math:`q` a whole number):

1. the accelerometer: :math:`e(t) = S\\,(a(t) + n(t))` volts, with the sensitivity
   :math:`S` (V/(m/s^2)) and white noise :math:`n` of one-sided density :math:`N_a`
   ((m/s^2)/sqrt(Hz)), i.e. standard deviation :math:`N_a\\sqrt{f_{sim}/2}` per
   simulation sample;
2. the anti-alias filter: a Butterworth low-pass of order ``order`` at
   ``cutoff_fraction`` x :math:`f_s`, an analog prototype discretised by the bilinear
   transform (cut-off pre-warped) at :math:`f_{sim}` (``scipy.signal.butter``);
3. sampling: every :math:`q`-th filtered value.  With :math:`q = 1` the channel samples at
   the simulation rate and aliasing is not modelled (nothing in the simulated signals
   lies above :math:`f_{sim}/2` except the noise, which is white up to there).

The measurement side divides by the nominal sensitivity (:meth:`Channel.to_accel`); a
calibration error can be modelled by giving the accelerometer a ``sensitivity_error``.

The noise is reproducible: a channel's generator is ``numpy.random.default_rng([seed,
stream])``, so the same ``(seed, stream)`` gives the same numbers, and the control and
response channels (streams 0 and 1) are independent.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import signal

from tmpd.rig.shaker import load_hardware
from tmpd.sim.errors import InputError

__all__ = ["Accelerometer", "AntiAliasFilter", "Channel", "ChannelRecorder", "SensorSet"]


@dataclass(frozen=True)
class Accelerometer:
    """An accelerometer's transduction and noise.

    Parameters
    ----------
    sensitivity : float  Nominal sensitivity :math:`S` (V/(m/s^2)).
    noise_density : float  White acceleration noise :math:`N_a` ((m/s^2)/sqrt(Hz)), >= 0.
    sensitivity_error : float  Relative deviation of the true from the nominal sensitivity (-).
    name : str
    """

    sensitivity: float
    noise_density: float
    sensitivity_error: float = 0.0
    name: str = "accelerometer"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sensitivity) and self.sensitivity > 0):
            raise InputError(f"sensitivity = {self.sensitivity!r} V/(m/s^2); valid: > 0")
        if not (math.isfinite(self.noise_density) and self.noise_density >= 0):
            raise InputError(f"noise_density = {self.noise_density!r} (m/s^2)/sqrt(Hz); valid: >= 0")
        if not (math.isfinite(self.sensitivity_error) and abs(self.sensitivity_error) < 0.5):
            raise InputError(f"sensitivity_error = {self.sensitivity_error!r}; valid: between -0.5 and 0.5")


@dataclass(frozen=True)
class AntiAliasFilter:
    """Butterworth low-pass of order ``order`` at ``cutoff_fraction`` x the sample rate."""

    order: int = 4
    cutoff_fraction: float = 0.4

    def __post_init__(self) -> None:
        if int(self.order) != self.order or not (1 <= self.order <= 12):
            raise InputError(f"antialias order = {self.order!r}; valid: an integer 1 to 12")
        if not (0.0 < self.cutoff_fraction < 0.5):
            raise InputError(f"antialias cutoff_fraction = {self.cutoff_fraction!r}; valid: between 0 and 0.5 "
                             "(a fraction of the sample rate, below Nyquist)")

    def sos(self, sample_rate: float, sim_rate: float) -> np.ndarray:
        """Second-order sections at the simulation rate."""
        fc = self.cutoff_fraction * sample_rate
        if fc >= 0.5 * sim_rate:
            raise InputError(f"anti-alias cut-off {fc:g} Hz; valid: below half the simulation rate "
                             f"{0.5 * sim_rate:g} Hz")
        return signal.butter(int(self.order), fc, btype="low", fs=sim_rate, output="sos")

    def gain(self, frequency_hz, sample_rate: float, sim_rate: float) -> np.ndarray:
        """Complex gain of the discretised filter at ``frequency_hz``."""
        _, h = signal.sosfreqz(self.sos(sample_rate, sim_rate), worN=np.atleast_1d(frequency_hz), fs=sim_rate)
        return h


@dataclass(frozen=True)
class Channel:
    """One acquisition channel: an accelerometer, an anti-alias filter and a sample rate.

    Parameters
    ----------
    accelerometer : Accelerometer
    sample_rate : float  :math:`f_s` (Hz).
    antialias : AntiAliasFilter
    stream : int  Noise stream number (0 control, 1 response by convention).
    name : str
    """

    accelerometer: Accelerometer
    sample_rate: float
    antialias: AntiAliasFilter = AntiAliasFilter()
    stream: int = 0
    name: str = "channel"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sample_rate) and self.sample_rate > 0):
            raise InputError(f"sample_rate = {self.sample_rate!r} Hz; valid: > 0")

    def recorder(self, sim_rate: float, seed: int) -> "ChannelRecorder":
        """A stateful recorder fed at ``sim_rate`` (Hz), noise from ``seed``."""
        return ChannelRecorder(self, sim_rate, seed)

    def to_accel(self, volts: np.ndarray) -> np.ndarray:
        """Volts -> m/s^2 with the nominal sensitivity."""
        return np.asarray(volts) / self.accelerometer.sensitivity


class ChannelRecorder:
    """Filter state, decimation phase and noise generator of one channel during a run."""

    def __init__(self, channel: Channel, sim_rate: float, seed: int):
        q = sim_rate / channel.sample_rate
        if abs(q - round(q)) > 1e-9 * q or round(q) < 1:
            raise InputError(f"simulation rate {sim_rate:g} Hz / sample rate {channel.sample_rate:g} Hz "
                             f"= {q:g}; valid: a whole number >= 1")
        if int(seed) != seed or seed < 0:
            raise InputError(f"seed = {seed!r}; valid: an integer >= 0")
        self.channel = channel
        self.q = int(round(q))
        self.sim_rate = float(sim_rate)
        self._sos = channel.antialias.sos(channel.sample_rate, sim_rate)
        self._zi = np.zeros((self._sos.shape[0], 2))
        self._phase = 0  # index, within the next block, of the next kept sample
        self._rng = np.random.default_rng([int(seed), int(channel.stream)])
        acc = channel.accelerometer
        self._sigma = acc.noise_density * math.sqrt(0.5 * sim_rate)
        self._S = acc.sensitivity * (1.0 + acc.sensitivity_error)

    def feed(self, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Feed true accelerations at the simulation rate; return ``(indices, volts)``.

        ``indices`` are the positions within ``accel`` of the samples kept (every
        :math:`q`-th, continuing across calls), ``volts`` the channel output there.
        """
        a = np.asarray(accel, dtype=float)
        n = a.size
        e = self._S * a
        if self._sigma > 0:
            e = e + self._S * self._sigma * self._rng.standard_normal(n)
        y, self._zi = signal.sosfilt(self._sos, e, zi=self._zi)
        idx = np.arange(self._phase, n, self.q)
        self._phase = (self._phase - n) % self.q
        return idx, y[idx]


@dataclass(frozen=True)
class SensorSet:
    """The control channel (table) and the response channel (tip of the structure)."""

    control: Channel
    response: Channel

    @classmethod
    def from_toml(cls, path: str | Path | None = None, sample_rate: float | None = None,
                  noise: bool = True) -> "SensorSet":
        """Both channels from ``data/shaker.toml`` (``[accelerometer]``, ``[acquisition]``).

        ``sample_rate`` overrides the file's; ``noise=False`` zeroes the noise density.
        """

        hw = load_hardware(path)
        acc = hw["accelerometer"]
        acq = hw["acquisition"]
        a = Accelerometer(acc["sensitivity"], acc["noise_density"] if noise else 0.0,
                          name="IEPE accelerometer, 100 mV/g class")
        aa = AntiAliasFilter(int(acq["antialias_order"]), acq["antialias_cutoff"])
        fs = acq["sample_rate"] if sample_rate is None else float(sample_rate)
        return cls(Channel(a, fs, aa, 0, "control (table)"),
                   Channel(a, fs, aa, 1, "response (tip)"))
