"""What the rig needs from a specimen, and a linear state-space specimen for the rig's tests.

The protocol
------------
A specimen sits on the shaker table.  Per control step of length ``dt`` the rig hands it
the table (base) acceleration and the specimen

1. advances its state over the step, taking the base acceleration as constant over the
   step (a float) or over ``n`` equal substeps (an array of ``n`` values, each the mean
   table acceleration over its substep: exact velocity increments);
2. returns :class:`SpecimenStep`: the force it exerts **on the table** at the end of the
   step (N, along the table axis, positive in the direction of positive table motion) and
   the absolute acceleration of its response channel **averaged over the step** (m/s^2;
   the change of its absolute velocity divided by ``dt``).  The average matches the rig's
   control channel, which is the table acceleration averaged over the same step (what
   the specimen was given), so both channels are sampled alike.

It also declares two masses:

``instantaneous_mass`` :math:`m_0` (kg)
    The part of the reaction that answers the base acceleration in the same instant:
    :math:`F = -m_0 a_{base} + F_{rest}(\\text{state})`.  The rig moves :math:`m_0` into
    the shaker's table (so it is integrated implicitly) and passes only :math:`F_{rest}`
    through the co-simulation, one step behind.  A rigid mass must be declared here:
    lagging a mass several times the armature's makes the coupling unstable.  For a
    modal beam model it is the residual mass :math:`M - \\sum_r \\Gamma_r^2`; contact forces
    (particles) depend on the state and belong to :math:`F_{rest}`.
``static_mass`` :math:`M` (kg)
    Everything the table carries, for the static sag of a vertical shaker and the
    controller's pre-flight estimates.

and lets the rig copy and restore its state (``get_state`` / ``set_state``; a warm start
from a previous point), or ``reset`` it to rest.

A base-excited modal model (relative coordinates :math:`\\eta_r`, mass-normalised modes)

.. math::

    \\ddot\\eta_r + 2\\zeta_r\\omega_r\\dot\\eta_r + \\omega_r^2\\eta_r = -\\Gamma_r a, \\qquad
    F = -\\Big(M a + \\sum_r \\Gamma_r \\ddot\\eta_r\\Big)
      = -\\Big(M - \\sum_r\\Gamma_r^2\\Big) a + \\sum_r \\Gamma_r(2\\zeta_r\\omega_r\\dot\\eta_r
        + \\omega_r^2\\eta_r)

so :math:`m_0 = M - \\sum_r\\Gamma_r^2` and :math:`F_{rest}` is a function of the state only.
The response at a point with modal amplitudes :math:`\\phi_r` is
:math:`a + \\sum_r\\phi_r\\ddot\\eta_r` (absolute).
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple, Protocol, Sequence, runtime_checkable

import control
import numpy as np
from scipy.linalg import expm

from tmpd.sim.errors import InputError

__all__ = ["SpecimenStep", "Specimen", "LinearSpecimen", "RigidMass"]


class SpecimenStep(NamedTuple):
    """What a specimen returns per control step.

    reaction_force : float  Force of the specimen on the table at the end of the step (N).
    response_accel : float  Absolute acceleration of the response channel, mean over the step (m/s^2).
    """

    reaction_force: float
    response_accel: float


@runtime_checkable
class Specimen(Protocol):
    """The narrow interface between the rig and whatever stands on the table."""

    @property
    def instantaneous_mass(self) -> float:
        """:math:`m_0` (kg): reaction part :math:`-m_0 a` answering the base acceleration at once."""

    @property
    def static_mass(self) -> float:
        """Total mass carried by the table (kg)."""

    def step(self, a_base: float | np.ndarray, dt: float) -> SpecimenStep:
        """Advance ``dt`` (s) under the base acceleration ``a_base`` (m/s^2, scalar or per substep)."""

    def get_state(self) -> Any:
        """A copy of the state (restorable with :meth:`set_state`)."""

    def set_state(self, state: Any) -> None:
        """Restore a state returned by :meth:`get_state`."""

    def reset(self) -> None:
        """Return to rest (zero relative motion)."""


def _as_array(name: str, v: Any, n: int | None = None) -> np.ndarray:
    a = np.atleast_1d(np.asarray(v, dtype=float))
    if a.ndim != 1 or (n is not None and a.size != n) or not np.all(np.isfinite(a)):
        want = f"{n} finite numbers" if n is not None else "finite numbers"
        raise InputError(f"{name} = {v!r}; valid: a list of {want}")
    return a


class LinearSpecimen:
    """A specimen given by a linear state-space model from base acceleration.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous model with one input (base acceleration, m/s^2) and two outputs:
        ``reaction`` (force on the table, N) and ``response`` (absolute acceleration of the
        response channel, m/s^2).  The reaction's feedthrough ``D[0, 0]`` is
        :math:`-m_0` (so :math:`m_0 \\ge 0`).
    static_mass : float  Total mass carried by the table (kg), :math:`\\ge m_0`.
    name : str

    Use :meth:`from_modal` for a base-excited modal model.
    """

    def __init__(self, sys: control.StateSpace, static_mass: float, name: str = "linear specimen"):
        if not isinstance(sys, control.StateSpace) or sys.ninputs != 1 or sys.noutputs != 2:
            raise InputError(f"sys = {sys!r}; valid: a control.StateSpace with 1 input (base "
                             "acceleration) and 2 outputs (reaction, response)")
        if sys.isdtime(strict=True):
            raise InputError("sys is discrete-time; valid: a continuous-time model (it is discretised per step)")
        self.sys = control.ss(sys.A, sys.B, sys.C, sys.D, inputs=["a_base"],
                              outputs=["reaction", "response"], name=name)
        self.name = name
        m0 = -float(np.asarray(sys.D)[0, 0])
        if m0 < 0:
            raise InputError(f"reaction feedthrough D[0,0] = {-m0!r} kg; valid: <= 0 "
                             "(the specimen's instantaneous mass m0 = -D[0,0] must be >= 0)")
        M = float(static_mass)
        if not math.isfinite(M) or M < m0 - 1e-12:
            raise InputError(f"static_mass = {static_mass!r} kg; valid: >= instantaneous mass {m0:.6g} kg")
        self._m0, self._M = m0, M
        self._A = np.asarray(sys.A, dtype=float)
        self._B = np.asarray(sys.B, dtype=float)
        self._C = np.asarray(sys.C, dtype=float)
        self._D = np.asarray(sys.D, dtype=float)
        self._D0 = self._D[:, 0].copy()
        self.x = np.zeros(self._A.shape[0])
        self._cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    # ---- construction
    @classmethod
    def from_modal(cls, frequencies_hz: Sequence[float], damping_ratios: Sequence[float] | float,
                   participation: Sequence[float], response_shape: Sequence[float],
                   total_mass: float, name: str = "modal specimen") -> "LinearSpecimen":
        """Base-excited modal model (see the module docstring).

        Parameters
        ----------
        frequencies_hz : list of float  Fixed-base natural frequencies :math:`f_r` (Hz).
        damping_ratios : float or list  Modal damping ratios :math:`\\zeta_r` (-).
        participation : list of float  :math:`\\Gamma_r = \\phi_r^T M 1` (kg^0.5) of the
            mass-normalised modes; :math:`\\Gamma_r^2` is the effective modal mass (kg).
        response_shape : list of float  Mode-shape values :math:`\\phi_r` at the response
            point (kg^-0.5).
        total_mass : float  :math:`M` (kg), the mass carried; :math:`M \\ge \\sum \\Gamma_r^2`.
        """
        f = _as_array("frequencies_hz", frequencies_hz)
        n = f.size
        z = np.broadcast_to(_as_array("damping_ratios", damping_ratios), (n,)).astype(float) \
            if np.size(damping_ratios) in (1, n) else _as_array("damping_ratios", damping_ratios, n)
        G = _as_array("participation", participation, n)
        phi = _as_array("response_shape", response_shape, n)
        if np.any(f <= 0):
            raise InputError(f"frequencies_hz = {list(f)}; valid: all > 0 Hz")
        if np.any(z < 0) or np.any(z >= 1):
            raise InputError(f"damping_ratios = {list(z)}; valid: each in [0, 1)")
        M = float(total_mass)
        meff = float(np.sum(G * G))
        if not (math.isfinite(M) and M >= meff):
            raise InputError(f"total_mass = {total_mass!r} kg; valid: >= the sum of effective modal "
                             f"masses sum(participation^2) = {meff:.6g} kg")
        w = 2 * np.pi * f
        K = np.diag(w * w)
        Cd = np.diag(2 * z * w)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -Cd]])
        B = np.concatenate([np.zeros(n), -G])[:, None]
        # etadd = -K eta - Cd etad - G a
        c_rest = np.concatenate([G * w * w, G * 2 * z * w])        # F_rest = G.(K eta + Cd etad)
        c_resp = np.concatenate([-phi * w * w, -phi * 2 * z * w])   # a + phi.etadd
        C = np.vstack([c_rest, c_resp])
        D = np.array([[-(M - meff)], [1.0 - float(phi @ G)]])
        spec = cls(control.ss(A, B, C, D), M, name=name)
        spec.modal = dict(frequencies_hz=f.copy(), damping_ratios=z.copy(), participation=G.copy(),
                          response_shape=phi.copy(), total_mass=M)
        return spec

    # ---- protocol
    @property
    def instantaneous_mass(self) -> float:
        return self._m0

    @property
    def static_mass(self) -> float:
        return self._M

    def state_space(self) -> control.StateSpace:
        """The continuous model (input ``a_base``; outputs ``reaction``, ``response``)."""
        return self.sys

    def _discrete(self, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """``Ad, Bd`` (ZOH) and the response's mean over a substep: ``r_mean = p @ x_k + q a``."""
        d = self._cache.get(h)
        if d is None:
            n = self._A.shape[0]
            # expm([[A, I, 0], [0, 0, I], [0, 0, 0]] h) = [[e^{Ah}, Psi1, Psi2], ...]
            M = np.zeros((3 * n, 3 * n))
            M[:n, :n] = self._A
            M[:n, n:2 * n] = np.eye(n)
            M[n:2 * n, 2 * n:] = np.eye(n)
            E = expm(M * h)
            Ad, Psi1, Psi2 = E[:n, :n], E[:n, n:2 * n], E[:n, 2 * n:]
            B = self._B[:, 0]
            Bd = Psi1 @ B
            cr, dr = self._C[1], self._D[1, 0]
            p = cr @ Psi1 / h
            q = float(cr @ Psi2 @ B / h + dr)
            d = (Ad, Bd, p, q)
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[h] = d
        return d

    def step(self, a_base: float | np.ndarray, dt: float) -> SpecimenStep:
        """Advance ``dt`` under held base acceleration(s); exact (ZOH) for held inputs.

        Returns the reaction at the end of the step and the response channel's mean over
        the step (both exact for the held inputs).
        """
        if isinstance(a_base, float):
            Ad, Bd, p, q = self._discrete(dt)
            x0 = self.x
            r_mean = float(p @ x0 + q * a_base)
            x = Ad @ x0 + Bd * a_base
            a_last = a_base
        else:
            a = np.atleast_1d(np.asarray(a_base, dtype=float))
            Ad, Bd, p, q = self._discrete(dt / a.size)
            x = self.x
            r_sum = 0.0
            for aj in a:
                r_sum += p @ x + q * aj
                x = Ad @ x + Bd * aj
            r_mean = float(r_sum / a.size)
            a_last = float(a[-1])
        self.x = x
        reaction = float(self._C[0] @ x + self._D0[0] * a_last)
        return SpecimenStep(reaction, r_mean)

    def get_state(self) -> np.ndarray:
        return self.x.copy()

    def set_state(self, state: Any) -> None:
        s = np.asarray(state, dtype=float)
        if s.shape != self.x.shape:
            raise InputError(f"state of shape {s.shape}; valid: shape {self.x.shape}")
        self.x = s.copy()

    def reset(self) -> None:
        self.x = np.zeros_like(self.x)

    # ---- ideal prescribed base (the reference the rig is compared with)
    def frequency_response(self, frequency_hz: Any) -> tuple[np.ndarray, np.ndarray]:
        """Steady-state ``(reaction, response)`` per unit base acceleration at ``frequency_hz``.

        Complex; ``reaction`` in N/(m/s^2) (minus the apparent mass), ``response``
        dimensionless (absolute response acceleration / base acceleration).
        """
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        H = np.asarray(self.sys(2j * np.pi * f)).reshape(2, -1)
        return H[0], H[1]

    def apparent_mass(self, frequency_hz: Any) -> np.ndarray:
        """:math:`-F/a` (kg, complex): the mass the table feels at each frequency."""
        return -self.frequency_response(frequency_hz)[0]


class RigidMass(LinearSpecimen):
    """A rigid mass on the table (no states): reaction :math:`-M a`, response = base."""

    def __init__(self, mass: float, name: str = "rigid mass"):
        M = float(mass)
        if not (math.isfinite(M) and M >= 0):
            raise InputError(f"mass = {mass!r} kg; valid: a finite number >= 0 kg")
        sys = control.ss(np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((2, 1)), np.array([[-M], [1.0]]))
        super().__init__(sys, M, name=name)
