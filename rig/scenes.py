"""Campaign tasks over the coupled simulator: one scene point, or a peak search in a band.

Registered with the campaign runner (``task = "rig.scenes:scene_point"`` or
``"rig.scenes:scene_peak"``); each task turns its point into a :class:`ScenePoint` or
:class:`PeakPoint` (keys, defaults, units and checks there). A point's keys (all SI):

``config``      baseline | pd | absorber | tmpd
``excitation``  force (A sin 2πft at x = L1, N) | base (G sin 2πft, m/s²)
``level``       A (N) or G (m/s²)
``frequency``   f (Hz), scene_point only
``particles``   free (DEM) | glued (rigid mass on the floor) | auto (glued where the bed cannot lift off,
                see ``sim.coupled.Scene``); default free
``duration``    simulated-time cap (s); default the fidelity's
``steady_stop`` stop at steady state (default true); false runs the whole duration (Table 3)
``history``     keep the per-cycle cumulative ledger as rows (Figs. 12–13); default false
``band``        scene_peak only: ``{mode = k, margin = m}`` (between the particles-fixed and
                particles-free k-th natural frequencies of the configuration, widened by the
                fraction m) or ``{low = f1, high = f2}`` in Hz
``xtol``        scene_peak: frequency resolution (Hz); default 0.005
``n_coarse``    scene_peak: runs of the coarse pass over the band (an integer >= 3); default 5
``warm_start``  scene_peak: start each run of the search from the state of the run nearest in frequency;
                scene_point in a chain: from the point before's (default true)
``linear_start`` steady-state runs only: near-linear starts (default true): the first run (scene_point: the run) from the rigid-bed
                model's steady state where that model's enclosure stays below the lift-off
                fraction of g, and a warm start moved by that model's change of steady state
                when it predicted the near run within 10 % (``LINEAR_MATCH``); scene_peak without a
                previous level: the search starts locally from the rigid-bed model's peak in the band
                where the model's enclosure stays below the lift-off fraction there (no coarse pass)
``prune``       scene_peak: stop a run once its amplitude plus the remaining transient's estimate is
                below the best run so far (less the steady-state tolerance): it cannot be the peak
                (default true; phasor steady-state rule only)
``gamma``       optional enclosure aspect ratio height/length at the paper's volume and width (Fig. 14):
                ``L = sqrt(L0 H0 / γ)``, ``H = sqrt(γ L0 H0)``
``fill_ratio``  optional v_g / v_gmax through the enclosure height alone (Fig. 15). v_g is the particles'
                volume over the enclosure's inner volume; v_gmax is its value when the ceiling just
                touches the top of the settled bed: the DEM bed of the paper's enclosure settled from
                the default seed (``sim.coupled.settled_bed_height``, H_bed = 10.82 mm), so
                ``H = H_bed / fill_ratio``. (The packing fraction of data/assumed.toml, 0.60, would
                put the bed's top at 7.16 mm; the small box's walls loosen the real bed, so fill
                ratios near 1 by that measure would not hold the particles.)
``inputs``      optional table of input overrides (dotted keys, SI)
``fidelity``    table of fidelity overrides (``data/fidelity.toml`` keys), the campaign's ``[fidelity]``
``fidelity_overrides``  table merged over ``fidelity`` (a sweep bundle can set it: the speed-vs-error
                benchmark sweeps fidelity settings that way)
``setting``     optional label of the fidelity setting (carried to the table, no effect)
``point_name``  optional label of the scene point (carried to the table, no effect)
``bed_seed``    optional seed of the particles' initial bed, overriding the point's own seed, so runs
                that must start from the same bed (a comparison of settings) do; in a campaign with
                ``replicates > 1`` replicate 0 keeps ``bed_seed`` and replicate r > 0 draws its own bed,
                the same for all its points (seed :func:`replicate_bed_seed`)
``replicate``   reserved, set by the runner in a campaign with ``replicates > 1``: the replicate number
``amp_rtol``    scene_peak: stop also once the bracket's runs lie within this fraction of the best (a flat
                peak: its amplitude is known, its frequency to the stated ``peak_resolution``); default
                0 (off), see :func:`sim.peaks.peak_search`
``chain_step``  scene_peak with a start (chained, or the rigid-bed model's peak): the local pass's first
                steps either side of it (Hz); default ``xtol`` (a peak that stayed put: three runs)
``previous``    reserved, set by the runner in a chained campaign (``[campaign] chain = KEY``). scene_point
                (chained along ``frequency``: a stepped sweep, as on the shaker) starts from the point
                before's final state (the bed as it was; the beam's motion scaled by the level ratio
                if the level changed, and moved by the rigid-bed model's change of steady state
                where that model matched the point before, as a search's warm start is), and its row
                gains ``final_state``. scene_peak (chained along ``level``) gets the
                result row of the same search at the level before. scene_peak then searches locally
                from that level's peak (:func:`sim.peaks.peak_search` with ``start``) instead of the
                coarse pass, its first run starting from that peak run's final state with the beam's
                motion scaled by (level / last level)^p, p the exponent d ln A / d ln level measured
                between the two levels before (1, linear, at a chain's second level), the bed moved
                with its enclosure. It finds the peak nearest the last one (continuation).

Configurations without DEM (1, 3, and glued particles) take the closed-form steady state unless
``duration`` or ``history`` asks for a time history.

Rows: the run's :meth:`sim.coupled.RunResult.to_row` (SI; ``stopped_below`` marks a pruned run);
scene_peak adds ``peak_frequency`` (Hz), ``peak_amplitude`` (m), ``peak_resolution`` (Hz, the final
bracket's half width), ``peak_at_edge``, ``peak_runs``, ``band_low``/``band_high`` (Hz),
``peak_evaluations`` (JSON: one ``[Hz, amplitude m, simulated s, CPU s, steady, stopped_below]`` per
run, in run order), ``wall_time_search`` and ``cpu_time_search`` (s, summed over the runs),
``peak_start`` (Hz: where a local search started, the last level's peak or the rigid-bed model's;
NaN after a coarse pass); in a chained campaign
also ``level_exponent`` (d ln A / d ln level from the level before; NaN at a chain's first level)
and ``final_state`` (JSON, :func:`sim.coupled.state_to_json`: the peak run's final modal, base and
particle state, the next level's start).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

from tmpd.rig.campaign.spec import derive_seed
from tmpd.rig.campaign.tasks import register_task
from tmpd.rig.points import (MAX_MODES, TaskPoint, at_least, check_fidelity_overrides, integer_at_least, is_bool,
                             is_number, is_table, key, one_of, positive)
from tmpd.sim.configs import CONFIGURATIONS, FREE, SCENE_PARTICLES, Config
from tmpd.sim.coupled import Excitation, Fidelity, Scene, settled_bed_height, state_from_json, state_to_json
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import Inputs, load_inputs
from tmpd.sim.peaks import peak_search
from tmpd.sim.provenance import file_digest, model_digest
from tmpd.sim.structure import build

_GAMMA = (lambda v: positive(v) and v < 100, "an enclosure height/length ratio in (0, 100)")
_FILL = (lambda v: positive(v) and v <= 1, "v_g / v_gmax in (0, 1]")


def _band_ok(band: Any) -> bool:
    if not isinstance(band, dict):
        return False
    if set(band) == {"low", "high"}:
        return positive(band["low"]) and is_number(band["high"]) and band["low"] < band["high"]
    mode, margin = band.get("mode"), band.get("margin", 0.02)
    return (set(band) <= {"mode", "margin"} and integer_at_least(1)(mode) and mode <= MAX_MODES
            and is_number(margin) and 0 <= margin < 1)


@dataclass(frozen=True, kw_only=True)
class _SceneKeys(TaskPoint):
    """The keys scene_point and scene_peak share (module docstring), SI."""

    WHAT = "scene point"

    config: str = key(doc="configuration", check=one_of(CONFIGURATIONS), valid=", ".join(CONFIGURATIONS))
    excitation: str = key(doc="force (at x = L1) or base", check=one_of(("force", "base")), valid="'force' or 'base'")
    level: float = key(unit="N or m/s^2", doc="force amplitude A or base-acceleration amplitude G",
                       check=positive, valid="a finite number > 0")
    particles: str = key(FREE, doc="free (DEM), glued or auto", check=one_of(SCENE_PARTICLES),
                         valid=", ".join(SCENE_PARTICLES))
    duration: float | None = key(None, unit="s", doc="simulated-time cap (None: the fidelity's)", check=positive,
                                 valid="a time > 0 s")
    steady_stop: bool = key(True, doc="stop at steady state", check=is_bool, valid="true or false")
    history: bool = key(False, doc="keep the per-cycle cumulative ledger as rows", check=is_bool,
                        valid="true or false")
    warm_start: bool = key(True, doc="start from the nearest run's (or the point before's) state", check=is_bool,
                           valid="true or false")
    linear_start: bool = key(True, doc="near-linear starts from the rigid-bed model", check=is_bool,
                             valid="true or false")
    gamma: float | None = key(None, doc="enclosure aspect ratio height/length (Fig. 14)", check=_GAMMA[0],
                              valid=_GAMMA[1])
    fill_ratio: float | None = key(None, doc="v_g / v_gmax through the enclosure height (Fig. 15)", check=_FILL[0],
                                   valid=_FILL[1])
    inputs: dict | None = key(None, doc="input overrides (dotted keys, SI)", check=is_table, valid="a table")
    fidelity: dict = key(factory=dict, doc="fidelity overrides (data/fidelity.toml keys)", check=is_table,
                         valid="a table")
    fidelity_overrides: dict | None = key(None, doc="merged over fidelity", check=is_table, valid="a table")
    setting: str | None = key(None, doc="label of the fidelity setting (carried to the table)")
    point_name: str | None = key(None, doc="label of the scene point (carried to the table)")
    bed_seed: int | None = key(None, doc="seed of the initial bed (None: the point's seed)",
                               check=integer_at_least(0), valid="an integer >= 0")
    previous: tuple | None = key(None, doc="reserved: the point before's rows in a chained campaign (None outside "
                                           "a chain, () at a chain's first point)")
    replicate: int = key(0, doc="reserved: the replicate number (campaigns with replicates > 1)",
                         check=integer_at_least(0), valid="an integer >= 0")

    def __post_init__(self):
        if self.gamma is not None and self.fill_ratio is not None:
            raise InputError("gamma and fill_ratio both given; valid: one of them (Fig. 14 or Fig. 15)")

    @classmethod
    def from_dict(cls, point):
        """The typed point (see :meth:`rig.points.TaskPoint.from_dict`); the runner's ``previous``
        (a list of rows, or None at a chain's first point) becomes a tuple."""
        if "previous" in point:
            point = {**point, "previous": tuple(point["previous"] or ())}
        return super().from_dict(point)

    @property
    def chained(self) -> bool:
        """Whether the point is in a chained campaign (its rows gain ``final_state``)."""
        return self.previous is not None

    @property
    def previous_row(self) -> dict | None:
        """The point before's first row in its chain, or None."""
        return (self.previous or [None])[0]

    @property
    def linear(self) -> bool:
        """Near-linear starts apply: asked for, and the run seeks the steady state (Table 3's runs
        start from rest)."""
        return self.linear_start and self.steady_stop and not self.history

    def bed_seed_for(self, seed: int) -> int:
        """The bed's seed: ``bed_seed`` if given (replicate 0; another replicate's own, see
        :func:`replicate_bed_seed`), else the point's ``seed`` (which differs per replicate already)."""
        if self.bed_seed is None:
            return int(seed)
        return replicate_bed_seed(self.bed_seed, self.replicate)

    def model_inputs(self) -> Inputs:
        """The inputs of the point: the data files', its overrides and its enclosure (SI)."""
        inputs = load_inputs()
        over = dict(self.inputs or {})
        over.update(enclosure_overrides(inputs, self.gamma, self.fill_ratio))
        if over:
            inputs = inputs.replace(note="campaign point", **{k.replace(".", "__"): v for k, v in over.items()})
        return inputs

    def model_fidelity(self) -> Fidelity:
        """``fidelity`` with ``fidelity_overrides`` merged over it."""
        over = {**self.fidelity, **(self.fidelity_overrides or {})}
        check_fidelity_overrides(over)
        return Fidelity.load(**over)

    def scene(self, inputs: Inputs, fidelity: Fidelity, frequency: float, seed: int | None = None) -> Scene:
        """The point's scene at ``frequency`` (Hz); the bed from :meth:`bed_seed_for` of ``seed``."""
        return Scene(inputs, self.config, Excitation(self.excitation, self.level, frequency), fidelity,
                     self.particles, seed=None if seed is None else self.bed_seed_for(seed))


def replicate_bed_seed(bed_seed: int, replicate: int) -> int:
    """The shared bed's seed of ``replicate``: ``bed_seed`` itself for replicate 0 (so one replicate gives
    today's numbers), else 63 bits derived from both (independent packings, the same on every worker)."""
    if replicate == 0:
        return int(bed_seed)
    return derive_seed(int(bed_seed), {"bed_replicate": int(replicate)})


@dataclass(frozen=True, kw_only=True)
class ScenePoint(_SceneKeys):
    """A scene_point point (module docstring)."""

    frequency: float = key(unit="Hz", doc="drive frequency", check=positive, valid="a frequency > 0 Hz")


@dataclass(frozen=True, kw_only=True)
class PeakPoint(_SceneKeys):
    """A scene_peak point (module docstring)."""

    band: dict = key(unit="Hz", doc="{mode = k, margin = m} or {low = f1, high = f2}", check=_band_ok,
                     valid=f"{{mode = k, margin = m}} (k an integer from 1 to {MAX_MODES}, 0 <= m < 1) or "
                           "{low = f1, high = f2} (Hz, 0 < f1 < f2)")
    xtol: float = key(0.005, unit="Hz", doc="frequency resolution", check=positive,
                      valid="a frequency resolution > 0 Hz")
    n_coarse: int = key(5, doc="runs of the coarse pass", check=integer_at_least(3), valid="an integer >= 3")
    prune: bool = key(True, doc="stop a run that cannot be the peak", check=is_bool, valid="true or false")
    chain_step: float | None = key(None, unit="Hz", doc="the local pass's first steps (None: xtol)", check=positive,
                                   valid="a step > 0 Hz")
    amp_rtol: float = key(0.0, doc="stop once the bracket's runs lie within this fraction (0: off)",
                          check=lambda v: at_least(0)(v) and v < 0.5, valid="0 (off) <= amp_rtol < 0.5")

    @property
    def step(self) -> float:
        """The local pass's first steps (Hz): ``chain_step``, else ``xtol``."""
        return float(self.xtol if self.chain_step is None else self.chain_step)


def enclosure_overrides(inputs, gamma=None, fill_ratio=None) -> dict:
    """Inner length/height (m) for an aspect ratio ``gamma`` (Fig. 14) or a filling ratio (Fig. 15)."""
    L0, W, H0 = (inputs[f"enclosure.inner_{k}"] for k in ("length", "width", "height"))
    if gamma is not None and fill_ratio is not None:
        raise InputError("gamma and fill_ratio both given; valid: one of them (Fig. 14 or Fig. 15)")
    if gamma is not None:
        if not _GAMMA[0](gamma):
            raise InputError(f"gamma = {gamma!r}; valid: {_GAMMA[1]}")
        return {"enclosure.inner_length": math.sqrt(L0 * H0 / gamma), "enclosure.inner_height": math.sqrt(gamma * L0 * H0)}
    if fill_ratio is not None:
        if not _FILL[0](fill_ratio):
            raise InputError(f"fill_ratio = {fill_ratio!r}; valid: {_FILL[1]}")
        return {"enclosure.inner_height": settled_bed_height(inputs) / fill_ratio}
    return {}


def _overflow(p: _SceneKeys, frequency, exc: ArithmeticError) -> InputError:
    """An absurd drive that overflows the envelope's checks, as an input error naming the drive."""
    return InputError(f"frequency = {frequency!r} Hz, level = {p.level!r}, duration = {p.duration!r}: the model's "
                      f"checks of this drive overflow ({type(exc).__name__}: {exc}); valid: a drive of a sensible size")


def _validate_point(point: dict) -> None:
    """The point's keys, its scene's envelope (sim.validity) and its run's feasibility, before anything runs."""
    p = ScenePoint.from_dict(point)
    try:
        p.scene(p.model_inputs(), p.model_fidelity(), p.frequency).check_run(p.duration)
    except (OverflowError, ZeroDivisionError) as exc:
        raise _overflow(p, p.frequency, exc) from None


def _validate_peak(point: dict) -> None:
    """As :func:`_validate_point`, at the search band's upper edge."""
    p = PeakPoint.from_dict(point)
    inputs, fidelity = p.model_inputs(), p.model_fidelity()
    p.scene(inputs, fidelity, 1.0)  # the keys that do not depend on the frequency
    f = band_of(inputs, p.config, p.band)[1]
    try:
        p.scene(inputs, fidelity, f).check_run(p.duration)
    except (OverflowError, ZeroDivisionError) as exc:
        raise _overflow(p, f, exc) from None


def _context() -> dict:
    """What every scene result depends on besides its point: the model (:func:`sim.provenance.model_digest`:
    the data files and the simulator's sources) and this module (the search, its
    starts and pruning); a change to any reruns the stored points (from the same seeds)."""
    return {**model_digest(), "task": file_digest(__file__)}


def _run(scene, point: _SceneKeys, start: dict | None = None, stop_below=None):
    if not scene.uses_dem and point.duration is None and not point.history:
        return scene.steady_state()
    return scene.run(duration=point.duration, steady_stop=point.steady_stop, record_history=point.history,
                     stop_below=stop_below, **(start or {}))


#: the rigid-bed linear model predicts a near run's response within this fraction: the bed acts as a
#: rigid mass, and the model's change of steady state between frequencies is worth applying
LINEAR_MATCH = 0.1


def _bed_can_lift(scene, frequency: float | None = None) -> bool:
    """Whether the rigid-bed model's enclosure reaches the lift-off fraction of g at ``frequency``
    (Hz; default the scene's): where it does not, the bed cannot leave the floor and the model holds."""
    f = scene.excitation.frequency if frequency is None else float(frequency)
    q = scene.rigid_bed_phasor(f)
    return (2 * math.pi * f) ** 2 * abs(complex(scene.modal.phi_enc @ q)) >= \
        scene.fidelity.liftoff_fraction * scene.inputs["gravity"]


def _rigid_bed_start(scene) -> dict:
    """From rest, or, where the bed cannot lift off (:func:`_bed_can_lift`), from the rigid-bed
    model's steady state with the bed moving with the enclosure."""
    if _bed_can_lift(scene):
        return {}
    q = scene.rigid_bed_phasor()
    w = scene.excitation.omega
    return {"beam_state": (q.imag.copy(), w * q.real.copy()), "dem_frame": (0.0, 0.0)}


def rigid_bed_peak(scene, lo: float, hi: float) -> float | None:
    """Frequency (Hz) of the rigid-bed model's largest tip response in ``[lo, hi]`` (Hz), if the
    model's enclosure stays below the lift-off fraction of g there (the bed cannot leave the floor,
    the model holds); else None. A grid of 201 points, then a bounded Brent search around the best."""

    m = scene.modal
    tip = lambda f: abs(complex(m.phi_tip @ scene.rigid_bed_phasor(f)))
    grid = np.linspace(lo, hi, 201)
    k = int(np.argmax([tip(f) for f in grid]))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    f = float(minimize_scalar(lambda f: -tip(f), bounds=(a, b), method="bounded",
                              options={"xatol": 1e-6 * (hi - lo)}).x)
    return None if _bed_can_lift(scene, f) else f


def _linear_shift(scene, f_old: float, beam: tuple, r_old) -> dict | None:
    """The warm start moved by the rigid-bed model's change of steady state from ``f_old`` to the
    scene's frequency, scaled by the ratio c of the measured to the modelled tip phasor at ``f_old``,
    when |c - 1| <= LINEAR_MATCH (a near-linear bed at a low level); None otherwise."""
    m = scene.modal
    q_old, q_new = scene.rigid_bed_phasor(f_old), scene.rigid_bed_phasor()
    z_lin = complex(m.phi_tip @ q_old)
    if not (r_old.steady and z_lin != 0):
        return None
    c = r_old.amplitude * complex(math.cos(r_old.phase), math.sin(r_old.phase)) / z_lin
    if abs(c - 1) > LINEAR_MATCH:
        return None
    w_old, w_new = 2 * math.pi * f_old, scene.excitation.omega
    eta, etad = np.asarray(beam[0], float), np.asarray(beam[1], float)
    d_eta = (c * (q_new - q_old)).imag
    d_etad = w_new * (c * q_new).real - w_old * (c * q_old).real
    gb, gv = (beam[2], beam[3]) if len(beam) == 4 else (0.0, 0.0)
    return {"beam_state": (eta + d_eta, etad + d_etad, gb, gv), "dem_frame": _frame(m, eta, etad, gb, gv)}


def _continued_start(scene, prev: dict) -> dict:
    """A chained search's first run: the last level's peak run's final state, the beam's (and base's)
    motion scaled by (level / last level)^p, p the last level's ``level_exponent`` (1 if none), the
    bed moved with its enclosure (see the module docstring)."""

    (eta, etad, gb, gv), bed = state_from_json(prev["final_state"])
    p = prev.get("level_exponent")
    p = 1.0 if p is None or not math.isfinite(p) else float(p)
    s = (scene.excitation.amplitude / float(prev["level"])) ** p
    m = scene.modal
    out = {"beam_state": (eta * s, etad * s, gb * s, gv * s)}
    if bed is not None and scene.uses_dem:
        out.update(dem_state=bed, dem_frame=_frame(m, eta, etad, gb, gv))
    return out


def _frame(m, eta, etad, gb, gv) -> tuple:
    """The enclosure a bed was in at the beam state ``(eta, etad, gb, gv)``: its node's height (m) and
    speed (m/s), the slope (rad) and its rate (rad/s) there (the last two for a rotating enclosure)."""
    return (float(m.phi_enc @ eta) + gb, float(m.phi_enc @ etad) + gv, float(m.dphi_enc @ eta),
            float(m.dphi_enc @ etad))


def _rows(result, extra: dict | None = None):
    row = result.to_row()
    row.update(extra or {})
    if result.history:
        h = result.history
        rows = []
        for i, t in enumerate(h["time"]):
            r = dict(row)
            r.update({"cycle": i + 1, "cycle_time": t, "cycle_amplitude": h["amplitude"][i]})
            r.update({f"cum_{k}": v[i] for k, v in h.items() if k not in ("time", "amplitude")})
            rows.append(r)
        return pd.DataFrame(rows)
    return pd.DataFrame([row])


def _swept_start(scene, prev: dict, linear: bool) -> dict:
    """A chained scene point's start: the point before's final state (a stepped sweep), its motion
    scaled by the level ratio where the level changed, moved by the rigid-bed model's change of steady
    state where the frequency changed and that model matched the point before (``_linear_shift``)."""

    start = _continued_start(scene, {**prev, "level_exponent": 1.0})
    f_old = float(prev["frequency"])
    if linear and scene.uses_dem and f_old != scene.excitation.frequency:
        s = scene.excitation.amplitude / float(prev["level"])
        r_old = SimpleNamespace(steady=bool(prev["steady"]), amplitude=s * float(prev["amplitude"]),
                                phase=float(prev["phase"]))
        start.update(_linear_shift(scene, f_old, start["beam_state"], r_old) or {})
    return start


@register_task("scene_point", validate=_validate_point, context=_context, chains=True, replicates=True)
def scene_point(point: dict, seed: int):
    """One scene point (see the module docstring)."""
    p = ScenePoint.from_dict(point)
    scene = p.scene(p.model_inputs(), p.model_fidelity(), p.frequency, seed)
    prev = p.previous_row
    start = {}
    if prev is not None and prev.get("final_state") and scene.uses_dem and p.warm_start:
        start = _swept_start(scene, prev, p.linear)
    elif p.linear and scene.uses_dem:
        start = _rigid_bed_start(scene)
    r = _run(scene, p, start)
    extra = {"setting": p.setting, "point_name": p.point_name}
    if p.chained:
        extra["final_state"] = state_to_json(r.final_state) if r.final_state is not None else None
    return _rows(r, extra)


def band_of(inputs, config: str, band: dict) -> tuple[float, float]:
    """The search band (Hz) of a configuration: explicit, or between the particles-glued and
    particles-detached natural frequency of mode ``band['mode']`` widened by ``band['margin']``."""
    if "low" in band:
        return float(band["low"]), float(band["high"])
    k = int(band["mode"])
    margin = float(band.get("margin", 0.02))
    f_free = build(inputs, config, "detached").beam.modes(k).frequency[k - 1]
    f_fixed = build(inputs, config, "glued").beam.modes(k).frequency[k - 1] if Config.parse(config).has_particles \
        else f_free
    return f_fixed * (1 - margin), f_free * (1 + margin)


@register_task("scene_peak", validate=_validate_peak, context=_context, chains=True, replicates=True)
def scene_peak(point: dict, seed: int):
    """Peak search inside a band (see the module docstring): the run at the peak, plus the search."""
    p = PeakPoint.from_dict(point)
    inputs, fid = p.model_inputs(), p.model_fidelity()
    lo, hi = band_of(inputs, p.config, p.band)
    warm = p.warm_start
    linear = p.linear
    states: dict[float, tuple] = {}  # final state and result of every run, by frequency
    prev = p.previous_row
    start_f = None
    if prev is not None and math.isfinite(prev.get("peak_frequency", math.nan)):
        start_f = min(max(float(prev["peak_frequency"]), lo), hi)
    elif linear and warm:
        scene = p.scene(inputs, fid, 1.0, seed)
        start_f = rigid_bed_peak(scene, lo, hi) if scene.uses_dem else None

    def evaluate(f, best):
        scene = p.scene(inputs, fid, f, seed)
        # warm start from the run nearest in frequency: the smallest change of steady state
        near = min(states, key=lambda g: abs(g - f)) if (warm and states and scene.uses_dem) else None
        start = {}
        if near is not None:
            (beam, dem), r_near = states[near]
            start = {"beam_state": beam, "dem_state": dem}
            if linear:
                start.update(_linear_shift(scene, near, beam, r_near) or {})
        elif warm and scene.uses_dem and prev is not None and prev.get("final_state") and f == start_f:
            start = _continued_start(scene, prev)
        elif linear and scene.uses_dem:
            start = _rigid_bed_start(scene)
        # pruning: a run stops once it surely stays below the best run so far (within its tolerance)
        below = best * (1 - fid.steady_rtol) if (best is not None and p.prune) else None
        r = _run(scene, p, start, below)
        states[f] = (r.final_state, r)
        return r.amplitude, r

    xtol = float(p.xtol)
    pk = peak_search(evaluate, lo, hi, xtol, int(p.n_coarse), start=start_f, step=p.step,
                     amp_rtol=float(p.amp_rtol))
    best = pk.results[[f for f, _ in pk.evaluations].index(pk.frequency)]
    extra = {}
    if p.chained:
        extra["level_exponent"] = math.nan
        if prev is not None and prev.get("peak_amplitude", 0) > 0 and float(prev["level"]) != p.level:
            extra["level_exponent"] = (math.log(pk.amplitude / prev["peak_amplitude"])
                                       / math.log(p.level / float(prev["level"])))
        extra["final_state"] = state_to_json(best.final_state) if best.final_state is not None else None
    return _rows(best, {"peak_start": math.nan if start_f is None else start_f, **extra,"peak_frequency": pk.frequency, "peak_amplitude": pk.amplitude,
                        "peak_resolution": pk.resolution, "peak_at_edge": pk.at_edge, "peak_runs": pk.n_runs,
                        "band_low": lo, "band_high": hi,
                        "peak_evaluations": json.dumps([[f, a, r.sim_time, r.cpu_time, bool(r.steady), bool(r.below)]
                                                        for (f, a), r in zip(pk.evaluations, pk.results)]),
                        "wall_time_search": sum(r.wall_time for r in pk.results),
                        "cpu_time_search": sum(r.cpu_time for r in pk.results)})
