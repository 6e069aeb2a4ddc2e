"""3-D DEM engine for the particle enclosure (paper Sec. 2.2, Eqs. 12-21).

Layers: compiled kernels over flat float64 arrays in SI (:mod:`.kernel`,
:mod:`.neighbours`, :func:`.contact.contact_force`) under a thin layer of
frozen dataclasses that validate once (:mod:`.bodies`, :mod:`.contact`).

The narrow interface a coupled simulator uses (see :mod:`.state`)::

    from tmpd.sim.dem import DemConfig, DemState, advance, advance_constant_acceleration
    cfg = DemConfig.from_inputs(load_inputs())
    state = DemState.create(cfg, positions, dt=cfg.time_step(v_max), impact_speed=v_max)
    res = advance_constant_acceleration(state, n_sub, B, V, A)   # enclosure at state.time
    res.force_mean, res.moment_mean      # particles on the enclosure (N, N m about the floor centre)
    res.force, res.moment                # per substep with record=("force", "moment")
    res.ledger_increment                 # energy ledger increments (J), see sim.dem.ledger
    warm = state.copy()                  # everything is in arrays: copies continue bit-identically

Frame: the lab frame (moving analytic walls), so the ledger's work of the
enclosure is the lab-frame work of the walls on the particles.
"""
from .bodies import DemConfig, Enclosure, Numerics, ParticleSpec
from .contact import ContactLaw, hertz_contact_time, restitution_from_alpha, tsuji_alpha
from .ledger import Ledger
from .state import (DemError, DemState, StepResult, advance, advance_constant_acceleration,
                    constant_acceleration_path)

__all__ = ["ContactLaw", "DemConfig", "DemError", "DemState", "Enclosure", "Ledger", "Numerics", "ParticleSpec",
           "StepResult", "advance", "advance_constant_acceleration", "constant_acceleration_path",
           "hertz_contact_time", "restitution_from_alpha", "tsuji_alpha"]
