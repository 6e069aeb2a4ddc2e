"""The four configurations of the paper (Sec. 3.2, Fig. 6) as segmented beams.

Configuration 1 (``baseline``) and 2 (``pd``) are the primary structure alone:
host beam with the tip block, the accelerometer and the enclosure at
``x = L1``.  Configurations 3 (``absorber``) and 4 (``tmpd``) add the TMPD beam
from ``x = L1`` with the enclosure at its tip ``x = L1 + L2``.  Particles are
``"absent"``, ``"detached"`` (in the enclosure touching nothing: no modal mass, the same beam as
absent) or ``"glued"`` (glued to the floor: a rigid mass in the enclosure); the words are those of
:mod:`sim.configs`.

What Table 1's masses include is the input ``masses.reading``:

``separate``
    M_t1 is the block alone, M_t2 the empty enclosure; the accelerometer and the
    particles are added to them.
``block_includes_accelerometer``
    M_t1 already holds the accelerometer (its mass is not added again).
``enclosure_includes_particles``
    M_t2 holds the particles: the empty enclosure weighs M_t2 minus their mass.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq

from tmpd.sim.beam import RigidBody, Segment, SegmentedBeam
from tmpd.sim.configs import ABSENT, DETACHED, GLUED, STRUCTURE_PARTICLES, Config
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import Inputs

#: the particle states :func:`build` takes (:mod:`sim.configs`)
PARTICLE_STATES = STRUCTURE_PARTICLES


def particle_mass(inputs: Inputs) -> float:
    """Total mass of the particles (kg): count × density × π d³/6."""
    d = inputs["particles.diameter"]
    return inputs["particles.count"] * inputs["particles.density"] * math.pi * d**3 / 6.0


def empty_enclosure_mass(inputs: Inputs) -> float:
    """Mass of the empty enclosure (kg) under the input ``masses.reading``."""
    m = inputs["enclosure.mass"]
    if inputs["masses.reading"] == "enclosure_includes_particles":
        m -= particle_mass(inputs)
    if m <= 0:
        raise InputError(f"enclosure.mass = {inputs['enclosure.mass']:g} kg is not more than the particles' "
                         f"{particle_mass(inputs):g} kg under masses.reading = 'enclosure_includes_particles'")
    return m


@dataclass(frozen=True)
class EnclosureGeometry:
    """A closed box of uniform wall thickness around the inner dimensions (m, kg·m²)."""

    wall: float
    outer_length: float
    outer_height: float
    inertia_com: float  # pitch inertia about its own centre of mass (kg·m²)


def enclosure_geometry(inputs: Inputs) -> EnclosureGeometry:
    """Wall thickness that gives the empty enclosure its mass at its density, and its pitch inertia.

    Solves ``ρ[(L+2t)(W+2t)(H+2t) − LWH] = m`` for ``t``; the inertia about
    the width axis through the centre is ``ρ/12 [V_o(L_o²+H_o²) − V_i(L²+H²)]``.
    """

    L, W, H = (inputs[f"enclosure.inner_{k}"] for k in ("length", "width", "height"))
    rho, m = inputs["enclosure.density"], empty_enclosure_mass(inputs)
    shell = lambda t: rho * ((L + 2 * t) * (W + 2 * t) * (H + 2 * t) - L * W * H) - m
    t = brentq(shell, 0.0, max(L, W, H))
    Lo, Wo, Ho = L + 2 * t, W + 2 * t, H + 2 * t
    J = rho / 12.0 * (Lo * Wo * Ho * (Lo**2 + Ho**2) - L * W * H * (L**2 + H**2))
    return EnclosureGeometry(t, Lo, Ho, J)


def bed_height(inputs: Inputs) -> float:
    """Height of the settled bed (m): ``N V_p / (φ L W)`` at the packing fraction φ, at most the inner height."""
    d = inputs["particles.diameter"]
    L, W = inputs["enclosure.inner_length"], inputs["enclosure.inner_width"]
    vol = inputs["particles.count"] * math.pi * d**3 / 6.0
    return min(vol / (inputs["particles.packing_fraction"] * L * W), inputs["enclosure.inner_height"])


def floor_height(inputs: Inputs) -> float:
    """Height of the enclosure's inner floor above the beam axis (m): half the TMPD beam's thickness
    plus the floor's wall."""
    return 0.5 * inputs["tmpd_beam.thickness"] + enclosure_geometry(inputs).wall


def bed_inertia(inputs: Inputs) -> float:
    """Pitch inertia of the bed glued to the floor (kg·m²), about the beam axis below its centre.

    A uniform slab of the enclosure's inner length and the bed height, plus
    ``m z²`` for its centre at ``z`` = :func:`floor_height` + half the bed above
    the beam axis (the bed swings about the axially rigid beam), plus the
    spheres' own spin inertia (2/5 m r² each).
    """
    m = particle_mass(inputs)
    d = inputs["particles.diameter"]
    h = bed_height(inputs)
    z = floor_height(inputs) + 0.5 * h
    return m * (inputs["enclosure.inner_length"] ** 2 + h**2) / 12.0 + m * z**2 + 0.4 * m * (d / 2) ** 2


@dataclass(frozen=True)
class Structure:
    """A configuration as a beam plus what the dynamics need to know about it.

    Attributes
    ----------
    config : str  One of :data:`CONFIGURATIONS`.
    particles : str  One of :data:`PARTICLE_STATES`.
    beam : SegmentedBeam  The modal model.
    primary_tip : float  x of the tip of the primary structure, the force/accelerometer point (m).
    enclosure_x : float  x of the enclosure's node (m).
    enclosure_floor : (float, float)  Where the centre of the enclosure's inner floor sits relative to
        its node (m): axially, the enclosure's centre-of-mass offset (its particles' centre when
        glued), and above the beam axis, :func:`floor_height`; the pivot of the rotating enclosure
        is the node (``fidelity.enclosure_rotation``).
    """

    config: str
    particles: str
    beam: SegmentedBeam
    primary_tip: float
    enclosure_x: float
    enclosure_floor: tuple[float, float] = (0.0, 0.0)


def build(inputs: Inputs, config: str, particles: str = DETACHED) -> Structure:
    """The segmented beam of a configuration (SI inputs from :func:`sim.parameters.load_inputs`);
    ``particles`` one of :data:`PARTICLE_STATES`."""
    cfg = Config.parse(config)
    config = cfg.value
    if particles not in PARTICLE_STATES:
        raise InputError(f"particles = {particles!r}; valid: {', '.join(PARTICLE_STATES)}")
    if not cfg.has_particles and particles == GLUED:
        particles = ABSENT  # configurations 1 and 3 hold no particles
    g = inputs.get
    host = Segment.rectangular(g("host_beam.length"), g("host_beam.width"), g("host_beam.thickness"),
                               g("host_beam.youngs_modulus"), g("host_beam.density"), "host_beam")
    reading = g("masses.reading")
    m_acc = 0.0 if reading == "block_includes_accelerometer" else g("accelerometer.mass")
    m_p = particle_mass(inputs)
    m_enc = empty_enclosure_mass(inputs)
    e1 = g("tip_block.com_offset")
    block = RigidBody.from_com(g("tip_block.mass"), e1, g("tip_block.rotary_inertia"), "tip_block")
    block = block + RigidBody.from_com(m_acc, 0.0, 0.0, "accelerometer")
    on_tmpd = cfg.has_absorber
    e_enc = g("enclosure.com_offset") if on_tmpd else e1  # on the block, the enclosure shares its centre
    enclosure = RigidBody.from_com(m_enc, e_enc, g("enclosure.rotary_inertia"), "enclosure")
    if particles == GLUED:
        enclosure = enclosure + RigidBody.from_com(m_p, e_enc, bed_inertia(inputs), "particles")
    floor = (float(e_enc), floor_height(inputs))
    clamp = g("clamp.rotational_stiffness")
    L1 = host.length
    if on_tmpd:
        tmpd = Segment.rectangular(g("tmpd_beam.length"), g("tmpd_beam.width"), g("tmpd_beam.thickness"),
                                   g("tmpd_beam.youngs_modulus"), g("tmpd_beam.density"), "tmpd_beam")
        link = g("tip_block.tmpd_root_offset")
        beam = SegmentedBeam((host, tmpd), (block, enclosure), clamp, ("host_beam", "tmpd_beam"), (link,))
        return Structure(config, particles, beam, L1, float(beam.node_x[-1]), floor)
    beam = SegmentedBeam((host,), (block + enclosure,), clamp, ("host_beam",))
    return Structure(config, particles, beam, L1, L1, floor)
