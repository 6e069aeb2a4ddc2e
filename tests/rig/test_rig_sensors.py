"""rig.sensors: reproducible noise, its level, sensitivity, anti-alias filter, decimation."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tmpd.rig.controller import demodulate
from tmpd.rig.sensors import Accelerometer, AntiAliasFilter, Channel, SensorSet
from tmpd.sim.errors import InputError


def _channel(noise=2e-5, fs=1024.0, order=4, cut=0.4, stream=0):
    return Channel(Accelerometer(10.2e-3, noise), fs, AntiAliasFilter(order, cut), stream)


def test_same_seed_same_numbers_and_independent_streams():
    x = np.zeros(5000)
    a = _channel().recorder(2048.0, 7).feed(x)[1]
    b = _channel().recorder(2048.0, 7).feed(x)[1]
    c = _channel().recorder(2048.0, 8).feed(x)[1]
    d = _channel(stream=1).recorder(2048.0, 7).feed(x)[1]
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert abs(np.corrcoef(a, d)[0, 1]) < 0.05


def test_noise_level_follows_density_and_filter_bandwidth():
    """Output variance = S^2 N_a^2 x noise bandwidth of the Butterworth (analog ENBW
    f_c (pi/2n)/sin(pi/2n)), within 5 %."""
    ch = _channel(noise=1e-4, fs=2048.0, order=4, cut=0.2)
    v = ch.recorder(2048.0, 3).feed(np.zeros(400_000))[1][1000:]
    n, fc = 4, 0.2 * 2048.0
    enbw = fc * (math.pi / (2 * n)) / math.sin(math.pi / (2 * n))
    expect = 10.2e-3 * 1e-4 * math.sqrt(enbw)
    assert np.std(v) == pytest.approx(expect, rel=0.05)


def test_sensitivity_and_filter_gain_recovered():
    """A tone through the noiseless channel comes back, in m/s^2, with the filter's gain."""
    ch = _channel(noise=0.0, fs=2048.0)
    fs, f = 2048.0, 11.0
    t = np.arange(int(4 * fs)) / fs
    _, v = ch.recorder(fs, 0).feed(0.3 * np.sin(2 * np.pi * f * t))
    est = demodulate(ch.to_accel(v)[fs.__int__():], 2 * np.pi * f * t[int(fs):])
    g = ch.antialias.gain(f, fs, fs)[0]
    assert est.amplitude == pytest.approx(0.3 * abs(g), rel=1e-6)
    assert est.phase == pytest.approx(np.angle(g), abs=1e-6)
    assert abs(g) == pytest.approx(1.0, abs=1e-6)          # 11 Hz is far inside the pass band


def test_cutoff_is_minus_3_db():
    aa = AntiAliasFilter(4, 0.4)
    g = aa.gain(0.4 * 1024.0, 1024.0, 4096.0)[0]
    assert 20 * np.log10(abs(g)) == pytest.approx(-3.01, abs=0.02)


def test_decimation_continues_across_blocks():
    ch = _channel(noise=0.0, fs=512.0)
    x = np.sin(np.arange(2003) * 0.01)
    whole = ch.recorder(2048.0, 0).feed(x)[1]
    rec = ch.recorder(2048.0, 0)
    parts = [rec.feed(blk)[1] for blk in np.split(x, [5, 6, 333, 1001, 1002])]
    assert np.allclose(np.concatenate(parts), whole, rtol=0, atol=1e-15)
    assert whole.size == math.ceil(2003 / 4)


def test_sensor_set_from_data_file():
    s = SensorSet.from_toml()
    assert s.control.sample_rate == s.response.sample_rate == 2048.0
    assert s.control.stream != s.response.stream
    assert s.control.accelerometer.sensitivity == pytest.approx(10.2e-3)
    assert SensorSet.from_toml(noise=False).control.accelerometer.noise_density == 0.0


def test_bad_inputs():
    with pytest.raises(InputError, match="whole number"):
        _channel(fs=1000.0).recorder(2048.0, 0)
    with pytest.raises(InputError, match="cutoff_fraction"):
        AntiAliasFilter(4, 0.6)
    with pytest.raises(InputError, match="sensitivity"):
        Accelerometer(-1.0, 0.0)
    with pytest.raises(InputError, match="seed"):
        _channel().recorder(2048.0, -1)
