r"""The modal equations of a configuration (Eqs. 7–11) and their exact discrete-time advance.

For a :class:`~sim.structure.Structure` with ``m`` mass-normalised modes,

.. math::  \ddot\eta_r + 2\zeta\omega_r\dot\eta_r + \omega_r^2\eta_r = N_r(t),\qquad
           N_r = \phi_r(x_F) F_\text{ext} + \phi_r(x_e) F_p + \phi_r'(x_e) M_p - \Gamma_r a_g

with the external point force ``F_ext`` at the primary tip ``x_F = L1`` (Sec. 4), the particles'
force ``F_p`` and moment ``M_p`` on the enclosure at ``x_e`` (Eq. 11, with the corrected bounds of
NOTES.md), and a base acceleration ``a_g`` (Sec. 3). ``w_rel(x) = Σ φ_r(x) η_r`` is the displacement
relative to the clamp; the absolute displacement adds the base motion ``g(t)`` (Eq. 7).

Over a step ``h`` each mode is advanced exactly for a modal force that is linear in time over
the step (first-order hold; a held force is the special case ``N_1 = N_0``): with
``x = (η, η̇)``, ``x_{k+1} = Φ x_k + Γ_0 N_k + Γ_1 (N_{k+1} − N_k)``, the matrices from the
matrix exponential of the augmented system. The scheme is exact for piecewise-linear forcing:
its only error is the forcing's own interpolation, O(h²) for a smooth drive.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import expm

from tmpd.sim.errors import InputError
from tmpd.sim.structure import Structure


@dataclass(frozen=True)
class Discretisation:
    """Per-mode exact transition over a step ``h`` (s): arrays of shape (m, 2, 2) and (m, 2)."""

    h: float
    Phi: np.ndarray
    G0: np.ndarray
    G1: np.ndarray


class ModalSystem:
    """Modal model of a structure with ``n_modes`` modes and modal damping ``zeta``.

    Parameters
    ----------
    structure : Structure  From :func:`sim.structure.build`.
    n_modes : int  Number of modes m (>= 1).
    zeta : float or array  Modal damping ratio(s), dimensionless.

    Attributes
    ----------
    omega : ndarray (m,)  Natural frequencies (rad/s).
    phi_tip, phi_enc, dphi_enc : ndarray (m,)  φ_r at the primary tip, at the enclosure node, and the
        slope φ_r' there (1/m); per unit modal coordinate (kg^-½).
    gamma : ndarray (m,)  Base participation Γ_r (kg^½).
    """

    def __init__(self, structure: Structure, n_modes: int, zeta):
        if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
            raise InputError(f"n_modes = {n_modes!r}; valid: an integer >= 1")
        self.structure = structure
        self.modes = structure.beam.modes(int(n_modes))
        self.n = int(n_modes)
        z = np.broadcast_to(np.asarray(zeta, dtype=float), (self.n,)).copy()
        if np.any(~np.isfinite(z)) or np.any(z < 0) or np.any(z >= 1):
            raise InputError(f"zeta = {zeta!r}; valid: modal damping ratios in [0, 1)")
        self.zeta = z
        self.omega = self.modes.omega.copy()
        self.phi_tip = self.modes.shape([structure.primary_tip])[:, 0]
        self.phi_enc = self.modes.shape([structure.enclosure_x])[:, 0]
        self.dphi_enc = self.modes.shape([structure.enclosure_x], 1)[:, 0]
        self.gamma = self.modes.base_participation()

    # -- closed-form steady state --------------------------------------------------------------
    def receptance(self, freq_hz, x_in: float | None = None, x_out: float | None = None) -> np.ndarray:
        """Steady-state displacement (m, complex) at ``x_out`` per unit force (N) at ``x_in``; both default to
        the primary tip."""
        x_in = self.structure.primary_tip if x_in is None else x_in
        x_out = self.structure.primary_tip if x_out is None else x_out
        return self.modes.frf_force(x_in, x_out, freq_hz, self.zeta)

    def transmissibility(self, freq_hz, x_out: float | None = None) -> np.ndarray:
        """Steady-state absolute acceleration at ``x_out`` per unit base acceleration (complex)."""
        x_out = self.structure.primary_tip if x_out is None else x_out
        return self.modes.frf_base(x_out, freq_hz, self.zeta)

    # -- time marching ---------------------------------------------------------------------------
    def discretise(self, h: float) -> Discretisation:
        """Exact first-order-hold transition matrices over a step ``h`` (s)."""
        if not (h > 0 and math.isfinite(h)):
            raise InputError(f"time step h = {h!r} s; valid: a finite number > 0 s")
        Phi = np.empty((self.n, 2, 2))
        G0 = np.empty((self.n, 2))
        G1 = np.empty((self.n, 2))
        for r in range(self.n):
            w, z = self.omega[r], self.zeta[r]
            # augmented state (η, η̇, N0, q, dN): N(t) = N0 + q(t), q(0) = 0, q̇ = dN / h
            B = np.zeros((5, 5))
            B[0, 1] = 1.0
            B[1, 0], B[1, 1], B[1, 2], B[1, 3] = -w * w, -2 * z * w, 1.0, 1.0
            B[3, 4] = 1.0 / h
            E = expm(B * h)
            Phi[r] = E[:2, :2]
            G0[r] = E[:2, 2]
            G1[r] = E[:2, 4]
        return Discretisation(h, Phi, G0, G1)

    @staticmethod
    def step(disc: Discretisation, eta: np.ndarray, etad: np.ndarray, N0: np.ndarray, N1: np.ndarray):
        """Advance (η, η̇) in place over ``disc.h`` with the modal force going linearly from N0 to N1
        (:func:`foh_step`, the coupled simulator's compiled loop calls the same function)."""
        N0, N1 = (np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=np.float64), eta.shape)) for x in (N0, N1))
        foh_step(disc.Phi, disc.G0, disc.G1, eta, etad, N0, N1)

    def energy(self, eta: np.ndarray, etad: np.ndarray) -> float:
        """Mechanical energy in the modal coordinates ½ Σ (η̇² + ω² η²) (J), relative to the clamp."""
        return 0.5 * float(np.sum(etad**2 + (self.omega * eta) ** 2))


@njit(cache=True)
def foh_step(Phi, G0, G1, eta, etad, N0, N1):
    """The exact first-order-hold step of every mode, in place: (η, η̇) ← Φ (η, η̇) + G0 N0 + G1 (N1 − N0),
    with the transition matrices of :meth:`ModalSystem.discretise` and the modal force going linearly
    from ``N0`` to ``N1`` over the step."""
    for i in range(eta.shape[0]):
        e = Phi[i, 0, 0] * eta[i] + Phi[i, 0, 1] * etad[i] + G0[i, 0] * N0[i] + G1[i, 0] * (N1[i] - N0[i])
        d = Phi[i, 1, 0] * eta[i] + Phi[i, 1, 1] * etad[i] + G0[i, 1] * N0[i] + G1[i, 1] * (N1[i] - N0[i])
        eta[i] = e
        etad[i] = d
