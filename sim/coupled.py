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
    cycle      at the end of each drive period: Fourier sums of the response over the period,
               the steady-state test

``F_p + m_p g`` is what reaches the beam: the modal coordinates are measured from the static
equilibrium under the particles' weight, so the static offset appears neither as work nor as
remaining energy (the particles' gravitational energy is booked relative to the floor).
"""
from __future__ import annotations

import math
import time
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from sim.errors import InputError
from sim.modal import ModalSystem
from sim.parameters import Inputs, data_dir
from sim.structure import CONFIGURATIONS, Structure, build, particle_mass

PARTICLE_MODES = ("free", "glued")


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
    stiffness_scale: float = 1.0

    def __post_init__(self):
        for f in ("n_modes", "steps_per_cycle", "steady_cycles", "min_cycles"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise InputError(f"fidelity.{f} = {v!r}; valid: an integer >= 1")
        if self.steps_per_cycle < 16:
            raise InputError(f"fidelity.steps_per_cycle = {self.steps_per_cycle}; valid: an integer >= 16")
        for f, hi in (("dem_dt_fraction", 0.1), ("steady_rtol", 1.0), ("duration_cap", 1e5),
                      ("steady_window_tau", 100.0), ("stiffness_scale", 1.0)):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and 0 < v <= hi):
                raise InputError(f"fidelity.{f} = {v!r}; valid: a number in (0, {hi:g}]")

    @classmethod
    def load(cls, path: Path | None = None, **overrides) -> "Fidelity":
        """``data/fidelity.toml`` (value/unit/reason entries), overridden by keyword arguments."""
        path = path or data_dir() / "fidelity.toml"
        try:
            doc = tomllib.loads(Path(path).read_text())
        except FileNotFoundError:
            raise InputError(f"{path}: fidelity file not found") from None
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"{path}: malformed TOML: {exc}") from None
        names = {f.name for f in fields(cls)}
        for key in list(doc) + list(overrides):
            if key not in names:
                raise InputError(f"fidelity: unknown key {key!r}; valid keys: {', '.join(sorted(names))}")
        missing = names - set(doc)
        if missing:
            raise InputError(f"{Path(path).name}: missing keys: {', '.join(sorted(missing))}")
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
    final_state: tuple | None = field(default=None, repr=False)  # ((eta, etad), DemState or None): warm start

    def to_row(self) -> dict:
        """A flat dict for a pandas row (SI units in the column names' documentation)."""
        row = {"config": self.config, "particles": self.particles, "excitation": self.excitation.kind,
               "level": self.excitation.amplitude, "frequency": self.excitation.frequency, "seed": self.seed,
               "method": self.method, "amplitude": self.amplitude, "phase": self.phase,
               "rms_displacement": self.rms_displacement, "rms_accel_abs": self.rms_accel_abs,
               "enclosure_amplitude": self.enclosure_amplitude, "steady": self.steady, "cycles": self.cycles,
               "sim_time": self.sim_time, "wall_time": self.wall_time}
        row.update({f"fidelity_{k}": v for k, v in self.fidelity.as_dict().items()})
        row.update({k: v for k, v in self.ledger.items() if isinstance(v, (int, float))})
        return row


# -- the scene ----------------------------------------------------------------------------------------
class Scene:
    """A configuration under one excitation, ready to run.

    Parameters
    ----------
    inputs : Inputs  From :func:`sim.parameters.load_inputs`.
    config : str  One of ``baseline, pd, absorber, tmpd``.
    excitation : Excitation
    fidelity : Fidelity, optional  Default :meth:`Fidelity.load`.
    particles : str  ``"free"`` (DEM) or ``"glued"`` (rigid mass on the floor, no DEM); ignored for
        the configurations without particles.
    seed : int, optional  Seed of the particles' random initial positions.
    """

    def __init__(self, inputs: Inputs, config: str, excitation: Excitation, fidelity: Fidelity | None = None,
                 particles: str = "free", seed: int | None = None):
        if config not in CONFIGURATIONS:
            raise InputError(f"config = {config!r}; valid: {', '.join(CONFIGURATIONS)}")
        if particles not in PARTICLE_MODES:
            raise InputError(f"particles = {particles!r}; valid: {', '.join(PARTICLE_MODES)}")
        self.inputs = inputs
        self.config = config
        self.excitation = excitation
        self.fidelity = fidelity or Fidelity.load()
        self.has_particles = config in ("pd", "tmpd")
        self.particles = particles if self.has_particles else "absent"
        self.uses_dem = self.has_particles and particles == "free"
        state = {"absent": "absent", "free": "free", "glued": "fixed"}[self.particles]
        self.structure: Structure = build(inputs, config, state)
        self.modal = ModalSystem(self.structure, self.fidelity.n_modes, inputs["beam.damping_ratio"])
        self.seed = seed if self.uses_dem else None
        m = self.modal.modes
        primary_segments = (0,)
        self._M_primary = m.mass_matrix(primary_segments, (0,))
        self._K_primary = m.stiffness_matrix(primary_segments, clamp=True)

    # -- closed form -------------------------------------------------------------------------------
    def steady_state(self) -> RunResult:
        """Closed-form steady state of a scene without DEM (linear modal model)."""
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
        p_damp = 0.5 * float(np.sum(2 * self.modal.zeta * self.modal.omega * (w * np.abs(q)) ** 2))
        e_mean = 0.25 * float(np.sum(np.abs(w * q) ** 2 + (self.modal.omega * np.abs(q)) ** 2))
        ledger = {"work_external_per_cycle": p_damp / f, "dissipation_structural_per_cycle": p_damp / f,
                  "energy_mean": e_mean}
        return RunResult(self.config, self.particles, ex, self.fidelity, self.seed, "closed_form",
                         float(abs(X)), float(np.angle(X)), float(abs(X) / math.sqrt(2)),
                         float(acc_abs / math.sqrt(2)), float(abs(Xe)), True, 0, 0.0,
                         time.perf_counter() - t0, ledger)

    def _modal_phasor(self) -> np.ndarray:
        ex = self.excitation
        w = ex.omega
        den = self.modal.omega**2 - w**2 + 2j * self.modal.zeta * self.modal.omega * w
        if ex.kind == "force":
            return self.modal.phi_tip * ex.amplitude / den
        return -self.modal.gamma * ex.amplitude / den

    # -- time marching ----------------------------------------------------------------------------------
    def run(self, duration: float | None = None, steady_stop: bool = True, record_history: bool = False,
            dem_state=None, beam_state=None, progress=None) -> RunResult:
        """March in time from rest (or from ``beam_state``/``dem_state``), to steady state or ``duration``.

        Parameters
        ----------
        duration : float, optional  Simulated time cap (s); default the fidelity's ``duration_cap``.
        steady_stop : bool  Stop at steady state (False: run the whole ``duration``, e.g. Table 3's 10 s).
        record_history : bool  Keep the per-cycle cumulative ledger (Figs. 12–13).
        dem_state, beam_state : optional  Warm start: a :class:`sim.dem.DemState` and ``(eta, etad)``.
        """
        fid = self.fidelity
        cap = fid.duration_cap if duration is None else float(duration)
        if not (cap > 0 and math.isfinite(cap)):
            raise InputError(f"duration = {duration!r} s; valid: a finite number > 0 s")
        marcher = _Marcher(self, dem_state, beam_state)
        return marcher.run(cap, steady_stop, record_history, progress)


class _Marcher:
    """The time loop of :meth:`Scene.run` (see the module docstring for its order)."""

    def __init__(self, scene: Scene, dem_state, beam_state):
        self.s = scene
        fid = scene.fidelity
        ex = scene.excitation
        self.T = 1.0 / ex.frequency
        self.H = self.T / fid.steps_per_cycle
        self.disc = scene.modal.discretise(self.H)
        m = scene.modal
        self.eta = np.zeros(m.n) if beam_state is None else np.array(beam_state[0], float)
        self.etad = np.zeros(m.n) if beam_state is None else np.array(beam_state[1], float)
        self.dem = None
        self.m_p = particle_mass(scene.inputs) if scene.uses_dem else 0.0
        self.g = scene.inputs["gravity"]
        if scene.uses_dem:
            self.dem, self.n_sub = _make_dem(scene, self.H, dem_state)
        # steady-state window: the last `window` per-cycle amplitudes must agree; it spans at least
        # steady_window_tau decay times of the slowest mode (linear damping: a conservative bound, the
        # particles only add damping), so a slow beat of the transient cannot pass for steady state
        tau = float(np.max(1.0 / (scene.modal.zeta * scene.modal.omega))) if np.all(scene.modal.zeta > 0) else math.inf
        self.window = max(fid.steady_cycles, int(math.ceil(fid.steady_window_tau * tau * ex.frequency)))

    def modal_force(self, t: float) -> np.ndarray:
        ex, m = self.s.excitation, self.s.modal
        if ex.kind == "force":
            return m.phi_tip * ex.value(t)
        return -m.gamma * ex.value(t)

    def run(self, cap: float, steady_stop: bool, record: bool, progress) -> RunResult:
        s, m, fid, ex = self.s, self.s.modal, self.s.fidelity, self.s.excitation
        t_wall = time.perf_counter()
        H, n_per = self.H, fid.steps_per_cycle
        w = ex.omega
        n_cycles_cap = max(1, int(math.floor(cap / self.T + 1e-9)))
        eta, etad = self.eta, self.etad
        phi_t, phi_e = m.phi_tip, m.phi_enc
        # ledger accumulators (J)
        W_ext = E_damp = W_pb = 0.0
        E0_beam = m.energy(eta, etad)
        dem_snap = self.dem.snapshot() if self.dem is not None else None
        t0 = self.dem.time if self.dem is not None else 0.0
        z_e0_total = None
        Fp = -self.m_p * self.g  # particle force on the enclosure (N, vertical); at rest: their weight
        sin_t = np.sin(w * (t0 + H * np.arange(1, n_per + 1)))
        cos_t = np.cos(w * (t0 + H * np.arange(1, n_per + 1)))
        amps, amps_e, hist = [], [], []
        win_s = win_c = win_se = win_ce = 0.0
        win_x2 = win_a2 = 0.0
        per_cycle = []  # (s, c, se, ce, x2, a2) per cycle
        steady = False
        t = self.t = t0
        N0 = self.modal_force(t)
        P_ext0 = self._drive_power(t, etad)
        P_d0 = m.damping_power(etad)
        cycle = 0
        for cycle in range(1, n_cycles_cap + 1):
            cs = cc = cse = cce = x2 = a2 = 0.0
            for k in range(n_per):
                t1 = t + H
                N1 = self.modal_force(t1)
                Np = 0.0
                if self.dem is not None:
                    z_e, v_e = float(phi_e @ eta), float(phi_e @ etad)
                    a_e = float(phi_e @ (N0 + phi_e * (Fp + self.m_p * self.g) - 2 * m.zeta * m.omega * etad
                                         - m.omega**2 * eta))
                    if ex.kind == "base":
                        gb, gv = ex.base_motion(t)
                        z_e, v_e, a_e = z_e + float(gb), v_e + float(gv), a_e + float(ex.value(t))
                    if z_e0_total is None:
                        z_e0_total = z_e
                    from sim.dem import advance_constant_acceleration

                    res = advance_constant_acceleration(self.dem, self.n_sub, (0.0, 0.0, z_e), (0.0, 0.0, v_e),
                                                        (0.0, 0.0, a_e))
                    Fp = float(res.force_mean[2])
                    Np = Fp + self.m_p * self.g
                w_e0 = float(phi_e @ eta)
                Nh = phi_e * Np
                m.step(self.disc, eta, etad, N0 + Nh, N1 + Nh)
                W_pb += Np * (float(phi_e @ eta) - w_e0)
                P_ext1 = self._drive_power(t1, etad)
                P_d1 = m.damping_power(etad)
                W_ext += 0.5 * H * (P_ext0 + P_ext1)
                E_damp += 0.5 * H * (P_d0 + P_d1)
                P_ext0, P_d0 = P_ext1, P_d1
                N0 = N1
                t = t1
                self.t = t
                x = float(phi_t @ eta)
                xe = float(phi_e @ eta)
                acc_rel = float(phi_t @ (N1 + Nh - 2 * m.zeta * m.omega * etad - m.omega**2 * eta))
                a_abs = acc_rel + (float(ex.value(t1)) if ex.kind == "base" else 0.0)
                cs += x * sin_t[k]
                cc += x * cos_t[k]
                cse += xe * sin_t[k]
                cce += xe * cos_t[k]
                x2 += x * x
                a2 += a_abs * a_abs
            per_cycle.append((cs, cc, cse, cce, x2, a2))
            amps.append(2.0 / n_per * math.hypot(cs, cc))
            if record:
                hist.append(self._ledger(W_ext, E_damp, W_pb, E0_beam, dem_snap, z_e0_total, t - t0))
            if progress is not None:
                progress(cycle, t - t0, amps[-1])
            k = self.window
            if steady_stop and cycle >= max(fid.min_cycles, k):
                last = np.array(amps[-k:])
                if np.all(np.abs(last - last.mean()) <= fid.steady_rtol * last.mean()):
                    steady = True
                    break
        k = min(fid.steady_cycles, len(per_cycle))
        tot = np.sum(np.array(per_cycle[-k:]), axis=0)
        n = k * n_per
        amp = 2.0 / n * math.hypot(tot[0], tot[1])
        # x = a sin(wt + p): sum x sin = a n/2 cos p, sum x cos = a n/2 sin p
        phase = math.atan2(tot[1], tot[0])
        amp_e = 2.0 / n * math.hypot(tot[2], tot[3])
        ledger = self._ledger(W_ext, E_damp, W_pb, E0_beam, dem_snap, z_e0_total, t - t0)
        history = None
        if record:
            history = {"time": [h["time"] for h in hist], "amplitude": amps,
                       **{key: [h[key] for h in hist] for key in hist[0] if key != "time"}} if hist else None
        return RunResult(s.config, s.particles, ex, fid, s.seed, "coupled_dem" if self.dem is not None else "modal_march",
                         amp, phase, math.sqrt(tot[4] / n), math.sqrt(tot[5] / n), amp_e, steady, cycle, t - t0,
                         time.perf_counter() - t_wall, ledger, history,
                         ((eta.copy(), etad.copy()), self.dem.copy() if self.dem is not None else None))

    def _drive_power(self, t: float, etad: np.ndarray) -> float:
        """Power of the drive on the structure (W): force × tip velocity, or −a_g Σ Γ η̇ (relative frame)."""
        ex, m = self.s.excitation, self.s.modal
        if ex.kind == "force":
            return float(ex.value(t)) * float(m.phi_tip @ etad)
        return -float(ex.value(t)) * float(m.gamma @ etad)

    def _ledger(self, W_ext, E_damp, W_pb, E0_beam, dem_snap, z_e0, elapsed) -> dict:
        s, m = self.s, self.s.modal
        eta, etad = self.eta, self.etad
        E_beam = m.energy(eta, etad)
        E_primary = 0.5 * float(etad @ s._M_primary @ etad + eta @ s._K_primary @ eta)
        out = {"time": elapsed, "work_external": W_ext, "dissipation_structural": E_damp,
               "energy_beam": E_beam, "energy_primary": E_primary, "energy_tmpd_beam": E_beam - E_primary,
               "energy_beam_change": E_beam - E0_beam, "work_particles_on_beam": W_pb}
        if self.dem is not None:
            led = self.dem.ledger_since(dem_snap)
            z_now = float(m.phi_enc @ eta)
            if s.excitation.kind == "base":
                z_now += float(s.excitation.base_motion(self.t)[0])
            dz = z_now - (z_e0 if z_e0 is not None else z_now)
            stored_rel = led.stored_change - self.m_p * self.g * dz  # gravity relative to the floor
            d = led.damping
            fr = led.friction
            out.update({
                "dissipation_pp": d["pp"] + fr["pp"],
                "dissipation_floor_ceiling_impact": d["floor_ceiling"],
                "dissipation_wall_friction": fr["floor_ceiling"] + fr["side"] + d["side"],
                "dissipation_particles": led.dissipated,
                "particles_stored_change": stored_rel,
                "work_walls_on_particles": led.work_enclosure,
                "dem_residual": led.residual,
            })
            dissipated = E_damp + led.dissipated
            stored = (E_beam - E0_beam) + stored_rel
        else:
            dissipated, stored = E_damp, E_beam - E0_beam
        out["closure_residual"] = W_ext - stored - dissipated
        out["closure_relative"] = abs(out["closure_residual"]) / W_ext if W_ext > 0 else 0.0
        return out


def _make_dem(scene: Scene, H: float, dem_state):
    """A settled bed (or the warm-start state) with a DEM step that divides the macro step H."""
    from sim.dem import DemConfig, DemState
    from sim.dem.initial import settle

    fid = scene.fidelity
    inputs = scene.inputs
    if fid.stiffness_scale != 1.0:  # softened contacts: the common DEM shortcut, a fidelity knob
        inputs = inputs.replace(note="fidelity.stiffness_scale",
                                particles__kn_pp_coeff=inputs["particles.kn_pp_coeff"] * fid.stiffness_scale,
                                particles__kn_pw_coeff=inputs["particles.kn_pw_coeff"] * fid.stiffness_scale)
    cfg = DemConfig.from_inputs(inputs, dt_fraction=fid.dem_dt_fraction,
                                dt_limit_fraction=max(0.1, fid.dem_dt_fraction))
    # largest expected impact speed: free fall over the box plus twice the enclosure's speed amplitude
    # in the particles-free linear response (an upper bound for the damped scene)
    v_enc = _enclosure_speed_bound(scene)
    g = scene.inputs["gravity"]
    v_imp = cfg.numerics.impact_speed_margin * (math.sqrt(2 * g * cfg.enclosure.height) + 2 * v_enc)
    dt_max = cfg.time_step(v_imp)
    n_sub = max(1, int(math.ceil(H / dt_max)))
    dt = H / n_sub
    if dem_state is not None:
        st = DemState.create(cfg, dem_state.x, dt=dt, impact_speed=v_imp, velocities=dem_state.v,
                             angular_velocities=dem_state.w)
    else:
        # every fidelity starts from the same bed: settled at the paper's stiffness and default numerics
        bed = settled_positions(DemConfig.from_inputs(scene.inputs), scene.seed)
        st = DemState.create(cfg, bed, dt=dt, impact_speed=v_imp)
    return st, n_sub


def cache_dir() -> Path:
    """Where settled beds are kept: ``$TMPD_CACHE_DIR`` or ``$XDG_CACHE_HOME/tmpd`` (``~/.cache/tmpd``)."""
    import os

    env = os.environ.get("TMPD_CACHE_DIR")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "tmpd"


def settled_positions(cfg, seed: int | None) -> np.ndarray:
    """The settled bed of ``cfg`` from ``seed`` (:func:`sim.dem.initial.settle`), cached on disk.

    The cache key hashes everything the settling depends on (the scene's configuration and the
    seed); a cached bed is the exact float64 array settling returns, so cached and fresh runs give
    the same numbers. A cache file that does not load is recomputed.
    """
    import hashlib
    import os

    from sim.dem.initial import settle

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
