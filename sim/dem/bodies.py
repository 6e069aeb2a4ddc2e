"""Bodies of the DEM scene: the enclosure, the particles, gravity, numerical settings.

Everything here is a frozen dataclass that validates once (an
:class:`~sim.errors.InputError` names the field, the value and the valid
range) and converts to the flat float64 arrays the kernels use.  Units are SI.

Geometry.  The enclosure is a closed rectangular box with six analytic walls.
Its reference point ``B`` (what the caller moves) is the centre of the inner
floor; in box coordinates the cavity is
``-L/2 <= x <= L/2, -W/2 <= y <= W/2, 0 <= z <= H`` (``z`` up, gravity along
``-z`` unless given as a vector).  The box translates (position, velocity given
at every step); it does not rotate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from tmpd.sim.errors import InputError
from tmpd.sim.parameters import data_dir, read_toml

from .contact import ContactLaw, hertz_contact_time, hertz_overlap_speed

NUMERICS_NAME = "dem_numerics.toml"  # in the data directory (sim.parameters.data_dir)


def _positive(owner: str, name: str, value, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{owner}.{name} = {value!r}; valid: a finite number > 0 {unit}") from None
    if not (0.0 < v < math.inf):
        raise InputError(f"{owner}.{name} = {value!r}; valid: a finite number > 0 {unit}")
    return v


@dataclass(frozen=True)
class Enclosure:
    """Inner cavity of the particle enclosure.

    Parameters
    ----------
    length : float
        Inner length along x (m).
    width : float
        Inner width along y (m).
    height : float
        Inner height along z (m).
    """

    length: float
    width: float
    height: float

    def __post_init__(self):
        for f in fields(self):
            _positive("Enclosure", f.name, getattr(self, f.name), "m")

    @property
    def volume(self) -> float:
        """Cavity volume (m^3)."""
        return self.length * self.width * self.height

    @classmethod
    def from_inputs(cls, inputs) -> "Enclosure":
        """Read ``enclosure.inner_{length,width,height}`` (m)."""
        return cls(float(inputs["enclosure.inner_length"]), float(inputs["enclosure.inner_width"]),
                   float(inputs["enclosure.inner_height"]))


@dataclass(frozen=True)
class ParticleSpec:
    """A monodisperse set of solid spheres.

    Parameters
    ----------
    count : int
        Number of particles (1).
    diameter : float
        Sphere diameter (m).
    density : float
        Material density (kg/m^3).
    """

    count: int
    diameter: float
    density: float

    def __post_init__(self):
        if not (isinstance(self.count, (int, np.integer)) and not isinstance(self.count, bool) and self.count >= 1):
            raise InputError(f"ParticleSpec.count = {self.count!r}; valid: an integer >= 1")
        _positive("ParticleSpec", "diameter", self.diameter, "m")
        _positive("ParticleSpec", "density", self.density, "kg/m^3")

    @property
    def radius(self) -> float:
        """Sphere radius (m)."""
        return 0.5 * self.diameter

    @property
    def mass(self) -> float:
        """Mass of one sphere (kg)."""
        return self.density * math.pi * self.diameter ** 3 / 6.0

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-particle radius (m), mass (kg) and moment of inertia ``2/5 m r^2`` (kg m^2)."""
        r = np.full(self.count, self.radius)
        m = np.full(self.count, self.mass)
        return r, m, 0.4 * m * r * r

    @classmethod
    def from_inputs(cls, inputs) -> "ParticleSpec":
        """Read ``particles.{count, diameter, density}``."""
        return cls(int(inputs["particles.count"]), float(inputs["particles.diameter"]),
                   float(inputs["particles.density"]))


@dataclass(frozen=True)
class Numerics:
    """Numerical settings (defaults in ``data/dem_numerics.toml``; see its reasons).

    Parameters
    ----------
    dt_fraction : float
        Time step / shortest Hertz contact time at the largest expected impact speed (1).
    dt_limit_fraction : float
        Largest accepted time step / that contact time (1); larger is refused.
    skin_fraction : float
        Verlet skin / largest diameter (1).
    max_overlap_fraction : float
        Overlap / smaller radius that stops the run with an error (1).
    stick_fraction : float
        Coulomb regularisation ``beta`` (1), see :mod:`sim.dem.contact`.
    settle_speed : float
        Speed (m/s) below which the initial bed counts as at rest.
    settle_max_time : float
        Longest settling allowed (s).
    impact_speed_margin : float
        Safety factor on the shaken box's expected impact speed (1).
    seed : int
        Default seed of the initial positions.
    """

    dt_fraction: float
    dt_limit_fraction: float
    skin_fraction: float
    max_overlap_fraction: float
    stick_fraction: float
    settle_speed: float
    settle_max_time: float
    impact_speed_margin: float
    seed: int

    def __post_init__(self):
        for f in fields(self):
            if f.name == "seed":
                if not (isinstance(self.seed, (int, np.integer)) and self.seed >= 0):
                    raise InputError(f"Numerics.seed = {self.seed!r}; valid: an integer >= 0")
                continue
            _positive("Numerics", f.name, getattr(self, f.name), "")
        if not self.dt_fraction <= self.dt_limit_fraction <= 0.2:
            raise InputError(f"Numerics.dt_limit_fraction = {self.dt_limit_fraction!r}; valid: "
                             f"dt_fraction ({self.dt_fraction}) <= value <= 0.2")
        if not self.stick_fraction <= 1.0:
            raise InputError(f"Numerics.stick_fraction = {self.stick_fraction!r}; valid: 0 < beta <= 1")
        if not self.max_overlap_fraction < 0.5:
            raise InputError(f"Numerics.max_overlap_fraction = {self.max_overlap_fraction!r}; valid: 0 < value < 0.5")
        if not self.skin_fraction <= 1.0:
            raise InputError(f"Numerics.skin_fraction = {self.skin_fraction!r}; valid: 0 < value <= 1")

    @classmethod
    def from_file(cls, path: str | Path | None = None, **overrides) -> "Numerics":
        """Load ``data/dem_numerics.toml`` (entries ``value``/``unit``/``reason``); keyword overrides win.

        Unknown or missing keys are refused.
        """

        p = Path(path) if path is not None else data_dir() / NUMERICS_NAME
        doc = read_toml(p, "DEM numerics file")
        names = {f.name for f in fields(cls)}
        for key in list(doc) + list(overrides):
            if key not in names:
                raise InputError(f"{p.name}: unknown key {key!r}; valid keys: {', '.join(sorted(names))}")
        missing = sorted(names - set(doc))
        if missing:
            raise InputError(f"{p.name}: missing keys: {', '.join(missing)}")
        vals = {}
        for key, tab in doc.items():
            if not isinstance(tab, dict) or set(tab) != {"value", "unit", "reason"}:
                raise InputError(f"{p.name}: {key}: expected a table with value, unit, reason")
            vals[key] = tab["value"]
        vals["seed"] = int(vals["seed"])
        vals.update(overrides)
        return cls(**vals)


@dataclass(frozen=True)
class DemConfig:
    """A complete DEM scene definition: enclosure + particles + contact law + gravity + numerics.

    Parameters
    ----------
    enclosure : Enclosure
    particles : ParticleSpec
    contact : ContactLaw
    gravity : tuple of 3 float
        Gravitational acceleration vector (m/s^2), e.g. ``(0, 0, -9.81)``.
    numerics : Numerics
    """

    enclosure: Enclosure
    particles: ParticleSpec
    contact: ContactLaw
    gravity: tuple[float, float, float]
    numerics: Numerics

    def __post_init__(self):
        g = tuple(float(x) for x in self.gravity)
        if len(g) != 3 or not all(math.isfinite(x) for x in g) or math.hypot(*g) > 1e4:
            raise InputError(f"DemConfig.gravity = {self.gravity!r}; valid: 3 finite numbers, |g| <= 1e4 m/s^2")
        object.__setattr__(self, "gravity", g)
        if self.particles.diameter >= min(self.enclosure.length, self.enclosure.width, self.enclosure.height):
            raise InputError(f"ParticleSpec.diameter = {self.particles.diameter!r} m; valid: smaller than the "
                             f"enclosure's smallest inner dimension")

    @classmethod
    def from_inputs(cls, inputs, friction_model: str = "coulomb", numerics: Numerics | None = None,
                    **numeric_overrides) -> "DemConfig":
        """The paper's scene (Table 2) from ``sim.parameters.load_inputs()``-style inputs."""
        g = float(inputs["gravity"])
        return cls(Enclosure.from_inputs(inputs), ParticleSpec.from_inputs(inputs),
                   ContactLaw.from_inputs(inputs, friction_model), (0.0, 0.0, -g),
                   numerics or Numerics.from_file(**numeric_overrides))

    def replace(self, **changes) -> "DemConfig":
        """A validated copy with some fields replaced."""

        return replace(self, **changes)

    # -- derived numbers ---------------------------------------------------
    def contact_time(self, impact_speed: float, wall_speed: float | None = None) -> float:
        """Shortest undamped Hertz contact time (s) over particle-particle contacts at ``impact_speed``
        and wall contacts at ``wall_speed`` (m/s; default ``impact_speed``)."""
        v = _positive("DemConfig.contact_time", "impact_speed", impact_speed, "m/s")
        vw = v if wall_speed is None else _positive("DemConfig.contact_time", "wall_speed", wall_speed, "m/s")
        r, m = self.particles.radius, self.particles.mass
        t_pp = hertz_contact_time(0.5 * m, self.contact.k_pp(r, r), v)
        t_pw = hertz_contact_time(m, self.contact.k_pw(r), vw)
        return min(t_pp, t_pw)

    def overlap_speeds(self, overlap_pp: float, overlap_pw: float) -> tuple[float, float]:
        """Impact speeds (m/s), particle-particle and against a wall, whose undamped Hertz impacts
        reach the overlaps ``overlap_pp`` and ``overlap_pw`` (m) (:func:`hertz_overlap_speed`)."""
        r, m = self.particles.radius, self.particles.mass
        return (hertz_overlap_speed(0.5 * m, self.contact.k_pp(r, r), overlap_pp),
                hertz_overlap_speed(m, self.contact.k_pw(r), overlap_pw))

    def time_step(self, impact_speed: float) -> float:
        """Default time step (s): ``dt_fraction`` x :meth:`contact_time`."""
        return self.numerics.dt_fraction * self.contact_time(impact_speed)

    def check_time_step(self, dt: float, impact_speed: float) -> float:
        """Refuse (InputError) a time step above ``dt_limit_fraction`` x the contact time."""
        dt = _positive("DemConfig", "dt", dt, "s")
        tc = self.contact_time(impact_speed)
        lim = self.numerics.dt_limit_fraction * tc
        if dt > lim * (1.0 + 1e-12):
            raise InputError(f"dt = {dt:.6g} s; valid: <= {lim:.6g} s ({self.numerics.dt_limit_fraction:g} x the "
                             f"Hertz contact time {tc:.6g} s at impact speed {impact_speed:.6g} m/s)")
        return dt
