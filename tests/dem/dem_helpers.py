"""Shared scene builders for the DEM tests (explicit numbers; Table 2 values where the paper gives them)."""
from __future__ import annotations

import numpy as np
import pytest

from tmpd.sim.dem import ContactLaw, DemConfig, Enclosure, Numerics, ParticleSpec

# Table 2 and assumed.toml values, written out so the kernels are tested with explicit inputs
D, RHO, CPP, CPW, E, MU, NU, G = 3.2e-3, 1190.0, 2.5e9, 4.5e9, 0.89, 0.52, 0.35, 9.81
PAPER_BOX = (34.04e-3, 24.64e-3, 19.30e-3)


def make_config(n=1, box=(0.05, 0.05, 0.05), e=E, mu=MU, gravity=(0.0, 0.0, -G), model="coulomb", **numerics):
    return DemConfig(Enclosure(*box), ParticleSpec(n, D, RHO), ContactLaw(CPP, CPW, e, mu, NU, model),
                     gravity, Numerics.from_file(**numerics))


@pytest.fixture(scope="session")
def paper_config():
    return make_config(210, PAPER_BOX)


def mass():
    return RHO * np.pi * D ** 3 / 6.0
