"""The configurations of the paper and the words for the particles' state, defined once.

Configurations (Sec. 3.2, Fig. 6): :class:`Config`, with what each holds (``has_particles``: an
enclosure with particles, 2 and 4; ``has_absorber``: the TMPD beam, 3 and 4).

Particle states, one vocabulary for the whole model; a word means the same wherever it appears:

``absent``    the configuration holds no particles (1 and 3)
``free``      the particles move freely in the enclosure: the DEM bed (a :class:`sim.coupled.Scene`)
``glued``     the particles glued to the enclosure's floor: a rigid mass moving with it (a scene
              without DEM, and the structure's particles-fixed modal model)
``detached``  the particles in the enclosure touching nothing: no modal mass (the structure's
              particles-free natural frequencies; a free bed's modal model, the DEM adding its forces)
``auto``      a scene's request: glued where the bed cannot lift off, else free

A scene is asked for :data:`SCENE_PARTICLES` and reports ``free``, ``glued`` or ``absent`` (the
``particles`` column of the result tables); :func:`sim.structure.build` takes
:data:`STRUCTURE_PARTICLES`; :func:`structure_state` maps the first onto the second.
"""
from __future__ import annotations

from enum import Enum

from tmpd.sim.errors import InputError

ABSENT = "absent"
FREE = "free"
GLUED = "glued"
DETACHED = "detached"
AUTO = "auto"

#: what a scene can be asked for (:class:`sim.coupled.Scene`)
SCENE_PARTICLES = (FREE, GLUED, AUTO)
#: the particle states of a modal model (:func:`sim.structure.build`)
STRUCTURE_PARTICLES = (ABSENT, DETACHED, GLUED)

_STRUCTURE_OF_SCENE = {ABSENT: ABSENT, FREE: DETACHED, GLUED: GLUED}


def structure_state(scene_particles: str) -> str:
    """The modal model's particle state for a scene's resolved state (``absent``, ``free`` or
    ``glued``): a free bed's beam carries no particle mass (``detached``; the DEM adds its forces)."""
    try:
        return _STRUCTURE_OF_SCENE[scene_particles]
    except KeyError:
        raise InputError(f"particles = {scene_particles!r}; valid: {', '.join(_STRUCTURE_OF_SCENE)}") from None


class Config(Enum):
    """A configuration of the paper; the value is its name in inputs and result tables."""

    BASELINE = "baseline"  # 1: the primary structure alone
    PD = "pd"  # 2: the particle damper at the primary tip
    ABSORBER = "absorber"  # 3: the TMPD beam with an empty enclosure (a tuned mass absorber)
    TMPD = "tmpd"  # 4: the TMPD beam with the particles

    @classmethod
    def parse(cls, name) -> "Config":
        """The configuration named ``name`` (a :class:`Config` passes through); else an InputError."""
        if isinstance(name, cls):
            return name
        for c in cls:
            if c.value == name:
                return c
        raise InputError(f"config = {name!r}; valid: {', '.join(CONFIGURATIONS)}")

    @property
    def number(self) -> int:
        """The paper's number of the configuration (1–4)."""
        return list(Config).index(self) + 1

    @property
    def has_particles(self) -> bool:
        """Whether the enclosure holds particles (2 and 4)."""
        return self in (Config.PD, Config.TMPD)

    @property
    def has_absorber(self) -> bool:
        """Whether the TMPD beam carries the enclosure (3 and 4)."""
        return self in (Config.ABSORBER, Config.TMPD)


#: the configurations' names, in the paper's order
CONFIGURATIONS = tuple(c.value for c in Config)
