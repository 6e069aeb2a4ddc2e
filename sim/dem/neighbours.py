"""Contact detection: linked cells + a Verlet list with a skin (paper Sec. 2.2.2).

The list is a half list in CSR form: the partners ``j > i`` of particle ``i``
are ``nbr_j[nbr_start[i]:nbr_start[i+1]]``, sorted ascending (``nbr_i`` repeats
the owner ``i`` of every entry, so the kernel walks all pairs in one flat loop), every pair with
``|x_i - x_j| < r_i + r_j + skin`` at the build.  Sorting makes the order in
which contacts are summed independent of how the list was built, so the
brute-force mode (every pair ``i < j``, never rebuilt) gives bit-identical
forces.

Rebuild rule (adaptive).  Pair distances do not depend on the frame, so the
displacement of each particle is measured since the build *relative to the
enclosure's displacement* (any common reference is rigorous:
``|d(x_i - x_j)| <= |dx_i - D| + |dx_j - D|``), which keeps a bed that moves
with the box from triggering rebuilds.  The list is rebuilt before a step
when the two largest such displacements add up to more than the skin: no
contact can then be missed.  Wall contacts are analytic and checked for every
particle at every step.

Cells are laid in enclosure coordinates (the cavity does not move relative
to them); each cell is at least ``2 r_max + skin`` wide, so partners are found
in the 27 cells around a particle's own.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


def cell_grid(length: float, width: float, height: float, min_cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Cell counts (int64[3]) and sizes (float64[3], m) covering the cavity with cells >= ``min_cell`` (m)."""
    dims = np.array([length, width, height])
    n = np.maximum(1, np.floor(dims / min_cell)).astype(np.int64)
    return n, dims / n


@njit(cache=True)
def build_verlet(x, radius, bx, by, bz, length, width, height, skin, ncell, csize,
                 cell_head, cell_next, nbr_start, nbr_j):
    """Build the Verlet half list with linked cells.

    Parameters
    ----------
    x : (n, 3) float64
        Particle positions, lab frame (m).
    radius : (n,) float64
        Radii (m).
    bx, by, bz : float
        Enclosure reference point (centre of the inner floor), lab frame (m).
    length, width, height : float
        Cavity size (m).
    skin : float
        Verlet skin (m).
    ncell : (3,) int64, csize : (3,) float64
        Cell counts and sizes (m), from :func:`cell_grid`.
    cell_head : (ncx*ncy*ncz,) int64, cell_next : (n,) int64
        Work arrays.
    nbr_start : (n+1,) int64, nbr_j : (cap,) int64
        Output list.

    Returns
    -------
    int
        Number of pairs, or -1 if ``cap`` was too small.
    """
    n = x.shape[0]
    ncx, ncy, ncz = ncell[0], ncell[1], ncell[2]
    for c in range(cell_head.shape[0]):
        cell_head[c] = -1
    for i in range(n):
        ix = int(math.floor((x[i, 0] - bx + 0.5 * length) / csize[0]))
        iy = int(math.floor((x[i, 1] - by + 0.5 * width) / csize[1]))
        iz = int(math.floor((x[i, 2] - bz) / csize[2]))
        ix = min(max(ix, 0), ncx - 1)
        iy = min(max(iy, 0), ncy - 1)
        iz = min(max(iz, 0), ncz - 1)
        c = (iz * ncy + iy) * ncx + ix
        cell_next[i] = cell_head[c]
        cell_head[c] = i
    cap = nbr_j.shape[0]
    count = 0
    for i in range(n):
        nbr_start[i] = count
        ix = int(math.floor((x[i, 0] - bx + 0.5 * length) / csize[0]))
        iy = int(math.floor((x[i, 1] - by + 0.5 * width) / csize[1]))
        iz = int(math.floor((x[i, 2] - bz) / csize[2]))
        ix = min(max(ix, 0), ncx - 1)
        iy = min(max(iy, 0), ncy - 1)
        iz = min(max(iz, 0), ncz - 1)
        xi0, xi1, xi2, ri = x[i, 0], x[i, 1], x[i, 2], radius[i]
        for dz in range(-1, 2):
            cz = iz + dz
            if cz < 0 or cz >= ncz:
                continue
            for dy in range(-1, 2):
                cy = iy + dy
                if cy < 0 or cy >= ncy:
                    continue
                for dx in range(-1, 2):
                    cx = ix + dx
                    if cx < 0 or cx >= ncx:
                        continue
                    j = cell_head[(cz * ncy + cy) * ncx + cx]
                    while j >= 0:
                        if j > i:
                            d0 = x[j, 0] - xi0
                            d1 = x[j, 1] - xi1
                            d2 = x[j, 2] - xi2
                            rc = ri + radius[j] + skin
                            if d0 * d0 + d1 * d1 + d2 * d2 < rc * rc:
                                if count >= cap:
                                    return -1
                                nbr_j[count] = j
                                count += 1
                        j = cell_next[j]
        # insertion sort of i's partners: a canonical summation order
        s = nbr_start[i]
        for a in range(s + 1, count):
            v = nbr_j[a]
            b = a - 1
            while b >= s and nbr_j[b] > v:
                nbr_j[b + 1] = nbr_j[b]
                b -= 1
            nbr_j[b + 1] = v
    nbr_start[n] = count
    return count


@njit(cache=True)
def build_all_pairs(n, nbr_start, nbr_j):
    """Brute-force mode: every pair ``i < j`` (returns the count, or -1 if ``cap`` is too small)."""
    count = 0
    if nbr_j.shape[0] < n * (n - 1) // 2:
        return -1
    for i in range(n):
        nbr_start[i] = count
        for j in range(i + 1, n):
            nbr_j[count] = j
            count += 1
    nbr_start[n] = count
    return count


#: rows of the per-pair constants ``nbr_f`` (see :func:`pair_constants`)
P_K, P_C, P_MT, P_KST, P_RS, P_OV = range(6)
N_PAIR_F = 6


@njit(cache=True)
def pair_constants(n, nbr_start, nbr_j, radius, mass, inv_mass, inv_inertia, kn_pp_coeff, alpha,
                   stick_over_dt, max_overlap, nbr_i, nbr_f):
    """Owner ``nbr_i`` of every listed pair and its constants ``nbr_f`` (rows ``P_*``, columns = pairs).

    ``P_K``: stiffness ``k = c_pp sqrt(r_i r_j / (r_i + r_j))`` (N/m^1.5); ``P_C``: dashpot
    ``alpha sqrt(m* k)`` with ``m* = m_i m_j / (m_i + m_j)``; ``P_MT``: tangential mass ``m_t`` (kg),
    ``1/m_t = 1/m_i + r_i^2/I_i + 1/m_j + r_j^2/I_j``; ``P_KST``: Coulomb cap ``(beta/dt) m_t`` (kg/s);
    ``P_RS``: contact distance ``r_i + r_j`` (m); ``P_OV``: overlap limit ``max_overlap min(r_i, r_j)`` (m).
    """
    for i in range(n):
        for a in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr_j[a]
            k = kn_pp_coeff * math.sqrt(radius[i] * radius[j] / (radius[i] + radius[j]))
            ms = mass[i] * mass[j] / (mass[i] + mass[j])
            mt = 1.0 / (inv_mass[i] + radius[i] * radius[i] * inv_inertia[i]
                        + inv_mass[j] + radius[j] * radius[j] * inv_inertia[j])
            nbr_i[a] = i
            nbr_f[P_K, a] = k
            nbr_f[P_C, a] = alpha * math.sqrt(ms * k)
            nbr_f[P_MT, a] = mt
            nbr_f[P_KST, a] = stick_over_dt * mt
            nbr_f[P_RS, a] = radius[i] + radius[j]
            nbr_f[P_OV, a] = max_overlap * min(radius[i], radius[j])


@njit(cache=True)
def transfer_history(n, old_start, old_j, old_xi, new_start, new_j, new_xi):
    """Carry tangential-spring histories of pairs present in both lists (both sorted); others start at 0."""
    for i in range(n):
        a = old_start[i]
        a_end = old_start[i + 1]
        for b in range(new_start[i], new_start[i + 1]):
            j = new_j[b]
            while a < a_end and old_j[a] < j:
                a += 1
            if a < a_end and old_j[a] == j:
                new_xi[b, 0] = old_xi[a, 0]
                new_xi[b, 1] = old_xi[a, 1]
                new_xi[b, 2] = old_xi[a, 2]
                new_xi[b, 3] = old_xi[a, 3]
            else:
                new_xi[b, 0] = 0.0
                new_xi[b, 1] = 0.0
                new_xi[b, 2] = 0.0
                new_xi[b, 3] = 0.0


def contacts_reference(x: np.ndarray, radius: np.ndarray) -> set[tuple[int, int]]:
    """All overlapping pairs ``(i, j), i < j`` by NumPy broadcasting (test reference)."""
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    rr = radius[:, None] + radius[None, :]
    i, j = np.nonzero(np.triu(d < rr, 1))
    return set(zip(i.tolist(), j.tolist()))
