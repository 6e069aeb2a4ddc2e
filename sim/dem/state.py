"""DEM state (all in arrays, copyable, bit-reproducible) and the narrow stepping interface.

::

    state = DemState.create(config, positions, dt=dt, impact_speed=v_max, box_pos=B0, box_vel=V0)
    res = advance(state, box_pos, box_vel)                 # (s, 3) arrays: enclosure at each substep
    res = advance(state, box_pos, box_vel, box_rot=rot)    # (s, 2): walls pitched about y through B
    res = advance_constant_acceleration(state, s, B0, V0, A0)   # enclosure at constant acceleration
    res.force_mean, res.moment_mean                        # particles on enclosure, averaged (N, N m)
    res.force, res.moment                                  # per substep, if asked for (record=...)
    res.ledger_increment                                   # ledger array increment over the chunk (J)
    state.energy()                                         # stored energies now (J)
    warm = state.copy()                                    # deep copy, continues identically

The enclosure's reference point ``B`` is the centre of its inner floor; the
force and moment are those the particles exert on the enclosure (moment about
``B``), at the substep times ``t_n`` the positions are known at.  Substep
``k`` of a chunk is at ``state.time + k dt``.  ``dt`` belongs to the state
(checked once against the stability limit at creation).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.distance import pdist

from tmpd.sim.errors import InputError

from . import kernel as K
from .bodies import DemConfig
from .contact import FRICTION_MODELS
from .ledger import Ledger, between, stored_dict
from .neighbours import N_PAIR_F, P_KST, cell_grid

NEIGHBOUR_MODES = {"verlet": 0, "brute": 1}
RECORDABLE = ("force", "moment", "contacts", "ledger")


class DemError(RuntimeError):
    """The DEM run stopped: a non-finite value, an overlap beyond the limit, a full neighbour list.

    The message names the step, the time and the particle.
    """


@dataclass
class StepResult:
    """What one call of :func:`advance` returns.

    Attributes
    ----------
    steps : int
        Substeps taken.
    force_mean, moment_mean : ndarray (3,)
        Time-averaged force (N) and moment about ``B`` (N m) of the particles on the enclosure.
    force, moment : ndarray (s, 3) or None
        Per substep (N, N m), when recorded.
    contacts : ndarray (s, 4) of int or None
        Per substep contact counts: particle-particle, floor, ceiling, side walls.
    ledger : ndarray (s, N_LEDGER) or None
        Ledger after each substep (J).
    ledger_increment : ndarray (N_LEDGER,)
        Ledger change over the chunk (J; the ``U_T_*`` slots are the values at the end).
    """

    steps: int
    force_mean: np.ndarray
    moment_mean: np.ndarray
    force: np.ndarray | None
    moment: np.ndarray | None
    contacts: np.ndarray | None
    ledger: np.ndarray | None
    ledger_increment: np.ndarray


#: the state's groups of arrays (attribute name, kernel type), in :func:`sim.dem.kernel.run_steps`'s order
_GROUPS = (("particles", K.Particles), ("neighbours", K.Neighbours), ("walls", K.Walls), ("control", K.Control))


class DemState:
    """Particles, neighbour list, histories, counters and ledger of one DEM run, all in arrays.

    Create with :meth:`create`. The arrays are held in four named groups that the compiled kernel
    takes as they are (:attr:`particles`, :attr:`neighbours`, :attr:`walls`, :attr:`control`: the
    :class:`~sim.dem.kernel.Particles`, :class:`~sim.dem.kernel.Neighbours`,
    :class:`~sim.dem.kernel.Walls`, :class:`~sim.dem.kernel.Control` named tuples, whose
    docstrings give every array's shape and unit); each array is also an attribute of the state
    by its own name (``state.x`` is ``state.particles.x``; assigning one replaces it in its group).
    Attributes ``x, v, w`` are the positions at ``time`` (m) and the velocities, angular velocities
    at ``time - dt/2`` (m/s, rad/s), lab frame.
    """

    config: DemConfig
    particles: K.Particles
    neighbours: K.Neighbours
    walls: K.Walls
    control: K.Control

    @classmethod
    def create(cls, config: DemConfig, positions, *, dt: float, impact_speed: float,
               velocities=None, angular_velocities=None, box_pos=(0.0, 0.0, 0.0), box_vel=(0.0, 0.0, 0.0),
               box_rot=(0.0, 0.0), time: float = 0.0, neighbour_mode: str = "verlet") -> "DemState":
        """A new state.

        Parameters
        ----------
        config : DemConfig
        positions : array (n, 3)
            Particle centres, lab frame (m); ``n`` must equal ``config.particles.count``.
        dt : float
            Time step (s), checked against ``dt_limit_fraction`` x the contact time at ``impact_speed``.
        impact_speed : float
            Largest expected impact speed (m/s) of the scene.
        velocities, angular_velocities : array (n, 3), optional
            At ``time - dt/2`` (m/s, rad/s); zero by default.
        box_pos, box_vel : 3 floats
            Enclosure reference point (m) and velocity (m/s) at ``time``.
        box_rot : 2 floats
            The box's pitch about y through B (rad) and its rate (rad/s) at ``time``, for rotating
            walls (see :func:`advance`).
        time : float
            Start time (s).
        neighbour_mode : str
            ``"verlet"`` (linked cells + Verlet list) or ``"brute"`` (every pair, for tests).
        """
        if neighbour_mode not in NEIGHBOUR_MODES:
            raise InputError(f"neighbour_mode = {neighbour_mode!r}; valid: 'verlet' or 'brute'")
        dt = config.check_time_step(dt, impact_speed)
        p = config.particles
        x = np.array(positions, dtype=np.float64, order="C")
        if x.shape != (p.count, 3):
            raise InputError(f"positions shape = {x.shape}; valid: ({p.count}, 3) for particles.count = {p.count}")
        if not np.all(np.isfinite(x)):
            raise InputError("positions: valid: finite numbers (m)")
        s = _Arrays()
        n = p.count
        s.x = x
        s.v = _vec(velocities, n, "velocities")
        s.w = _vec(angular_velocities, n, "angular_velocities")
        s.u = s.v.copy()
        s.uw = s.w.copy()
        s.radius, s.mass, s.inertia = p.arrays()
        s.inv_mass = 1.0 / s.mass
        s.inv_inertia = 1.0 / s.inertia
        law = config.contact
        alpha = law.alpha
        s.kw = law.kn_pw_coeff * np.sqrt(s.radius)
        s.cw = alpha * np.sqrt(s.mass * s.kw)
        s.mtw = 1.0 / (s.inv_mass + s.radius ** 2 * s.inv_inertia)
        enc = config.enclosure
        num = config.numerics
        skin = num.skin_fraction * 2.0 * float(s.radius.max())
        ncell, csize = cell_grid(enc.length, enc.width, enc.height, 2.0 * float(s.radius.max()) + skin)
        s.ncell, s.csize = ncell, csize
        if neighbour_mode == "brute":
            cap = max(1, n * (n - 1) // 2)
        else:
            rmin, rmax = float(s.radius.min()), float(s.radius.max())
            bound = ((2 * rmax + skin + 0.95 * rmin) / (0.95 * rmin)) ** 3
            cap = int(min(max(1, n * (n - 1) // 2), math.ceil(n * bound / 2) + n))
        s.nbr_start = np.zeros(n + 1, np.int64)
        s.nbr_i = np.zeros(cap, np.int64)
        s.nbr_j = np.zeros(cap, np.int64)
        s.nbr_f = np.zeros((N_PAIR_F, cap))
        s.con = np.zeros(cap + 2, np.int64)
        s.con_d = np.zeros((4, cap + 2))
        s.nbr_xi = np.zeros((cap, 4))
        s.old_start = np.zeros(n + 1, np.int64)
        s.old_j = np.zeros(cap, np.int64)
        s.old_xi = np.zeros((cap, 4))
        s.wall_xi = np.zeros((6 * n, 4))
        s.cell_head = np.zeros(int(np.prod(ncell)), np.int64)
        s.cell_next = np.zeros(n, np.int64)
        s.acc = np.zeros((n, K.N_ACC))
        s.box_frame = np.zeros((5, n, 3))  # rotating walls' work arrays (kernel.run_steps)
        s.box_acc = np.zeros((n, 15))
        s.wall_cand = np.zeros((6, n), np.int64)
        s.wall_ncand = np.zeros(6, np.int64)
        s.wall_con = np.zeros((6, n), np.int64)
        s.wall_f = np.zeros((6, 4, n))
        b = np.array(box_pos, dtype=np.float64).reshape(3)
        bv = np.array(box_vel, dtype=np.float64).reshape(3)
        s.x_build = x.copy()
        s.box_build = b.copy()
        beta, beta_rate = (float(r) for r in box_rot)
        s.box_half = np.append(b - 0.5 * dt * bv, beta - 0.5 * dt * beta_rate)
        f = np.zeros(K.N_FPAR)
        f[K.F_L], f[K.F_W], f[K.F_H] = enc.length, enc.width, enc.height
        f[K.F_GX:K.F_GZ + 1] = config.gravity
        f[K.F_MU] = law.friction
        f[K.F_ALPHA] = alpha
        f[K.F_KTR] = law.kt_ratio
        f[K.F_STICK] = num.stick_fraction
        f[K.F_DT] = dt
        f[K.F_SKIN] = skin
        f[K.F_MAXOV] = num.max_overlap_fraction
        f[K.F_CPP] = law.kn_pp_coeff
        s.fpar = f
        s.ipar = np.zeros(K.N_IPAR, np.int64)
        s.ipar[K.I_MODEL] = FRICTION_MODELS[law.friction_model]
        s.ipar[K.I_MODE] = NEIGHBOUR_MODES[neighbour_mode]
        s.counters = np.zeros(K.N_COUNTERS, np.int64)
        s.counters[K.C_FORCE_REBUILD] = 1
        s.scal = np.zeros(K.N_SCAL)
        s.scal[K.S_T0] = float(time)
        s.ledger = np.zeros(K.N_LEDGER)
        state = cls()
        state.config = config
        state.impact_speed = float(impact_speed)
        for name, group in _GROUPS:
            setattr(state, name, group(*(getattr(s, f) for f in group._fields)))
        return state

    # -- properties ------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of particles."""
        return self.x.shape[0]

    @property
    def dt(self) -> float:
        """Time step (s)."""
        return float(self.fpar[K.F_DT])

    @property
    def steps(self) -> int:
        """Steps taken since creation."""
        return int(self.counters[K.C_STEPS])

    @property
    def time(self) -> float:
        """Time of the positions (s)."""
        return float(self.scal[K.S_T0] + self.counters[K.C_STEPS] * self.fpar[K.F_DT])

    @property
    def rebuilds(self) -> int:
        """Neighbour-list builds so far."""
        return int(self.counters[K.C_REBUILDS])

    @property
    def skin(self) -> float:
        """Verlet skin (m)."""
        return float(self.fpar[K.F_SKIN])

    def copy(self) -> "DemState":
        """A deep copy: advancing it gives bit-identical numbers to advancing ``self``."""
        s = DemState()
        s.config = self.config
        s.impact_speed = self.impact_speed
        for name, group in _GROUPS:
            setattr(s, name, group(*(a.copy() for a in getattr(self, name))))
        return s

    def set_time_step(self, dt: float, impact_speed: float) -> None:
        """Continue with the time step ``dt`` (s), checked against the limit at ``impact_speed`` (m/s).

        Between two steps the state holds the positions at ``t`` and the velocities at
        ``t - dt_old/2``. The next step's kick, with the accelerations at ``t``, first carries them
        over ``(dt_old - dt)/2`` to ``t - dt/2`` (``w`` alike): the variable-step leapfrog, whose
        kick spans ``(dt_old + dt)/2``; exact under constant acceleration. Until that step the
        stored energies are those of the old half step (:meth:`energy_array`); the time origin is
        rebased so that :attr:`time` is continuous, and the listed pairs' Coulomb caps
        ``(beta/dt) m_t`` are rescaled. A ``dt`` equal to the present step changes nothing.
        """
        dt = self.config.check_time_step(dt, impact_speed)
        old = self.dt
        self.impact_speed = float(impact_speed)
        if dt == old:
            return
        shift = 0.5 * (old - dt)
        self.scal[K.S_SHIFT] += shift  # the kernel's next step moves v, w from t - dt_old/2 to t - dt/2
        t_now = self.time
        n_pairs = int(self.counters[K.C_NPAIRS])
        self.nbr_f[P_KST, :n_pairs] *= old / dt
        self.fpar[K.F_DT] = dt
        self.scal[K.S_T0] = t_now - self.counters[K.C_STEPS] * dt

    def max_overlaps(self) -> tuple[float, float]:
        """Largest particle-particle and particle-wall overlaps (m) at the half step (positions
        ``x - v dt/2``, the enclosure at its half-step point and pitch), 0 where nothing touches."""

        xh = self.x - (0.5 * self.dt + self.scal[K.S_SHIFT]) * self.v
        r = self.radius
        if self.n > 1:
            d = pdist(xh)
            i, j = np.triu_indices(self.n, 1)
            pp = float(max(0.0, np.max(r[i] + r[j] - d)))
        else:
            pp = 0.0
        enc = self.config.enclosure
        rel = xh - self.box_half[:3]
        c, s = math.cos(self.box_half[3]), math.sin(self.box_half[3])
        bx = c * rel[:, 0] - s * rel[:, 2]  # box frame, as the kernel's _to_box_frame
        bz = s * rel[:, 0] + c * rel[:, 2]
        by = rel[:, 1]
        gaps = np.stack([bz, enc.height - bz, 0.5 * enc.length - np.abs(bx), 0.5 * enc.width - np.abs(by)])
        pw = float(max(0.0, np.max(r[None, :] - gaps)))
        return pp, pw

    def kernel_groups(self) -> tuple:
        """``(particles, neighbours, walls, control)``: the groups in the order
        :func:`sim.dem.kernel.run_steps` takes them, for compiled loops that call the kernel
        themselves (``sim.coupled_kernel``)."""
        return self.particles, self.neighbours, self.walls, self.control

    def energy_array(self) -> np.ndarray:
        """Stored energies (J) in :data:`sim.dem.ledger.STORED_NAMES` order, at the half step."""
        out = np.zeros(6)
        fpar = self.fpar
        if self.scal[K.S_SHIFT] != 0.0:  # a step change not taken yet: v and box_half are the old step's
            fpar = fpar.copy()
            fpar[K.F_DT] += 2.0 * self.scal[K.S_SHIFT]
        K.stored_energy(self.particles, fpar, self.box_half, out)
        return out

    def energy(self) -> dict:
        """Stored energies now (J), by kind and partner (see :mod:`sim.dem.ledger`)."""

        return stored_dict(self.energy_array(), self.ledger)

    def snapshot(self) -> tuple[np.ndarray, np.ndarray]:
        """(ledger array, stored energies) now, for :meth:`ledger_since`."""
        return self.ledger.copy(), self.energy_array()

    def ledger_since(self, snap: tuple[np.ndarray, np.ndarray]) -> Ledger:
        """The energy :class:`~sim.dem.ledger.Ledger` since ``snap`` (from :meth:`snapshot`)."""
        return between(snap[0], snap[1], self.ledger, self.energy_array())


def _group_attribute(group: str, kind: type, field: str) -> property:
    """``DemState.<field>``: the array ``<group>.<field>``; assigning it replaces it in the group."""
    def get(self):
        return getattr(getattr(self, group), field)

    def set(self, value):
        setattr(self, group, getattr(self, group)._replace(**{field: value}))

    return property(get, set, doc=f"``{group}.{field}`` (see :class:`sim.dem.kernel.{kind.__name__}`)")


for _name, _kind in _GROUPS:
    for _field in _kind._fields:
        setattr(DemState, _field, _group_attribute(_name, _kind, _field))
del _name, _kind, _field


class _Arrays:
    """The arrays of a new state, by name, before they are grouped (:meth:`DemState.create`)."""


def _vec(a, n, name) -> np.ndarray:
    if a is None:
        return np.zeros((n, 3))
    arr = np.array(a, dtype=np.float64, order="C")
    if arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: shape {arr.shape}; valid: ({n}, 3) finite numbers")
    return arr


_EMPTY3 = np.zeros((0, 3))
_EMPTY4I = np.zeros((0, 4), np.int64)
_EMPTYL = np.zeros((0, K.N_LEDGER))
_NO_ROT = np.zeros((0, 2))


def advance(state: DemState, box_pos, box_vel, record: tuple[str, ...] = (), box_rot=None) -> StepResult:
    """Advance ``state`` by ``len(box_pos)`` substeps with the enclosure where given.

    Parameters
    ----------
    state : DemState
        Updated in place.
    box_pos, box_vel : array (s, 3)
        Enclosure reference point (m) and velocity (m/s) at substep times ``state.time + k dt``.
    record : tuple of str
        Any of ``"force"``, ``"moment"``, ``"contacts"``, ``"ledger"``: per substep outputs.
    box_rot : array (s, 2), optional
        Rotating walls: the box's pitch about the lab's y axis through ``B`` (rad; lab = R box with
        R the right-handed rotation about +y, the +x end going down for a positive pitch) and its
        rate (rad/s) at the substep times; gravity stays the lab's. None: the walls only translate.

    Raises
    ------
    DemError
        On a non-finite value, an overlap above ``max_overlap_fraction`` of a radius,
        or a full neighbour list; the message names the step, the time and the particle.
    """
    bp = np.ascontiguousarray(box_pos, dtype=np.float64)
    bv = np.ascontiguousarray(box_vel, dtype=np.float64)
    if bp.ndim != 2 or bp.shape[1] != 3 or bv.shape != bp.shape:
        raise InputError(f"box_pos, box_vel shapes {bp.shape}, {bv.shape}; valid: equal (s, 3)")
    br = _NO_ROT if box_rot is None else np.ascontiguousarray(box_rot, dtype=np.float64)
    if box_rot is not None and br.shape != (bp.shape[0], 2):
        raise InputError(f"box_rot shape {br.shape}; valid: ({bp.shape[0]}, 2), pitch (rad) and rate (rad/s)")
    for r in record:
        if r not in RECORDABLE:
            raise InputError(f"record = {r!r}; valid: any of {', '.join(RECORDABLE)}")
    s = bp.shape[0]
    force = np.zeros((s, 3))
    moment = np.zeros((s, 3))
    contacts = np.zeros((s, 4), np.int64) if "contacts" in record else _EMPTY4I
    led = np.zeros((s, K.N_LEDGER)) if "ledger" in record else _EMPTYL
    before = state.ledger.copy()
    st = K.run_steps(bp, bv, br, state.particles, state.neighbours, state.walls, state.control,
                     K.Records(force, moment, contacts, led))
    if st != K.OK:
        _raise(state, st)
    return StepResult(steps=s, force_mean=force.mean(axis=0) if s else np.zeros(3),
                      moment_mean=moment.mean(axis=0) if s else np.zeros(3),
                      force=force if "force" in record else None,
                      moment=moment if "moment" in record else None,
                      contacts=contacts if "contacts" in record else None,
                      ledger=led if "ledger" in record else None,
                      ledger_increment=_increment(before, state.ledger))


def _increment(before, after):
    d = after - before
    d[K.U_T_PP:K.U_T_SW + 1] = after[K.U_T_PP:K.U_T_SW + 1]
    return d


def constant_acceleration_path(n_steps: int, dt: float, box_pos, box_vel, box_acc):
    """Enclosure positions and velocities (s, 3) at ``k dt``, ``k < n_steps``, under constant acceleration.

    ``B_k = B0 + V0 t + A t^2 / 2``, ``V_k = V0 + A t`` (m, m/s, m/s^2).
    """
    t = (np.arange(n_steps) * dt)[:, None]
    b0 = np.asarray(box_pos, float).reshape(1, 3)
    v0 = np.asarray(box_vel, float).reshape(1, 3)
    a0 = np.asarray(box_acc, float).reshape(1, 3)
    return b0 + v0 * t + 0.5 * a0 * t * t, v0 + a0 * t


def advance_constant_acceleration(state: DemState, n_steps: int, box_pos, box_vel, box_acc,
                                  record: tuple[str, ...] = ()) -> StepResult:
    """Advance by ``n_steps`` substeps with the enclosure at constant acceleration over the chunk.

    ``box_pos``, ``box_vel``, ``box_acc`` (m, m/s, m/s^2) are the enclosure's state at
    ``state.time``. (The coupled beam simulator builds the same path inside its compiled loop,
    ``sim.coupled_kernel.march``, and calls the kernel directly.)
    """
    bp, bv = constant_acceleration_path(int(n_steps), state.dt, box_pos, box_vel, box_acc)
    return advance(state, bp, bv, record)


def _raise(state: DemState, status: int):
    step = int(state.counters[K.C_BAD_STEP])
    t = float(state.scal[K.S_T0] + step * state.dt)
    i = int(state.counters[K.C_BAD_PARTICLE])
    val = float(state.scal[K.S_BAD_VALUE])
    if status == K.NONFINITE:
        msg = f"non-finite position or velocity of particle {i} at step {step} (t = {t:.9g} s)"
    elif status == K.OVERLAP:
        msg = (f"overlap of particle {i} is {val:.3g} of its radius at step {step} (t = {t:.9g} s); limit "
               f"max_overlap_fraction = {state.fpar[K.F_MAXOV]:g} (an impact too fast for the time step, or bodies placed overlapping); the state is invalid")
    elif status == K.LIST_FULL:
        msg = f"neighbour list capacity {state.nbr_j.shape[0]} exceeded at step {step} (t = {t:.9g} s)"
    else:  # pragma: no cover
        msg = f"kernel status {status} at step {step}"
    raise DemError(msg)
