"""Initial states: random non-overlapping positions from a seed, settled under gravity to rest.

Placement.  Sites of a hexagonal close-packed lattice with spacing
``s = d (1 + gap)`` are laid in the cavity (at least ``r`` plus the jitter
from every wall); ``n`` of them are drawn at random (``numpy`` PCG64 from the
seed) and each particle is displaced by a uniform jitter in a cube of half
width ``(s - d) / (2 sqrt 3)``, so no two spheres and no sphere and wall
overlap.  The sites are drawn among the lowest ``1.5 n`` (all of them
when fewer), so the bed falls a short way and settles quickly.  More particles than sites is an :class:`~sim.errors.InputError`
that says how many fit; :func:`settle` then settles the bed in an enclosure raised until they fit
(a dense fill, e.g. Fig. 15's v_g / v_gmax = 0.9) and accepts it if the settled bed is under the real
ceiling, else an InputError with the bed's height.

Settling.  The enclosure is held still and the particles fall under gravity
with the full contact law, until no particle is faster than
``numerics.settle_speed`` (checked every 2 ms of simulated time), or an
error after ``numerics.settle_max_time``.  After twice the free-fall time
over the cavity height, every tenth check that fails also quenches the bed (sets
all velocities to zero): ideal spheres have no rolling resistance, and a lone
sphere rolling on the floor would otherwise keep the bed "moving" for as long
as it takes to meet another one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from tmpd.sim.errors import InputError
from tmpd.sim.validity import check_packing

from .bodies import DemConfig
from .state import DemState, advance

#: relative gap between lattice sites, ``s = d (1 + PLACEMENT_GAP)`` (a geometric, not physical, choice)
PLACEMENT_GAP = 0.04
#: the random sites are drawn among the lowest ``LOW_SITE_SLACK * n`` lattice sites
LOW_SITE_SLACK = 1.5


def lattice_sites(config: DemConfig, gap: float = PLACEMENT_GAP) -> tuple[np.ndarray, float]:
    """HCP sites (m, box coordinates, floor centre at the origin) and the jitter half width (m)."""
    d = config.particles.diameter
    r = 0.5 * d
    s = d * (1.0 + gap)
    h = (s - d) / (2.0 * math.sqrt(3.0))
    m = r + h * math.sqrt(3.0)
    enc = config.enclosure
    lo = np.array([-0.5 * enc.length + m, -0.5 * enc.width + m, m])
    hi = np.array([0.5 * enc.length - m, 0.5 * enc.width - m, enc.height - m])
    if np.any(hi < lo - 1e-15):
        return np.zeros((0, 3)), h
    dz = s * math.sqrt(2.0 / 3.0)
    dy = s * math.sqrt(3.0) / 2.0
    sites = []
    nz = int(math.floor((hi[2] - lo[2]) / dz + 1e-9)) + 1
    for k in range(nz):
        z = lo[2] + k * dz
        ox = 0.5 * s if k % 2 else 0.0
        oy = s * math.sqrt(3.0) / 6.0 if k % 2 else 0.0
        ny = int(math.floor((hi[1] - lo[1] - oy) / dy + 1e-9)) + 1
        for jy in range(max(ny, 0)):
            y = lo[1] + oy + jy * dy
            ox2 = ox + (0.5 * s if jy % 2 else 0.0)
            nx = int(math.floor((hi[0] - lo[0] - ox2) / s + 1e-9)) + 1
            for ix in range(max(nx, 0)):
                sites.append((lo[0] + ox2 + ix * s, y, z))
    return np.array(sites, dtype=np.float64).reshape(-1, 3), h


def max_particles(config: DemConfig) -> int:
    """How many particles :func:`random_positions` can place in the enclosure."""
    return lattice_sites(config)[0].shape[0]


def random_positions(config: DemConfig, seed: int, box_pos=(0.0, 0.0, 0.0)) -> np.ndarray:
    """``particles.count`` random non-overlapping centres (m, lab frame, enclosure at ``box_pos``)."""
    n = config.particles.count
    sites, h = lattice_sites(config)
    if n > sites.shape[0]:
        raise InputError(f"particles.count = {n} does not fit in the enclosure "
                         f"{config.enclosure.length:g} x {config.enclosure.width:g} x {config.enclosure.height:g} m "
                         f"with diameter {config.particles.diameter:g} m; valid: <= {sites.shape[0]}")
    rng = np.random.default_rng(int(seed))
    # draw among the lowest sites (a share LOW_SITE_SLACK larger than needed): a short fall settles fast
    pool = np.argsort(sites[:, 2], kind="stable")[:min(sites.shape[0], int(math.ceil(LOW_SITE_SLACK * n)))]
    pick = pool[rng.choice(pool.shape[0], size=n, replace=False)]
    x = sites[np.sort(pick)] + rng.uniform(-h, h, size=(n, 3))
    return x + np.asarray(box_pos, float).reshape(1, 3)


@dataclass(frozen=True)
class SettledBed:
    """A settled bed: positions (m, enclosure floor centre at the origin) and how it got there."""

    positions: np.ndarray
    seed: int
    settle_time: float  # simulated time (s)
    max_speed: float  # m/s at the end
    steps: int


def settle(config: DemConfig, seed: int | None = None, check_every: float = 2e-3) -> SettledBed:
    """Random positions from ``seed`` (default ``numerics.seed``), settled under gravity in a still enclosure."""

    num = config.numerics
    seed = num.seed if seed is None else int(seed)
    enc = config.enclosure  # a bed that cannot fit is refused before any settling (sim/validity.py)
    check_packing(config.particles.count, config.particles.diameter, enc.length, enc.width, enc.height)
    target = config
    if max_particles(config) < config.particles.count:
        config = _taller(config)
    x0 = random_positions(config, seed)
    g = math.hypot(*config.gravity)
    v_imp = num.impact_speed_margin * max(math.sqrt(2.0 * g * config.enclosure.height), 1e-3)
    dt = config.time_step(v_imp)
    state = DemState.create(config, x0, dt=dt, impact_speed=v_imp)
    chunk = max(1, int(round(check_every / dt)))
    zeros = np.zeros((chunk, 3))
    t_fall = math.sqrt(2.0 * config.enclosure.height / g) if g > 0 else 0.0
    checks = 0
    while True:
        advance(state, zeros, zeros)
        vmax = float(np.sqrt((state.v ** 2).sum(axis=1)).max())
        if state.time > t_fall and vmax < num.settle_speed:
            break
        checks += 1
        if state.time > 2.0 * t_fall and checks % 10 == 0:
            # quench (every 10th check): spheres have no rolling resistance, so a lone roller on the floor would roll
            # until it meets another; stopping everything lets the bed relax to rest under gravity
            for a in (state.v, state.w, state.u, state.uw):
                a[:] = 0.0
        if state.time > num.settle_max_time:
            raise InputError(f"settle: the bed is not at rest after {state.time:.3g} s (fastest particle "
                             f"{vmax:.3g} m/s); valid: numerics.settle_max_time > {state.time:.3g} s or a larger "
                             f"settle_speed")
    x = state.x.copy()
    if config is not target:
        top = float(np.max(x[:, 2] + config.particles.diameter / 2.0))
        if top > target.enclosure.height:
            raise InputError(f"particles.count = {config.particles.count}: the bed settled in a taller enclosure is "
                             f"{top:.6g} m tall, above the enclosure height {target.enclosure.height:.6g} m; valid: "
                             f"an enclosure at least {top:.6g} m tall (a smaller filling ratio) or fewer particles")
    return SettledBed(positions=x, seed=seed, settle_time=state.time, max_speed=vmax, steps=state.steps)


def _taller(config: DemConfig) -> DemConfig:
    """``config`` with the enclosure raised (by steps of 20 %) until the random placement fits the particles:
    a dense fill is settled with its ceiling out of the way and then checked against the real one."""

    enc = config.enclosure
    h = enc.height
    for _ in range(60):
        h *= 1.2
        tall = replace(config, enclosure=replace(enc, height=h))
        if max_particles(tall) >= config.particles.count:
            return tall
    raise InputError(f"particles.count = {config.particles.count} does not fit in an enclosure of "
                     f"{enc.length:g} x {enc.width:g} m floor at any height")
