"""One vocabulary for configurations and particle states (sim.configs), shared by the structure and the scene."""
import numpy as np
import pytest

from tmpd.sim.configs import (ABSENT, CONFIGURATIONS, DETACHED, FREE, GLUED, SCENE_PARTICLES, STRUCTURE_PARTICLES,
                         Config, structure_state)
from tmpd.sim.coupled import Excitation, Scene
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import load_inputs
from tmpd.sim.structure import build

INPUTS = load_inputs()


def test_configurations_know_what_they_hold():
    assert CONFIGURATIONS == ("baseline", "pd", "absorber", "tmpd")
    assert [c.number for c in Config] == [1, 2, 3, 4]
    assert [c.value for c in Config if c.has_particles] == ["pd", "tmpd"]
    assert [c.value for c in Config if c.has_absorber] == ["absorber", "tmpd"]
    assert Config.parse("tmpd") is Config.TMPD and Config.parse(Config.PD) is Config.PD
    with pytest.raises(InputError, match=r"^config = 'tmd'; valid: baseline, pd, absorber, tmpd$"):
        Config.parse("tmd")


def test_each_word_means_one_thing():
    """The scene's words and the structure's share only ``glued`` (and ``absent``), meaning the same."""
    assert SCENE_PARTICLES == ("free", "glued", "auto") and STRUCTURE_PARTICLES == ("absent", "detached", "glued")
    assert structure_state(FREE) == DETACHED and structure_state(GLUED) == GLUED and structure_state(ABSENT) == ABSENT
    with pytest.raises(InputError, match="particles = 'fixed'; valid: absent, detached, glued"):
        build(INPUTS, "pd", "fixed")
    with pytest.raises(InputError, match="particles = 'free'; valid: absent, detached, glued"):
        build(INPUTS, "pd", "free")   # "free" is the DEM bed of a scene, not a modal model



@pytest.mark.parametrize("config", ["pd", "tmpd"])
def test_structure_and_scene_agree_on_glued_and_free(config):
    """``build(.., "glued")`` is the glued-bed model a ``Scene(particles="glued")`` runs; a free
    (DEM) scene's modal model is the detached structure, the particles-free natural frequencies."""
    ex = Excitation("force", 0.11, 6.0)
    glued = Scene(INPUTS, config, ex, particles="glued")
    assert glued.particles == "glued" and not glued.uses_dem and glued.structure.particles == GLUED
    f_glued = build(INPUTS, config, GLUED).beam.modes(2).frequency
    np.testing.assert_array_equal(glued.structure.beam.modes(2).frequency, f_glued)
    np.testing.assert_allclose(glued.modal.omega[:2] / (2 * np.pi), f_glued, rtol=1e-12)
    free = Scene(INPUTS, config, ex, particles="free")
    assert free.particles == "free" and free.uses_dem and free.structure.particles == DETACHED
    f_detached = build(INPUTS, config, DETACHED).beam.modes(2).frequency
    np.testing.assert_array_equal(free.structure.beam.modes(2).frequency, f_detached)
    assert np.all(f_glued < f_detached)   # the glued bed's mass lowers the frequencies


@pytest.mark.parametrize("config", ["baseline", "absorber"])
def test_configurations_without_particles_report_absent(config):
    s = Scene(INPUTS, config, Excitation("force", 0.11, 6.0), particles="glued")
    assert s.particles == ABSENT and s.structure.particles == ABSENT and not s.uses_dem
    np.testing.assert_array_equal(build(INPUTS, config, GLUED).beam.modes(2).frequency,
                                  build(INPUTS, config, DETACHED).beam.modes(2).frequency)
