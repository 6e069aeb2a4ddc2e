"""Issue 8's guard: the project's default fidelity (data/fidelity.toml) reproduces the speed-vs-error
benchmark's reference fidelity (data/campaigns/bench_accuracy.toml, setting ``reference``) within 1 % in
tip amplitude on one small point, so a change that breaks the default's accuracy fails CI.

The point: the TMPD at A = 0.11 N, 5.70 Hz (its first peak), started from the beam's linear steady
state (particles absent) so the enclosure moves at about 1.4 g from the first step and the bed is
thrown at once; 1 s (5 whole cycles) with particles free. Not timed: the reference run costs about
35 s of CPU, the default about 1 s.
"""
import numpy as np
import pytest

from tmpd.sim.coupled import Excitation, Fidelity, Scene
from tmpd.sim.parameters import data_dir, load_inputs, read_toml

INPUTS = load_inputs()
LEVEL, FREQ, DURATION = 0.11, 5.70, 1.0


def reference_overrides() -> dict:
    camp = read_toml(data_dir() / "campaigns" / "bench_accuracy.toml")
    (ref,) = [s for s in camp["sweep"]["settings"] if s["setting"] == "reference"]
    return ref["fidelity_overrides"]


def from_steady_beam(fid: Fidelity):
    scene = Scene(INPUTS, "tmpd", Excitation("force", LEVEL, FREQ), fid, seed=1)
    q = scene._modal_phasor()  # modal amplitudes of the particle-free linear steady state
    w = 2 * np.pi * FREQ
    return scene.run(duration=DURATION, steady_stop=False, beam_state=(q.imag.copy(), w * q.real))


@pytest.mark.slow  # the reference setting's DEM run, about 2 min
def test_default_fidelity_reproduces_the_reference_amplitude():
    default = Fidelity.load()
    ref = from_steady_beam(Fidelity.load(**reference_overrides()))
    run = from_steady_beam(default)
    assert ref.method == run.method == "coupled_dem" and ref.cycles == run.cycles == 5
    # the particles do work: the bed leaves the floor from the start
    assert ref.ledger["dissipation_particles"] > 0.02 * ref.ledger["work_external"]
    assert run.amplitude == pytest.approx(ref.amplitude, rel=0.01)
