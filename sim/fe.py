"""Finite-element cross-check of :mod:`sim.beam`: Euler–Bernoulli Hermite elements.

Cubic Hermite elements with the consistent mass matrix, the rigid bodies of
the :class:`~sim.beam.SegmentedBeam` lumped at their nodes with their full
2×2 mass matrix ``[[m, S], [S, J]]``, and the clamp as a rotational spring (or
rigid).  An independent method: it shares only the input dataclasses with the
exact solution.  For a smooth mode the frequency error falls as h⁴.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import eigh

from tmpd.sim.beam import SegmentedBeam
from tmpd.sim.errors import InputError


def element_matrices(length: float, EI: float, rhoA: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of one Hermite element on (w1, θ1, w2, θ2).

    Parameters
    ----------
    length : float  Element length (m).
    EI : float  Bending stiffness (N·m²).
    rhoA : float  Mass per length (kg/m).
    """
    L = length
    k = EI / L**3 * np.array([[12, 6 * L, -12, 6 * L],
                              [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                              [-12, -6 * L, 12, -6 * L],
                              [6 * L, 2 * L**2, -6 * L, 4 * L**2]])
    m = rhoA * L / 420 * np.array([[156, 22 * L, 54, -13 * L],
                                   [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                                   [54, 13 * L, 156, -22 * L],
                                   [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])
    return k, m


def assemble(beam: SegmentedBeam, elements_per_segment: int | tuple[int, ...] = 40):
    """Global (K, M, node_x) with the clamp's constrained DOFs removed.

    DOFs are (w, θ) of every node from ``x = 0``; ``w0`` is removed, and ``θ0``
    too if the clamp is rigid.
    """
    nseg = len(beam.segments)
    ne = (elements_per_segment,) * nseg if isinstance(elements_per_segment, (int, np.integer)) else tuple(elements_per_segment)
    if len(ne) != nseg or any((not isinstance(n, (int, np.integer))) or n < 1 for n in ne):
        raise InputError(f"elements_per_segment = {elements_per_segment!r}; valid: an integer >= 1 (or one per segment)")
    n_nodes = sum(ne) + 1
    K = np.zeros((2 * n_nodes, 2 * n_nodes))
    M = np.zeros_like(K)
    xs = [0.0]
    node = 0
    for k, (seg, n) in enumerate(zip(beam.segments, ne)):
        h = seg.length / n
        ke, me = element_matrices(h, seg.EI, seg.rhoA)
        for j in range(n):
            d = np.arange(2 * node, 2 * node + 4)
            if j == 0 and k > 0 and beam.links[k - 1] > 0:
                # the element's left end sits across a rigid link from the body node: d_left = T d_node
                G = np.eye(4)
                G[0:2, 0:2] = beam.link_matrix(k - 1)
                kg, mg = G.T @ ke @ G, G.T @ me @ G
            else:
                kg, mg = ke, me
            K[np.ix_(d, d)] += kg
            M[np.ix_(d, d)] += mg
            node += 1
            xs.append(xs[-1] + h + (beam.links[k - 1] if (j == 0 and k > 0) else 0.0))
    body_nodes = np.cumsum(ne)
    for b, nd in zip(beam.bodies, body_nodes):
        d = slice(2 * nd, 2 * nd + 2)
        M[d, d] += b.matrix
    if not math.isinf(beam.clamp_stiffness):
        K[1, 1] += beam.clamp_stiffness
        keep = np.arange(1, 2 * n_nodes)
    else:
        keep = np.arange(2, 2 * n_nodes)
    return K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], np.array(xs), keep


def fe_modes(beam: SegmentedBeam, n_modes: int = 4, elements_per_segment: int | tuple[int, ...] = 40):
    """First ``n_modes`` natural frequencies (Hz) and mass-normalised DOF vectors by FE.

    Returns
    -------
    frequency : ndarray (n_modes,)  Natural frequencies (Hz).
    vectors : ndarray (n_dofs, n_modes)  Mode vectors on the kept DOFs, ``Φᵀ M Φ = I``.
    node_x : ndarray  Node positions (m).
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
        raise InputError(f"n_modes = {n_modes!r}; valid: an integer >= 1")
    K, M, xs, _ = assemble(beam, elements_per_segment)
    if n_modes > K.shape[0]:
        raise InputError(f"n_modes = {n_modes} exceeds the {K.shape[0]} FE degrees of freedom; refine the mesh")
    lam, vec = eigh(K, M, subset_by_index=[0, n_modes - 1])
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi), vec, xs
