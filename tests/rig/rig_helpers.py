"""Shared builders for the rig tests: the data-file shaker and a lightly damped linear specimen.

The specimen is a two-mode base-excited modal model with the scale of the paper's primary
structure (fixed-base modes at 5.9 and 10.3 Hz, 1 % damping, 0.25 kg effective mass in mode 1,
0.45 kg on the table).  On the B&K 4809 it couples strongly: the table's response at fixed
drive dips at 5.9 Hz (the specimen absorbs) and peaks at the coupled mode near 5.82 Hz.
"""
from __future__ import annotations

import numpy as np

from tmpd.rig.sensors import SensorSet
from tmpd.rig.shaker import Shaker
from tmpd.rig.specimen import LinearSpecimen

F1, F2 = 5.9, 10.3          # fixed-base natural frequencies (Hz)
ZETA = 0.01                 # modal damping ratio
GAMMA = (0.5, -0.2236)      # participation factors (kg^0.5)
PHI_TIP = (1.9, 0.2)        # mode shapes at the response point (kg^-0.5)
MASS = 0.45                 # mass on the table (kg)
G_TARGET = 0.3              # the paper's highest level (m/s^2)


def shaker(**overrides) -> Shaker:
    return Shaker.from_toml(**overrides)


def specimen(zeta: float = ZETA) -> LinearSpecimen:
    return LinearSpecimen.from_modal([F1, F2], zeta, GAMMA, PHI_TIP, MASS, name="two-mode test specimen")


def sensors(noise: bool = True) -> SensorSet:
    return SensorSet.from_toml(noise=noise)


def coupled_mode_hz(sh: Shaker, sp: LinearSpecimen) -> float:
    """Frequency of the coupled rig mode nearest the first fixed-base mode (Hz)."""
    ev = np.linalg.eigvals(np.asarray(sh.coupled_state_space(sp).A))
    ev = ev[ev.imag > 0]
    return float(abs(ev[np.argmin(abs(abs(ev) / (2 * np.pi) - F1))]) / (2 * np.pi))
