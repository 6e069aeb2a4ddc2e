r"""The coupled beam–DEM simulator: the four configurations under force or base excitation.

A scene is *structure + enclosure + particles + excitation*; configurations 1–4 are
compositions of those parts (:mod:`sim.structure`), not four code paths:

* ``baseline`` (1) and ``absorber`` (3) hold no particles: their steady state is the
  closed-form modal response (:meth:`~sim.modal.ModalSystem.receptance`), and only a run that
  asks for a time history marches in time; no DEM is built.
* ``pd`` (2) and ``tmpd`` (4) put the DEM enclosure at ``x = L1`` or ``x = L1 + L2``. With
  ``particles="glued"`` the particles are a rigid mass on the floor (the particles-fixed modal
  model) and again no DEM runs.

Loop order of one macro step ``t -> t + H`` (``H = T / steps_per_cycle``)::

    drive      N_ext(t), N_ext(t+H) from the excitation (force at L1, or -Γ a_g for a base
               acceleration, prescribed or supplied by a controller)
    enclosure  z_e, v_e, a_e at t from the modal state (a_e with the particle force of the last step)
    DEM        n_sub substeps (dt = H / n_sub) with the enclosure at constant acceleration a_e
               from (z_e, v_e); returns the particles' mean force F_p on the enclosure over the step
    beam       exact first-order-hold step of the modal equations with
               N = N_ext (linear over the step) + φ_e (F_p + m_p g) (held)
    ledger     trapezoidal work of the drive, damping dissipation; F_p Δz_e exactly (held force)
    cycle      at the end of each drive period: Fourier sums of the response over the period
               (:class:`sim.signal.CycleSums`),
               the steady-state test; with ``fidelity.dem_dt_adaptive`` (the default) the DEM
               step for the next period from the bed's contacts
               (:meth:`CoupledStepper.adapt_dem_step`; the first period runs at the fixed step,
               sized for the worst impact the scene could see; an external controller's stepper
               keeps the fixed step unless it calls the method)

The macro steps of a period run in one compiled loop (:mod:`sim.coupled_kernel`); only the
per-cycle work (Fourier sums, ledger, steady-state test) is Python.

``F_p + m_p g`` is what reaches the beam: the modal coordinates are measured from the static
equilibrium under the particles' weight, so the static offset appears neither as work nor as
remaining energy (the particles' gravitational energy is booked relative to the floor).

With ``fidelity.enclosure_rotation`` (off by default) the enclosure is a rigid body on its node that
also turns with the beam's slope θ = φ'_e·η there: the pivot is the node, the inner floor's centre
sits at the structure's enclosure offset from it (axially the enclosure's centre of mass,
``enclosure.com_offset`` on the TMPD beam, and above the beam axis by half the TMPD beam's thickness
plus the floor's wall: :attr:`sim.structure.Structure.enclosure_floor`), the DEM's walls turn with θ
(θ on the same constant-acceleration path over a macro step as the node's height), and the
particles' moment M about the node joins the force, N = … + φ_e (F_p + m_p g) + φ'_e (M − M_0),
held likewise; M_0 = −m_p g e is the weight's moment at rest (the bed centred over the floor at
the axial offset e), which, like the weight, belongs to the static equilibrium. The ledger's
``work_particles_on_beam`` then includes ∫(M − M_0) dθ and the particles' stored energy is booked
relative to the floor's centre of mass point (``- m_p g Δz_e + M_0 Δθ``). Gravity stays vertical.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import NamedTuple

import numpy as np

from tmpd.sim import coupled_kernel as CK
from tmpd.sim.configs import ABSENT, AUTO, FREE, GLUED, SCENE_PARTICLES, Config, structure_state
from tmpd.sim.dem import DemConfig, DemState
from tmpd.sim.dem import kernel as K
from tmpd.sim.dem.contact import FRICTION_MODELS
from tmpd.sim.dem.initial import settle
from tmpd.sim.dem.state import _raise
from tmpd.sim.errors import InputError
from tmpd.sim.modal import ModalSystem
from tmpd.sim.parameters import Inputs, data_dir, read_toml
from tmpd.sim.signal import CycleSums
from tmpd.sim.steady import RULES, PhasorRule, block_cycles, flat_steady, flat_window
from tmpd.sim.structure import Structure, build, particle_mass
from tmpd.sim import validity as V

#: what a scene's particles can be asked to be (:mod:`sim.configs`)
PARTICLE_MODES = SCENE_PARTICLES


# -- inputs ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Excitation:
    """A harmonic drive.

    Parameters
    ----------
    kind : str  ``"force"``: point force ``A sin(2π f t)`` at x = L1 (Sec. 4); ``"base"``: base
        acceleration ``G sin(2π f t)`` (Sec. 3, ideal shaker).
    amplitude : float  A (N) or G (m/s²), > 0.
    frequency : float  f (Hz), > 0.
    """

    kind: str
    amplitude: float
    frequency: float

    def __post_init__(self):
        if self.kind not in ("force", "base"):
            raise InputError(f"excitation kind = {self.kind!r}; valid: 'force' or 'base'")
        unit = "N" if self.kind == "force" else "m/s^2"
        for name, v, u in (("amplitude", self.amplitude, unit), ("frequency", self.frequency, "Hz")):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0 < v < math.inf):
                raise InputError(f"excitation {name} = {v!r} {u}; valid: a finite number > 0 {u}")

    @property
    def omega(self) -> float:
        return 2 * math.pi * self.frequency

    def value(self, t):
        """Force (N) or base acceleration (m/s²) at time(s) ``t`` (s)."""
        return self.amplitude * np.sin(self.omega * np.asarray(t))

    def base_motion(self, t):
        """Base displacement (m) and velocity (m/s) at ``t`` for a base excitation (zero-mean harmonic)."""
        w = self.omega
        return -self.amplitude / w**2 * np.sin(w * np.asarray(t)), -self.amplitude / w * np.cos(w * np.asarray(t))


@dataclass(frozen=True)
class Fidelity:
    """Numerical settings of a coupled run (defaults in ``data/fidelity.toml``, with reasons)."""

    n_modes: int
    steps_per_cycle: int
    dem_dt_fraction: float
    steady_rtol: float
    steady_cycles: int
    min_cycles: int
    duration_cap: float
    steady_window_tau: float
    stiffness_scale: float
    skin_fraction: float
    max_macro_step: float
    liftoff_fraction: float
    steady_rule: str
    steady_block_tau: float
    enclosure_rotation: bool
    dem_dt_adaptive: bool
    friction_model: str

    def __post_init__(self):
        for f in ("enclosure_rotation", "dem_dt_adaptive"):
            if not isinstance(getattr(self, f), bool):
                raise InputError(f"fidelity.{f} = {getattr(self, f)!r}; valid: true or false")
        if not (isinstance(self.friction_model, str) and self.friction_model in FRICTION_MODELS):
            raise InputError(f"fidelity.friction_model = {self.friction_model!r}; valid: "
                             f"{' or '.join(map(repr, FRICTION_MODELS))}")
        if self.steady_rule not in RULES:
            raise InputError(f"fidelity.steady_rule = {self.steady_rule!r}; valid: {' or '.join(map(repr, RULES))}")
        for f in ("n_modes", "steps_per_cycle", "steady_cycles", "min_cycles"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise InputError(f"fidelity.{f} = {v!r}; valid: an integer >= 1")
        if self.n_modes > 20:  # the exact modal analysis (sim/beam.py) breaks down far beyond
            raise InputError(f"fidelity.n_modes = {self.n_modes}; valid: an integer from 1 to 20")
        if self.steps_per_cycle < 16:
            raise InputError(f"fidelity.steps_per_cycle = {self.steps_per_cycle}; valid: an integer >= 16")
        for f, hi in (("dem_dt_fraction", 0.2), ("steady_rtol", 1.0), ("duration_cap", 1e5),
                      ("steady_window_tau", 100.0), ("steady_block_tau", 100.0), ("stiffness_scale", 1.0), ("skin_fraction", 1.0),
                      ("liftoff_fraction", 1.0), ("max_macro_step", 1.0)):
            v = getattr(self, f)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and 0 < v <= hi):
                raise InputError(f"fidelity.{f} = {v!r}; valid: a number in (0, {hi:g}]")

    @classmethod
    def load(cls, path: Path | None = None, **overrides) -> "Fidelity":
        """``data/fidelity.toml`` (value/unit/reason entries), overridden by keyword arguments."""
        path = path or data_dir() / "fidelity.toml"
        doc = read_toml(path, "fidelity file")
        names = {f.name for f in fields(cls)}
        for key in list(doc) + list(overrides):
            if key not in names:
                raise InputError(f"fidelity: unknown key {key!r}; valid keys: {', '.join(sorted(names))}")
        missing = names - set(doc)
        if missing:
            raise InputError(f"{Path(path).name}: missing keys: {', '.join(sorted(missing))}")
        bad = next((k for k in sorted(names) if not (isinstance(doc[k], dict) and "value" in doc[k])), None)
        if bad is not None:
            raise InputError(f"{Path(path).name}: [{bad}] = {doc[bad]!r}; valid: a table with a value (and its unit and reason)")
        vals = {k: doc[k]["value"] for k in names}
        vals.update(overrides)
        return cls(**vals)

    def as_dict(self) -> dict:
        return asdict(self)


# -- results ------------------------------------------------------------------------------------------
@dataclass
class RunResult:
    """One scene point: what it was, what it gave, how long it took.

    Amplitudes are of the drive-frequency component over the measured whole cycles; the ledger
    is in J over the whole run (from rest, or from the warm-start state).
    """

    config: str
    particles: str
    excitation: Excitation
    fidelity: Fidelity
    seed: int | None
    method: str  # "closed_form", "modal_march" or "coupled_dem"
    amplitude: float  # displacement amplitude of the primary tip, relative to the base (m)
    phase: float  # phase lead of the tip displacement over the drive (rad)
    rms_displacement: float  # m, relative, over the measured cycles
    rms_accel_abs: float  # absolute tip acceleration RMS (m/s^2)
    enclosure_amplitude: float  # relative displacement amplitude of the enclosure node (m)
    steady: bool
    cycles: int
    sim_time: float  # s
    wall_time: float  # s
    ledger: dict = field(default_factory=dict)
    history: dict | None = None  # per-cycle cumulative ledger and amplitudes, when recorded
    final_state: tuple | None = field(default=None, repr=False)  # ((eta, etad, gb, gv), DemState or None): warm start
    cpu_time: float = math.nan  # process CPU time of the run (s): the speed measure on a shared machine
    below: bool = False  # stopped early: its steady amplitude is surely below ``stop_below`` (not steady)
    dem_steps: dict | None = None  # the DEM's steps: count, smallest and largest dt (s), changes (CoupledStepper.dem_steps)
    validity: str = V.OK  # "ok", or why the result is outside the model's envelope (sim.validity, data/validity.toml)

    def to_row(self) -> dict:
        """A flat dict for a pandas row (SI units in the column names' documentation)."""
        row = {"config": self.config, "particles": self.particles, "excitation": self.excitation.kind,
               "level": self.excitation.amplitude, "frequency": self.excitation.frequency, "seed": self.seed,
               "method": self.method, "amplitude": self.amplitude, "phase": self.phase,
               "rms_displacement": self.rms_displacement, "rms_accel_abs": self.rms_accel_abs,
               "enclosure_amplitude": self.enclosure_amplitude, "steady": self.steady, "cycles": self.cycles,
               "sim_time": self.sim_time, "wall_time": self.wall_time, "cpu_time": self.cpu_time,
               "stopped_below": self.below, "validity": self.validity}
        if self.dem_steps is not None:
            row.update({f"dem_{k}": v for k, v in self.dem_steps.items()})
        row.update({f"fidelity_{k}": v for k, v in self.fidelity.as_dict().items()})
        row.update({k: v for k, v in self.ledger.items() if isinstance(v, (int, float))})
        return row


class BedState(NamedTuple):
    """The particles of a bed for a warm start (lab frame), each (n, 3): centres (m), velocities (m/s)
    and angular velocities (rad/s); a :class:`sim.dem.DemState` serves as one too."""

    x: np.ndarray
    v: np.ndarray
    w: np.ndarray


def state_to_json(final_state: tuple) -> str:
    """A run's :attr:`RunResult.final_state` as JSON text (exact: floats by their repr), for a stored
    row that a later run starts from (a chained campaign's next level)."""

    beam, bed = final_state
    eta, etad = np.asarray(beam[0], float), np.asarray(beam[1], float)
    gb, gv = (float(beam[2]), float(beam[3])) if len(beam) == 4 else (0.0, 0.0)
    out = {"eta": eta.tolist(), "etad": etad.tolist(), "base": [gb, gv]}
    if bed is not None:
        out["bed"] = {k: np.asarray(getattr(bed, k), float).tolist() for k in ("x", "v", "w")}
    return json.dumps(out)


def state_from_json(text: str) -> tuple:
    """The inverse of :func:`state_to_json`: ``((eta, etad, gb, gv), BedState or None)``."""

    d = json.loads(text)
    beam = (np.array(d["eta"], float), np.array(d["etad"], float), float(d["base"][0]), float(d["base"][1]))
    bed = d.get("bed")
    return beam, (BedState(*(np.array(bed[k], float).reshape(-1, 3) for k in ("x", "v", "w"))) if bed else None)


# -- the scene ----------------------------------------------------------------------------------------
class Scene:
    """A configuration under one excitation, ready to run.

    Parameters
    ----------
    inputs : Inputs  From :func:`sim.parameters.load_inputs`.
    config : str  One of ``baseline, pd, absorber, tmpd``.
    excitation : Excitation
    fidelity : Fidelity, optional  Default :meth:`Fidelity.load`.
    particles : str  ``"free"`` (DEM), ``"glued"`` (rigid mass on the floor, no DEM) or ``"auto"``:
        glued when the bed cannot lift off, i.e. the enclosure's acceleration amplitude in the glued
        model's steady state stays below ``fidelity.liftoff_fraction`` × g, else free. Ignored for
        the configurations without particles.
    seed : int, optional  Seed of the particles' random initial positions.
    """

    def __init__(self, inputs: Inputs, config: str, excitation: Excitation, fidelity: Fidelity | None = None,
                 particles: str = "free", seed: int | None = None):
        cfg = Config.parse(config)
        if particles not in PARTICLE_MODES:
            raise InputError(f"particles = {particles!r}; valid: {', '.join(PARTICLE_MODES)}")
        self.inputs = inputs
        self.config = cfg.value
        self.excitation = excitation
        self.fidelity = fidelity or Fidelity.load()
        self.has_particles = cfg.has_particles
        self.enclosure_accel_glued = None
        if particles == AUTO and self.has_particles:
            glued = Scene(inputs, config, excitation, self.fidelity, GLUED)
            self.enclosure_accel_glued = glued.enclosure_accel_amplitude()
            lift = self.fidelity.liftoff_fraction * inputs["gravity"]
            particles = GLUED if self.enclosure_accel_glued < lift else FREE
        self.particles = particles if self.has_particles else ABSENT
        self.uses_dem = self.has_particles and particles == FREE
        self.structure: Structure = build(inputs, config, structure_state(self.particles))
        self.modal = ModalSystem(self.structure, self.fidelity.n_modes, inputs["beam.damping_ratio"])
        self.seed = seed if self.uses_dem else None
        self._check_envelope()
        m = self.modal.modes
        primary_segments = (0,)
        self._M_primary = m.mass_matrix(primary_segments, (0,))
        self._K_primary = m.stiffness_matrix(primary_segments, clamp=True)

    # -- validity envelope (sim/validity.py, data/validity.toml) ---------------------------------------
    def _check_envelope(self) -> None:
        """Refuse, before any simulation, a scene outside the envelope's ``before`` limits: the drive
        against the first mode the model leaves out; with the DEM, particles that fit the box, the DEM's
        resolution of the drive and a drive cycle's macro steps."""
        lim = V.limits()
        f = self.excitation.frequency
        V.check_truncation(f, _omitted_mode_hz(self.inputs, self.config, self.structure.particles,
                                               self.fidelity.n_modes), self.fidelity.n_modes, lim)
        if self.uses_dem:
            cfg, _, dt_max = _dem_config(self)
            enc = cfg.enclosure
            V.check_packing(cfg.particles.count, cfg.particles.diameter, enc.length, enc.width, enc.height, lim)
            V.check_dem_resolution(f, dt_max, lim)
            V.check_macro_steps(max(self.fidelity.steps_per_cycle, math.ceil(1.0 / (f * self.fidelity.max_macro_step))),
                                f, lim)

    def deflections(self, tip: complex, enclosure: complex) -> dict[str, tuple[float, float]]:
        """``{what: (amplitude m, beam length m)}`` of a response with tip and enclosure phasors (m, relative
        to the base, one convention): the primary tip against the host beam, and with the absorber the
        enclosure's motion relative to the primary tip against the TMPD beam (:func:`sim.validity.deflection_flags`)."""
        out = {"primary tip": (abs(tip), float(self.inputs["host_beam.length"]))}
        if self.structure.enclosure_x > self.structure.primary_tip:
            out["enclosure relative to the primary tip"] = (abs(enclosure - tip), float(self.inputs["tmpd_beam.length"]))
        return out

    # -- closed form -------------------------------------------------------------------------------
    def steady_state(self) -> RunResult:
        """Closed-form steady state of a scene without DEM (linear modal model)."""
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # an overflow is flagged, not warned
            return self._steady_state()

    def _steady_state(self) -> RunResult:
        if self.uses_dem:
            raise InputError(f"config = {self.config!r} with particles = 'free' has no closed form; use run()")
        t0 = time.perf_counter()
        ex, f = self.excitation, self.excitation.frequency
        w = ex.omega
        if ex.kind == "force":
            H = self.modal.receptance([f])[0]
            X = H * ex.amplitude
            Xe = self.modal.receptance([f], x_out=self.structure.enclosure_x)[0] * ex.amplitude
            acc_abs = abs(X) * w**2
        else:
            T = self.modal.transmissibility([f])[0]  # absolute acceleration / a_g
            rel_acc = (T - 1.0) * ex.amplitude  # relative acceleration phasor
            X = -rel_acc / w**2
            Te = self.modal.transmissibility([f], x_out=self.structure.enclosure_x)[0]
            Xe = -(Te - 1.0) * ex.amplitude / w**2
            acc_abs = abs(T) * ex.amplitude
        # steady-state energy per cycle: the drive's work equals the damping dissipation
        q = self._modal_phasor()
        with np.errstate(over="ignore", invalid="ignore"):  # an absurd drive overflows: flagged below, not warned
            p_damp = 0.5 * float(np.sum(2 * self.modal.zeta * self.modal.omega * (w * np.abs(q)) ** 2))
            e_mean = 0.25 * float(np.sum(np.abs(w * q) ** 2 + (self.modal.omega * np.abs(q)) ** 2))
        ledger = {"work_external_per_cycle": p_damp / f, "dissipation_structural_per_cycle": p_damp / f,
                  "energy_mean": e_mean}
        return RunResult(self.config, self.particles, ex, self.fidelity, self.seed, "closed_form",
                         float(abs(X)), float(np.angle(X)), float(abs(X) / math.sqrt(2)),
                         float(acc_abs / math.sqrt(2)), float(abs(Xe)), True, 0, 0.0,
                         time.perf_counter() - t0, ledger,
                         validity=V.validity_text(V.deflection_flags(self.deflections(complex(X), complex(Xe)))))

    def enclosure_accel_amplitude(self) -> float:
        """Absolute acceleration amplitude of the enclosure in the closed-form steady state (m/s²)."""
        ex = self.excitation
        with np.errstate(over="ignore", invalid="ignore"):  # an absurd drive gives inf: the DEM's checks refuse it
            if ex.kind == "force":
                Xe = self.modal.receptance([ex.frequency], x_out=self.structure.enclosure_x)[0] * ex.amplitude
                return float(abs(Xe) * ex.omega**2)
            return float(abs(self.modal.transmissibility([ex.frequency], x_out=self.structure.enclosure_x)[0])
                         * ex.amplitude)

    def rigid_bed_phasor(self, frequency: float | None = None) -> np.ndarray:
        """Steady-state modal phasor ``Q`` (kg^0.5 m; ``eta(t) = Im(Q e^{iωt})`` for a drive
        ``A sin ωt``) in this scene's modal coordinates with the particles, if any, as a rigid mass on
        the enclosure: ``(Λ - ω² (I + m_p φ_e φ_eᵀ) + iω C) Q = φ_tip A`` (force) or
        ``-(Γ + m_p φ_e) G`` (base). At ``frequency`` (Hz), default the excitation's."""
        ex = self.excitation
        w = 2 * math.pi * (ex.frequency if frequency is None else float(frequency))
        m = self.modal
        m_p = particle_mass(self.inputs) if self.uses_dem else 0.0
        pe = m.phi_enc
        A = np.diag(m.omega**2 + 2j * m.zeta * m.omega * w) - w**2 * (np.eye(m.n) + m_p * np.outer(pe, pe))
        rhs = m.phi_tip * ex.amplitude if ex.kind == "force" else -(m.gamma + m_p * pe) * ex.amplitude
        return np.linalg.solve(A, rhs.astype(complex))

    def _modal_phasor(self) -> np.ndarray:
        ex = self.excitation
        w = ex.omega
        den = self.modal.omega**2 - w**2 + 2j * self.modal.zeta * self.modal.omega * w
        if ex.kind == "force":
            return self.modal.phi_tip * ex.amplitude / den
        return -self.modal.gamma * ex.amplitude / den

    # -- time marching ----------------------------------------------------------------------------------
    def run(self, duration: float | None = None, steady_stop: bool = True, record_history: bool = False,
            dem_state=None, beam_state=None, progress=None, stop_below: float | None = None,
            dem_frame: tuple[float, float] | None = None) -> RunResult:
        """March in time from rest (or from ``beam_state``/``dem_state``), to steady state or ``duration``.

        Parameters
        ----------
        duration : float, optional  Simulated time cap (s); default the fidelity's ``duration_cap``.
        steady_stop : bool  Stop at steady state (False: run the whole ``duration``, e.g. Table 3's 10 s).
        record_history : bool  Keep the per-cycle cumulative ledger (Figs. 12–13).
        dem_state, beam_state : optional  Warm start: another run's ``final_state`` (see :class:`CoupledStepper`).
        dem_frame : optional  See :class:`CoupledStepper`.
        progress : callable, optional  ``progress(cycle, time s, z)`` after every whole cycle, ``z`` the
            cycle's complex drive-frequency phasor of the tip (m; amplitude ``abs(z)``).
        stop_below : float, optional  Amplitude (m): with the phasor rule, stop as soon as the last block's
            amplitude plus the remaining transient's estimate is below it (the run cannot reach it; a
            peak search's pruning), flagged ``below`` and not steady.
        """
        cap = self.check_run(duration)
        if stop_below is not None and not (stop_below >= 0 and math.isfinite(stop_below)):
            raise InputError(f"stop_below = {stop_below!r} m; valid: a finite amplitude >= 0 m")
        marcher = _Marcher(self, dem_state, beam_state, dem_frame)
        with np.errstate(over="ignore", invalid="ignore"):  # an absurd drive overflows: flagged, not warned
            return marcher.run(cap, steady_stop, record_history, progress, stop_below)

    def check_run(self, duration: float | None = None) -> float:
        """The simulated-time cap (s) of a run of ``duration`` (default the fidelity's ``duration_cap``),
        refused (InputError) before any work when it is not a number, holds no whole drive cycle, or
        would need more DEM steps than the envelope allows (:func:`sim.validity.check_dem_steps`)."""
        cap = self.fidelity.duration_cap if duration is None else duration
        if isinstance(cap, bool) or not isinstance(cap, (int, float)) or not (0 < cap < math.inf):
            raise InputError(f"duration = {duration!r} s; valid: a finite number > 0 s")
        cap = float(cap)
        T = 1.0 / self.excitation.frequency
        if cap < T * (1 - 1e-9):
            raise InputError(f"duration = {cap:g} s is shorter than one drive cycle ({T:.4g} s at "
                             f"{self.excitation.frequency:g} Hz); valid: a duration >= {T:.4g} s")
        if self.uses_dem:  # feasibility, before any settling
            _, _, dt_max = _dem_config(self)
            V.check_dem_steps(cap / dt_max, dt_max, cap)
        else:  # a modal march: its macro steps, at the DEM's day-long limit (each costs about as much)
            steps = cap * self.excitation.frequency * self.fidelity.steps_per_cycle
            V.check_dem_steps(steps, 1.0 / (self.excitation.frequency * self.fidelity.steps_per_cycle), cap,
                              what="macro steps")
        return cap

    def slowest_decay_time(self) -> float:
        """Decay time 1/(ζ ω) of the least damped mode of the structure (s; inf if one is undamped)."""
        z = self.modal.zeta
        return float(np.max(1.0 / (z * self.modal.omega))) if np.all(z > 0) else math.inf

    def stepper(self, H: float, dem_state=None, beam_state=None, base_velocity: float = 0.0) -> "CoupledStepper":
        """A :class:`CoupledStepper` with macro step ``H`` (s), for an external controller."""
        if not (H > 0 and math.isfinite(H)):
            raise InputError(f"macro step H = {H!r} s; valid: a finite number > 0 s")
        return CoupledStepper(self, H, dem_state, beam_state, base_velocity)


class CoupledStepper:
    """The state of a scene in time and one macro step of the loop (module docstring).

    The narrow interface an external controller uses (the rig's shaker co-simulation)::

        st = scene.stepper(H)                  # macro step H (s), from rest
        out = st.step(a0=a, a1=a)              # base acceleration (m/s^2) at both ends of the step
        out.reaction_force, out.tip_accel_abs  # force of the structure on the base (N), tip (m/s^2)

    Parameters
    ----------
    scene : Scene
    H : float  Macro step (s); the DEM takes ``n_sub`` substeps of ``H / n_sub`` inside it.
    dem_state : DemState, optional  Warm start: the particles (lab frame, the frame of ``beam_state``'s
        base displacement), re-created at this stepper's DEM step with the enclosure where it is.
    beam_state : optional  Warm start: ``(eta, etad)`` (kg^0.5 m, kg^0.5 m/s), the base at rest at zero,
        or ``(eta, etad, base displacement (m), base velocity (m/s))`` as :meth:`final_state` gives.
    base_velocity : float  Initial base velocity (m/s) (a zero-mean harmonic base motion starts
        with ``-G/ω``).
    dem_frame : (float, float), optional  The enclosure's height (m) and vertical velocity (m/s) the
        particles of ``dem_state`` (or of the settled bed, at rest at zero, when there is none) were
        placed in: they are moved with the enclosure to where it starts now, so the bed keeps its
        place and speed relative to it. Default: a warm start's frame is ``beam_state``'s own
        enclosure (only a jump of the base velocity moves the particles); a settled bed is not moved.
        With ``fidelity.enclosure_rotation`` a 4-tuple adds the slope (rad) and its rate (rad/s) of that
        frame (default: a warm start's own, else untilted): the bed is turned with the enclosure.
    """

    def __init__(self, scene: "Scene", H: float, dem_state=None, beam_state=None, base_velocity: float = 0.0,
                 dem_frame: tuple[float, float] | None = None):
        self.s = scene
        self.H = H
        m = scene.modal
        self.disc = m.discretise(H)
        self.eta = np.zeros(m.n) if beam_state is None else np.array(beam_state[0], float)
        self.etad = np.zeros(m.n) if beam_state is None else np.array(beam_state[1], float)
        self.gb, self.gv = 0.0, float(base_velocity)  # base displacement (m) and velocity (m/s)
        gv_was = self.gv
        if beam_state is not None and len(beam_state) == 4:  # the base's motion carries over too
            self.gb, gv_was = float(beam_state[2]), float(beam_state[3])
        self.m_p = particle_mass(scene.inputs) if scene.uses_dem else 0.0
        self.grav = scene.inputs["gravity"]
        self.rotation = scene.uses_dem and scene.fidelity.enclosure_rotation
        # the enclosure's floor centre from its node (m), and the moment of the bed's weight about the
        # node at rest (N m, conjugate to the slope): the bed centred over the floor's centre
        self.arm = np.array(scene.structure.enclosure_floor, float)
        self.M_static = -self.m_p * self.grav * float(self.arm[0]) if self.rotation else 0.0
        self.dem, self.n_sub = (None, 0)
        self._work = None  # the compiled loop's DEM work arrays, made at the first step
        self.vrel2 = np.zeros(1)  # largest squared particle speed relative to the box since the last adapt (m^2/s^2)
        if scene.uses_dem:
            # a warm-start bed keeps its place in the enclosure; a jump of the base's velocity (a new
            # drive starts with its own) carries the particles with the structure
            box = (self.enclosure_z(), self.enclosure_v())
            if dem_frame is None:
                shift = (0.0, self.gv - gv_was) if dem_state is not None else (0.0, 0.0)
            else:
                shift = (box[0] - float(dem_frame[0]), box[1] - float(dem_frame[1]))
            tilt = None
            if self.rotation:  # the slope now and the one the bed was placed at (untilted unless told)
                th = (self.enclosure_theta(), float(m.dphi_enc @ self.etad))
                was = th if dem_state is not None and dem_frame is None else (0.0, 0.0)
                if dem_frame is not None and len(dem_frame) == 4:
                    was = (float(dem_frame[2]), float(dem_frame[3]))
                tilt = (th, was, self.arm)
            self.dem, self.n_sub = _make_dem(scene, H, dem_state, box, shift, tilt)
            self.dem_steps0 = self.dem.steps
            self.n_sub_fixed = self.n_sub  # the fixed step's substeps: the adaptive step's floor
            self.dt_range = [self.dem.dt, self.dem.dt]  # smallest and largest DEM step used (s)
            self.dt_changes = 0
        self.t = 0.0
        self.Fp = -self.m_p * self.grav  # particles' force on the enclosure (N, vertical); at rest: their weight
        self.Np = 0.0  # its dynamic part F_p + m_p g, held over the last step
        self.Mp = self.M_static  # their moment about the node (N m, conjugate to the slope); at rest: the weight's
        self.Nm = 0.0  # its dynamic part, held over the last step
        self.restart_ledger()

    def restart_ledger(self) -> None:
        """Start the energy ledger (and the run time ``t - t0``) from the present state."""
        # accumulators (J): drive work, damping, particles' work on the beam
        self.W_ext = self.E_damp = self.W_pb = 0.0
        self.E0_beam = self.s.modal.energy(self.eta, self.etad)
        self.dem_snap = self.dem.snapshot() if self.dem is not None else None
        self.z_e0 = self.enclosure_z()
        self.theta0 = self.enclosure_theta()
        self.t0 = self.t

    def set_motion(self, eta, etad, base_displacement: float, base_velocity: float, particle_force: float,
                   time: float, dem=None, particle_moment: float | None = None) -> None:
        """Put the stepper in a given state (an external controller's saved state); the ledger restarts.

        eta, etad : modal coordinates (kg^0.5 m) and rates; base displacement (m) and velocity (m/s);
        particle_force : the particles' force on the enclosure over the last macro step (N, weight
        included); time (s); dem : a DEM state to continue from (copied), or None to keep this one's;
        particle_moment : with the enclosure rotation, their moment about the node over the last macro
        step (N m, conjugate to the slope, weight included; default the weight's at rest).
        """
        self.eta[:] = eta
        self.etad[:] = etad
        self.gb, self.gv = float(base_displacement), float(base_velocity)
        self.Fp = float(particle_force)
        self.Np = self.Fp + self.m_p * self.grav
        self.Mp = self.M_static if particle_moment is None else float(particle_moment)
        self.Nm = self.Mp - self.M_static if self.rotation else 0.0
        self.t = float(time)
        if dem is not None and self.dem is not None:
            self.dem = dem.copy()
            n_sub = max(1, int(round(self.H / self.dem.dt)))
            if n_sub != self.n_sub:  # a state saved after an adaptive step change
                self.n_sub, self._work = n_sub, None
        self.restart_ledger()

    def enclosure_z(self) -> float:
        """Absolute vertical displacement of the enclosure node (m)."""
        return float(self.s.modal.phi_enc @ self.eta) + self.gb

    def enclosure_v(self) -> float:
        """Absolute vertical velocity of the enclosure node (m/s)."""
        return float(self.s.modal.phi_enc @ self.etad) + self.gv

    def enclosure_theta(self) -> float:
        """Slope of the beam at the enclosure node (rad; the base does not turn)."""
        return float(self.s.modal.dphi_enc @ self.eta)

    def step(self, force0: float = 0.0, force1: float = 0.0, a0: float = 0.0, a1: float = 0.0) -> "StepOutput":
        """One macro step with the point force at x = L1 going linearly from ``force0`` to ``force1`` (N)
        and the base acceleration from ``a0`` to ``a1`` (m/s²)."""
        out = self.march(np.array([force0], float), np.array([force1], float), np.array([a0], float),
                         np.array([a1], float))
        return StepOutput(*(float(o[0]) for o in out))

    def march(self, force0, force1, a0, a1) -> "StepOutput":
        """``len(force0)`` macro steps, step k with the force going linearly from ``force0[k]`` to
        ``force1[k]`` (N) and the base acceleration from ``a0[k]`` to ``a1[k]`` (m/s²): the same numbers
        as that many :meth:`step` calls, in one compiled loop (:mod:`sim.coupled_kernel`). Returns a
        :class:`StepOutput` of arrays, one value per step (at its end)."""

        f0, f1, g0, g1 = (np.ascontiguousarray(x, dtype=np.float64) for x in (force0, force1, a0, a1))
        n = f0.shape[0]
        if f0.ndim != 1 or any(x.shape != f0.shape for x in (f1, g0, g1)):
            raise InputError(f"force0, force1, a0, a1 shapes {[np.shape(x) for x in (force0, force1, a0, a1)]}; "
                             "valid: four 1-D arrays of one length")
        m, H = self.s.modal, self.H
        sc = np.array([self.t, self.gb, self.gv, self.Fp, self.Np, self.W_ext, self.E_damp, self.W_pb, self.Mp,
                       self.Nm])
        outs = tuple(np.empty(n) for _ in range(4))
        d = self.disc
        args = (f0, f1, g0, g1, self.eta, self.etad, sc, d.Phi, d.G0, d.G1, m.omega, m.zeta, m.phi_tip, m.phi_enc,
                m.gamma, H)
        M = self.s.structure.beam.total_mass
        if self.dem is not None:
            if self._work is None:
                self._work = (np.zeros((self.n_sub, 3)), np.zeros((self.n_sub, 3)),
                              np.zeros((self.n_sub if self.rotation else 0, 2)),
                              K.Records(np.zeros((self.n_sub, 3)), np.zeros((self.n_sub, 3)),
                                        np.zeros((0, 4), np.int64), np.zeros((0, K.N_LEDGER))))
            status, _ = CK.march(*args, self.m_p, self.grav, M, self.n_sub, self.dem.kernel_groups(), *self._work,
                                 *outs, m.dphi_enc, self.arm, self.M_static, self.vrel2)
        else:
            status, _ = CK.march_modal(*args, M, *outs)
        (self.t, self.gb, self.gv, self.Fp, self.Np, self.W_ext, self.E_damp, self.W_pb, self.Mp,
         self.Nm) = (float(x) for x in sc)
        if status != 0:
            _raise(self.dem, status)
        return StepOutput(*outs)

    def adapt_dem_step(self, hysteresis: float = 0.1) -> bool:
        """Resize the DEM step to the particles' motion since the last call (``fidelity.dem_dt_adaptive``);
        True if it changed.

        The fixed step (:func:`_dem_config`) is sized for the worst impact the scene could see (free
        fall over the box plus the particles-free response's enclosure speed); this one for the
        contacts the bed has: the Hertz contact time, pp and wall, at the larger of the impact speed
        that the largest relative speed seen at the macro steps' ends allows (twice it between two
        particles) and the speed of an impact whose peak overlap equals the largest overlap now (a
        resting bed's contacts carry its weight: their stiffness, not an impact, sets the step), times
        the DEM's ``impact_speed_margin``, and at least ``g H`` (what a particle at rest can gain
        between two samples). The step is ``dem_dt_fraction`` of it, a whole fraction of the macro
        step, but never shorter than the fixed step, which the accuracy benchmark found within 1 %
        where the bed moves (there the rule asks for about the fixed step anyway: 0-3 % more steps
        without the floor in warm-started runs at three of Fig. 11's peaks, README).
        It shrinks at once and grows only when ``hysteresis`` of the substeps or more are saved.
        A later impact faster than foreseen meets a step too long by (its speed / the design's)^0.2
        at most: 10 times faster, 1.6 times the intended fraction of its contact time, until the
        next call."""
        if self.dem is None:
            return False
        d = self.dem
        cfg = d.config
        v_rel = math.sqrt(float(self.vrel2[0]))
        self.vrel2[0] = 0.0
        v_eq_pp, v_eq_pw = cfg.overlap_speeds(*d.max_overlaps())
        margin = cfg.numerics.impact_speed_margin
        v_min = self.grav * self.H
        v_pp = max(margin * max(2.0 * v_rel, v_eq_pp), v_min)
        v_pw = max(margin * max(v_rel, v_eq_pw), v_min)
        tc = cfg.contact_time(v_pp, v_pw)
        n_new = max(1, int(math.ceil(self.H / (self.s.fidelity.dem_dt_fraction * tc) * (1 - 1e-12))))
        n_new = min(n_new, self.n_sub_fixed)  # never below the fixed step
        if n_new == self.n_sub or (self.n_sub > n_new >= self.n_sub * (1.0 - hysteresis)):
            return False
        dt = self.H / n_new
        d.set_time_step(dt, min(v_pp, v_pw))
        self.n_sub = n_new
        self._work = None
        self.dt_range = [min(self.dt_range[0], dt), max(self.dt_range[1], dt)]
        self.dt_changes += 1
        return True

    def dem_steps(self) -> dict | None:
        """The DEM's steps so far: ``steps`` taken since the start, smallest and largest step ``dt_min``,
        ``dt_max`` (s), ``changes`` of the step; None without DEM."""
        if self.dem is None:
            return None
        return {"steps": self.dem.steps - self.dem_steps0, "dt_min": self.dt_range[0], "dt_max": self.dt_range[1],
                "changes": self.dt_changes}

    def ledger(self) -> dict:
        """The run's energies so far (J); see README for the keys."""
        s, m = self.s, self.s.modal
        eta, etad = self.eta, self.etad
        E_beam = m.energy(eta, etad)
        E_primary = 0.5 * float(etad @ s._M_primary @ etad + eta @ s._K_primary @ eta)
        out = {"time": self.t - self.t0, "work_external": self.W_ext, "dissipation_structural": self.E_damp,
               "energy_beam": E_beam, "energy_primary": E_primary, "energy_tmpd_beam": E_beam - E_primary,
               "energy_beam_change": E_beam - self.E0_beam, "work_particles_on_beam": self.W_pb}
        if self.dem is not None:
            led = self.dem.ledger_since(self.dem_snap)
            # the weight's static force and moment drive the beam's equilibrium, not its motion
            stored_rel = (led.stored_change - self.m_p * self.grav * (self.enclosure_z() - self.z_e0)
                          + self.M_static * (self.enclosure_theta() - self.theta0))
            d, fr = led.damping, led.friction
            out.update({
                "dissipation_pp": d["pp"] + fr["pp"],
                "dissipation_floor_ceiling_impact": d["floor_ceiling"],
                "dissipation_wall_friction": fr["floor_ceiling"] + fr["side"] + d["side"],
                "dissipation_particles": led.dissipated,
                "particles_stored_change": stored_rel,
                "work_walls_on_particles": led.work_enclosure,
                "dem_residual": led.residual,
            })
            dissipated = self.E_damp + led.dissipated
            stored = (E_beam - self.E0_beam) + stored_rel
        else:
            dissipated, stored = self.E_damp, E_beam - self.E0_beam
        out["closure_residual"] = self.W_ext - stored - dissipated
        out["closure_relative"] = abs(out["closure_residual"]) / abs(self.W_ext) if self.W_ext else 0.0
        return out

    def dissipated(self) -> float:
        """Energy dissipated since the stepper's start (J): modal damping plus the particles'."""
        if self.dem is None:
            return self.E_damp
        return self.E_damp + self.dem.ledger_since(self.dem_snap).dissipated

    def final_state(self) -> tuple:
        """``((eta, etad, base displacement, base velocity), DemState or None)``: a warm start's inputs."""
        return ((self.eta.copy(), self.etad.copy(), float(self.gb), float(self.gv)),
                self.dem.copy() if self.dem is not None else None)


class StepOutput(NamedTuple):
    """What one macro step gives: the primary tip's and the enclosure's relative displacement (m), the
    tip's absolute acceleration (m/s²) and the force of the structure on the base (N), at the step's end."""

    tip: float
    enclosure: float
    tip_accel_abs: float
    reaction_force: float


class _Marcher:
    """The prescribed-excitation time loop of :meth:`Scene.run`: a :class:`CoupledStepper` driven by a
    harmonic force or base acceleration, with per-cycle Fourier sums and the steady-state test."""

    def __init__(self, scene: "Scene", dem_state, beam_state, dem_frame=None):
        self.s = scene
        fid, ex = scene.fidelity, scene.excitation
        self.T = 1.0 / ex.frequency
        n_per = fid.steps_per_cycle
        if scene.uses_dem:  # macro steps no longer than max_macro_step: the coupling's energy error
            n_per = max(n_per, int(math.ceil(self.T / fid.max_macro_step)))
        self.n_per = n_per
        H = self.T / n_per
        v0 = float(ex.base_motion(0.0)[1]) if ex.kind == "base" else 0.0
        self.st = CoupledStepper(scene, H, dem_state, beam_state, base_velocity=v0, dem_frame=dem_frame)
        # steady state (sim/steady.py): the slowest linear decay time, in cycles (the particles only
        # add damping, so it bounds the coupled transient's), sizes the flat rule's window and the
        # phasor rule's blocks
        self.tau_cycles = scene.slowest_decay_time() * ex.frequency
        self.window = flat_window(self.tau_cycles, fid.steady_window_tau, fid.steady_cycles)
        self.block = block_cycles(min(self.tau_cycles, 1e6), fid.steady_block_tau, fid.steady_cycles)

    def run(self, cap: float, steady_stop: bool, record: bool, progress, stop_below=None) -> RunResult:
        s, fid, ex, st = self.s, self.s.fidelity, self.s.excitation, self.st
        t_wall, t_cpu = time.perf_counter(), time.process_time()
        n_per = self.n_per
        H = st.H
        w = ex.omega
        n_cycles_cap = max(1, int(math.floor(cap / self.T + 1e-9)))
        k_idx = np.arange(1, n_per + 1)
        # per-cycle Fourier sums (sim/signal.py) at the step ends' drive phases, the same every cycle:
        # the tip's and the enclosure's phasors, the tip's displacement and acceleration squares
        sums = CycleSums(w * H * k_idx)
        drive = ex.value(H * np.arange(n_per + 1))  # one period of the drive, exact at every step end
        d0, d1, zero = drive[:-1], drive[1:], np.zeros(n_per)
        amps, hist, zs = [], [], []
        phasor = fid.steady_rule == "phasor"
        steady = below = False
        rule = PhasorRule(self.block, self.tau_cycles, fid.steady_rtol, fid.min_cycles) if phasor else None
        adaptive = fid.dem_dt_adaptive and st.dem is not None
        lim = V.limits()
        stop_at = lim.stop_ratio * lim.deflection_ratio
        stopped = None  # why the run stopped outside the envelope
        cycle = 0
        for cycle in range(1, n_cycles_cap + 1):
            if adaptive and cycle > 1:  # the DEM step for this cycle, from the motion of the last
                st.adapt_dem_step()
            out = st.march(d0, d1, zero, zero) if ex.kind == "force" else st.march(zero, zero, d0, d1)
            z_tip, z_enc = sums.add((out.tip, out.enclosure), (out.tip, out.tip_accel_abs))
            zs.append(z_tip)
            amps.append(abs(z_tip))
            ratio = V.deflection_ratio(s.deflections(z_tip, z_enc))
            if not ratio <= stop_at:  # far outside the small-deflection model: the rest is wasted work
                stopped = (f"stopped: cycle {cycle} reached {ratio:.3g} of a beam's length "
                           f"(stop_ratio {lim.stop_ratio:g} x the limit {lim.deflection_ratio:g})")
            if record:
                hist.append(st.ledger())
            if progress is not None:
                progress(cycle, st.t - st.t0, zs[-1])
            if steady_stop:
                if phasor:
                    verdict = rule.add(zs[-1], stop_below)
                    steady, below = verdict == "steady", verdict == "below"
                elif cycle >= fid.min_cycles:
                    steady = flat_steady(np.array(amps), self.window, fid.steady_rtol)
                if steady or below:
                    break
            if stopped:
                break
        # amplitude and RMS over the last whole cycles: the phasor rule's block, the flat rule's
        # steady_cycles
        k = min(self.block if phasor else fid.steady_cycles, len(sums))
        amp, phase = sums.phasor(k, 0)  # x = a sin(wt + p): Σ x sin = a n/2 cos p, Σ x cos = a n/2 sin p
        amp_e, _ = sums.phasor(k, 1)
        flags = V.deflection_flags(s.deflections(zs[-1], z_enc), lim)
        if stopped:
            flags = (flags or [f"small_deflection: outside the limit {lim.deflection_ratio:g}"]) + [stopped]
        history = None
        if record and hist:
            history = {"time": [h["time"] for h in hist], "amplitude": amps,
                       **{key: [h[key] for h in hist] for key in hist[0] if key != "time"}}
        return RunResult(s.config, s.particles, ex, fid, s.seed, "coupled_dem" if st.dem is not None else "modal_march",
                         amp, phase, sums.rms(k, 0), sums.rms(k, 1), amp_e, steady, cycle,
                         st.t - st.t0, time.perf_counter() - t_wall, st.ledger(), history, st.final_state(),
                         time.process_time() - t_cpu, below, st.dem_steps(), V.validity_text(flags))


def fidelity_dem_config(inputs: Inputs, fid: Fidelity) -> DemConfig:
    """The DEM configuration a coupled run at fidelity ``fid`` uses for ``inputs``: the contacts softened
    by ``stiffness_scale``, the fidelity's DEM step, skin and friction law."""
    if fid.stiffness_scale != 1.0:  # softened contacts: the common DEM shortcut, a fidelity knob
        inputs = inputs.replace(note="fidelity.stiffness_scale",
                                particles__kn_pp_coeff=inputs["particles.kn_pp_coeff"] * fid.stiffness_scale,
                                particles__kn_pw_coeff=inputs["particles.kn_pw_coeff"] * fid.stiffness_scale)
    base = DemConfig.from_inputs(inputs).numerics
    # softened contacts overlap more (the peak overlap of an impact grows as stiffness^-0.4): the
    # overlap that stops a run as invalid grows with them, up to 0.45 of the radius
    max_ov = min(0.45, base.max_overlap_fraction * fid.stiffness_scale ** -0.4)
    return DemConfig.from_inputs(inputs, friction_model=fid.friction_model, dt_fraction=fid.dem_dt_fraction,
                                 dt_limit_fraction=max(0.1, fid.dem_dt_fraction), skin_fraction=fid.skin_fraction,
                                 max_overlap_fraction=max_ov)


def _dem_config(scene: "Scene"):
    """(DEM configuration, largest expected impact speed m/s, largest DEM step s) of a scene."""

    cfg = fidelity_dem_config(scene.inputs, scene.fidelity)
    # largest expected impact speed: free fall over the box plus twice the enclosure's speed amplitude
    # in the particles-free linear response (an upper bound for the damped scene)
    v_enc = _enclosure_speed_bound(scene)
    g = scene.inputs["gravity"]
    v_imp = cfg.numerics.impact_speed_margin * (math.sqrt(2 * g * cfg.enclosure.height) + 2 * v_enc)
    return cfg, v_imp, cfg.time_step(v_imp)


def _make_dem(scene: "Scene", H: float, dem_state, box: tuple[float, float], shift=(0.0, 0.0), tilt=None):
    """A settled bed (or the warm-start state), moved up by ``shift[0]`` m and sped up by ``shift[1]``
    m/s, with a DEM step that divides the macro step H; the enclosure's node at height and speed ``box``.

    ``tilt`` (rotating enclosure): ``((theta, rate), (theta_was, rate_was), arm)``, the slope (rad) and
    its rate (rad/s) now and where the bed was placed, and the floor centre's offset from the node (m):
    the box starts pitched with the slope, and the bed is turned with it about the node."""

    cfg, v_imp, dt_max = _dem_config(scene)
    n_sub = max(1, int(math.ceil(H / dt_max * (1 - 1e-12))))
    dt = H / n_sub
    where = {"box_pos": (0.0, 0.0, box[0]), "box_vel": (0.0, 0.0, box[1])}
    dz, dv = shift
    if dem_state is not None:
        x, v, w = dem_state.x.copy(), dem_state.v.copy(), dem_state.w
    else:
        # every fidelity starts from the same bed: settled at the paper's stiffness and default numerics
        x = settled_positions(DemConfig.from_inputs(scene.inputs), scene.seed).copy()
        v, w = np.zeros_like(x), None
    x[:, 2] += dz
    v[:, 2] += dv
    if tilt is not None:
        (th, thd), (th0, thd0), (ax, az) = tilt
        beta, rate = -th, -thd  # the box turns by -slope about +y
        c, s = math.cos(beta), math.sin(beta)
        rx, rz = c * ax + s * az, c * az - s * ax
        where = {"box_pos": (rx - ax, 0.0, box[0] + rz - az), "box_vel": (rate * rz, 0.0, box[1] - rate * rx),
                 "box_rot": (beta, rate)}
        if th != th0 or thd != thd0:
            x, v, w = _turn_bed(x, v, np.zeros_like(x) if w is None else w, np.array([-ax, 0.0, box[0] - az]),
                                th0 - th, -thd0, rate)
    st = DemState.create(cfg, x, dt=dt, impact_speed=v_imp, velocities=v, angular_velocities=w, **where)
    return st, n_sub


def _turn_bed(x, v, w, pivot, d_beta, rate0, rate1):
    """The bed (lab centres m, velocities m/s, angular velocities rad/s) turned by ``d_beta`` (rad) about
    the lab's y axis through ``pivot`` (m), its motion taken from a frame turning at ``rate0`` to one at
    ``rate1`` (rad/s, about +y): it keeps its place and motion relative to the turned enclosure."""
    c, s = math.cos(d_beta), math.sin(d_beta)
    Rm = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    om0, om1 = np.array([0.0, rate0, 0.0]), np.array([0.0, rate1, 0.0])
    r = x - pivot
    r1 = r @ Rm.T
    v1 = (v - np.cross(om0, r)) @ Rm.T + np.cross(om1, r1)
    w1 = (w - om0) @ Rm.T + om1
    return pivot + r1, v1, w1


_OMITTED: dict = {}


def _omitted_mode_hz(inputs: Inputs, config: str, state: str, n_modes: int) -> float:
    """Natural frequency (Hz) of mode ``n_modes + 1`` of a configuration's structure: the first mode the
    modal model leaves out (:func:`sim.validity.check_truncation`); computed once per structure."""
    key = (tuple((k, inputs[k]) for k in sorted(inputs)), config, state, int(n_modes))
    if key not in _OMITTED:
        if len(_OMITTED) > 256:
            _OMITTED.clear()
        structure = build(inputs, config, state)
        _OMITTED[key] = float(structure.beam.modes(int(n_modes) + 1).omega[-1] / (2 * math.pi))
    return _OMITTED[key]


def cache_dir() -> Path:
    """Where settled beds are kept: ``$TMPD_CACHE_DIR`` or ``$XDG_CACHE_HOME/tmpd`` (``~/.cache/tmpd``)."""

    env = os.environ.get("TMPD_CACHE_DIR")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "tmpd"


def settled_bed_height(inputs: Inputs) -> float:
    """Top of the settled bed (m above the floor): the highest particle's top in the inputs' enclosure,
    settled from the default seed (cached like every bed). The ceiling height at which the bed just
    reaches the ceiling, the v_gmax of Fig. 15's filling ratio."""

    cfg = DemConfig.from_inputs(inputs)
    x = settled_positions(cfg, None)
    return float(np.max(x[:, 2]) + cfg.particles.diameter / 2.0)


def settled_positions(cfg, seed: int | None) -> np.ndarray:
    """The settled bed of ``cfg`` from ``seed`` (:func:`sim.dem.initial.settle`), cached on disk.

    The cache key hashes everything the settling depends on (the scene's configuration and the
    seed); a cached bed is the exact float64 array settling returns, so cached and fresh runs give
    the same numbers. A cache file that does not load is recomputed.
    """

    seed = cfg.numerics.seed if seed is None else int(seed)
    h = hashlib.sha256(repr((cfg, seed)).encode())
    for src in sorted((Path(__file__).parent / "dem").glob("*.py")):  # a changed engine settles anew
        h.update(src.read_bytes())
    key = h.hexdigest()[:20]
    path = cache_dir() / "beds" / f"{key}.npy"
    try:
        x = np.load(path)
        if x.shape == (cfg.particles.count, 3) and np.all(np.isfinite(x)):
            return x
    except (OSError, ValueError):
        pass
    x = settle(cfg, seed).positions
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
    np.save(tmp, x)
    os.replace(tmp, path)
    return x


def _enclosure_speed_bound(scene: Scene) -> float:
    """Speed amplitude of the enclosure (m/s, absolute) in the undamped-by-particles linear response."""
    ex = scene.excitation
    m = scene.modal
    q = scene._modal_phasor()
    amp = float(np.sum(np.abs(m.phi_enc * q)))
    return amp * ex.omega + (ex.amplitude / ex.omega if ex.kind == "base" else 0.0)
