"""tmpd bench steady's rule replay (rig/bench/steady.py) on synthetic records."""
import subprocess
import sys

import numpy as np

from tmpd.rig.bench.steady import verdict


def test_replay_matches_the_rules_on_a_modulated_record():
    """A record that settles (decay 24 cycles) into a ±1.5 % modulation of period 6.5 cycles: the
    flat rule never passes, the phasor rule does, within 0.5 % of the true mean, after the transient."""
    k = np.arange(240)
    z = 2.5e-3 * (1 + 0.015 * np.sin(2 * np.pi * k / 6.5)) * (1 - np.exp(-k / 24.0)) * np.exp(0.3j)
    n_flat, ok_flat, _ = verdict(z, 5.6, 24.0, "flat", 0.01, None, 1.0, 5, 10)
    n_ph, ok_ph, amp = verdict(z, 5.6, 24.0, "phasor", 0.01, 0.4, 1.0, 5, 10)
    assert not ok_flat and n_flat == len(z)
    assert ok_ph and 24 < n_ph < len(z) and abs(amp / 2.5e-3 - 1) < 0.005


def test_bad_tail_is_one_line():
    p = subprocess.run([sys.executable, "-m", "tmpd.rig.console", "bench", "steady", "--duration", "3", "--tail", "5"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "--tail = 5" in p.stderr and len(p.stderr.strip().splitlines()) == 1
