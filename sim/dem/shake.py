"""The shaken-box scene: the enclosure driven with a prescribed vertical sinusoid.

The standard way particle dampers are characterised on a shaker.  The
enclosure's floor centre moves as

.. math::

    z_B(t) = X (1 - \\cos\\omega t),\\quad v_B = X\\omega \\sin\\omega t,\\quad
    a_B = X\\omega^2 \\cos\\omega t = \\Gamma g \\cos\\omega t

(starting at rest), with the amplitude given as acceleration ``Gamma`` (in units
of the scene's own ``|g|``, so ``Gamma = 1`` is the lift-off threshold)
or as displacement ``X``.  The bed is first placed at random from the seed
and settled in the still enclosure (:mod:`sim.dem.initial`).

Reported over the steady window (whole drive cycles after
``transient_cycles``): the mean dissipated power (ledger), the fraction of
time the bed is off the floor (no particle touches it), and the bed's
complex effective mass at the drive frequency,

.. math::

    M = \\hat F / \\hat a = M' - i M'',\\qquad \\eta = M''/M',\\qquad
    P_1 = \\tfrac12 |\\hat a|^2 M''/\\omega

where ``F = -F_z`` is the vertical force needed to shake the bed (minus the
particles' force on the enclosure) and hats are the Fourier components at
``omega``.  ``P_1`` is the mean power of the walls over the window (only
the fundamental of the force does work against a sinusoidal motion), hence
the mean dissipated power once the bed is in a steady state; it is reported
as a cross-check of the ledger.  A bed glued to the floor has ``M' =``
its mass and ``eta = 0``.

The mean dissipated power is split by the ledger into what the drive supplied (the walls' work,
``drive_power``) and what came out of stored energy (``stored_power``: gravity as the bed settles or
creeps, kinetic and contact energy). A window where the drive supplied less than
``driven_fraction`` of the dissipation (``data/validity.toml``) is flagged in ``validity``: its power
is not the damper's response to the drive.

CLI: ``tmpd shake --freq HZ (--accel G | --disp MM) --duration S [--seed N]
[--friction-model coulomb|mindlin] [--json]``; the paper's enclosure and
particles (Table 2, from ``data/``) are the default scene.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from tmpd.sim import validity as V
from tmpd.sim.errors import InputError

from .initial import settle
from .ledger import between
from .state import DemState, advance

#: steps per call of the kernel (memory per chunk ~ 24 * CHUNK bytes per recorded quantity)
CHUNK = 20000


@dataclass(frozen=True)
class Drive:
    """Vertical sinusoidal drive of the enclosure.

    Parameters
    ----------
    frequency : float
        Drive frequency (Hz).
    displacement : float
        Displacement amplitude ``X`` (m).
    """

    frequency: float
    displacement: float

    def __post_init__(self):
        for name in ("frequency", "displacement"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 < v < math.inf):
                raise InputError(f"Drive.{name} = {v!r}; valid: a finite number > 0 "
                                 + ("Hz" if name == "frequency" else "m"))

    @classmethod
    def from_acceleration(cls, frequency: float, accel_g: float, gravity: float) -> "Drive":
        """From the acceleration amplitude ``accel_g`` in units of ``gravity`` (m/s^2), the scene's g."""
        if not (isinstance(accel_g, (int, float)) and 0.0 < accel_g < math.inf):
            raise InputError(f"accel = {accel_g!r} g; valid: a finite number > 0")
        if not (isinstance(frequency, (int, float)) and 0.0 < frequency < math.inf):
            raise InputError(f"Drive.frequency = {frequency!r}; valid: a finite number > 0 Hz")
        w = 2.0 * math.pi * frequency
        return cls(float(frequency), accel_g * gravity / (w * w))

    @property
    def omega(self) -> float:
        """Angular frequency (rad/s)."""
        return 2.0 * math.pi * self.frequency

    @property
    def acceleration(self) -> float:
        """Acceleration amplitude (m/s^2)."""
        return self.displacement * self.omega ** 2

    @property
    def velocity(self) -> float:
        """Velocity amplitude (m/s)."""
        return self.displacement * self.omega

    def path(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Enclosure position, velocity (s, 3) and vertical acceleration (s,) at times ``t`` (s)."""
        wt = self.omega * t
        pos = np.zeros((t.shape[0], 3))
        vel = np.zeros((t.shape[0], 3))
        pos[:, 2] = self.displacement * (1.0 - np.cos(wt))
        vel[:, 2] = self.velocity * np.sin(wt)
        return pos, vel, self.acceleration * np.cos(wt)


@dataclass
class ShakeResult:
    """Result of :func:`shake` (SI units); :meth:`as_dict` for JSON, :meth:`to_row` for pandas."""

    frequency: float
    accel_amplitude: float
    displacement_amplitude: float
    duration: float
    seed: int
    friction_model: str
    n_particles: int
    bed_mass: float
    dt: float
    steps: int
    window: tuple[float, float]
    mean_power: float
    fundamental_power: float
    off_floor_fraction: float
    effective_mass: complex
    loss_factor: float
    ledger: object  # sim.dem.ledger.Ledger over the whole run
    ledger_window: object  # over the steady window
    contacts_per_step: float
    rebuilds_per_1000: float
    settle_time: float
    wall_time: float
    gravity: float = 0.0  # |g| of the scene (m/s^2), the unit of accel_amplitude_g
    validity: str = V.OK  # "ok", or why the result is outside the envelope (sim.validity: energy not fed by the drive)

    @property
    def drive_power(self) -> float:
        """Mean power the drive (the walls) supplied over the steady window (W)."""
        return self.ledger_window.work_enclosure / self._t_window

    @property
    def stored_power(self) -> float:
        """Mean power released from stored energy over the window (W): gravity (the bed settling), kinetic
        and contact energy; ``mean_power`` is ``drive_power + stored_power`` less the ledger's residual."""
        return -self.ledger_window.stored_change / self._t_window

    @property
    def driven_fraction(self) -> float:
        """Share of the window's dissipation the drive supplied (1; nan when nothing was dissipated)."""
        d = self.ledger_window.dissipated
        return self.ledger_window.work_enclosure / d if d > 0 else math.nan

    @property
    def _t_window(self) -> float:
        return self.window[1] - self.window[0]

    def as_dict(self) -> dict:
        """Plain numbers (SI) for JSON."""
        return {
            "frequency_hz": self.frequency,
            "accel_amplitude_m_s2": self.accel_amplitude,
            "accel_amplitude_g": self.accel_amplitude / self.gravity,
            "displacement_amplitude_m": self.displacement_amplitude,
            "duration_s": self.duration,
            "seed": self.seed,
            "friction_model": self.friction_model,
            "n_particles": self.n_particles,
            "bed_mass_kg": self.bed_mass,
            "dt_s": self.dt,
            "steps": self.steps,
            "window_s": list(self.window),
            "mean_dissipated_power_w": self.mean_power,
            "drive_power_w": self.drive_power,
            "stored_energy_power_w": self.stored_power,
            "driven_fraction": self.driven_fraction,
            "validity": self.validity,
            "fundamental_power_w": self.fundamental_power,
            "off_floor_fraction": self.off_floor_fraction,
            "effective_mass_kg": self.effective_mass.real,
            "effective_mass_loss_kg": -self.effective_mass.imag,
            "effective_mass_ratio": self.effective_mass.real / self.bed_mass,
            "loss_factor": self.loss_factor,
            "contacts_per_step": self.contacts_per_step,
            "rebuilds_per_1000_steps": self.rebuilds_per_1000,
            "settle_time_s": self.settle_time,
            "wall_time_s": self.wall_time,
            "ledger": self.ledger.as_dict(),
            "ledger_window": self.ledger_window.as_dict(),
        }

    def to_row(self):
        """A one-row :class:`pandas.DataFrame` of the scalar results."""

        d = {k: v for k, v in self.as_dict().items() if not isinstance(v, (dict, list))}
        d["residual_rel"] = self.ledger.relative_residual
        return pd.DataFrame([d])


def shake(config, drive: Drive, duration: float, seed: int | None = None, transient_cycles: int = 2,
          positions: np.ndarray | None = None, dt: float | None = None) -> ShakeResult:
    """Run the shaken-box scene.

    Parameters
    ----------
    config : DemConfig
        Scene (enclosure, particles, contact law, numerics).
    drive : Drive
        Vertical sinusoid.
    duration : float
        Simulated time after settling (s).
    seed : int, optional
        Seed of the initial positions (default ``numerics.seed``).
    transient_cycles : int
        Drive cycles discarded before the steady window.
    positions : array (n, 3), optional
        A settled bed (m, floor centre at the origin) to start from instead of settling one.
    dt : float, optional
        Time step (s); default ``dt_fraction`` x the contact time at the expected impact speed.
    """

    duration = float(duration)
    if not (0.0 < duration < math.inf):
        raise InputError(f"duration = {duration!r} s; valid: a finite number > 0")
    t_wall = _time.perf_counter()
    seed = config.numerics.seed if seed is None else int(seed)
    g = math.hypot(*config.gravity)
    v_imp = config.numerics.impact_speed_margin * (2.0 * drive.velocity
                                                   + math.sqrt(2.0 * g * config.enclosure.height))
    dt = config.time_step(v_imp) if dt is None else float(dt)
    # the envelope's limits known before any work (sim/validity.py): the bed fits, the DEM step resolves
    # the drive, the run is feasible
    enc = config.enclosure
    V.check_packing(config.particles.count, config.particles.diameter, enc.length, enc.width, enc.height)
    V.check_dem_resolution(drive.frequency, dt)
    V.check_dem_steps(duration / dt, dt, duration)
    n_steps = int(round(duration / dt))
    period = 1.0 / drive.frequency
    n_cycles = int(math.floor((n_steps + 0.5) * dt / period))
    if n_cycles - transient_cycles < 1:
        raise InputError(f"duration = {duration:g} s; valid: at least {transient_cycles + 1} drive cycles "
                         f"({(transient_cycles + 1) * period:g} s at {drive.frequency:g} Hz)")
    settle_time = 0.0
    if positions is None:
        bed = settle(config, seed)
        positions, settle_time = bed.positions, bed.settle_time
    state = DemState.create(config, positions, dt=dt, impact_speed=v_imp)
    w_lo = int(round(transient_cycles * period / dt))
    w_hi = min(n_steps, int(round(n_cycles * period / dt)))
    snap0 = state.snapshot()
    snap_w0 = snap_w1 = None
    f_hat = 0j
    a_hat = 0j
    off = 0
    w_steps = 0
    contacts = 0
    reb0 = state.rebuilds
    k = 0
    while k < n_steps:
        m = min(CHUNK, n_steps - k)
        # cut the chunk at the window edges so the ledger snapshots fall on them
        for edge in (w_lo, w_hi):
            if k < edge < k + m:
                m = edge - k
        if k == w_lo:
            snap_w0 = state.snapshot()
        t = (k + np.arange(m)) * dt
        bp, bv, az = drive.path(t)
        res = advance(state, bp, bv, record=("force", "contacts"))
        contacts += int(res.contacts.sum())
        if w_lo <= k < w_hi:
            ph = np.exp(-1j * drive.omega * t)
            f_hat += np.sum(-res.force[:, 2] * ph)
            a_hat += np.sum(az * ph)
            off += int(np.count_nonzero(res.contacts[:, 1] == 0))
            w_steps += m
        k += m
        if k == w_hi:
            snap_w1 = state.snapshot()
    if snap_w1 is None:  # pragma: no cover - w_hi == n_steps handled above
        snap_w1 = state.snapshot()
    ledger = state.ledger_since(snap0)
    lw = between(snap_w0[0], snap_w0[1], snap_w1[0], snap_w1[1])
    t_win = w_steps * dt
    mass = config.particles.count * config.particles.mass
    m_eff = f_hat / a_hat
    p1 = 0.5 * (2.0 * abs(a_hat) / w_steps) ** 2 * (-m_eff.imag) / drive.omega
    return ShakeResult(
        frequency=drive.frequency, accel_amplitude=drive.acceleration, displacement_amplitude=drive.displacement,
        duration=n_steps * dt, seed=seed, friction_model=config.contact.friction_model,
        n_particles=config.particles.count, bed_mass=mass, dt=dt, steps=n_steps,
        window=(w_lo * dt, w_hi * dt), mean_power=lw.dissipated / t_win, fundamental_power=float(p1),
        off_floor_fraction=off / w_steps, effective_mass=complex(m_eff),
        loss_factor=float(-m_eff.imag / m_eff.real) if m_eff.real != 0 else math.inf,
        ledger=ledger, ledger_window=lw, contacts_per_step=contacts / n_steps,
        rebuilds_per_1000=1000.0 * (state.rebuilds - reb0) / n_steps, settle_time=settle_time,
        wall_time=_time.perf_counter() - t_wall, gravity=g,
        validity=V.validity_text(V.energy_flags(lw.work_enclosure, lw.dissipated)))
