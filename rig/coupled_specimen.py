r"""The coupled beam–DEM simulator on the shaker table: :class:`rig.specimen.Specimen` over a
:class:`sim.coupled.Scene`.

Any configuration works: the linear ones (``baseline``, ``absorber``, ``particles="glued"``) step
the modal model alone, ``pd``/``tmpd`` with free particles also run the DEM inside each macro step
(:class:`sim.coupled.CoupledStepper`).  For the linear ones :func:`linear_specimen` gives the same
model as a :class:`rig.specimen.LinearSpecimen` (exact zero-order hold, faster); the tests check
that the two agree.

Mapping of one rig step ``[t, t + dt)`` onto the simulator
------------------------------------------------------------
The rig hands over the table acceleration held over the step (a float) or over ``n`` equal
substeps (``n`` values, each the substep's mean).  Each substep of ``dt / n`` is ``k`` macro steps
``H = dt / (n k)`` of the coupled stepper with the base acceleration constant at that substep's
value (``a0 = a1``; the stepper's first-order hold is then exact for the held input);
``k = ceil((dt / n) / max_macro_step)``.  ``max_macro_step`` defaults to the fidelity's
``max_macro_step`` when the DEM runs (the particle force is held over a macro step, so the
coupling's energy error grows with its length; ``data/fidelity.toml``), and to one macro step per
substep without DEM (the modal step is exact for the held input).  At the rig's 2048 Hz one
macro step per rig step gives 170–512 steps per drive cycle over 4–12 Hz.

Masses and the reaction (the protocol's convention)
---------------------------------------------------
With the structure's total mass :math:`M_s` (beam, bodies, accelerometer; glued particles
included; free particles not: they are the DEM's) and the base participation
:math:`\Gamma_r` of the retained modes, the stepper's reaction on the base at the end of a step is

.. math::  R = -\Big(M_s a + \sum_r \Gamma_r \ddot\eta_r\Big) + (F_p + m_p g)
           = -\Big(M_s - \sum_r\Gamma_r^2\Big) a + F_{rest}

(:math:`\ddot\eta_r = -\Gamma_r a + \dots`), so

* ``instantaneous_mass`` :math:`m_0 = M_s - \sum_r \Gamma_r^2` (kg), the residual mass of the
  truncated modal model, which the rig lumps into the table;
* :math:`F_{rest} = R + m_0 a` depends on the state only: the modal springs and dampers and the
  particles' dynamic force :math:`F_p + m_p g` on the enclosure (their weight is static and
  belongs to the sag), passed one step behind by the rig.  The particles (4.3 g) are light beside
  the 60 g armature, so lagging their force is stable;
* ``static_mass`` :math:`M_s + m_p` (kg, :math:`m_p` only with free particles): everything the
  table carries.

``step`` returns :math:`R` (N, the force on the table, positive along positive table motion) and
the primary tip's absolute acceleration averaged over the step: the change of its absolute
velocity :math:`\sum_r \phi_r(L_1)\dot\eta_r + \dot g` over the step divided by ``dt`` (exact,
whatever happens inside the step).

A DEM error inside a step (:class:`sim.dem.state.DemError`) is raised as :class:`SimulatorStop`,
a :class:`rig.shaker.RigStop`: the sine-test drivers then end the run with the points measured
so far kept and the DEM's message as the failure.

State
-----
:meth:`CoupledSpecimen.get_state` copies the modal state, the base's displacement and velocity,
the held particle force and the DEM state; :meth:`~CoupledSpecimen.set_state` restores it;
:meth:`~CoupledSpecimen.reset` returns to rest (zero relative motion, the scene's settled bed,
the base at rest).  The stepper is built lazily at the first step, for the macro step that step
needs; a later step of another length rebuilds it from the current state (the DEM's time step is
tied to the macro step).  The energy ledger (:meth:`~CoupledSpecimen.ledger`) counts from the last
(re)build of the stepper.
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from tmpd.rig.shaker import RigStop
from tmpd.rig.specimen import LinearSpecimen, SpecimenStep
from tmpd.sim.coupled import Scene
from tmpd.sim.dem.state import DemError
from tmpd.sim.errors import InputError
from tmpd.sim.structure import particle_mass

__all__ = ["CoupledSpecimen", "CoupledState", "SimulatorStop", "linear_specimen"]


class SimulatorStop(RigStop):
    """The specimen's simulator refused to go on (a :class:`sim.dem.state.DemError`: e.g. an
    overlap beyond the DEM's limit).  A :class:`RigStop`, so the sine-test drivers end the run
    and keep the points measured; ``limit`` is ``"simulator"``, the DEM's message in ``detail``."""

    def __init__(self, detail: str, frequency_hz: float = math.nan, time_s: float = math.nan):
        super().__init__("simulator", math.nan, math.nan, "", frequency_hz, time_s, detail=detail)

    def _message(self) -> str:
        at = f" at {self.frequency_hz:.2f} Hz" if math.isfinite(self.frequency_hz) else ""
        when = f" (t = {self.time_s:.3f} s)" if math.isfinite(self.time_s) else ""
        return f"specimen simulator stopped{at}{when}: {self.detail}"


class CoupledState(NamedTuple):
    """A copy of a :class:`CoupledSpecimen`'s state.

    eta, etad : ndarray  Modal coordinates (kg^0.5 m) and their rates.
    base_displacement, base_velocity : float  Base (table) displacement (m) and velocity (m/s).
    particle_force : float  Particles' mean force on the enclosure over the last macro step (N,
        vertical, weight included).
    time : float  Specimen time (s).
    dem : DemState or None  A deep copy of the DEM state (None without free particles).
    macro_step : float or None  The macro step H (s) the DEM state's time step belongs to (None:
        the rest state before any step).
    macro_per_substep : int  Macro steps per rig substep when the state was taken.
    particle_moment : float or None  With ``fidelity.enclosure_rotation``: the particles' mean moment
        about the enclosure's node over the last macro step (N m, conjugate to the slope, weight
        included); None: the weight's at rest.
    adapt_clock : float  Specimen time (s) of the last resize of the adaptive DEM step.
    """

    eta: np.ndarray
    etad: np.ndarray
    base_displacement: float
    base_velocity: float
    particle_force: float
    time: float
    dem: Any
    macro_step: float | None
    macro_per_substep: int = 1
    particle_moment: float | None = None
    adapt_clock: float = 0.0


def _residual_mass(scene) -> tuple[float, float]:
    """(M_s, sum Gamma^2) of a scene (kg)."""
    M = float(scene.structure.beam.total_mass)
    g = np.asarray(scene.modal.gamma, dtype=float)
    return M, float(g @ g)


class CoupledSpecimen:
    """A :class:`sim.coupled.Scene` as a rig specimen (module docstring).

    Parameters
    ----------
    scene : sim.coupled.Scene  Any configuration; its excitation is not used (the rig drives the
        base), its fidelity sets the modes and the DEM numerics, its seed the settled bed.
    max_macro_step : float, optional  Largest macro step (s); default the scene's
        ``fidelity.max_macro_step`` with the DEM, one macro step per rig substep without.
    name : str, optional
    adapt_every_s : float  With ``fidelity.dem_dt_adaptive`` (the default), the DEM step is resized
        (:meth:`sim.coupled.CoupledStepper.adapt_dem_step`) every this much specimen time (s), from
        the particles' fastest motion since the last resize. The rig does not tell the specimen its
        drive period, so the default 0.25 s is the longest period of the 4-12 Hz band: every window
        spans at least one whole drive cycle, as the simulator's own per-cycle rule does.
    """

    def __init__(self, scene, max_macro_step: float | None = None, name: str | None = None,
                 adapt_every_s: float = 0.25):
        if not isinstance(scene, Scene):
            raise InputError(f"scene = {type(scene).__name__}; valid: a sim.coupled.Scene")
        if max_macro_step is not None and not (math.isfinite(max_macro_step) and max_macro_step > 0):
            raise InputError(f"max_macro_step = {max_macro_step!r} s; valid: a finite number > 0 s")
        if not (math.isfinite(adapt_every_s) and adapt_every_s > 0):
            raise InputError(f"adapt_every_s = {adapt_every_s!r} s; valid: a finite number > 0 s")
        self.scene = scene
        self.adaptive = bool(scene.uses_dem and scene.fidelity.dem_dt_adaptive)
        self.adapt_every_s = float(adapt_every_s)
        self._t_adapt = 0.0
        if max_macro_step is None and scene.uses_dem:
            max_macro_step = getattr(scene.fidelity, "max_macro_step", None)
        self.max_macro_step = max_macro_step
        M, g2 = _residual_mass(scene)
        if scene.uses_dem:
            m_p = particle_mass(scene.inputs)
        else:
            m_p = 0.0
        self._m0 = M - g2
        self._M = M + m_p
        self.particle_mass = m_p
        self.name = name or f"{scene.config} (particles {scene.particles}), coupled simulator"
        self._st = None
        self._h: float | None = None
        self._k = 1
        self._time = 0.0

    # ---- protocol
    @property
    def instantaneous_mass(self) -> float:
        """:math:`m_0 = M_s - \\sum_r\\Gamma_r^2` (kg)."""
        return self._m0

    @property
    def static_mass(self) -> float:
        """:math:`M_s + m_p` (kg)."""
        return self._M

    @property
    def stepper(self):
        """The current :class:`sim.coupled.CoupledStepper` (None before the first step)."""
        return self._st

    def _ensure(self, h: float) -> None:
        """A stepper whose substeps of ``h`` (s) are whole numbers of macro steps."""
        if self._st is not None and self._h == h:
            return
        k = 1 if self.max_macro_step is None else max(1, int(math.ceil(h / self.max_macro_step - 1e-9)))
        H = h / k
        if self._st is None:
            self._st = self.scene.stepper(H)
            self._st.t = self._time
        else:
            self._rebuild(self._capture(), H)
        self._h, self._k = h, k

    def _capture(self) -> CoupledState:
        st = self._st
        return CoupledState(st.eta.copy(), st.etad.copy(), float(st.gb), float(st.gv), float(st.Fp),
                            float(st.t), st.dem.copy() if st.dem is not None else None, float(st.H), self._k,
                            float(st.Mp), self._t_adapt)

    def _rebuild(self, s: CoupledState, H: float) -> None:
        """A new stepper of macro step ``H`` holding state ``s``."""
        st = self.scene.stepper(H, dem_state=s.dem, beam_state=(s.eta, s.etad, s.base_displacement, s.base_velocity),
                                base_velocity=s.base_velocity)
        self._restore_into(st, s, dem_copied=True)
        self._st = st

    def _restore_into(self, st, s: CoupledState, dem_copied: bool = False) -> None:
        st.set_motion(s.eta, s.etad, s.base_displacement, s.base_velocity, s.particle_force, s.time,
                      None if dem_copied else s.dem, s.particle_moment)

    def step(self, a_base: float | np.ndarray, dt: float) -> SpecimenStep:
        """Advance ``dt`` (s) under the held base acceleration(s) ``a_base`` (m/s^2).

        Returns the reaction on the table at the end of the step (N) and the primary tip's
        absolute acceleration averaged over the step (m/s^2).
        """
        a = np.atleast_1d(np.asarray(a_base, dtype=float))
        if a.ndim != 1 or a.size == 0:
            raise InputError(f"a_base of shape {np.shape(a_base)}; valid: a number or a 1-D array of substep values")
        if not (dt > 0 and math.isfinite(dt)):
            raise InputError(f"dt = {dt!r} s; valid: a finite number > 0 s")
        self._ensure(dt / a.size)
        st, k = self._st, self._k
        phi = self.scene.modal.phi_tip
        v0 = float(phi @ st.etad) + st.gv
        held = np.repeat(a, k)  # k macro steps per substep, the base acceleration held over each
        zero = np.zeros(held.size)
        try:
            out = st.march(zero, zero, held, held)
        except RuntimeError as err:
            if isinstance(err, DemError):
                raise SimulatorStop(str(err)) from err
            raise
        v1 = float(phi @ st.etad) + st.gv
        self._time = st.t
        if self.adaptive and self._time - self._t_adapt >= self.adapt_every_s - 1e-12:
            st.adapt_dem_step()
            self._t_adapt = self._time
        return SpecimenStep(float(out.reaction_force[-1]), (v1 - v0) / dt)

    def get_state(self) -> CoupledState:
        """A copy of the state (module docstring); the rest state before the first step."""
        if self._st is None:
            n = self.scene.modal.n
            return CoupledState(np.zeros(n), np.zeros(n), 0.0, 0.0, -self.particle_mass * self.scene.inputs["gravity"],
                                self._time, None, None)
        return self._capture()

    def set_state(self, state: CoupledState) -> None:
        """Restore a state from :meth:`get_state` (the ledger restarts)."""
        if not isinstance(state, CoupledState):
            raise InputError(f"state = {type(state).__name__}; valid: a CoupledState from get_state()")
        n = self.scene.modal.n
        if np.shape(state.eta) != (n,) or np.shape(state.etad) != (n,):
            raise InputError(f"state with {np.size(state.eta)} modes; valid: {n} modes of this scene")
        if self.scene.uses_dem and state.dem is None and state.macro_step is not None:
            raise InputError("state without a DEM state; valid: a state of a scene with free particles")
        if state.macro_step is None:          # the rest state: rebuild lazily from the settled bed
            if np.any(state.eta) or np.any(state.etad):
                raise InputError("state without a macro step must be the rest state")
            self._st, self._h = None, None
            self._time = float(state.time)
            return
        if self._st is not None and self._st.H == state.macro_step:
            self._restore_into(self._st, state)
        else:
            st = self.scene.stepper(state.macro_step, dem_state=state.dem,
                                    beam_state=(state.eta, state.etad, state.base_displacement, state.base_velocity),
                                    base_velocity=state.base_velocity)
            if st.dem is not None:
                st.dem = state.dem.copy()  # bit-identical continuation (not a re-created state)
                st.n_sub = max(1, int(round(st.H / st.dem.dt)))  # the state's own (adapted) DEM step
                st._work = None
            self._restore_into(st, state, dem_copied=True)
            self._st = st
        k = int(state.macro_per_substep)
        self._h, self._k = state.macro_step * k, k
        self._time = float(state.time)
        self._t_adapt = float(state.adapt_clock)

    def reset(self) -> None:
        """Return to rest: zero relative motion, the base at rest, the scene's settled bed."""
        self._st, self._h, self._k = None, None, 1
        self._time = self._t_adapt = 0.0

    # ---- extras
    def ledger(self) -> dict:
        """The coupled stepper's energy ledger (J) since its last (re)build (:meth:`CoupledStepper.ledger`)."""
        if self._st is None:
            return {}
        return self._st.ledger()


def linear_specimen(scene, name: str | None = None) -> LinearSpecimen:
    """The linear configurations' modal model as a :class:`LinearSpecimen` (exact ZOH).

    Built from the scene's own :class:`sim.modal.ModalSystem`: natural frequencies, modal damping,
    base participation :math:`\\Gamma_r`, mode shapes at the primary tip, and the structure's
    total mass (so :math:`m_0 = M_s - \\sum\\Gamma_r^2`, as :class:`CoupledSpecimen`).  Refuses a
    scene with free particles (no linear model).
    """
    if scene.uses_dem:
        raise InputError(f"config = {scene.config!r} with free particles has no linear model; use CoupledSpecimen")
    m = scene.modal
    M = float(scene.structure.beam.total_mass)
    return LinearSpecimen.from_modal(m.omega / (2 * np.pi), m.zeta, m.gamma, m.phi_tip, M,
                                     name=name or f"{scene.config} (particles {scene.particles}), modal model")
