r"""The Sec. 3 campaign: the four configurations on the virtual shaker, beside the ideal base.

Sec. 3.2 of the paper drives each configuration from its clamp "in swept sine mode in the
frequency range of 4–12 Hz", the shaker voltage "adjusted based on the measurement of the
accelerometer attached to the base" so that the base acceleration keeps its amplitude G = 0.15,
0.25 and 0.3 m/s², and plots the RMS of the primary tip's absolute acceleration against
frequency (Figs. 7–9), experiment beside simulation.  Here the experiment is the virtual rig
(:mod:`rig.shaker`, :mod:`rig.sensors`, :mod:`rig.controller`, a stepped sine of
:func:`rig.sine_test.run_stepped_sine`) and the simulation the same points with an ideal
prescribed base (:class:`rig.sine_test.PrescribedBase`: same sensors, tracking filter and loop,
no shaker).  The test is a stepped sine by default (``sine = "stepped"``); ``sine = "swept"`` runs
the paper's logarithmic sweep (:func:`rig.sine_test.run_swept_sine`, ``sweep_rate`` in oct/min),
whose lag through these lightly damped resonances the report's sweep page measures.

One campaign point is one test, ``(config, level, base)`` over the whole band, phase-continuous
from point to point as on a real controller.  ``plan = "grid"`` runs the given frequencies in
order and returns one row per grid frequency; ``plan = "adaptive"`` runs them as a coarse grid,
then a closed-loop peak search inside each mode's particles-fixed-to-free band
(:class:`rig.sine_test.AdaptivePlan`, resolution ``xtol``) and returns one row per measured point
in run order (``stage``: ``coarse`` or ``peak<mode>``; ``order``).  ``dwell = "steady"`` ends each
point's dwell by Sec. 4's steady-state rule (:class:`rig.sine_test.SteadyDwell`: at least
``near_tau`` decay times inside a mode band, capped at ``max_dwell_s``), ``dwell = "fixed"``
settles the loop and waits ``min_dwell_s``.  With ``particles = "auto"`` a stepped adaptive plan
of configuration 2 or 4 runs the points where the glued bed cannot lift off (:func:`lift_off`) on
the glued model and the rest with the DEM, as two runs.  The campaign task is
``rig.sec3:sec3_sine`` (``data/campaigns/sec3.toml``, ``sec3_sweep.toml``).

The specimen
------------
Configurations without free particles (1, 3, and ``particles = "glued"``) use
:func:`rig.coupled_specimen.linear_specimen`, the scene's modal model as an exact-ZOH
:class:`~rig.specimen.LinearSpecimen`; configurations 2 and 4 with free particles use
:class:`rig.coupled_specimen.CoupledSpecimen`, the coupled beam–DEM stepper (``specimen =
"coupled"`` forces the latter for any configuration).  The DEM's time step is set once per run
for the largest enclosure speed the particles-free linear model predicts over the grid at the
target level (the scene is built at that grid frequency), so one time step is safe at every
point.  Every run of a campaign starts from the same settled bed (``bed_seed``), rig and ideal
alike; the sensor noise uses the point's seed.

Point keys (all SI)
-------------------
The keys of :class:`Sec3Point` (their defaults, units and checks there):

``config``           baseline | pd | absorber | tmpd
``level``            target base-acceleration amplitude G (m/s², peak)
``frequencies``      the grid (Hz): a list, or a range ``{start, stop, step}`` (stop included)
``base``             ``rig`` (shaker + loop), ``ideal`` (prescribed base + the same loop) or
                     ``fixed`` (shaker at a fixed drive, no loop: the drive the loop needed at
                     ``fixed_drive_at``, found by a one-point closed-loop run first)
``particles``        free (DEM) | glued | auto (glued if the bed cannot lift off at the grid
                     frequency of the largest enclosure speed, :class:`sim.coupled.Scene`); default free
``specimen``         auto (default) | coupled
``measure_cycles``   whole cycles per measurement (default 10)
``min_dwell_s``      least time at each point before its measurement (s, default 0): the
                     response's own transient decays with :math:`1/(\zeta\omega)` (3.5–4.5 s for
                     the lightly damped modes here), which the control loop does not wait for
``fixed_min_dwell_s`` the dwell of a ``fixed`` run (s, default 10): in open loop the driver
                     waits only ``max(min_dwell_s, 2/f)``
``fixed_drive_at``   frequency (Hz) whose closed-loop drive the ``fixed`` run holds; default
                     the first grid frequency
``n_sub``            substeps per co-simulation step handed to the specimen (default 1)
``controller``       table of :class:`rig.controller.ControllerSettings` overrides
``shaker``           table of :meth:`rig.shaker.Shaker.from_toml` overrides (e.g. ``voltage_limit``)
``bed_seed``         seed of the settled particle bed (default 0)
``sine``             stepped (default) | swept
``plan``             grid (default) | adaptive
``xtol``             adaptive plan: resolution, the final bracket's half width (Hz, default 0.01)
``search_step``      adaptive plan: first local steps of a peak search (Hz, default 0.05)
``band_margin``      widening of each mode's particles-fixed-to-free band (fraction, default 0.03)
``dwell``            fixed (default) | steady
``max_dwell_s``      steady dwell: the cap of one point's dwell (s, default 20)
``near_tau``         steady dwell: least dwell near a resonance (decay times, default 1)
``sweep_rate``       swept sine: logarithmic rate (oct/min, default 1)
``point_name``       a label carried into the rows
``inputs``           table of input overrides (dotted keys, SI)
``fidelity``         table of ``data/fidelity.toml`` overrides (the DEM's stiffness, time step and
                     ``max_macro_step``, the number of modes; ``steps_per_cycle`` and the
                     steady-state keys do not apply: the rig's step and dwell set them)

A hardware limit, the controller's abort band or a DEM error ends the run: the rows measured
so far are kept, the rest of the grid is returned with ``measured = False``, and every row of
the run carries the stop's message in ``failure`` (the campaign point is still "ok").

Result columns (one row per grid frequency or measured point)
-------------------------------------------------------------
See :data:`COLUMNS`; each is described there with its unit.  The campaign task adds the
table-valued inputs it was given (``frequencies``, ``controller``, ``shaker``, ``inputs``) as
JSON text columns.

Analysis and figures
--------------------
:func:`sec3_peaks` (:mod:`analysis.sec3`) gives the resonance peaks of every ``(config, level,
base)`` curve with their uncertainty: the peak search's where there is one, else the SDOF
refinement inside each mode's particles-fixed-to-free band (:func:`analysis.frf.peak_table`);
:func:`sec3_shift` tabulates the peak frequency against level with its position in that band, its
uncertainty and its sign (the paper's observation: toward the particles-free frequency as the
level rises); :func:`analysis.sec3.sec3_claims` checks the paper's Sec. 3.2 claims.  :func:`plot_sec3` draws
Figs. 7–9 (rig solid, ideal base dashed; one row per level) into a Figure or an array of Axes;
:func:`plot_control_error` the loop against the fixed drive.  For example::

    import pandas as pd
    from tmpd.rig.sec3 import plot_sec3, plot_control_error, sec3_peaks, sec3_shift
    table = pd.read_parquet("results/sec3/sec3-quick.parquet")
    fig = plot_sec3(table)                      # or plot_sec3(table, fig) / plot_sec3(table, axes)
    plot_control_error(table)                   # a new Axes, or plot_control_error(table, ax)
    shift = sec3_shift(sec3_peaks(table))
"""
from __future__ import annotations

import cmath
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from tmpd.analysis.sec3 import sec3_inputs, modal_peak_frequencies, mode_bands, sec3_peaks, sec3_shift
from tmpd.rig.campaign.spec import expand_range
from tmpd.rig.campaign.tasks import register_task
from tmpd.rig.controller import ControllerSettings
from tmpd.rig.coupled_specimen import CoupledSpecimen, linear_specimen
from tmpd.rig.points import TaskPoint, at_least, integer_at_least, is_table, key, one_of, positive
from tmpd.rig.shaker import Shaker
from tmpd.rig.sine_test import AdaptivePlan, PrescribedBase, SteadyDwell, run_stepped_sine, run_swept_sine
from tmpd.sim.configs import AUTO, CONFIGURATIONS, FREE, GLUED, SCENE_PARTICLES, Config
from tmpd.sim.coupled import Excitation, Fidelity, Scene, _enclosure_speed_bound
from tmpd.sim.errors import InputError
from tmpd.sim.parameters import data_dir, read_toml
from tmpd.sim.provenance import files_digest, model_digest
from tmpd.sim.validity import deflection_flags, validity_text

__all__ = ["BASES", "COLUMNS", "SEC3_PANELS", "build_scene", "campaign_controller", "make_specimen", "run_sec3",
           "sec3_sine", "modal_peak_frequencies", "peak_grid", "sec3_peaks", "sec3_shift", "plot_sec3",
           "plot_control_error"]

#: the three ways of driving the base
BASES = ("rig", "ideal", "fixed")

#: result columns of :func:`run_sec3` (and the campaign table), with their meaning and unit
COLUMNS: dict[str, str] = {
    "config": "configuration: baseline (1), pd (2), absorber (3), tmpd (4)",
    "particles": "free (DEM), glued (rigid mass) or absent",
    "level": "target base-acceleration amplitude G (m/s^2, peak)",
    "base": "rig (shaker + sensors + loop), ideal (prescribed base + sensors + loop), fixed (shaker at a fixed drive)",
    "frequency": "drive frequency (Hz)",
    "measured": "False for grid points after a stop (their values are NaN)",
    "rms_accel_abs": "RMS of the response channel, the primary tip's absolute acceleration, over the measured whole cycles (m/s^2)",
    "tip_accel_amplitude": "drive-frequency component of the same channel (m/s^2, peak)",
    "base_accel": "achieved control (table) amplitude, drive-frequency component (m/s^2, peak)",
    "base_rms": "RMS of the control channel over the window (m/s^2)",
    "control_error": "base_accel / level - 1 (-)",
    "transmissibility_rms": "rms_accel_abs / (base_accel / sqrt 2): RMS tip response per RMS achieved base acceleration (-)",
    "closed_form_rms": "modal closed form at the achieved base_accel (m/s^2; linear specimens only, NaN with the DEM)",
    "drive_voltage": "drive amplitude at the amplifier input (V)",
    "amplifier_voltage": "amplifier output amplitude (V; NaN for the ideal base)",
    "current_peak": "largest coil current in the window (A; NaN for the ideal base)",
    "displacement_pp": "table displacement peak-to-peak in the window (m; NaN for the ideal base)",
    "time_to_converge": "from the start of the point to the last entry into the settle tolerance (s; NaN in open loop)",
    "converged": "settled within the tolerance before measuring",
    "alarm": "control error outside the alarm band",
    "overshoot": "largest relative excursion of the control amplitude past the target (-; NaN in open loop)",
    "t_start": "test time at the start of the point (s)",
    "t_end": "test time at the end of its measurement (s)",
    "cycles": "whole cycles measured",
    "fixed_drive": "the held drive of a fixed run (V; NaN otherwise)",
    "stage": "grid (a given grid), coarse or peak<k> (an adaptive plan's coarse grid or its peak search in mode k's band), sweep (a swept-sine log row)",
    "sine": "stepped or swept",
    "plan": "grid or adaptive (stepped sine; empty for a sweep)",
    "dwell": "fixed or steady",
    "sweep_rate": "logarithmic sweep rate (oct/min; NaN for a stepped sine)",
    "order": "run order of the point within its run (-1: not reached)",
    "validity": "ok, or the small-deflection flag of the tip's measured motion relative to the table (sim.validity; empty: not measured)",
    "dwell_stop": "what ended the dwell: fixed (settled and min_dwell_s), steady (the steady-state rule), cap (max_dwell_s reached, not steady)",
    "peak_frequency": "the peak search's result for this row's stage (Hz; NaN outside a peak stage)",
    "peak_rms": "the RMS response at peak_frequency (m/s^2)",
    "peak_resolution": "half width of the peak search's final bracket (Hz)",
    "peak_at_edge": "the peak search's best point lies at its band's edge (the peak may lie outside)",
    "failure": "message of the stop (limit, abort band, DEM error) that ended this run; empty if none",
    "failure_limit": "what stopped the run (stroke, amplifier voltage, amplifier current, abort band, simulator); empty if none",
    "failure_frequency": "frequency at which it stopped (Hz; NaN if none)",
    "specimen": "modal (LinearSpecimen) or coupled (CoupledSpecimen)",
    "n_modes": "modes of the modal model",
    "bed_seed": "seed of the settled bed (DEM runs; -1 without DEM)",
    "noise_seed": "seed of the sensor noise",
    "run_wall_s": "wall time of the whole run (s)",
}

#: the specimens a run can ask for
SPECIMENS = ("auto", "coupled")
#: stepped or swept sine (key sine); a grid or an adaptive plan; a fixed or a steady-state dwell
SINES = ("stepped", "swept")
PLANS = ("grid", "adaptive")
DWELLS = ("fixed", "steady")


def _grid_ok(frequencies: Any) -> bool:
    grid(frequencies)   # raises its own message
    return True


def _count_ok(v: Any) -> bool:
    """An integral number >= 1 (an int, or a float with an integral value)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and int(v) == v and v >= 1


_NONNEG = (at_least(0.0), "a finite number >= 0")


@dataclass(frozen=True, kw_only=True)
class Sec3Point(TaskPoint):
    """A Sec. 3 point: the keys of the module docstring, each with its default and unit (SI)."""

    WHAT = "sec3 point"

    config: str = key(doc="configuration", check=one_of(CONFIGURATIONS), valid=", ".join(CONFIGURATIONS))
    level: float = key(unit="m/s^2", doc="target base-acceleration amplitude G (peak)", check=positive,
                       valid="a finite number > 0")
    frequencies: Any = key(unit="Hz", doc="the grid: a list or {start, stop, step} (stop included)", check=_grid_ok)
    base: str = key(doc="rig, ideal or fixed", check=one_of(BASES), valid=", ".join(BASES))
    particles: str = key(FREE, doc="free (DEM), glued or auto", check=one_of(SCENE_PARTICLES),
                         valid=", ".join(SCENE_PARTICLES))
    specimen: str = key("auto", doc="auto (modal model without DEM) or coupled", check=one_of(SPECIMENS),
                        valid="'auto' or 'coupled'")
    measure_cycles: int = key(10, doc="whole cycles per measurement", check=_count_ok, valid="an integer >= 1")
    min_dwell_s: float = key(0.0, unit="s", doc="least time at each point before its measurement",
                             check=_NONNEG[0], valid=_NONNEG[1])
    fixed_min_dwell_s: float = key(10.0, unit="s", doc="the dwell of a fixed run", check=_NONNEG[0],
                                   valid=_NONNEG[1])
    fixed_drive_at: float | None = key(None, unit="Hz", doc="frequency whose closed-loop drive a fixed run holds "
                                       "(None: the first grid frequency)", check=positive,
                                       valid="a finite number > 0")
    n_sub: int = key(1, doc="substeps per co-simulation step", check=_count_ok, valid="an integer >= 1")
    controller: dict | None = key(None, doc="rig.controller.ControllerSettings overrides", check=is_table,
                                  valid="a table")
    shaker: dict | None = key(None, doc="rig.shaker.Shaker.from_toml overrides", check=is_table, valid="a table")
    bed_seed: int = key(0, doc="seed of the settled particle bed", check=integer_at_least(0),
                        valid="an integer >= 0")
    inputs: dict | None = key(None, doc="input overrides (dotted keys, SI)", check=is_table, valid="a table")
    fidelity: dict | None = key(None, doc="data/fidelity.toml overrides", check=is_table, valid="a table")
    sine: str = key("stepped", doc="stepped or swept sine", check=one_of(SINES), valid=", ".join(SINES))
    plan: str = key("grid", doc="grid (the frequencies as given) or adaptive (coarse grid + a peak search per mode)",
                    check=one_of(PLANS), valid=", ".join(PLANS))
    xtol: float = key(0.01, unit="Hz", doc="adaptive plan: frequency resolution (half width of the final bracket)",
                      check=positive, valid="a finite number > 0")
    search_step: float = key(0.05, unit="Hz", doc="adaptive plan: first local steps of a peak search", check=positive,
                             valid="a finite number > 0")
    band_margin: float = key(0.03, unit="1", doc="widening of each mode's particles-fixed-to-free band (fraction)",
                             check=at_least(0.0), valid="a finite number >= 0")
    dwell: str = key("fixed", doc="fixed (settle, then min_dwell_s) or steady (the phasor rule, with a cap)",
                     check=one_of(DWELLS), valid=", ".join(DWELLS))
    max_dwell_s: float = key(20.0, unit="s", doc="steady dwell: the cap of one point's dwell", check=positive,
                             valid="a finite number > 0")
    near_tau: float = key(1.0, unit="1", doc="steady dwell: least dwell near a resonance, in decay times",
                          check=at_least(0.0), valid="a finite number >= 0")
    point_name: str | None = key(None, doc="label of the point (carried to the table, no effect)")
    sweep_rate: float = key(1.0, unit="oct/min", doc="swept mode: logarithmic sweep rate", check=positive,
                            valid="a finite number > 0")


# --------------------------------------------------------------------------- inputs
def grid(frequencies: Any) -> np.ndarray:
    """The frequency grid (Hz): a list of numbers, or ``{start, stop, step}`` (stop included)."""
    if isinstance(frequencies, Mapping):
        vals = expand_range("frequencies", dict(frequencies))
    else:
        vals = frequencies
    try:
        f = np.asarray(vals, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"frequencies = {frequencies!r}; valid: a list of Hz or {{start, stop, step}}") from None
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0) or np.any(np.diff(f) <= 0):
        raise InputError(f"frequencies = {frequencies!r}; valid: increasing frequencies > 0 Hz")
    return f


def build_scene(config: str, level: float, frequencies: Sequence[float], *, particles: str = "free",
                fidelity: Mapping | None = None, inputs: Mapping | None = None, bed_seed: int = 0):
    """The :class:`sim.coupled.Scene` of one run.

    Its excitation (``base``, ``level``, at the grid frequency of the largest particles-free
    enclosure speed) only sets the DEM's time step (see the module docstring) and, with
    ``particles = "auto"``, whether the bed can lift off there (else it runs glued).
    """
    f = grid(frequencies)
    inp = sec3_inputs(inputs)
    fid = Fidelity.load(**dict(fidelity or {}))
    fw = float(f[0])
    if Config.parse(config).has_particles and particles != GLUED and f.size > 1:
        probe = Scene(inp, config, Excitation("base", float(level), fw), fid, FREE, seed=bed_seed)
        speeds = []
        for fi in f:
            probe.excitation = Excitation("base", float(level), float(fi))
            speeds.append(_enclosure_speed_bound(probe))
        fw = float(f[int(np.argmax(speeds))])
    return Scene(inp, config, Excitation("base", float(level), fw), fid, particles, seed=bed_seed)


def make_specimen(scene, kind: str = "auto"):
    """``(specimen, label)``: the modal model for a scene without DEM (``kind = "auto"``), else
    the coupled stepper (:mod:`rig.coupled_specimen`)."""

    if kind not in SPECIMENS:
        raise InputError(f"specimen = {kind!r}; valid: 'auto' (modal model without DEM) or 'coupled'")
    if kind == "auto" and not scene.uses_dem:
        return linear_specimen(scene), "modal"
    return CoupledSpecimen(scene), "coupled"


def _controller(over: Mapping | None):
    over = dict(over or {})
    valid = set(ControllerSettings.__dataclass_fields__)
    bad = set(over) - valid
    if bad:
        raise InputError(f"controller: unknown key(s) {', '.join(sorted(bad))}; valid: {', '.join(sorted(valid))}")
    return ControllerSettings(**over)


def _shaker(over: Mapping | None, gravity: float):
    """The data file's shaker with the ``shaker`` overrides, its static sag under the model's
    ``gravity`` (m/s^2) unless the overrides set one."""
    return Shaker.from_toml(**{"gravity": gravity, **dict(over or {})})


# --------------------------------------------------------------------------- one run
def run_sec3(config: str, level: float, frequencies: Any, base: str = "rig", *, seed: int = 0, **keys: Any):
    """One stepped-sine run of the Sec. 3 campaign; a DataFrame with one row per grid frequency.

    ``keys`` are the other point keys of the module docstring (defaults and units in
    :class:`Sec3Point`); ``seed`` is the sensor-noise seed.  See :func:`run_point`.
    """
    return run_point(Sec3Point.from_dict({"config": config, "level": level, "frequencies": frequencies, "base": base,
                                          **keys}), seed)


def _check_sweep(p: Sec3Point, f: np.ndarray) -> None:
    if p.sine == "swept" and (f.size < 2 or p.base == "fixed"):
        raise InputError(f"sine = 'swept' with base = {p.base!r} and {f.size} frequencies; valid: base 'rig' or "
                         "'ideal' and a range (the sweep runs from its first to its last frequency)")


def _plan(p: Sec3Point, f: np.ndarray, inputs: Mapping | None):
    if p.plan == "grid":
        return f
    bands = mode_bands(p.config, f, p.band_margin, inputs)
    return AdaptivePlan(tuple(float(x) for x in f), tuple(bands.values()), float(p.xtol), float(p.search_step),
                        tuple(bands))


def _dwell(p: Sec3Point, scene, f: np.ndarray, inputs: Mapping | None) -> SteadyDwell | None:
    if p.dwell == "fixed":
        return None
    fid = scene.fidelity
    if p.max_dwell_s < 1.0 / float(np.min(f)):
        raise InputError(f"max_dwell_s = {p.max_dwell_s!r} s; valid: at least one cycle of the lowest frequency "
                         f"({1.0 / float(np.min(f)):.4g} s at {float(np.min(f)):g} Hz)")
    d = SteadyDwell(scene.slowest_decay_time(), fid.steady_rtol, fid.steady_block_tau, int(fid.steady_cycles),
                    int(fid.min_cycles), float(p.max_dwell_s), tuple(mode_bands(p.config, f, p.band_margin, inputs).values()),
                    float(p.near_tau))
    d.check(float(np.min(f)))
    return d


_NAN_COLUMNS = ("rms_accel_abs", "tip_accel_amplitude", "base_accel", "base_rms", "control_error",
                "transmissibility_rms", "closed_form_rms", "drive_voltage", "amplifier_voltage", "current_peak",
                "displacement_pp", "time_to_converge", "overshoot", "t_start", "t_end", "cycles")


def _point_row(p, modal, order: int, host_length: float) -> dict:
    A = p.control_amplitude
    T = abs(modal.transmissibility([p.frequency_hz])[0]) if modal is not None else math.nan
    # the small-deflection limit on what the rig measures: the tip's motion relative to the table,
    # from the response phasor (re the control channel) less the table's, over omega^2
    w = 2 * math.pi * float(p.frequency_hz)
    rel = abs(p.response_amplitude * cmath.exp(1j * p.response_phase) - A) / w**2
    validity = validity_text(deflection_flags({"primary tip": (rel, host_length)}))
    return dict(frequency=float(p.frequency_hz), measured=True, rms_accel_abs=p.response_rms,
                tip_accel_amplitude=p.response_amplitude, base_accel=A, base_rms=p.control_rms,
                control_error=p.control_error,
                transmissibility_rms=p.response_rms / (A / math.sqrt(2)) if A > 0 else math.nan,
                closed_form_rms=float(T * A / math.sqrt(2)), drive_voltage=p.drive_voltage,
                amplifier_voltage=p.amplifier_voltage, current_peak=p.current_peak,
                displacement_pp=p.displacement_pp, time_to_converge=p.time_to_converge,
                converged=bool(p.converged), alarm=bool(p.alarm), overshoot=p.overshoot, t_start=p.t_start,
                t_end=p.t_end, cycles=p.cycles, stage=p.stage, dwell_stop=p.dwell_stop, order=order,
                validity=validity)


def _unmeasured_row(f: float, stage: str) -> dict:
    row = dict(frequency=float(f), measured=False, converged=False, alarm=False, stage=stage, dwell_stop="",
               order=-1, validity="")
    row.update({k: math.nan for k in _NAN_COLUMNS})
    return row


def lift_off(config: str, level: float, frequencies, fidelity: Mapping | None = None,
             inputs: Mapping | None = None) -> np.ndarray:
    """Where the bed can lift off: True at each frequency (Hz) whose glued-bed steady state has an
    enclosure acceleration amplitude of at least ``fidelity.liftoff_fraction`` x g at the base
    acceleration ``level`` (m/s^2); the test of :class:`sim.coupled.Scene`'s ``particles = "auto"``."""
    f = np.atleast_1d(np.asarray(frequencies, dtype=float))
    inp = sec3_inputs(inputs)
    fid = Fidelity.load(**dict(fidelity or {}))
    sc = Scene(inp, config, Excitation("base", float(level), float(f[0])), fid, GLUED)
    lim = fid.liftoff_fraction * inp["gravity"]
    out = []
    for fi in f:
        sc.excitation = Excitation("base", float(level), float(fi))
        out.append(sc.enclosure_accel_amplitude() >= lim)
    return np.asarray(out, dtype=bool)


def _parts(p: Sec3Point, f: np.ndarray, plan):
    """The runs of a point: ``[(particles, plan)]``. With particles = "auto", a stepped adaptive plan
    on configuration 2 or 4 is split (model only what each point needs): the coarse points and the
    peak-search bands where the bed cannot lift off (:func:`lift_off`, bands sampled every 0.01 Hz)
    run on the glued model, the rest with the DEM, each as one phase-continuous run."""
    if not (p.particles == AUTO and Config.parse(p.config).has_particles and p.sine == "stepped"
            and isinstance(plan, AdaptivePlan) and p.base in ("ideal", "rig")):
        return [(p.particles, plan)]
    lifts = lift_off(p.config, p.level, f, p.fidelity, p.inputs)
    free_band = [bool(np.any(lift_off(p.config, p.level, np.arange(lo, hi + 1e-9, 0.01), p.fidelity, p.inputs)))
                 for lo, hi in plan.bands]
    inp = sec3_inputs(p.inputs)
    glued = Scene(inp, p.config, Excitation("base", float(p.level), float(f[0])),
                  Fidelity.load(**dict(p.fidelity or {})), GLUED)
    parts = []
    for particles, want in ((GLUED, False), (FREE, True)):
        coarse = tuple(float(x) for x, l in zip(f, lifts) if l == want)
        keep = [k for k, fb in enumerate(free_band) if fb == want]
        starts = ()
        if want:   # a DEM search starts at the glued model's peak in its band (closed form)
            fine = [np.arange(plan.bands[k][0], plan.bands[k][1] + 1e-9, 0.005) for k in keep]
            starts = tuple(float(x[np.argmax(np.abs(glued.modal.transmissibility(x)))]) for x in fine)
        if coarse or keep:
            parts.append((particles, AdaptivePlan(coarse, tuple(plan.bands[k] for k in keep), plan.xtol, plan.step,
                                                  tuple(plan.labels[k] for k in keep), starts)))
    return parts


def run_point(point: Sec3Point, seed: int = 0):
    """One stepped- or swept-sine run of a Sec. 3 point; ``seed`` is the sensor-noise seed.

    Returns a :class:`pandas.DataFrame` with the columns of :data:`COLUMNS` plus
    ``fidelity_<key>`` for every fidelity setting; ``.attrs`` holds the driver's settings and
    the failure dict (or None).
    """

    t_wall = time.perf_counter()
    p = point
    config, base, bed_seed = p.config, p.base, p.bed_seed
    f = grid(p.frequencies)
    G = float(p.level)
    dwell, fixed_dwell = float(p.min_dwell_s), float(p.fixed_min_dwell_s)
    ctl = _controller(p.controller)
    _check_sweep(p, f)
    whole = _plan(p, f, p.inputs)
    runs = []
    for particles, plan in _parts(p, f, whole):
        span = plan.span if isinstance(plan, AdaptivePlan) else f
        sc = build_scene(config, G, span if span.size else f, particles=particles, fidelity=p.fidelity,
                         inputs=p.inputs, bed_seed=bed_seed)
        res, u_fixed = _drive(p, sc, plan, f, G, ctl, seed, dwell, fixed_dwell)
        runs.append((sc, plan, res, u_fixed))
    fail = next((r[2].failure for r in runs if r[2].failure), None)
    sc0 = runs[-1][0]
    fid = sc0.fidelity.as_dict()
    rows = []
    for sc, plan, res, u_fixed in runs:
        modal = None if sc.uses_dem else sc.modal
        L1 = float(sc.inputs["host_beam.length"])
        common = dict(config=config, particles=sc.particles, level=G, base=base,
                      specimen="coupled" if sc.uses_dem or p.specimen == "coupled" else "modal", n_modes=sc.modal.n,
                      bed_seed=int(bed_seed) if sc.uses_dem else -1, noise_seed=int(seed), fixed_drive=u_fixed,
                      failure=fail["message"] if fail else "", failure_limit=fail["limit"] if fail else "",
                      failure_frequency=float(fail["frequency_hz"]) if fail else math.nan)
        part = []
        if p.sine == "stepped" and p.plan == "grid":
            # one row per grid frequency, in grid order (points not reached after a stop: unmeasured)
            by_f = {round(pt.frequency_hz, 9): (k, pt) for k, pt in enumerate(res.points)}
            for fi in f:
                hit = by_f.get(round(float(fi), 9))
                part.append(_point_row(hit[1], modal, hit[0], L1) if hit else _unmeasured_row(fi, "grid"))
        else:
            # every measured point in run order, then the coarse grid's points not reached
            part = [_point_row(pt, modal, k, L1) for k, pt in enumerate(res.points)]
            if p.sine == "stepped":
                done = {round(pt.frequency_hz, 9) for pt in res.points if pt.stage == "coarse"}
                part += [_unmeasured_row(fi, "coarse") for fi in plan.coarse
                         if round(float(fi), 9) not in done]
        peaks = {pk["stage"]: pk for pk in res.peaks}
        for row in part:
            pk = peaks.get(row["stage"])
            row.update(peak_frequency=pk["frequency"] if pk else math.nan,
                       peak_rms=pk["amplitude"] if pk else math.nan,
                       peak_resolution=pk["resolution"] if pk else math.nan,
                       peak_at_edge=bool(pk["at_edge"]) if pk else False)
        rows += [dict(common, **r) for r in part]
    wall = time.perf_counter() - t_wall
    df = pd.DataFrame(rows)
    df["sine"], df["plan"], df["dwell"] = p.sine, p.plan if p.sine == "stepped" else "", p.dwell
    df["sweep_rate"] = float(p.sweep_rate) if p.sine == "swept" else math.nan
    df["run_wall_s"] = wall
    for k, v in fid.items():
        df[f"fidelity_{k}"] = v
    df = df[[c for c in COLUMNS if c in df.columns] + [c for c in df.columns if c not in COLUMNS]]
    last = runs[-1][2]
    df.attrs.update(settings=last.settings, failure=fail, shaker=last.shaker, specimen=last.specimen,
                    peaks=[pk for *_, r, _ in runs for pk in r.peaks])
    return df


def _drive(p: Sec3Point, sc, plan, f: np.ndarray, G: float, ctl, seed: int, dwell: float, fixed_dwell: float):
    """One driver run of a point on scene ``sc``: ``(SineTestResult, fixed drive or NaN)``."""
    steady = _dwell(p, sc, f, p.inputs)
    sp, _ = make_specimen(sc, p.specimen)
    kw = dict(controller=ctl, seed=int(seed), n_sub=int(p.n_sub))
    skw = dict(kw, measure_cycles=int(p.measure_cycles), steady=steady)
    gravity = sc.inputs["gravity"]
    actuator = PrescribedBase() if p.base == "ideal" else _shaker(p.shaker, gravity)
    if p.sine == "swept":
        return run_swept_sine(actuator, sp, float(f[0]), float(f[-1]), G, float(p.sweep_rate), law="log", **kw), \
            math.nan
    if p.base in ("ideal", "rig"):
        return run_stepped_sine(actuator, sp, plan, G, min_dwell_s=dwell, **skw), math.nan
    f_ref = float(f[0]) if p.fixed_drive_at is None else float(p.fixed_drive_at)
    ref = run_stepped_sine(actuator, sp, [f_ref], G, min_dwell_s=0.0, **dict(skw, steady=None))
    if not ref.points:
        return ref, math.nan
    u_fixed = ref.points[0].drive_voltage
    return run_stepped_sine(_shaker(p.shaker, gravity), sp, plan, G, open_loop_drive=u_fixed,
                            min_dwell_s=max(dwell, fixed_dwell), **skw), u_fixed


# --------------------------------------------------------------------------- campaign task
def _validate(point: dict) -> None:
    p = Sec3Point.from_dict(point)
    f = grid(p.frequencies)
    inputs = sec3_inputs(p.inputs)
    sc = Scene(inputs, p.config, Excitation("base", float(p.level), float(f[0])),
               Fidelity.load(**dict(p.fidelity or {})), p.particles)
    if float(np.max(f)) != float(f[0]):  # the envelope at the band's top too (modal truncation)
        Scene(inputs, p.config, Excitation("base", float(p.level), float(np.max(f))), sc.fidelity, p.particles)
    _check_sweep(p, f)
    plan = _plan(p, f, p.inputs)
    if isinstance(plan, AdaptivePlan):
        plan.check()
    _dwell(p, sc, f, p.inputs)
    _controller(p.controller)
    _shaker(p.shaker, inputs["gravity"])


def _context() -> dict:
    """What every Sec. 3 result depends on besides its point: the model (:func:`sim.provenance.model_digest`)
    and the rig modules it simulates with; a change to any reruns the stored points (from the same seeds)."""
    here = Path(__file__).resolve().parent
    rig = ("sec3.py", "shaker.py", "controller.py", "sensors.py", "sine_test.py", "specimen.py",
           "coupled_specimen.py", "points.py")
    return {**model_digest(), "rig": files_digest(here / name for name in rig)}


@register_task("sec3_sine", validate=_validate, context=_context)
def sec3_sine(point: dict, seed: int):
    """One Sec. 3 stepped-sine run (module docstring): rows per grid frequency."""
    p = Sec3Point.from_dict(point)
    df = run_point(p, seed)
    df["point_name"] = p.point_name or ""
    # table-valued inputs (the grid, controller and shaker overrides) as JSON text, so that the
    # campaign table keeps them as plain columns
    for k, v in point.items():
        if k != "fidelity" and isinstance(v, (dict, list)):
            df[k] = json.dumps(v, sort_keys=True)
    return df


def campaign_controller(config: str = "baseline", base: str = "rig") -> dict:
    """The controller overrides of the full Sec. 3 campaign's case ``(config, base)``
    (``data/campaigns/sec3.toml``; the first level's), for runs outside the campaign that must use
    the same loop (``tmpd check``)."""

    path = data_dir() / "campaigns" / "sec3.toml"
    doc = read_toml(path, "campaign file (the Sec. 3 controller settings live there)")
    scene = doc.get("scene", {})
    for case in doc.get("sweep", {}).get("case", []):
        if case.get("config") == config and case.get("base") == base:
            return dict(case.get("controller", scene.get("controller", {})))
    raise InputError(f"{path}: no case with config = {config!r}, base = {base!r}")


# --------------------------------------------------------------------------- peaks and shift
def peak_grid(config: str, step_hz: float, half_points: int, inputs: Mapping | None = None) -> list[float]:
    """A grid of multiples of ``step_hz`` (Hz): the ``half_points`` points either side of each
    natural frequency of ``config`` in 4–12 Hz (and the nearest one), ascending."""
    modes = modal_peak_frequencies(config, inputs)
    step = float(step_hz)
    return sorted({round(step * (round(f / step) + k), 9) for lo, f in modes.values() for k in range(-half_points, half_points + 1)})


# --------------------------------------------------------------------------- figures
#: default panels of :func:`plot_sec3`: Fig. 7–9 (a) PD beside the baseline, (b) TMPD beside the
#: baseline and the particles-free absorber
SEC3_PANELS: tuple[tuple[str, ...], ...] = (("baseline", "pd"), ("baseline", "absorber", "tmpd"))
_COLOURS = {"baseline": "0.35", "pd": "tab:blue", "absorber": "tab:green", "tmpd": "tab:red"}


def _axes_grid(target, nrows: int, ncols: int):
    if target is None:
        fig = plt.figure(figsize=(5.0 * ncols, 3.2 * nrows), layout="constrained")
        target = fig
    if isinstance(target, Figure):
        axes = np.asarray(target.subplots(nrows, ncols, squeeze=False))
        return target, axes
    axes = np.asarray(target, dtype=object)
    if axes.ndim == 0:
        axes = axes.reshape(1, 1)
    if axes.ndim == 1:
        axes = axes.reshape(nrows, ncols) if axes.size == nrows * ncols else axes.reshape(1, -1)
    if axes.shape != (nrows, ncols):
        raise InputError(f"plot_sec3: {axes.shape} axes given; valid: {nrows} x {ncols} (levels x panels)")
    return axes.flat[0].figure, axes


def plot_sec3(table, target=None, *, levels: Sequence[float] | None = None,
              panels: Sequence[Sequence[str]] = SEC3_PANELS, value: str = "rms_accel_abs",
              log: bool = True):
    """Figs. 7–9 from a Sec. 3 table: the rig's FRFs (solid, markers) beside the ideal base's (dashed).

    Parameters
    ----------
    table : pandas.DataFrame  The campaign table (or :func:`run_sec3` frames concatenated);
        needs ``config``, ``level``, ``base``, ``frequency``, ``measured`` and ``value``.
    target : matplotlib Figure, array of Axes, or None
        A Figure gets ``len(levels) x len(panels)`` subplots; an array of Axes must have that
        shape (rows: levels, columns: panels); None makes a new Figure.
    levels : list of float, optional  Rows, default every level in the table.
    panels : list of lists of config names  One column each (default :data:`SEC3_PANELS`);
        a configuration missing from the table is skipped.
    value : str  Column plotted (default the RMS absolute tip acceleration, m/s²).
    log : bool  Logarithmic response axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = table[table["measured"].astype(bool)] if "measured" in table.columns else table
    lv = sorted(t["level"].unique()) if levels is None else list(levels)
    fig, axes = _axes_grid(target, len(lv), len(panels))
    for i, G in enumerate(lv):
        tl = t[np.isclose(t["level"], G)]
        for j, panel in enumerate(panels):
            ax = axes[i, j]
            for cfg in panel:
                for base, style in (("rig", dict(ls="-", marker="o", ms=2.5)), ("ideal", dict(ls="--"))):
                    c = tl[(tl["config"] == cfg) & (tl["base"] == base)].sort_values("frequency")
                    if c.empty:
                        continue
                    ax.plot(c["frequency"], c[value], color=_COLOURS.get(cfg), lw=1.0,
                            label=f"{cfg}, {'rig' if base == 'rig' else 'ideal base'}", **style)
            ax.set_title(f"G = {G:g} m/s$^2$: " + " / ".join(panel), fontsize=9)
            if i == len(lv) - 1:
                ax.set_xlabel("frequency (Hz)")
            ax.set_ylabel("RMS tip acceleration (m/s$^2$)" if value == "rms_accel_abs" else value)
            if log:
                ax.set_yscale("log")
            ax.grid(True, lw=0.3, alpha=0.5)
            if ax.lines:
                ax.legend(fontsize=7)
    return fig


def plot_control_error(table, ax=None, *, configs: Sequence[str] = ("baseline", "absorber"),
                       level: float | None = None, band: float = 0.02):
    """The loop against a fixed drive: control error (%) vs frequency, with the ±``band`` lines.

    Plots the ``rig`` (closed loop, solid) and ``fixed`` (dashed) rows of ``table`` for
    ``configs`` at ``level`` (default the highest level with fixed rows) on a symmetric-log axis,
    linear within ±``band`` (the loop's few tenths of a percent stay visible beside the fixed
    drive's hundreds).  Returns the Axes.
    """

    if ax is None:
        ax = plt.figure(figsize=(6, 3.5), layout="constrained").add_subplot()
    t = table[table["measured"].astype(bool)] if "measured" in table.columns else table
    if level is None:
        fx = t[t["base"] == "fixed"]
        level = float(fx["level"].max()) if not fx.empty else float(t["level"].max())
    t = t[np.isclose(t["level"], level)]
    for cfg in configs:
        for base, ls in (("rig", "-"), ("fixed", "--")):
            c = t[(t["config"] == cfg) & (t["base"] == base)].sort_values("frequency")
            if not c.empty:
                ax.plot(c["frequency"], 100 * c["control_error"], ls=ls, marker="o", ms=2.5, lw=1.0,
                        color=_COLOURS.get(cfg), label=f"{cfg}, {'loop' if base == 'rig' else 'fixed drive'}")
    for s in (-1, 1):
        ax.axhline(100 * s * band, color="k", lw=0.6, ls=":")
    ax.set_yscale("symlog", linthresh=100 * band)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("control error (%)")
    ax.set_title(f"base acceleration held by the loop vs a fixed drive, G = {level:g} m/s$^2$", fontsize=9)
    ax.grid(True, lw=0.3, alpha=0.5)
    if ax.lines:
        ax.legend(fontsize=7)
    return ax
