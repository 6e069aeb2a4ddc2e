"""The DEM energy ledger: what the walls put in, what is stored, what is dissipated.

Between two snapshots (a ledger array and the stored energies at each end):

.. math::

    W_\\text{enclosure} = \\Delta(K_t + K_r + V_g + U_n + U_t) + D_n + D_t + \\text{residual}

* ``W_enclosure`` : work of the walls on the particles in the lab frame,
  ``sum F_wall . V_box dt`` (floor/ceiling and side walls);
* stored: translational and rotational kinetic energy, gravitational
  potential, Hertz energy held in the contacts ``U_n``, tangential-spring
  energy ``U_t`` (Mindlin model; 0 for Coulomb);
* ``D_n`` : dissipation of the Tsuji dashpots, by partner (particle-particle,
  floor/ceiling, side walls), booked with the exact step-mean velocities;
* ``D_t`` : friction dissipation by partner, ``-(tangential work on the
  relative motion) - Delta U_t``: for Coulomb the slip work itself; for
  Mindlin it includes the spring energy a contact still holds when it slips
  or separates;
* ``residual`` : the integrator's error (the Hertz springs' work is a
  trapezoidal rule on the step-mean velocities, see :mod:`sim.dem.kernel`).

``gross`` is ``int |P_wall| dt``, the energy exchanged with the walls in either
direction, against which the residual is judged.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernel as K

CATEGORIES = ("pp", "floor_ceiling", "side")
STORED_NAMES = ("kinetic_translation", "kinetic_rotation", "gravity", "elastic_pp", "elastic_floor_ceiling",
                "elastic_side")


@dataclass(frozen=True)
class Ledger:
    """Energy balance over an interval (J).

    Attributes
    ----------
    work_enclosure : float
        Work of the walls on the particles, lab frame (J).
    work_enclosure_by_wall : dict
        Same, split ``floor_ceiling`` / ``side`` (J).
    stored_start, stored_end : dict
        Stored energies at the two ends (J): kinetic, gravity, elastic by partner, tangential spring.
    damping : dict
        Normal (dashpot) dissipation by partner (J).
    friction : dict
        Friction dissipation by partner (J).
    gross : float
        ``int |P_wall| dt`` (J).
    """

    work_enclosure: float
    work_enclosure_by_wall: dict
    stored_start: dict
    stored_end: dict
    damping: dict
    friction: dict
    gross: float

    @property
    def stored_change(self) -> float:
        """Change of the total stored energy (J)."""
        return sum(self.stored_end.values()) - sum(self.stored_start.values())

    @property
    def dissipated(self) -> float:
        """Total dissipation (J)."""
        return sum(self.damping.values()) + sum(self.friction.values())

    @property
    def residual(self) -> float:
        """``W_enclosure - Delta stored - dissipated`` (J)."""
        return self.work_enclosure - self.stored_change - self.dissipated

    @property
    def relative_residual(self) -> float:
        """``|residual| / gross`` (1); ``inf`` when nothing was exchanged."""
        return abs(self.residual) / self.gross if self.gross > 0 else (0.0 if self.residual == 0 else np.inf)

    def as_dict(self) -> dict:
        """Plain floats for JSON (J)."""
        return {
            "work_enclosure": self.work_enclosure,
            "work_enclosure_by_wall": dict(self.work_enclosure_by_wall),
            "stored_start": dict(self.stored_start),
            "stored_end": dict(self.stored_end),
            "stored_change": self.stored_change,
            "damping": dict(self.damping),
            "friction": dict(self.friction),
            "dissipated": self.dissipated,
            "gross_wall_exchange": self.gross,
            "residual": self.residual,
            "relative_residual": self.relative_residual,
        }


def stored_dict(energy: np.ndarray, ledger: np.ndarray) -> dict:
    """Stored energies (J) from :func:`sim.dem.kernel.stored_energy`'s output and a ledger array."""
    d = {name: float(e) for name, e in zip(STORED_NAMES, energy)}
    for cat, slot in zip(CATEGORIES, (K.U_T_PP, K.U_T_FC, K.U_T_SW)):
        d[f"tangential_spring_{cat}"] = float(ledger[slot])
    return d


def between(ledger0: np.ndarray, energy0: np.ndarray, ledger1: np.ndarray, energy1: np.ndarray) -> Ledger:
    """The :class:`Ledger` of the interval between two (ledger array, stored energy) snapshots."""
    d = ledger1 - ledger0
    damping = {c: float(d[s]) for c, s in zip(CATEGORIES, (K.D_N_PP, K.D_N_FC, K.D_N_SW))}
    friction = {}
    for c, sw, su in zip(CATEGORIES, (K.W_T_PP, K.W_T_FC, K.W_T_SW), (K.U_T_PP, K.U_T_FC, K.U_T_SW)):
        friction[c] = float(-d[sw] - (ledger1[su] - ledger0[su]))
    by_wall = {"floor_ceiling": float(d[K.W_ENC_FC]), "side": float(d[K.W_ENC_SW])}
    return Ledger(work_enclosure=by_wall["floor_ceiling"] + by_wall["side"], work_enclosure_by_wall=by_wall,
                  stored_start=stored_dict(energy0, ledger0), stored_end=stored_dict(energy1, ledger1),
                  damping=damping, friction=friction, gross=float(d[K.GROSS]))
