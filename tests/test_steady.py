"""The steady-state rules (sim/steady.py) on synthetic per-cycle phasors of known steady state."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmpd.sim.steady import block_cycles, flat_steady, phasor_bound, replay


def transient(n, z_ss, c, tau, beat):
    """Per-cycle phasors of one decaying mode: decay time ``tau`` cycles, turning ``beat`` rad/cycle."""
    k = np.arange(n)
    return z_ss + c * np.exp((-1.0 / tau + 1j * beat) * k)


@settings(max_examples=300, deadline=None)
@given(tau=st.floats(2.0, 200.0), tau_fast=st.floats(0.2, 1.0), beat=st.floats(-math.pi, math.pi),
       c_mag=st.floats(0.0, 5.0), c_arg=st.floats(-math.pi, math.pi), block_tau=st.floats(0.1, 1.0),
       n=st.integers(10, 400))
def test_phasor_bound_holds_for_one_mode_at_any_beat(tau, tau_fast, beat, c_mag, c_arg, block_tau, n):
    """Whatever the beat frequency, and for a mode decaying faster than the assumed time, the bound from
    the last two blocks is not below the true error of the last block's mean phasor."""
    z_ss = 1.0 + 0.3j
    z = transient(n, z_ss, c_mag * np.exp(1j * c_arg), tau * tau_fast, beat)
    B = block_cycles(tau, block_tau, 3)
    bound = phasor_bound(z, B, tau)
    if len(z) < 2 * B:
        assert bound == math.inf
        return
    err = abs(np.mean(z[-B:]) - z_ss)
    assert err <= bound * (1 + 1e-9) + 1e-12


def test_phasor_rule_stops_once_the_transient_is_within_tolerance():
    """From rest (the transient is the whole response) the verdict comes only when the remaining
    error is below rtol, and not much later than that."""
    tau, rtol = 25.0, 0.01
    z = transient(2000, 2.0, -2.0, tau, 0.05)
    B = block_cycles(tau, 0.4, 5)
    k_stop, ok, amp = replay(z, B, tau, rtol)
    assert ok and amp == abs(np.mean(z[k_stop - B:k_stop]))
    err = abs(np.mean(z[k_stop - B:k_stop]) - 2.0) / 2.0
    assert err <= rtol / (1 - rtol)
    # the true error of the block mean falls below rtol at ~ tau ln(1/rtol) cycles; the bound's
    # stop may be later by the blocks it needs, never earlier than the error allows
    k_true = next(k for k in range(B, len(z)) if abs(np.mean(z[k - B:k]) - 2.0) / 2.0 <= rtol)
    assert k_true <= k_stop <= k_true + 4 * B


def test_persistent_modulation_passes_the_phasor_rule_not_the_flat_one():
    """A steady response with a ±1.5 % modulation of period 6.5 cycles (the TMPD's first peak):
    the flat rule never passes at rtol = 1 %, the phasor rule passes within five blocks (two to
    compare, then half a block of passing checks, with room for chance disagreements) and its
    amplitude is the mean within 0.3 %."""
    k = np.arange(200)
    amp = 2.5e-3 * (1 + 0.015 * np.sin(2 * np.pi * k / 6.5))
    z = amp * np.exp(1j * 0.4)
    tau = 24.0
    B = block_cycles(tau, 0.4, 5)
    assert not any(flat_steady(np.abs(z[:n]), 24, 0.01) for n in range(24, 201))
    n_stop, ok, _ = replay(z, B, tau, 0.01)
    assert ok and n_stop <= 5 * B
    assert abs(abs(np.mean(z[n_stop - B:n_stop])) / 2.5e-3 - 1) < 3e-3


def test_undamped_structure_is_never_steady_by_the_phasor_rule():
    z = np.ones(100, complex)
    assert phasor_bound(z, 10, math.inf) == math.inf and not replay(z, 10, math.inf, 0.01)[1]
    assert block_cycles(math.inf, 0.4, 5) == 5


@pytest.mark.parametrize("block_tau", [0.3, 0.4])
@pytest.mark.parametrize("beat", [0.0, 0.05, 0.09])
def test_modulation_over_a_slow_transient_does_not_stop_it_early(beat, block_tau):
    """The worst record tried: from rest, 24 cycles' decay time, beating or not, under a ±1.5 %
    modulation of period 6.5 cycles that never decays. Two block means can agree by chance for a
    cycle (a single passing check stops up to 4 % low), so the verdict asks for half a block of
    passing checks; the amplitude it reports is then within 1.5 % of the steady one (1.2 % at worst,
    blocks of 0.3 decay times without a beat: the limit of the rule under a persistent modulation)."""
    k = np.arange(300)
    z = 2.5e-3 * (1 + 0.015 * np.sin(2 * np.pi * k / 6.5)) * (1 - np.exp((-1 / 24.0 + 1j * beat) * k)) * np.exp(0.3j)
    n, ok, amp = replay(z, block_cycles(24.0, block_tau, 5), 24.0, 0.01, 10)
    assert ok and abs(amp / 2.5e-3 - 1) < 0.015
