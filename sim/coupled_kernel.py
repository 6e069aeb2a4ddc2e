"""Compiled macro-step loop of the coupled beam-DEM stepper (:class:`sim.coupled.CoupledStepper`).

:func:`march` performs ``len(f0)`` macro steps exactly as that many calls of
``CoupledStepper.step`` would (same operations in the same order, so the same numbers), but inside
numba: the enclosure path for the DEM substeps, the DEM kernel (:func:`sim.dem.kernel.run_steps`),
the exact first-order-hold modal step and the ledger sums, with no Python between macro steps. At a
softened contact stiffness a macro step holds only a few DEM substeps and the Python loop around
them cost about as much as the DEM itself (profile of ``tmpd run --config tmpd --force 0.11 --freq
5.70 --fidelity stiffness_scale=0.001 --fidelity dem_dt_fraction=0.05``: 1.9 s in the kernel,
1.6 s around it for 9658 macro steps).

Enclosure rotation (``fidelity.enclosure_rotation``): the enclosure is a rigid body on the node that
also turns with the beam's slope ``theta = phi'_e . eta`` (rad) about the node's y axis; its inner
floor's centre B sits at ``arm = (axial, vertical)`` (m) from the node in the box frame (the
structure's enclosure centre: :attr:`sim.structure.Structure.enclosure_floor`). Over a macro step
the node's height and the slope both follow the constant-acceleration path from the step's start;
the DEM sees the walls turned by ``beta = -theta`` about +y (a positive slope lifts the +x end).
The particles' moment about the node, conjugate to the slope, ``M = -(M_B + (B - node) x F)_y``,
is held over the step like the force and enters as ``phi'_e M`` (its part beyond the weight's
static moment ``-m_p g arm_x``, as the force's beyond the weight).

Units: SI throughout (m, s, N, J, N m, rad); modal coordinates are mass-normalised.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from tmpd.sim.dem import kernel as K
from tmpd.sim.modal import foh_step

# slots of the scalar state ``sc``
T, GB, GV, FP, NP, W_EXT, E_DAMP, W_PB, MP, NM = range(10)
N_SCALARS = 10


@njit(cache=True)
def _dot(a, b):
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def _drive(k, f0s, f1s, a0s, a1s, etad, phi_tip, gamma, c2, N0, N1):
    """Modal drives at both ends of step k (in N0, N1), the drive's power and the damping power at its
    start (W)."""
    f0, f1, a0, a1 = f0s[k], f1s[k], a0s[k], a1s[k]
    for i in range(etad.shape[0]):
        N0[i] = phi_tip[i] * f0 - gamma[i] * a0
        N1[i] = phi_tip[i] * f1 - gamma[i] * a1
    P_ext0 = f0 * _dot(phi_tip, etad) - a0 * _dot(gamma, etad)
    P_d0 = 0.0
    for i in range(etad.shape[0]):
        P_d0 += c2[i] * etad[i] ** 2
    return P_ext0, P_d0


@njit(cache=True)
def _beam(k, f0s, f1s, a0s, a1s, eta, etad, sc, Phi, G0, G1, c2, w2, phi_tip, phi_enc, gamma, H, total_mass,
          N0, N1, P_ext0, P_d0, out_tip, out_enc, out_acc, out_reaction, rot, dphi_enc):
    """Step k of the beam with the particles' dynamic force ``sc[NP]`` (and, with ``rot``, moment
    ``sc[NM]`` through the slopes ``dphi_enc``) held (:func:`sim.modal.foh_step`); ledger sums and
    outputs. Adds the held force into ``N0``, ``N1``."""
    n = eta.shape[0]
    f1, a0, a1 = f1s[k], a0s[k], a1s[k]
    Np = sc[NP]
    w_e0 = _dot(phi_enc, eta)
    if rot:
        Nm = sc[NM]
        th0 = _dot(dphi_enc, eta)
        for i in range(n):
            nh = phi_enc[i] * Np + dphi_enc[i] * Nm
            N0[i] += nh
            N1[i] += nh
    else:
        for i in range(n):  # the held particle force joins the drive (N0, N1 are rebuilt every step)
            nh = phi_enc[i] * Np
            N0[i] += nh
            N1[i] += nh
    foh_step(Phi, G0, G1, eta, etad, N0, N1)
    sc[W_PB] += Np * (_dot(phi_enc, eta) - w_e0)
    if rot:
        sc[W_PB] += Nm * (_dot(dphi_enc, eta) - th0)
    P_ext1 = f1 * _dot(phi_tip, etad) - a1 * _dot(gamma, etad)
    sc[W_EXT] += 0.5 * H * (P_ext0 + P_ext1)
    P_d1 = 0.0
    for i in range(n):
        P_d1 += c2[i] * etad[i] ** 2
    sc[E_DAMP] += 0.5 * H * (P_d0 + P_d1)
    dgb = sc[GV] * H + (2 * a0 + a1) * H * H / 6.0
    sc[GB] += dgb
    # the base also works on the particles through the structure (their inertia is not in the modal
    # drive): the dynamic force the enclosure puts on them, -Np, times the base's displacement
    sc[W_EXT] -= Np * dgb
    sc[GV] += 0.5 * (a0 + a1) * H
    sc[T] += H
    tip_rel = 0.0
    g_dd = 0.0
    for i in range(n):
        dd = N1[i] - c2[i] * etad[i] - w2[i] * eta[i]
        tip_rel += phi_tip[i] * dd
        g_dd += gamma[i] * dd
    out_tip[k] = _dot(phi_tip, eta)
    out_enc[k] = _dot(phi_enc, eta)
    out_acc[k] = tip_rel + a1
    out_reaction[k] = -(total_mass * a1 + g_dd) + Np


@njit(cache=True)
def march_modal(f0s, f1s, a0s, a1s, eta, etad, sc, Phi, G0, G1, omega, zeta, phi_tip, phi_enc, gamma, H,
                total_mass, out_tip, out_enc, out_acc, out_reaction):
    """:func:`march` without particles (no DEM): the beam alone."""
    N0 = np.empty(eta.shape[0])
    N1 = np.empty(eta.shape[0])
    c2 = 2.0 * zeta * omega
    w2 = omega**2
    for k in range(f0s.shape[0]):
        P_ext0, P_d0 = _drive(k, f0s, f1s, a0s, a1s, etad, phi_tip, gamma, c2, N0, N1)
        _beam(k, f0s, f1s, a0s, a1s, eta, etad, sc, Phi, G0, G1, c2, w2, phi_tip, phi_enc, gamma, H, total_mass,
              N0, N1, P_ext0, P_d0, out_tip, out_enc, out_acc, out_reaction, False, phi_enc)
    return 0, f0s.shape[0]


@njit(cache=True, inline="always")
def _arm(beta, ax, az):
    """``R(beta) (ax, 0, az)``: the node-to-B vector (m) of the box pitched by ``beta`` about +y
    (x and z components)."""
    c = math.cos(beta)
    s = math.sin(beta)
    return c * ax + s * az, c * az - s * ax


@njit(cache=True)
def march(f0s, f1s, a0s, a1s, eta, etad, sc, Phi, G0, G1, omega, zeta, phi_tip, phi_enc, gamma, H, m_p, grav,
          total_mass, n_sub, dem, bp, bv, br, records, out_tip, out_enc, out_acc, out_reaction, dphi_enc, arm,
          m_static, vrel2):
    """Macro steps ``k = 0 .. len(f0s) - 1`` with the point force going linearly from ``f0s[k]`` to
    ``f1s[k]`` (N) and the base acceleration from ``a0s[k]`` to ``a1s[k]`` (m/s^2) over step k.

    ``eta``, ``etad`` (modal state) and ``sc`` (slots ``T .. W_PB``: time s, base displacement m and
    velocity m/s, particle force N and its dynamic part N, drive work J, damping J, particles' work
    on the beam J, particle moment N m and its dynamic part N m) are updated in place. ``n_sub`` DEM
    substeps per macro step on the groups of arrays ``dem`` (:meth:`sim.dem.state.DemState.kernel_groups`);
    ``bp``, ``bv`` (n_sub, 3) are work arrays, ``records`` (:class:`sim.dem.kernel.Records`) the kernel's
    records: force and moment (n_sub, 3) (N, N m), contacts and ledger empty. ``br`` (n_sub, 2) turns the enclosure rotation on (module docstring; empty
    (0, 2): translation only), with the slopes ``dphi_enc`` (1/m per modal unit), B's offset ``arm``
    (2,) from the node (m) and the weight's static moment ``m_static`` (N m). Outputs per macro step,
    at its end: primary tip and enclosure displacement relative to the base (m), tip absolute
    acceleration (m/s^2), force of the structure on the base (N). ``vrel2[0]`` (m^2/s^2) is raised to
    the largest squared speed of a particle relative to the enclosure's point B seen at the macro
    steps' ends (the adaptive DEM step's measure).

    Returns (status, macro steps done): status 0, or the DEM kernel's error code at that step.
    """
    n = eta.shape[0]
    N0 = np.empty(n)
    N1 = np.empty(n)
    c2 = 2.0 * zeta * omega
    w2 = omega**2
    dt = H / n_sub
    rot = br.shape[0] > 0
    ax, az = arm[0], arm[1]
    force, moment = records.force, records.moment
    for k in range(f0s.shape[0]):
        P_ext0, P_d0 = _drive(k, f0s, f1s, a0s, a1s, etad, phi_tip, gamma, c2, N0, N1)
        # the enclosure at constant acceleration over the step, from the beam's state at its start
        Np = sc[NP]
        z_e = _dot(phi_enc, eta) + sc[GB]
        v_e = _dot(phi_enc, etad) + sc[GV]
        if rot:  # the node's height and the slope, each at its constant acceleration
            Nm = sc[NM]
            s = 0.0
            s_th = 0.0
            for i in range(n):
                dd = N0[i] + phi_enc[i] * Np + dphi_enc[i] * Nm - c2[i] * etad[i] - w2[i] * eta[i]
                s += phi_enc[i] * dd
                s_th += dphi_enc[i] * dd
            a_e = s + a0s[k]
            th = _dot(dphi_enc, eta)
            thd = _dot(dphi_enc, etad)
            for j in range(n_sub):
                t = j * dt
                beta = -(th + thd * t + 0.5 * s_th * t * t)
                beta_rate = -(thd + s_th * t)
                rx, rz = _arm(beta, ax, az)
                bp[j, 0] = rx - ax
                bp[j, 2] = z_e + v_e * t + 0.5 * a_e * t * t + (rz - az)
                bv[j, 0] = beta_rate * rz  # omega x (B - node), omega = (0, beta', 0)
                bv[j, 2] = v_e + a_e * t - beta_rate * rx
                br[j, 0] = beta
                br[j, 1] = beta_rate
        else:
            s = 0.0
            for i in range(n):
                s += phi_enc[i] * (N0[i] + phi_enc[i] * Np - c2[i] * etad[i] - w2[i] * eta[i])
            a_e = s + a0s[k]
            for j in range(n_sub):
                t = j * dt
                bp[j, 2] = z_e + v_e * t + 0.5 * a_e * t * t
                bv[j, 2] = v_e + a_e * t
        st = K.run_steps(bp, bv, br, dem[0], dem[1], dem[2], dem[3], records)
        if st != 0:
            return st, k
        vp = dem[0].v  # the particles' velocities (m/s), at the last substep's middle
        j = n_sub - 1
        vx, vz = bv[j, 0], bv[j, 2]
        for i in range(vp.shape[0]):
            q = (vp[i, 0] - vx) ** 2 + vp[i, 1] ** 2 + (vp[i, 2] - vz) ** 2
            if q > vrel2[0]:
                vrel2[0] = q
        fs = 0.0
        for j in range(n_sub):
            fs += force[j, 2]
        sc[FP] = fs / n_sub
        sc[NP] = sc[FP] + m_p * grav
        if rot:  # the moment about the node, conjugate to the slope (beta = -theta)
            ms = 0.0
            for j in range(n_sub):
                rx, rz = _arm(br[j, 0], ax, az)
                ms -= moment[j, 1] + rz * force[j, 0] - rx * force[j, 2]
            sc[MP] = ms / n_sub
            sc[NM] = sc[MP] - m_static
        _beam(k, f0s, f1s, a0s, a1s, eta, etad, sc, Phi, G0, G1, c2, w2, phi_tip, phi_enc, gamma, H, total_mass,
              N0, N1, P_ext0, P_d0, out_tip, out_enc, out_acc, out_reaction, rot, dphi_enc)
    return 0, f0s.shape[0]
