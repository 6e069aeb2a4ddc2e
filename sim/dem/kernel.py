"""The compiled DEM time loop (paper Eqs. 12-21) and the stored-energy evaluation.

Frame.  Everything is integrated in the **lab frame**: the walls are analytic
planes that move with the enclosure's reference point ``B(t)`` (given at every
step) and act on the particles through the contact law with the wall's
velocity ``V(t)`` in the relative velocity.  The enclosure's acceleration
never enters (there is no inertial force), the work the walls do
``sum F_wall . V dt`` is the lab-frame work the coupled beam simulator needs
to close its own ledger, and gravity stays a constant field.  The box frame
would need the inertial force ``-m a_box`` and a conversion of its work back
to the lab frame; the list rebuild and the cells use enclosure coordinates
(see :mod:`sim.dem.neighbours`), so the lab frame costs nothing there.

Rotating walls (optional).  Given a pitch ``beta(t)`` of the box about the
lab's ``y`` axis through ``B`` (``box_rot``; lab = ``R(beta)`` box, ``R`` the
right-handed rotation about +y, so a positive ``beta`` turns the box's +x end
down), the wall contacts are evaluated in the box frame with the same contact
code: at each step every particle's box-frame position ``l = R^T (x - B)``,
angular velocity ``R^T w`` and velocity relative to the wall's material point
at the contact point ``c``, ``R^T (u - V) - omega x c`` (``omega = (0, beta', 0)``,
the wall's own velocity at ``c`` being ``V + omega x R c``).  The walls'
forces and torques are summed in the box frame and turned to the lab before
the kick; the force and moment on the enclosure (about B, at the contact
points) are returned as lab vectors; the tangential wall springs live in the
box frame (they turn with the wall).  The wall work is booked with the wall's
velocity at ``c``, so it is the work the enclosure's translation and rotation
receive.  The list, its cells and the wall candidates are built from the
box-frame positions and the rebuild test measures box-frame displacements, so
the rule below stays rigorous; a change of frame (rotation on or off) forces
a rebuild.  Gravity stays the lab's.  The fixed walls' code path is untouched
(the walls only translate when ``box_rot`` is empty); with ``beta = 0``
imposed the rotating path gives its numbers to round-off (the wall forces are
summed before they join the others).

Loop order of one step ``n -> n+1`` (leapfrog, Eqs. 20-21)::

    B, V  <- box_pos[s], box_vel[s]                  # enclosure at t_n
    if two largest box-relative displacements since build > skin: rebuild list
    wall_con[k] <- the particles touching wall k, in particle order (of those near it at the list build)
    con   <- the listed pairs (i<j) with overlap, in list order (one flat pass over the pairs)
    for pairs in con:                                # Eqs. 12-18, velocities u = v^(n-1/2) + a^(n-1) dt/2
        F_i, F_j, T_i, T_j += contact force, torques (Eq. 19)
    for walls k = x-, x+, y-, y+, floor, ceiling:    # wall velocity V; normal along a fixed axis
        for particles i in wall_con[k]: F_i, T_i += wall contact force; force, moment on the enclosure
    for particles i:
        v^(n+1/2) = v^(n-1/2) + F_i/m_i dt ;  w^(n+1/2) = w^(n-1/2) + T_i/I_i dt     # Eq. 20
        F_i <- m_i g, T_i <- 0                       # the accumulators of the next step
        ledger += particle-particle and gravity works with vbar = (v^(n-1/2) + v^(n+1/2))/2, wbar likewise
        x^(n+1) = x^n + v^(n+1/2) dt                                                # Eq. 21
        displacement since build, NaN check
    ledger += the wall contacts' works with the same vbar, wbar (walls in order, particles in order)
    outputs[s] <- force and moment of the particles on the enclosure, contact counts, ledger

Energy accounting.  ``1/2 m |v^(n+1/2)|^2 - 1/2 m |v^(n-1/2)|^2 = F^n . vbar^n dt``
holds exactly, so each force's work booked with ``vbar`` (and ``wbar`` for
torques) adds up to the change of the half-step kinetic energy to round-off.
Potential energies are evaluated at the half-step positions
``x^(n-1/2) = x^n - v^(n-1/2) dt/2`` (box at ``B + V dt/2`` of the last step),
where gravity's work is exact and the Hertz springs' is a trapezoidal rule
(second order).  The closure residual is therefore the integrator's own error.

Ledger slots (cumulative, J, except ``U_T_*``: the tangential-spring energy held now):
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit


def _drop_stale_cache() -> None:
    """Numba keys a cached function on its own file only: the compiled loop inlines the
    contact law and calls the list builders, so a change in ``contact.py`` or
    ``neighbours.py`` must discard this module's cache too (else a stale kernel runs)."""
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256(b"".join((here / f).read_bytes() for f in ("contact.py", "neighbours.py"))).hexdigest()
    cache = here / "__pycache__"
    stamp = cache / "kernel.deps.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        for f in cache.glob("kernel.*.nb[ic]"):
            f.unlink()
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # a read-only install: nothing cached can be stale there
        pass


_drop_stale_cache()

from .contact import contact_force
from .neighbours import (P_C, P_K, P_KST, P_MT, P_OV, P_RS, build_all_pairs, build_verlet, pair_constants,
                         transfer_history)

#: columns of the per-particle work array ``acc`` (see :func:`run_steps`)
N_ACC = 21


# ---------------- the kernel's arguments: named groups of arrays (numba takes them as named tuples) ----
# ``n`` particles, ``cap`` the neighbour list's capacity (pairs), ``s`` the steps of one call.


class Particles(NamedTuple):
    """The particles: state, constants and per-particle work arrays (lab frame, SI).

    Attributes
    ----------
    x : (n, 3) float64
        Centres at ``t_n`` (m).
    v, w : (n, 3) float64
        Velocities (m/s) and angular velocities (rad/s) at ``t_n - dt/2``.
    u, uw : (n, 3) float64
        Their predictions at ``t_n``, ``v + a dt/2`` (m/s) and ``w + alpha dt/2`` (rad/s), used in
        the dashpots and the friction.
    radius, mass, inv_mass : (n,) float64
        m, kg, 1/kg.
    inertia, inv_inertia : (n,) float64
        Moment of inertia about the centre (kg m^2) and its inverse (1/(kg m^2)).
    kw : (n,) float64
        Hertz wall stiffness (N/m^1.5).
    cw : (n,) float64
        Wall dashpot coefficient ``alpha sqrt(m kw)`` (kg/(s m^0.25): times ``delta^(1/4)`` and a
        velocity it is a force in N).
    mtw : (n,) float64
        Tangential mass against a wall, ``1 / (1/m + r^2/I)`` (kg).
    acc : (n, N_ACC) float64
        Work array: columns 0-2 particle-particle spring plus wall forces (N), 3-5
        particle-particle dashpot (N), 6-8 particle-particle tangential force (N), 9-11
        particle-particle torques divided by the radius (N), 12-14 wall torques (N m), 15-20
        step-mean velocities (m/s) and angular velocities (rad/s), for the wall works.
    """

    x: np.ndarray
    v: np.ndarray
    w: np.ndarray
    u: np.ndarray
    uw: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inv_mass: np.ndarray
    inertia: np.ndarray
    inv_inertia: np.ndarray
    kw: np.ndarray
    cw: np.ndarray
    mtw: np.ndarray
    acc: np.ndarray


class Neighbours(NamedTuple):
    """The particle-particle neighbour list, its cells and contact histories (:mod:`sim.dem.neighbours`).

    Attributes
    ----------
    x_build : (n, 3) float64
        Centres at the last list build (m; with rotating walls the box-frame centres).
    box_build : (3,) float64
        Enclosure point B at the last list build (m; zero with rotating walls).
    nbr_start : (n + 1,) int64
        CSR offsets: particle ``i``'s partners ``j > i`` are ``nbr_j[nbr_start[i]:nbr_start[i+1]]``.
    nbr_i, nbr_j : (cap,) int64
        Owner ``i`` and partner ``j`` of every listed pair.
    nbr_f : (N_PAIR_F, cap) float64
        Per-pair constants, rows ``P_*`` of :mod:`sim.dem.neighbours` (N/m^1.5, kg/(s m^0.25), kg, kg/s,
        m, m).
    nbr_xi : (cap, 4) float64
        Tangential spring of every listed pair (m, 3 columns) and the stiffness it was last used with
        (N/m); Mindlin only.
    old_start, old_j, old_xi : (n + 1,) int64, (cap,) int64, (cap, 4) float64
        The previous list and its histories, kept during a rebuild to carry the histories over.
    con : (cap + 2,) int64
        Work: the listed pairs in contact this step, in list order (2 longer for the look-ahead).
    con_d : (4, cap + 2) float64
        Work: their separation vectors ``x_j - x_i`` (m, rows 0-2) and squared distances (m^2, row 3).
    cell_head : (ncell.prod(),) int64, cell_next : (n,) int64
        Work: the linked cells of a build.
    ncell : (3,) int64, csize : (3,) float64
        Cell counts and sizes (m).
    """

    x_build: np.ndarray
    box_build: np.ndarray
    nbr_start: np.ndarray
    nbr_i: np.ndarray
    nbr_j: np.ndarray
    nbr_f: np.ndarray
    nbr_xi: np.ndarray
    old_start: np.ndarray
    old_j: np.ndarray
    old_xi: np.ndarray
    con: np.ndarray
    con_d: np.ndarray
    cell_head: np.ndarray
    cell_next: np.ndarray
    ncell: np.ndarray
    csize: np.ndarray


class Walls(NamedTuple):
    """The six walls (0-5: x-, x+, y-, y+, floor, ceiling): enclosure pose, contact lists, histories.

    Attributes
    ----------
    box_half : (4,) float64
        Enclosure point B (m) and pitch (rad) at ``t_n - dt/2``: ``B + V dt/2``, ``beta + beta' dt/2``
        of the last step (pitch 0 without rotation).
    wall_cand : (6, n) int64, wall_ncand : (6,) int64
        ``wall_cand[k, :wall_ncand[k]]`` the particles that can touch wall ``k`` before the next list
        build, in particle order.
    wall_con : (6, n) int64
        Work: ``wall_con[k, :cnt]`` the candidates touching wall ``k`` this step.
    wall_f : (6, 4, n) float64
        Work: their dashpot force, normal force and the two tangential forces (N), see
        :func:`_wall_contacts`.
    wall_xi : (6 n, 4) float64
        Tangential spring of particle ``i`` on wall ``k`` in row ``6 i + k`` (m, 3 columns) and the
        stiffness it was last used with (N/m); Mindlin only.
    box_frame : (5, n, 3) float64
        Work of rotating walls: :func:`_to_box_frame`'s box-frame centres (m), velocities (m/s) and
        angular velocities (rad/s).
    box_acc : (n, 15) float64
        Work of rotating walls: the wall forces (N, columns 0-2) and torques (N m, 12-14) in the box
        frame (columns as :attr:`Particles.acc`'s).
    """

    box_half: np.ndarray
    wall_cand: np.ndarray
    wall_ncand: np.ndarray
    wall_con: np.ndarray
    wall_f: np.ndarray
    wall_xi: np.ndarray
    box_frame: np.ndarray
    box_acc: np.ndarray


class Control(NamedTuple):
    """Parameters, counters and the energy ledger of a run.

    Attributes
    ----------
    fpar : (N_FPAR,) float64
        Parameters, slots ``F_*`` (SI: m, m/s^2, 1, s ...).
    ipar : (N_IPAR,) int64
        Switches, slots ``I_*`` (friction model, neighbour mode).
    counters : (N_COUNTERS,) int64
        Counters, slots ``C_*`` (steps, rebuilds, listed pairs, status ...).
    scal : (N_SCAL,) float64
        Scalars, slots ``S_*`` (start time s, displacements since the build m, ...).
    ledger : (N_LEDGER,) float64
        Cumulative energy ledger (J; ``U_T_*``: the tangential-spring energy held now).
    """

    fpar: np.ndarray
    ipar: np.ndarray
    counters: np.ndarray
    scal: np.ndarray
    ledger: np.ndarray


class Records(NamedTuple):
    """What :func:`run_steps` records per step; an array with 0 rows is not recorded.

    Attributes
    ----------
    force, moment : (s, 3) or (0, 3) float64
        Force (N) and moment about B (N m) of the particles on the enclosure, lab frame.
    contacts : (s, 4) or (0, 4) int64
        Contacts: particle-particle, floor, ceiling, side walls.
    ledger : (s, N_LEDGER) or (0, N_LEDGER) float64
        The ledger after the step (J).
    """

    force: np.ndarray
    moment: np.ndarray
    contacts: np.ndarray
    ledger: np.ndarray

# ledger slots
W_ENC_FC, W_ENC_SW, W_GRAV = 0, 1, 2
D_N_PP, D_N_FC, D_N_SW = 3, 4, 5
W_T_PP, W_T_FC, W_T_SW = 6, 7, 8
GROSS = 9
U_T_PP, U_T_FC, U_T_SW = 10, 11, 12
N_LEDGER = 13
LEDGER_NAMES = ("work_enclosure_floor_ceiling", "work_enclosure_side", "work_gravity",
                "damping_pp", "damping_floor_ceiling", "damping_side",
                "tangential_work_pp", "tangential_work_floor_ceiling", "tangential_work_side",
                "gross_wall_exchange", "tangential_spring_pp", "tangential_spring_floor_ceiling",
                "tangential_spring_side")
__doc__ += "\n".join(f"    {i:2d} ``{n}``" for i, n in enumerate(LEDGER_NAMES)) + "\n"

# fpar slots
F_L, F_W, F_H, F_GX, F_GY, F_GZ, F_MU, F_ALPHA, F_KTR, F_STICK, F_DT, F_SKIN, F_MAXOV, F_CPP = range(14)
N_FPAR = 14
# ipar slots
I_MODEL, I_MODE = 0, 1
N_IPAR = 2
# counters
C_STEPS, C_REBUILDS, C_NPAIRS, C_STATUS, C_BAD_STEP, C_BAD_PARTICLE, C_SUM_PP, C_FORCE_REBUILD, C_SUM_WALL = range(9)
C_LAST_PP = 9  # particle-particle contacts of the last step
C_FRAME = 10  # frame of the last list build: 0 lab (walls translate only), 1 box frame (rotating walls)
N_COUNTERS = 11
# scalars
S_T0, S_D1, S_D2, S_BAD_VALUE, S_SHIFT = range(5)
N_SCAL = 5
# status codes
OK, NONFINITE, OVERLAP, LIST_FULL = 0, 1, 2, 3


@njit(cache=True)
def _rebuild(x, bx, by, bz, particles, neighbours, walls, control):
    """Build the neighbour list and the wall candidates from the centres ``x`` (n, 3) (m) with the
    enclosure at ``(bx, by, bz)`` (m), carry the histories over; returns a status code."""
    radius, mass, inv_mass, inv_inertia = particles.radius, particles.mass, particles.inv_mass, particles.inv_inertia
    nb = neighbours
    x_build, box_build, nbr_start, nbr_i, nbr_j, nbr_f = (nb.x_build, nb.box_build, nb.nbr_start, nb.nbr_i,
                                                          nb.nbr_j, nb.nbr_f)
    nbr_xi, old_start, old_j, old_xi = nb.nbr_xi, nb.old_start, nb.old_j, nb.old_xi
    cell_head, cell_next, ncell, csize = nb.cell_head, nb.cell_next, nb.ncell, nb.csize
    wall_cand, wall_ncand = walls.wall_cand, walls.wall_ncand
    fpar, ipar, counters, scal = control.fpar, control.ipar, control.counters, control.scal
    n = x.shape[0]
    model = ipar[I_MODEL]
    if model == 1:
        npairs = counters[C_NPAIRS]
        for i in range(n + 1):
            old_start[i] = nbr_start[i]
        for a in range(npairs):
            old_j[a] = nbr_j[a]
            old_xi[a, 0] = nbr_xi[a, 0]
            old_xi[a, 1] = nbr_xi[a, 1]
            old_xi[a, 2] = nbr_xi[a, 2]
            old_xi[a, 3] = nbr_xi[a, 3]
    if ipar[I_MODE] == 1:
        cnt = build_all_pairs(n, nbr_start, nbr_j)
    else:
        cnt = build_verlet(x, radius, bx, by, bz, fpar[F_L], fpar[F_W], fpar[F_H], fpar[F_SKIN], ncell, csize,
                           cell_head, cell_next, nbr_start, nbr_j)
    if cnt < 0:
        return LIST_FULL
    pair_constants(n, nbr_start, nbr_j, radius, mass, inv_mass, inv_inertia, fpar[F_CPP], fpar[F_ALPHA],
                   fpar[F_STICK] / fpar[F_DT], fpar[F_MAXOV], nbr_i, nbr_f)
    # brute force is never rebuilt: every particle is a candidate for every wall
    margin = math.inf if ipar[I_MODE] == 1 else fpar[F_SKIN]
    _wall_candidates(x, radius, bx, by, bz, 0.5 * fpar[F_L], 0.5 * fpar[F_W], fpar[F_H], margin, wall_cand,
                     wall_ncand)
    if model == 1:
        if counters[C_NPAIRS] > 0 or counters[C_REBUILDS] > 0:
            transfer_history(n, old_start, old_j, old_xi, nbr_start, nbr_j, nbr_xi)
        else:
            for a in range(cnt):
                nbr_xi[a, 0] = 0.0
                nbr_xi[a, 1] = 0.0
                nbr_xi[a, 2] = 0.0
                nbr_xi[a, 3] = 0.0
    counters[C_NPAIRS] = cnt
    counters[C_REBUILDS] += 1
    counters[C_FORCE_REBUILD] = 0
    for i in range(n):
        x_build[i, 0] = x[i, 0]
        x_build[i, 1] = x[i, 1]
        x_build[i, 2] = x[i, 2]
    box_build[0] = bx
    box_build[1] = by
    box_build[2] = bz
    scal[S_D1] = 0.0
    scal[S_D2] = 0.0
    return OK


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _coulomb_cap(fn, t2, mu, kst):
    """Friction magnitude per unit slip (kg/s): ``min(mu F_n / |v_t|, kst)`` without a root or a division
    when the cap binds (``(mu F_n)^2 >= kst^2 |v_t|^2``, the sticking contacts of a resting bed); the
    same value as :func:`sim.dem.contact.coulomb_contact`'s up to the rounding at the switch."""
    mf = mu * fn
    if mf * mf >= kst * kst * t2:
        return kst
    return mf / math.sqrt(t2)


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _pp_roots(a, i, j, d0, d1, d2, dd, nbr_f):
    """(pair, i, j, unit normal i -> j, overlap delta, delta^(3/2), delta^(1/4)) of a contact with
    separation ``d`` (i -> j) and squared distance ``dd`` -- the part with the roots and the division."""
    dist = math.sqrt(dd)
    inv = 1.0 / dist
    delta = nbr_f[P_RS, a] - dist
    sd = math.sqrt(delta)
    return a, i, j, d0 * inv, d1 * inv, d2 * inv, delta, delta * sd, math.sqrt(sd)


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _pp_geometry_kept(c, con, nbr_i, nbr_j, nbr_f, con_d):
    """:func:`_pp_roots` of contact ``c`` of the compacted list, with the separation and squared
    distance the pair pass kept in ``con_d``."""
    a = np.uint64(con[c])
    return _pp_roots(a, np.uint64(nbr_i[a]), np.uint64(nbr_j[a]), con_d[0, c], con_d[1, c], con_d[2, c], con_d[3, c],
                     nbr_f)


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _pp_slip(i, j, nx, ny, nz, u, uw, radius):
    """Eq. 18: velocity of i's contact point relative to j's, ``u_i - u_j + (r_i w_i + r_j w_j) x n``."""
    ri = radius[i]
    rj = radius[j]
    s0 = ri * uw[i, 0] + rj * uw[j, 0]
    s1 = ri * uw[i, 1] + rj * uw[j, 1]
    s2 = ri * uw[i, 2] + rj * uw[j, 2]
    return (u[i, 0] - u[j, 0] + (s1 * nz - s2 * ny),
            u[i, 1] - u[j, 1] + (s2 * nx - s0 * nz),
            u[i, 2] - u[j, 2] + (s0 * ny - s1 * nx))


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _pp_normal(g, u, uw, radius, nbr_f):
    """Hertz-Tsuji normal force of a contact from :func:`_pp_geometry_kept`'s ``g`` (Eqs. 12, 16, 18):
    (pair, i, j, normal, delta, spring and dashpot parts, F_n >= 0, tangential slip velocity)."""
    a, i, j, nx, ny, nz, delta, dsd, q = g
    vx, vy, vz = _pp_slip(i, j, nx, ny, nz, u, uw, radius)
    fs = nbr_f[P_K, a] * dsd
    vn = vx * nx + vy * ny + vz * nz
    fn = max(fs + nbr_f[P_C, a] * q * vn, 0.0)  # no tension
    return a, i, j, nx, ny, nz, delta, fs, fn - fs, fn, vx - vn * nx, vy - vn * ny, vz - vn * nz


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _pp_accumulate(acc, i, j, nx, ny, nz, fs, fd, ftx, fty, ftz):
    """Add a contact's spring, dashpot and tangential forces on i (minus on j) and its torques
    divided by the radius, ``n x F_t`` on both (Eq. 19), to ``acc``."""
    e0 = fs * nx
    e1 = fs * ny
    e2 = fs * nz
    acc[i, 0] -= e0
    acc[i, 1] -= e1
    acc[i, 2] -= e2
    acc[j, 0] += e0
    acc[j, 1] += e1
    acc[j, 2] += e2
    e0 = fd * nx
    e1 = fd * ny
    e2 = fd * nz
    acc[i, 3] -= e0
    acc[i, 4] -= e1
    acc[i, 5] -= e2
    acc[j, 3] += e0
    acc[j, 4] += e1
    acc[j, 5] += e2
    acc[i, 6] += ftx
    acc[i, 7] += fty
    acc[i, 8] += ftz
    acc[j, 6] -= ftx
    acc[j, 7] -= fty
    acc[j, 8] -= ftz
    c0 = ny * ftz - nz * fty
    c1 = nz * ftx - nx * ftz
    c2 = nx * fty - ny * ftx
    acc[i, 9] += c0
    acc[i, 10] += c1
    acc[i, 11] += c2
    acc[j, 9] += c0
    acc[j, 10] += c1
    acc[j, 11] += c2


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _wall_offset(wall, half_l, half_w, height):
    """Wall ``wall`` (0-5: x-, x+, y-, y+, floor, ceiling) is at ``l_axis = sg (off - dist)`` in box
    coordinates: the distance of a centre ``l`` from it is ``off - sg l_axis``. Returns (axis, sg, off)."""
    axis = wall >> 1
    sg = 1.0 if wall & 1 else -1.0
    if axis == 0:
        off = half_l
    elif axis == 1:
        off = half_w
    else:
        off = height if wall & 1 else 0.0
    return axis, sg, off


@njit(cache=True, fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _wall_candidates(x, radius, bx, by, bz, half_l, half_w, height, margin, wall_cand, wall_ncand):
    """At a list build: ``wall_cand[k, :wall_ncand[k]]`` the particles closer than their radius plus
    ``margin`` to wall ``k`` (in particle order).  Until the next build no particle moves more than
    the skin relative to the enclosure, so with ``margin`` = skin no other particle can touch it."""
    for wall in range(6):
        axis, sg, off = _wall_offset(wall, half_l, half_w, height)
        b = bx if axis == 0 else (by if axis == 1 else bz)
        m = 0
        for i in range(x.shape[0]):
            wall_cand[wall, m] = i
            m += off - sg * (x[i, axis] - b) < radius[i] + margin
        wall_ncand[wall] = m


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _wall_list(wall, wall_cand, wall_ncand, x, radius, b, half_l, half_w, height, wall_con):
    """The candidates of wall ``wall`` that touch it now (enclosure at ``b``), in particle order, into
    ``wall_con[wall]`` (no branch per particle); returns their number."""
    axis, sg, off = _wall_offset(wall, half_l, half_w, height)
    bk = b[axis]
    m = 0
    for c in range(wall_ncand[wall]):
        i = np.uint64(wall_cand[wall, c])
        wall_con[wall, m] = i
        m += off - sg * (x[i, axis] - bk) < radius[i]
    return m


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _wall_contacts(wall, cnt, wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc,
                   b, vb, half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model):
    """The contacts of wall ``wall`` with the particles listed in ``wall_con[wall, :cnt]``.

    The normal ``n = sg e_axis`` (centre to wall) is a fixed axis, so the contact law is written in
    the frame ``(axis, p, q)`` (cyclic): the slip has no normal component, no root or division
    finds the normal.  Adds the force to ``acc[:, 0:3]``, the torque to ``acc[:, 12:15]``; keeps
    the dashpot force, normal force and tangential force ``(fd, f_axis, ft_p, ft_q)`` in ``wall_f``
    for the ledger.  Returns (status, slot, value, force on the enclosure (3), moment about B (3),
    tangential spring energy).  (Rotating walls: :func:`_all_wall_contacts_rot` calls it with
    box-frame arrays.)
    """
    axis, sg, off = _wall_offset(wall, half_l, half_w, height)
    kp = (axis + 1) % 3
    kq = (axis + 2) % 3
    fb0 = 0.0
    fb1 = 0.0
    fb2 = 0.0
    mb0 = 0.0
    mb1 = 0.0
    mb2 = 0.0
    ut_sum = 0.0
    for c in range(cnt):
        i = np.uint64(wall_con[wall, c])
        ri = radius[i]
        lk = x[i, axis] - b[axis]
        lp = x[i, kp] - b[kp]
        lq = x[i, kq] - b[kq]
        dist = off - sg * lk
        delta = ri - dist
        if delta > maxov * ri:
            return OVERLAP, c, delta / ri, fb0, fb1, fb2, mb0, mb1, mb2, ut_sum
        rsg = sg * ri
        # Eq. 18 with the wall at rest in its own frame: u - V + r w x n
        vk = u[i, axis] - vb[axis]
        vp = u[i, kp] - vb[kp] + rsg * uw[i, kq]
        vq = u[i, kq] - vb[kq] - rsg * uw[i, kp]
        if model == 0:
            sd = math.sqrt(delta)
            fs = kw[i] * delta * sd
            fn = max(fs + cw[i] * math.sqrt(sd) * (sg * vk), 0.0)
            fd = fn - fs
            f = _coulomb_cap(fn, vp * vp + vq * vq, mu, sod * mtw[i])
            ftp = -f * vp
            ftq = -f * vq
        else:
            if axis == 0:
                nx, ny, nz, vx, vy, vz = sg, 0.0, 0.0, vk, vp, vq
            elif axis == 1:
                nx, ny, nz, vx, vy, vz = 0.0, sg, 0.0, vq, vk, vp
            else:
                nx, ny, nz, vx, vy, vz = 0.0, 0.0, sg, vp, vq, vk
            fs, fd, ft0, ft1, ft2, ut = contact_force(nx, ny, nz, delta, vx, vy, vz, kw[i], cw[i], mtw[i], mu, ktr,
                                                      alpha, stick, dt, model, wall_xi, 6 * i + wall)
            fn = fs + fd
            ftp = ft1 if kp == 1 else (ft2 if kp == 2 else ft0)
            ftq = ft2 if kq == 2 else (ft0 if kq == 0 else ft1)
            ut_sum += ut
        fk = -sg * fn
        tp = -rsg * ftq
        tq = rsg * ftp
        wall_f[wall, 0, c] = fd
        wall_f[wall, 1, c] = fk
        wall_f[wall, 2, c] = ftp
        wall_f[wall, 3, c] = ftq
        # force and torque on the particle, global frame
        if axis == 0:
            f0, f1, f2 = fk, ftp, ftq
            t0, t1, t2 = 0.0, tp, tq
            p0, p1, p2 = lk + sg * dist, lp, lq
        elif axis == 1:
            f0, f1, f2 = ftq, fk, ftp
            t0, t1, t2 = tq, 0.0, tp
            p0, p1, p2 = lq, lk + sg * dist, lp
        else:
            f0, f1, f2 = ftp, ftq, fk
            t0, t1, t2 = tp, tq, 0.0
            p0, p1, p2 = lp, lq, lk + sg * dist
        acc[i, 0] += f0
        acc[i, 1] += f1
        acc[i, 2] += f2
        acc[i, 12] += t0
        acc[i, 13] += t1
        acc[i, 14] += t2
        # on the enclosure, moment about B; contact point c - B = l + dist n
        fb0 -= f0
        fb1 -= f1
        fb2 -= f2
        mb0 -= p1 * f2 - p2 * f1
        mb1 -= p2 * f0 - p0 * f2
        mb2 -= p0 * f1 - p1 * f0
    return OK, 0, 0.0, fb0, fb1, fb2, mb0, mb1, mb2, ut_sum


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _wall_powers(wall, cnt, wall_con, wall_f, radius, acc, vb):
    """Powers (W) of wall ``wall``'s contacts with the step-mean velocities ``acc[:, 15:21]``:
    dashpot, tangential (force and torque on the slip), enclosure (wall force . V)."""
    axis = wall >> 1
    sg = 1.0 if wall & 1 else -1.0
    kp = (axis + 1) % 3
    kq = (axis + 2) % 3
    e_dn = 0.0
    e_wt = 0.0
    e_enc = 0.0
    for c in range(cnt):
        i = np.uint64(wall_con[wall, c])
        rsg = sg * radius[i]
        fd = wall_f[wall, 0, c]
        fk = wall_f[wall, 1, c]
        ftp = wall_f[wall, 2, c]
        ftq = wall_f[wall, 3, c]
        rk = acc[i, 15 + axis] - vb[axis]
        rp = acc[i, 15 + kp] - vb[kp]
        rq = acc[i, 15 + kq] - vb[kq]
        e_dn -= sg * fd * rk
        e_wt += ftp * rp + ftq * rq - rsg * ftq * acc[i, 18 + kp] + rsg * ftp * acc[i, 18 + kq]
        e_enc += fk * vb[axis] + ftp * vb[kp] + ftq * vb[kq]
    return e_dn, e_wt, e_enc


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _all_wall_contacts(wcnt, wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc, b, vb,
                       half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model):
    """:func:`_wall_contacts` of the six walls in order, each with its wall number a constant.
    Returns (status, particle, value, force on the enclosure (3), moment (3), spring energy floor/ceiling, side)."""
    fb0 = 0.0
    fb1 = 0.0
    fb2 = 0.0
    mb0 = 0.0
    mb1 = 0.0
    mb2 = 0.0
    ut_fc = 0.0
    ut_sw = 0.0
    st, slot, val, g0, g1, g2, h0, h1, h2, ut = _wall_contacts(
        0, wcnt[0], wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc, b, vb,
        half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model)
    if st != OK:
        return st, wall_con[0, slot], val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw
    fb0 += g0
    fb1 += g1
    fb2 += g2
    mb0 += h0
    mb1 += h1
    mb2 += h2
    ut_sw += ut
    st, slot, val, g0, g1, g2, h0, h1, h2, ut = _wall_contacts(
        1, wcnt[1], wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc, b, vb,
        half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model)
    if st != OK:
        return st, wall_con[1, slot], val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw
    fb0 += g0
    fb1 += g1
    fb2 += g2
    mb0 += h0
    mb1 += h1
    mb2 += h2
    ut_sw += ut
    st, slot, val, g0, g1, g2, h0, h1, h2, ut = _wall_contacts(
        2, wcnt[2], wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc, b, vb,
        half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model)
    if st != OK:
        return st, wall_con[2, slot], val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw
    fb0 += g0
    fb1 += g1
    fb2 += g2
    mb0 += h0
    mb1 += h1
    mb2 += h2
    ut_sw += ut
    st, slot, val, g0, g1, g2, h0, h1, h2, ut = _wall_contacts(
        3, wcnt[3], wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc, b, vb,
        half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model)
    if st != OK:
        return st, wall_con[3, slot], val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw
    fb0 += g0
    fb1 += g1
    fb2 += g2
    mb0 += h0
    mb1 += h1
    mb2 += h2
    ut_sw += ut
    st, slot, val, g0, g1, g2, h0, h1, h2, ut = _wall_contacts(
        4, wcnt[4], wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc, b, vb,
        half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model)
    if st != OK:
        return st, wall_con[4, slot], val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw
    fb0 += g0
    fb1 += g1
    fb2 += g2
    mb0 += h0
    mb1 += h1
    mb2 += h2
    ut_fc += ut
    st, slot, val, g0, g1, g2, h0, h1, h2, ut = _wall_contacts(
        5, wcnt[5], wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc, b, vb,
        half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model)
    if st != OK:
        return st, wall_con[5, slot], val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw
    fb0 += g0
    fb1 += g1
    fb2 += g2
    mb0 += h0
    mb1 += h1
    mb2 += h2
    ut_fc += ut
    return OK, 0, 0.0, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _all_wall_powers(wcnt, wall_con, wall_f, radius, acc, vb):
    """:func:`_wall_powers` of the six walls in order: (dashpot, tangential, enclosure) powers of the
    floor and ceiling, then of the side walls (W)."""
    e_dn_fc = 0.0
    e_wt_fc = 0.0
    e_enc_fc = 0.0
    e_dn_sw = 0.0
    e_wt_sw = 0.0
    e_enc_sw = 0.0
    e_dn, e_wt, e_enc = _wall_powers(0, wcnt[0], wall_con, wall_f, radius, acc, vb)
    e_dn_sw += e_dn
    e_wt_sw += e_wt
    e_enc_sw += e_enc
    e_dn, e_wt, e_enc = _wall_powers(1, wcnt[1], wall_con, wall_f, radius, acc, vb)
    e_dn_sw += e_dn
    e_wt_sw += e_wt
    e_enc_sw += e_enc
    e_dn, e_wt, e_enc = _wall_powers(2, wcnt[2], wall_con, wall_f, radius, acc, vb)
    e_dn_sw += e_dn
    e_wt_sw += e_wt
    e_enc_sw += e_enc
    e_dn, e_wt, e_enc = _wall_powers(3, wcnt[3], wall_con, wall_f, radius, acc, vb)
    e_dn_sw += e_dn
    e_wt_sw += e_wt
    e_enc_sw += e_enc
    e_dn, e_wt, e_enc = _wall_powers(4, wcnt[4], wall_con, wall_f, radius, acc, vb)
    e_dn_fc += e_dn
    e_wt_fc += e_wt
    e_enc_fc += e_enc
    e_dn, e_wt, e_enc = _wall_powers(5, wcnt[5], wall_con, wall_f, radius, acc, vb)
    e_dn_fc += e_dn
    e_wt_fc += e_wt
    e_enc_fc += e_enc
    return e_dn_fc, e_wt_fc, e_enc_fc, e_dn_sw, e_wt_sw, e_enc_sw


@njit(cache=True, inline="always")
def _cyclic(axis, a0, a1, a2):
    """Components ``(a_axis, a_p, a_q)`` of a vector in the frame ``(axis, p, q)`` (cyclic)."""
    if axis == 0:
        return a0, a1, a2
    if axis == 1:
        return a1, a2, a0
    return a2, a0, a1


@njit(cache=True, fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _wall_powers_rot(wcnt, wall_con, wall_f, radius, acc, xr, half_l, half_w, height, cr, sr, vb, om):
    """:func:`_all_wall_powers` with rotating walls: the step-mean velocities ``acc[:, 15:21]`` turned
    to the box frame (``R^T``; ``cr, sr`` the pitch's cosine and sine) and the wall's velocity taken at
    the contact point ``c`` on the wall (from the box-frame centres ``xr`` at the step's start):
    ``R^T V + omega x c``, ``V = vb`` (m/s, lab) the velocity of B, ``omega = (0, om, 0)`` (rad/s)."""
    V0 = cr * vb[0] - sr * vb[2]
    V1 = vb[1]
    V2 = sr * vb[0] + cr * vb[2]
    e_dn_fc = 0.0
    e_wt_fc = 0.0
    e_enc_fc = 0.0
    e_dn_sw = 0.0
    e_wt_sw = 0.0
    e_enc_sw = 0.0
    for wall in range(6):
        axis, sg, off = _wall_offset(wall, half_l, half_w, height)
        e_dn = 0.0
        e_wt = 0.0
        e_enc = 0.0
        for c in range(wcnt[wall]):
            i = wall_con[wall, c]
            rsg = sg * radius[i]
            fd = wall_f[wall, 0, c]
            fk = wall_f[wall, 1, c]
            ftp = wall_f[wall, 2, c]
            ftq = wall_f[wall, 3, c]
            cx = sg * off if axis == 0 else xr[i, 0]
            cz = sg * off if axis == 2 else xr[i, 2]
            Wk, Wp, Wq = _cyclic(axis, V0 + om * cz, V1, V2 - om * cx)
            a0 = acc[i, 15]
            a2 = acc[i, 17]
            rk, rp, rq = _cyclic(axis, cr * a0 - sr * a2, acc[i, 16], sr * a0 + cr * a2)
            g0 = acc[i, 18]
            g2 = acc[i, 20]
            wk, wp, wq = _cyclic(axis, cr * g0 - sr * g2, acc[i, 19], sr * g0 + cr * g2)
            rk -= Wk
            rp -= Wp
            rq -= Wq
            e_dn -= sg * fd * rk
            e_wt += ftp * rp + ftq * rq - rsg * ftq * wp + rsg * ftp * wq
            e_enc += fk * Wk + ftp * Wp + ftq * Wq
        if wall < 4:
            e_dn_sw += e_dn
            e_wt_sw += e_wt
            e_enc_sw += e_enc
        else:
            e_dn_fc += e_dn
            e_wt_fc += e_wt
            e_enc_fc += e_enc
    return e_dn_fc, e_wt_fc, e_enc_fc, e_dn_sw, e_wt_sw, e_enc_sw


@njit(cache=True, fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _to_box_frame(x, u, uw, b, vb, cr, sr, om, box_frame):
    """The box-frame arrays of rotating walls, ``box_frame`` (5, n, 3): [0] the centres
    ``l = R^T (x - b)`` (m); [1], [2], [3] the velocities ``R^T (u - vb)`` relative to the wall's
    motion (m/s) for the y walls, the x walls and the floor and ceiling: each less ``omega x c`` at
    the contact point ``c``, its parts that vary with the particle (the constant parts, ``omega x``
    the wall's own offset, are the walls' velocities of :func:`_all_wall_contacts_rot`); [4] the
    angular velocities ``R^T uw`` (rad/s). ``R`` is the pitch about y (cosine ``cr``, sine ``sr``),
    ``omega = (0, om, 0)`` (rad/s)."""
    for i in range(x.shape[0]):
        l0 = x[i, 0] - b[0]
        l2 = x[i, 2] - b[2]
        p0 = cr * l0 - sr * l2
        p2 = sr * l0 + cr * l2
        box_frame[0, i, 0] = p0
        box_frame[0, i, 1] = x[i, 1] - b[1]
        box_frame[0, i, 2] = p2
        d0 = u[i, 0] - vb[0]
        d2 = u[i, 2] - vb[2]
        q0 = cr * d0 - sr * d2
        q1 = u[i, 1] - vb[1]
        q2 = sr * d0 + cr * d2
        qx = q0 - om * p2  # omega x c = (om c_z, 0, -om c_x)
        qz = q2 + om * p0
        box_frame[1, i, 0] = qx  # y walls: c_x, c_z are the centre's
        box_frame[1, i, 1] = q1
        box_frame[1, i, 2] = qz
        box_frame[2, i, 0] = qx  # x walls: c_z is the centre's, c_x the wall's
        box_frame[2, i, 1] = q1
        box_frame[2, i, 2] = q2
        box_frame[3, i, 0] = q0  # floor, ceiling: c_x is the centre's, c_z the wall's
        box_frame[3, i, 1] = q1
        box_frame[3, i, 2] = qz
        box_frame[4, i, 0] = cr * uw[i, 0] - sr * uw[i, 2]
        box_frame[4, i, 1] = uw[i, 1]
        box_frame[4, i, 2] = sr * uw[i, 0] + cr * uw[i, 2]


@njit(cache=True, fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def _all_wall_contacts_rot(wcnt, wall_con, wall_f, box_frame, radius, kw, cw, mtw, wall_xi, box_acc,
                           half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model, om):
    """:func:`_all_wall_contacts` with rotating walls, all in the box frame (:func:`_to_box_frame`'s
    arrays, B at the origin): each wall with its velocity arrays and the constant part of its
    velocity at the contact, ``omega x`` its own offset (``om`` the pitch rate, rad/s). The forces and
    torques on the particles go to ``box_acc`` (box frame), the force and moment on the enclosure
    are box-frame. Returns what :func:`_all_wall_contacts` does."""
    zero3 = np.zeros(3)
    vb = np.zeros(3)
    xr = box_frame[0]
    wr = box_frame[4]
    fb0 = 0.0
    fb1 = 0.0
    fb2 = 0.0
    mb0 = 0.0
    mb1 = 0.0
    mb2 = 0.0
    ut_fc = 0.0
    ut_sw = 0.0
    for wall in range(6):
        axis, sg, off = _wall_offset(wall, half_l, half_w, height)
        vb[0] = om * sg * off if axis == 2 else 0.0
        vb[2] = -om * sg * off if axis == 0 else 0.0
        ur = box_frame[2] if axis == 0 else (box_frame[1] if axis == 1 else box_frame[3])
        st, slot, val, g0, g1, g2, h0, h1, h2, ut = _wall_contacts(
            wall, wcnt[wall], wall_con, wall_f, xr, ur, wr, radius, kw, cw, mtw, wall_xi, box_acc, zero3, vb,
            half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model)
        if st != OK:
            return st, wall_con[wall, slot], val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw
        fb0 += g0
        fb1 += g1
        fb2 += g2
        mb0 += h0
        mb1 += h1
        mb2 += h2
        if wall < 4:
            ut_sw += ut
        else:
            ut_fc += ut
    return OK, 0, 0.0, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw


@njit(cache=True, fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def run_steps(box_pos, box_vel, box_rot, particles, neighbours, walls, control, records):
    """Advance the particles by ``box_pos.shape[0]`` steps; return a status code (0 = ok).

    Parameters
    ----------
    box_pos, box_vel : (s, 3) float64
        Enclosure reference point (centre of the inner floor) and its velocity at each
        step's start time ``t_n`` (m, m/s), lab frame.
    box_rot : (s, 2) or (0, 2) float64
        The box's pitch ``beta`` about the lab's y axis through B (rad; lab = R(beta) box, +x end
        down for beta > 0) and its rate (rad/s) at each step's start: rotating walls (module
        docstring); empty: the walls only translate (the fixed-axis code path).
    particles : Particles
        Positions at ``t_n`` and velocities at ``t_n - dt/2``, updated; ``u, uw`` the velocity
        predictions at ``t_n``, ``acc`` the force accumulators (updated).
    neighbours : Neighbours
        Neighbour list, its cells and histories; rebuilt when the displacements since the build
        (relative to the enclosure; with rotating walls in the box frame) exceed the skin.
    walls : Walls
        Wall candidates and contacts, histories, rotating walls' work arrays; ``box_half`` set to
        ``B + V dt/2``, ``beta + beta' dt/2`` (0 without rotation) after each step.
    control : Control
        Parameters (slots ``F_*``, ``I_*`` of this module; SI); counters, scalars and the cumulative
        energy ledger (J), updated.
    records : Records
        Per step force (N) and moment about ``B`` (N m) of the particles on the enclosure, contact
        counts and the ledger (J), each only if its array has ``s`` rows.
    """
    x, v, w, u, uw = particles.x, particles.v, particles.w, particles.u, particles.uw
    radius, mass, inv_mass, inv_inertia = particles.radius, particles.mass, particles.inv_mass, particles.inv_inertia
    kw, cw, mtw, acc = particles.kw, particles.cw, particles.mtw, particles.acc
    x_build, box_build = neighbours.x_build, neighbours.box_build
    nbr_i, nbr_j, nbr_f, nbr_xi = neighbours.nbr_i, neighbours.nbr_j, neighbours.nbr_f, neighbours.nbr_xi
    con, con_d = neighbours.con, neighbours.con_d
    box_half, wall_cand, wall_ncand, wall_con = walls.box_half, walls.wall_cand, walls.wall_ncand, walls.wall_con
    wall_f, wall_xi, box_frame, box_acc = walls.wall_f, walls.wall_xi, walls.box_frame, walls.box_acc
    fpar, ipar, counters, scal, ledger = control.fpar, control.ipar, control.counters, control.scal, control.ledger
    out_force, out_moment, out_contacts, out_ledger = records.force, records.moment, records.contacts, records.ledger
    n = x.shape[0]
    nsteps = box_pos.shape[0]
    half_l = 0.5 * fpar[F_L]
    half_w = 0.5 * fpar[F_W]
    height = fpar[F_H]
    gx, gy, gz = fpar[F_GX], fpar[F_GY], fpar[F_GZ]
    mu, alpha, ktr, stick = fpar[F_MU], fpar[F_ALPHA], fpar[F_KTR], fpar[F_STICK]
    dt = fpar[F_DT]
    hdt = 0.5 * dt
    sod = stick / dt
    shift = scal[S_SHIFT]
    skin = fpar[F_SKIN]
    maxov = fpar[F_MAXOV]
    model = ipar[I_MODEL]
    verlet = ipar[I_MODE] == 0
    rec_f = out_force.shape[0] > 0
    rec_m = out_moment.shape[0] > 0
    rec_c = out_contacts.shape[0] > 0
    rec_l = out_ledger.shape[0] > 0
    bvec = np.zeros(3)
    vbox = np.zeros(3)
    zero3 = np.zeros(3)
    wcnt = np.zeros(6, np.int64)
    rot = box_rot.shape[0] > 0
    frame = 1 if rot else 0
    xr = box_frame[0]
    cr = 1.0
    sr = 0.0
    om = 0.0
    # the centres and box the wall lists use: the lab's, or the box frame's (box at the origin)
    xw, bw = (xr, zero3) if rot else (x, bvec)

    for i in range(n):  # accumulators of the first step (the kick resets them for the next)
        acc[i, 0] = mass[i] * gx
        acc[i, 1] = mass[i] * gy
        acc[i, 2] = mass[i] * gz
        for q in range(3, 15):
            acc[i, q] = 0.0
    for s in range(nsteps):
        b0 = box_pos[s, 0]
        b1 = box_pos[s, 1]
        b2 = box_pos[s, 2]
        v0b = box_vel[s, 0]
        v1b = box_vel[s, 1]
        v2b = box_vel[s, 2]
        bvec[0] = b0
        bvec[1] = b1
        bvec[2] = b2
        vbox[0] = v0b
        vbox[1] = v1b
        vbox[2] = v2b
        if rot:
            om = box_rot[s, 1]
            cr = math.cos(box_rot[s, 0])
            sr = math.sin(box_rot[s, 0])
            _to_box_frame(x, u, uw, bvec, vbox, cr, sr, om, box_frame)
        if (counters[C_FORCE_REBUILD] != 0 or counters[C_FRAME] != frame
                or (verlet and scal[S_D1] + scal[S_D2] > skin)):
            if rot:  # list, cells and wall candidates from the box-frame centres, the box at the origin
                st = _rebuild(xr, 0.0, 0.0, 0.0, particles, neighbours, walls, control)
            else:
                st = _rebuild(x, b0, b1, b2, particles, neighbours, walls, control)
            counters[C_FRAME] = frame
            if st != OK:
                counters[C_STATUS] = st
                counters[C_BAD_STEP] = counters[C_STEPS]
                return st

        # the particles touching each wall (of those near it at the list build), in particle order
        wcnt[0] = _wall_list(0, wall_cand, wall_ncand, xw, radius, bw, half_l, half_w, height, wall_con)
        wcnt[1] = _wall_list(1, wall_cand, wall_ncand, xw, radius, bw, half_l, half_w, height, wall_con)
        wcnt[2] = _wall_list(2, wall_cand, wall_ncand, xw, radius, bw, half_l, half_w, height, wall_con)
        wcnt[3] = _wall_list(3, wall_cand, wall_ncand, xw, radius, bw, half_l, half_w, height, wall_con)
        wcnt[4] = _wall_list(4, wall_cand, wall_ncand, xw, radius, bw, half_l, half_w, height, wall_con)
        wcnt[5] = _wall_list(5, wall_cand, wall_ncand, xw, radius, bw, half_l, half_w, height, wall_con)
        if model == 1:  # a tangential spring that separated from its wall starts from zero next time
            for i in range(n):
                l0 = xw[i, 0] - bw[0]
                l1 = xw[i, 1] - bw[1]
                l2 = xw[i, 2] - bw[2]
                for wall in range(6):
                    axis, sg, off = _wall_offset(wall, half_l, half_w, height)
                    lk = l0 if axis == 0 else (l1 if axis == 1 else l2)
                    hrow = 6 * i + wall
                    if not (off - sg * lk < radius[i]) and wall_xi[hrow, 3] != 0.0:
                        wall_xi[hrow, 0] = 0.0
                        wall_xi[hrow, 1] = 0.0
                        wall_xi[hrow, 2] = 0.0
                        wall_xi[hrow, 3] = 0.0

        # ---------------- particle-particle contacts ----------------
        # (1) the listed pairs that overlap, in list order (one flat loop, no branch per pair), and
        # their separations and squared distances (con_d): in a dense bed (the last step had at least
        # one contact per particle) kept by the pass itself, else computed after it for the few
        # contacts (the same numbers either way).
        npairs = counters[C_NPAIRS]
        keep = counters[C_LAST_PP] >= n
        nc = 0
        if keep:
            for a in range(npairs):
                i = np.uint64(nbr_i[a])
                j = np.uint64(nbr_j[a])
                d0 = x[j, 0] - x[i, 0]
                d1 = x[j, 1] - x[i, 1]
                d2 = x[j, 2] - x[i, 2]
                rs = nbr_f[P_RS, a]
                dd = d0 * d0 + d1 * d1 + d2 * d2
                con[nc] = a
                con_d[0, nc] = d0
                con_d[1, nc] = d1
                con_d[2, nc] = d2
                con_d[3, nc] = dd
                nc += not (dd >= rs * rs)
        else:
            for a in range(npairs):
                i = np.uint64(nbr_i[a])
                j = np.uint64(nbr_j[a])
                d0 = x[j, 0] - x[i, 0]
                d1 = x[j, 1] - x[i, 1]
                d2 = x[j, 2] - x[i, 2]
                rs = nbr_f[P_RS, a]
                con[nc] = a
                nc += not (d0 * d0 + d1 * d1 + d2 * d2 >= rs * rs)
            for c in range(nc):
                a = np.uint64(con[c])
                i = np.uint64(nbr_i[a])
                j = np.uint64(nbr_j[a])
                d0 = x[j, 0] - x[i, 0]
                d1 = x[j, 1] - x[i, 1]
                d2 = x[j, 2] - x[i, 2]
                con_d[0, c] = d0
                con_d[1, c] = d1
                con_d[2, c] = d2
                con_d[3, c] = d0 * d0 + d1 * d1 + d2 * d2
        counters[C_LAST_PP] = nc
        n_pp = nc
        ut_pp = 0.0
        # (2) their contact law (Eqs. 12-18), in that order
        if model == 0 and nc > 0:
            # Software-pipelined over three contacts: the geometry (the roots) of contact c + 2 and
            # the normal force of contact c + 1 are computed alongside the friction and the
            # accumulation of contact c, so their long dependency chains overlap.
            con[nc] = con[nc - 1]  # the look-ahead past the last contact reads a valid one
            con[nc + 1] = con[nc - 1]
            for r in range(4):
                con_d[r, nc] = con_d[r, nc - 1]
                con_d[r, nc + 1] = con_d[r, nc - 1]
            g = _pp_geometry_kept(0, con, nbr_i, nbr_j, nbr_f, con_d)
            h = _pp_normal(g, u, uw, radius, nbr_f)
            g = _pp_geometry_kept(1, con, nbr_i, nbr_j, nbr_f, con_d)
            for c in range(nc):
                a, i, j, nx, ny, nz, delta, fs, fd, fn, tx, ty, tz = h
                h = _pp_normal(g, u, uw, radius, nbr_f)
                g = _pp_geometry_kept(c + 2, con, nbr_i, nbr_j, nbr_f, con_d)
                if delta > nbr_f[P_OV, a]:
                    counters[C_STATUS] = OVERLAP
                    counters[C_BAD_STEP] = counters[C_STEPS]
                    counters[C_BAD_PARTICLE] = i
                    scal[S_BAD_VALUE] = delta / min(radius[i], radius[j])
                    return OVERLAP
                f = _coulomb_cap(fn, tx * tx + ty * ty + tz * tz, mu, nbr_f[P_KST, a])
                _pp_accumulate(acc, i, j, nx, ny, nz, fs, fd, -f * tx, -f * ty, -f * tz)
        elif model == 1:
            c = 0
            for a in range(npairs):  # a tangential spring that separated starts from zero next time
                if c < nc and con[c] == a:
                    c += 1
                elif nbr_xi[a, 3] != 0.0:
                    nbr_xi[a, 0] = 0.0
                    nbr_xi[a, 1] = 0.0
                    nbr_xi[a, 2] = 0.0
                    nbr_xi[a, 3] = 0.0
            for c in range(nc):
                a, i, j, nx, ny, nz, delta, dsd, q = _pp_geometry_kept(c, con, nbr_i, nbr_j, nbr_f, con_d)
                if delta > nbr_f[P_OV, a]:
                    counters[C_STATUS] = OVERLAP
                    counters[C_BAD_STEP] = counters[C_STEPS]
                    counters[C_BAD_PARTICLE] = i
                    scal[S_BAD_VALUE] = delta / min(radius[i], radius[j])
                    return OVERLAP
                vx, vy, vz = _pp_slip(i, j, nx, ny, nz, u, uw, radius)
                fs, fd, ftx, fty, ftz, ut = contact_force(nx, ny, nz, delta, vx, vy, vz, nbr_f[P_K, a],
                                                          nbr_f[P_C, a], nbr_f[P_MT, a], mu, ktr, alpha, stick,
                                                          dt, model, nbr_xi, a)
                ut_pp += ut
                _pp_accumulate(acc, i, j, nx, ny, nz, fs, fd, ftx, fty, ftz)

        # ---------------- wall contacts (six analytic planes, Eqs. 12-18) ----------------
        if rot:
            st, bad, val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw = _all_wall_contacts_rot(
                wcnt, wall_con, wall_f, box_frame, radius, kw, cw, mtw, wall_xi, box_acc,
                half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model, om)
            # the wall forces and torques to the lab: x = c x_b + s z_b, z = c z_b - s x_b
            for i in range(n):
                for q in (0, 12):
                    a0 = box_acc[i, q]
                    a2 = box_acc[i, q + 2]
                    acc[i, q] += cr * a0 + sr * a2
                    acc[i, q + 1] += box_acc[i, q + 1]
                    acc[i, q + 2] += cr * a2 - sr * a0
                    box_acc[i, q] = 0.0
                    box_acc[i, q + 1] = 0.0
                    box_acc[i, q + 2] = 0.0
        else:
            st, bad, val, fb0, fb1, fb2, mb0, mb1, mb2, ut_fc, ut_sw = _all_wall_contacts(
                wcnt, wall_con, wall_f, x, u, uw, radius, kw, cw, mtw, wall_xi, acc, bvec, vbox,
                half_l, half_w, height, mu, ktr, alpha, stick, sod, dt, maxov, model)
        if st != OK:
            counters[C_STATUS] = st
            counters[C_BAD_STEP] = counters[C_STEPS]
            counters[C_BAD_PARTICLE] = bad
            scal[S_BAD_VALUE] = val
            return st
        if rot:  # the force and moment on the enclosure as lab vectors
            fb0, fb2 = cr * fb0 + sr * fb2, cr * fb2 - sr * fb0
            mb0, mb2 = cr * mb0 + sr * mb2, cr * mb2 - sr * mb0
        n_floor = wcnt[4]
        n_ceil = wcnt[5]
        n_side = wcnt[0] + wcnt[1] + wcnt[2] + wcnt[3]

        # ---------------- kick, ledger, drift (one pass per particle) ----------------
        e_grav = 0.0
        e_dn_pp = 0.0
        e_wt_pp = 0.0
        d1max = 0.0
        d2max = 0.0
        db0 = b0 - box_build[0]
        db1 = b1 - box_build[1]
        db2 = b2 - box_build[2]
        for i in range(n):
            ri = radius[i]
            # kick (Eq. 20): particle-particle and wall forces, gravity
            im = inv_mass[i]
            ii = inv_inertia[i]
            fs0 = acc[i, 0]
            fs1 = acc[i, 1]
            fs2 = acc[i, 2]
            fd0 = acc[i, 3]
            fd1 = acc[i, 4]
            fd2 = acc[i, 5]
            ft0 = acc[i, 6]
            ft1 = acc[i, 7]
            ft2 = acc[i, 8]
            tp0 = ri * acc[i, 9]
            tp1 = ri * acc[i, 10]
            tp2 = ri * acc[i, 11]
            al0 = (tp0 + acc[i, 12]) * ii
            al1 = (tp1 + acc[i, 13]) * ii
            al2 = (tp2 + acc[i, 14]) * ii
            mi = mass[i]
            acc[i, 0] = mi * gx  # the accumulators of the next step
            acc[i, 1] = mi * gy
            acc[i, 2] = mi * gz
            for q in range(3, 15):
                acc[i, q] = 0.0
            a0 = (fs0 + fd0 + ft0) * im
            a1 = (fs1 + fd1 + ft1) * im
            a2 = (fs2 + fd2 + ft2) * im
            vo0 = v[i, 0]
            vo1 = v[i, 1]
            vo2 = v[i, 2]
            wo0 = w[i, 0]
            wo1 = w[i, 1]
            wo2 = w[i, 2]
            if shift != 0.0:  # the step changed (DemState.set_time_step): the velocities to t - dt/2
                vo0 += a0 * shift
                vo1 += a1 * shift
                vo2 += a2 * shift
                wo0 += al0 * shift
                wo1 += al1 * shift
                wo2 += al2 * shift
            vn0 = vo0 + a0 * dt
            vn1 = vo1 + a1 * dt
            vn2 = vo2 + a2 * dt
            wn0 = wo0 + al0 * dt
            wn1 = wo1 + al1 * dt
            wn2 = wo2 + al2 * dt
            vb0 = vo0 + a0 * hdt
            vb1 = vo1 + a1 * hdt
            vb2 = vo2 + a2 * hdt
            wb0 = wo0 + al0 * hdt
            wb1 = wo1 + al1 * hdt
            wb2 = wo2 + al2 * hdt
            # ledger: powers with the mean velocities (the walls' below, from these)
            e_grav += mi * (gx * vb0 + gy * vb1 + gz * vb2)
            e_dn_pp += fd0 * vb0 + fd1 * vb1 + fd2 * vb2
            e_wt_pp += (ft0 * vb0 + ft1 * vb1 + ft2 * vb2
                        + tp0 * wb0 + tp1 * wb1 + tp2 * wb2)
            acc[i, 15] = vb0
            acc[i, 16] = vb1
            acc[i, 17] = vb2
            acc[i, 18] = wb0
            acc[i, 19] = wb1
            acc[i, 20] = wb2
            v[i, 0] = vn0
            v[i, 1] = vn1
            v[i, 2] = vn2
            w[i, 0] = wn0
            w[i, 1] = wn1
            w[i, 2] = wn2
            u[i, 0] = vn0 + a0 * hdt
            u[i, 1] = vn1 + a1 * hdt
            u[i, 2] = vn2 + a2 * hdt
            uw[i, 0] = wn0 + al0 * hdt
            uw[i, 1] = wn1 + al1 * hdt
            uw[i, 2] = wn2 + al2 * hdt
            # drift (Eq. 21)
            xn0 = x[i, 0] + vn0 * dt
            xn1 = x[i, 1] + vn1 * dt
            xn2 = x[i, 2] + vn2 * dt
            x[i, 0] = xn0
            x[i, 1] = xn1
            x[i, 2] = xn2
            e0 = xn0 - x_build[i, 0] - db0
            e1 = xn1 - x_build[i, 1] - db1
            e2 = xn2 - x_build[i, 2] - db2
            dsq = e0 * e0 + e1 * e1 + e2 * e2
            # a NaN or infinity in x or v (x^(n+1) = x^n + v dt carries v's) makes the squared
            # displacement non-finite, one in w the sum; so does a displacement above 1e150 m
            chk = dsq + ((wn0 + wn1) + wn2)
            if not (abs(chk) < 1e300):
                counters[C_STATUS] = NONFINITE
                counters[C_BAD_STEP] = counters[C_STEPS]
                counters[C_BAD_PARTICLE] = i
                scal[S_BAD_VALUE] = chk
                return NONFINITE
            if dsq > d2max:
                if dsq > d1max:
                    d2max = d1max
                    d1max = dsq
                else:
                    d2max = dsq
        if rot:
            # displacements since the build in the box frame (x_build holds box-frame centres)
            d1max = 0.0
            d2max = 0.0
            for i in range(n):
                l0 = x[i, 0] - b0
                l2 = x[i, 2] - b2
                e0 = cr * l0 - sr * l2 - x_build[i, 0]
                e1 = x[i, 1] - b1 - x_build[i, 1]
                e2 = sr * l0 + cr * l2 - x_build[i, 2]
                dsq = e0 * e0 + e1 * e1 + e2 * e2
                if dsq > d2max:
                    if dsq > d1max:
                        d2max = d1max
                        d1max = dsq
                    else:
                        d2max = dsq
            e_dn_fc, e_wt_fc, e_enc_fc, e_dn_sw, e_wt_sw, e_enc_sw = _wall_powers_rot(
                wcnt, wall_con, wall_f, radius, acc, xr, half_l, half_w, height, cr, sr, vbox, om)
        else:
            e_dn_fc, e_wt_fc, e_enc_fc, e_dn_sw, e_wt_sw, e_enc_sw = _all_wall_powers(wcnt, wall_con, wall_f,
                                                                                       radius, acc, vbox)

        shift = 0.0
        scal[S_SHIFT] = 0.0
        p_wall = e_enc_fc + e_enc_sw
        ledger[W_ENC_FC] += e_enc_fc * dt
        ledger[W_ENC_SW] += e_enc_sw * dt
        ledger[W_GRAV] += e_grav * dt
        ledger[D_N_PP] -= e_dn_pp * dt
        ledger[D_N_FC] -= e_dn_fc * dt
        ledger[D_N_SW] -= e_dn_sw * dt
        ledger[W_T_PP] += e_wt_pp * dt
        ledger[W_T_FC] += e_wt_fc * dt
        ledger[W_T_SW] += e_wt_sw * dt
        ledger[GROSS] += abs(p_wall) * dt
        ledger[U_T_PP] = ut_pp
        ledger[U_T_FC] = ut_fc
        ledger[U_T_SW] = ut_sw
        scal[S_D1] = math.sqrt(d1max)
        scal[S_D2] = math.sqrt(d2max)
        box_half[0] = b0 + v0b * hdt
        box_half[1] = b1 + v1b * hdt
        box_half[2] = b2 + v2b * hdt
        box_half[3] = box_rot[s, 0] + om * hdt if rot else 0.0
        counters[C_STEPS] += 1
        counters[C_SUM_PP] += n_pp
        counters[C_SUM_WALL] += n_floor + n_ceil + n_side
        if rec_f:
            out_force[s, 0] = fb0
            out_force[s, 1] = fb1
            out_force[s, 2] = fb2
        if rec_m:
            out_moment[s, 0] = mb0
            out_moment[s, 1] = mb1
            out_moment[s, 2] = mb2
        if rec_c:
            out_contacts[s, 0] = n_pp
            out_contacts[s, 1] = n_floor
            out_contacts[s, 2] = n_ceil
            out_contacts[s, 3] = n_side
        if rec_l:
            for q in range(N_LEDGER):
                out_ledger[s, q] = ledger[q]
    return OK


@njit(cache=True)
def stored_energy(particles, fpar, box_half, out):
    """Stored energies (J) of ``particles`` (:class:`Particles`) at the half-step positions
    ``x - v dt/2``, box at ``box_half`` (B (m) and pitch (rad), see :class:`Walls`), with the
    parameters ``fpar`` (:class:`Control`'s, or a copy with another step).

    ``out`` (6,): translational and rotational kinetic energy (half-step
    velocities), gravitational potential ``-m g . x``, Hertz elastic energy
    ``2/5 k delta^(5/2)`` of particle-particle, floor/ceiling and side-wall
    contacts.  Pairs are found by brute force (O(n^2), about 30 us for 210
    particles), independent of the list.
    """
    x, v, w, radius, mass = particles.x, particles.v, particles.w, particles.radius, particles.mass
    inertia, kw = particles.inertia, particles.kw
    n = x.shape[0]
    hdt = 0.5 * fpar[F_DT]
    half_l = 0.5 * fpar[F_L]
    half_w = 0.5 * fpar[F_W]
    height = fpar[F_H]
    gx, gy, gz = fpar[F_GX], fpar[F_GY], fpar[F_GZ]
    cpp = fpar[F_CPP]
    cr = math.cos(box_half[3])
    sr = math.sin(box_half[3])
    ke = 0.0
    kr = 0.0
    pe = 0.0
    u_pp = 0.0
    u_fc = 0.0
    u_sw = 0.0
    for i in range(n):
        h0 = x[i, 0] - hdt * v[i, 0]
        h1 = x[i, 1] - hdt * v[i, 1]
        h2 = x[i, 2] - hdt * v[i, 2]
        ke += 0.5 * mass[i] * (v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)
        kr += 0.5 * inertia[i] * (w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2)
        pe -= mass[i] * (gx * h0 + gy * h1 + gz * h2)
        ri = radius[i]
        l0 = h0 - box_half[0]
        l1 = h1 - box_half[1]
        l2 = h2 - box_half[2]
        if box_half[3] != 0.0:  # rotating walls: box-frame coordinates
            l0, l2 = cr * l0 - sr * l2, sr * l0 + cr * l2
        for dist, side in ((l0 + half_l, 1), (half_l - l0, 1), (l1 + half_w, 1), (half_w - l1, 1),
                           (l2, 0), (height - l2, 0)):
            d = ri - dist
            if d > 0.0:
                e = 0.4 * kw[i] * d * d * math.sqrt(d)
                if side:
                    u_sw += e
                else:
                    u_fc += e
        for j in range(i + 1, n):
            d0 = x[j, 0] - hdt * v[j, 0] - h0
            d1 = x[j, 1] - hdt * v[j, 1] - h1
            d2 = x[j, 2] - hdt * v[j, 2] - h2
            rs = ri + radius[j]
            dd = d0 * d0 + d1 * d1 + d2 * d2
            if dd < rs * rs:
                d = rs - math.sqrt(dd)
                k = cpp * math.sqrt(ri * radius[j] / rs)
                u_pp += 0.4 * k * d * d * math.sqrt(d)
    out[0] = ke
    out[1] = kr
    out[2] = pe
    out[3] = u_pp
    out[4] = u_fc
    out[5] = u_sw
