"""The model's validity envelope: the limits of ``data/validity.toml`` and the checks against them.

Two kinds of limit (each entry's ``applies``):

* ``before``: known before any simulation (modal truncation, the DEM's resolution of the drive,
  feasibility: steps, memory, particles that fit the box). Outside, the check raises
  :class:`~sim.errors.InputError` naming the field, its value and what would be valid.
* ``result``: known only from the response (small deflections; the shaken box's energy fed by
  the drive). Outside, the result carries the reasons in its ``validity`` text (``"ok"`` when it
  holds: :func:`validity_text`), and a time-marched run stops once far outside (``stop_ratio``).

The physics modules call these checks; this module imports nothing but the data loader.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from tmpd.sim.errors import InputError
from tmpd.sim.parameters import data_dir, read_toml

#: the result's validity when every limit holds
OK = "ok"


@dataclass(frozen=True)
class Limits:
    """The limits of ``data/validity.toml`` (dimensionless; reasons in the file)."""

    deflection_ratio: float
    stop_ratio: float
    truncation_ratio: float
    dem_steps_per_cycle: float
    max_macro_steps_per_cycle: float
    max_dem_steps: float
    driven_fraction: float
    packing_fraction_max: float


@lru_cache(maxsize=4)
def _load(path: Path, mtime_ns: int) -> Limits:
    doc = read_toml(path, "validity file")
    names = list(Limits.__dataclass_fields__)
    unknown = sorted(set(doc) - set(names))
    if unknown:
        raise InputError(f"{path.name}: unknown key {unknown[0]!r}; valid keys: {', '.join(names)}")
    vals = {}
    for k in names:
        entry = doc.get(k)
        if not isinstance(entry, dict) or "value" not in entry:
            raise InputError(f"{path.name}: missing [{k}] with a value")
        v = entry["value"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0 < v < math.inf):
            raise InputError(f"{path.name}: {k} = {v!r}; valid: a finite number > 0")
        vals[k] = float(v)
    for k in ("driven_fraction", "packing_fraction_max", "truncation_ratio"):
        if vals[k] > 1:
            raise InputError(f"{path.name}: {k} = {vals[k]!r}; valid: a number in (0, 1]")
    return Limits(**vals)


def limits() -> Limits:
    """The envelope of ``data/validity.toml`` (``$TMPD_DATA_DIR`` if set), read once per file version."""
    path = data_dir() / "validity.toml"
    try:
        mtime = path.stat().st_mtime_ns
    except OSError:
        raise InputError(f"{path}: validity file not found") from None
    return _load(path, mtime)


def validity_text(flags: list[str]) -> str:
    """``"ok"``, or the flags joined by ``"; "`` (each ``"<limit>: <what>"``)."""
    return OK if not flags else "; ".join(flags)


# ------------------------------------------------------------------------------------------ before
def check_truncation(frequency: float, omitted_hz: float, n_modes: int, lim: Limits | None = None) -> None:
    """Refuse a drive at ``frequency`` (Hz) above ``truncation_ratio`` x the first omitted mode (Hz)."""
    lim = lim or limits()
    f_max = lim.truncation_ratio * omitted_hz
    if frequency > f_max:
        raise InputError(f"frequency = {frequency:g} Hz is above the modal model's range with n_modes = {n_modes}: "
                         f"valid: <= {f_max:.4g} Hz ({lim.truncation_ratio:g} x the first omitted mode, "
                         f"{omitted_hz:.4g} Hz; data/validity.toml truncation_ratio), or more modes "
                         f"(--fidelity n_modes={n_modes + 1})")


def check_dem_resolution(frequency: float, dt: float, lim: Limits | None = None) -> None:
    """Refuse a drive at ``frequency`` (Hz) that the DEM step ``dt`` (s) samples fewer than
    ``dem_steps_per_cycle`` times a cycle."""
    lim = lim or limits()
    if not (frequency > 0 and dt > 0):
        raise InputError(f"frequency = {frequency!r} Hz with a DEM step of {dt!r} s; valid: both > 0")
    per = math.inf if frequency * dt == 0 else 1.0 / (frequency * dt)  # an underflowing product: resolved
    if per < lim.dem_steps_per_cycle:
        f_max = 1.0 / (lim.dem_steps_per_cycle * dt)
        raise InputError(f"frequency = {frequency:g} Hz leaves {per:.3g} DEM steps of {dt:.3g} s per drive cycle; "
                         f"valid: <= {f_max:.4g} Hz (at least {lim.dem_steps_per_cycle:g} steps per cycle, "
                         f"data/validity.toml dem_steps_per_cycle)")


def check_dem_steps(n_steps: float, dt: float, duration: float, field: str = "duration",
                    lim: Limits | None = None, what: str = "DEM steps") -> None:
    """Refuse a run of ``n_steps`` DEM steps (of ``dt`` s over ``duration`` s) above ``max_dem_steps``."""
    lim = lim or limits()
    if not n_steps <= lim.max_dem_steps:  # also NaN
        raise InputError(f"{field} = {duration:g} s needs {n_steps:.3g} {what} of {dt:.3g} s; valid: at most "
                         f"{lim.max_dem_steps:.3g} steps (about a day of DEM; data/validity.toml max_dem_steps): "
                         f"a shorter duration or a smaller drive")


def check_macro_steps(n_per: float, frequency: float, lim: Limits | None = None) -> None:
    """Refuse a drive cycle of more than ``max_macro_steps_per_cycle`` macro steps (memory)."""
    lim = lim or limits()
    if not n_per <= lim.max_macro_steps_per_cycle:
        f_min = frequency * n_per / lim.max_macro_steps_per_cycle
        raise InputError(f"frequency = {frequency:g} Hz needs {n_per:.3g} macro steps per drive cycle; valid: "
                         f">= {f_min:.3g} Hz (at most {lim.max_macro_steps_per_cycle:.3g} steps per cycle, "
                         f"data/validity.toml max_macro_steps_per_cycle)")


def check_packing(count: int, diameter: float, length: float, width: float, height: float,
                  lim: Limits | None = None) -> None:
    """Refuse ``count`` spheres of ``diameter`` (m) that cannot lie below the ceiling of an enclosure
    ``length`` x ``width`` x ``height`` (m) even at ``packing_fraction_max``."""
    lim = lim or limits()
    box = f"{length:g} x {width:g} x {height:g} m"
    if diameter >= min(length, width, height):
        raise InputError(f"particles.diameter = {diameter:g} m does not fit in the enclosure {box}; valid: "
                         f"< {min(length, width, height):g} m")
    solid = count * math.pi * diameter**3 / 6.0
    need = solid / (lim.packing_fraction_max * length * width)
    if need > height:
        n_max = int(lim.packing_fraction_max * length * width * height / (math.pi * diameter**3 / 6.0))
        raise InputError(f"particles.count = {count} of {diameter:g} m cannot fit below the ceiling of the enclosure "
                         f"{box}: even at the densest random packing ({lim.packing_fraction_max:g}, "
                         f"data/validity.toml packing_fraction_max) the bed is {need:.4g} m tall; valid: at most "
                         f"{n_max} particles, or an enclosure at least {need:.4g} m tall")


# ------------------------------------------------------------------------------------------ result
def deflection_flags(ratios: dict[str, tuple[float, float]], lim: Limits | None = None) -> list[str]:
    """Flags for the amplitudes outside the small-deflection limit.

    ``ratios``: ``{what: (amplitude m, beam length m)}``, e.g. ``{"primary tip": (a, L1)}``.
    """
    lim = lim or limits()
    out = []
    for what, (amp, length) in ratios.items():
        if not math.isfinite(amp):
            out.append(f"overflow: {what} amplitude is {amp!r} (the drive is beyond what floating point holds)")
            continue
        r = amp / length if length > 0 else math.inf
        if not r <= lim.deflection_ratio:
            out.append(f"small_deflection: {what} amplitude {1e3 * amp:.4g} mm is {r:.3g} of its beam's "
                       f"{1e3 * length:.4g} mm (limit {lim.deflection_ratio:g}; the linear beam model does not hold)")
    return out


def deflection_ratio(ratios: dict[str, tuple[float, float]]) -> float:
    """The largest amplitude / length of ``ratios`` (see :func:`deflection_flags`)."""
    return max((a / L if L > 0 else math.inf) for a, L in ratios.values())


def energy_flags(work_drive: float, dissipated: float, lim: Limits | None = None) -> list[str]:
    """Flags for a window's dissipation not set by the drive: the stored energy changed by more than
    ``1 - driven_fraction`` of ``dissipated`` (J) either way over the window, ``work_drive`` (J) the walls'
    work (``dissipated = work_drive - stored change``, less the ledger's residual)."""
    lim = lim or limits()
    if dissipated <= 0:
        return []
    share = work_drive / dissipated
    if not abs(share - 1.0) <= 1.0 - lim.driven_fraction:
        if share < 1:
            return [f"energy: the drive supplied {100 * share:.3g} % of the {dissipated:.3g} J dissipated over the "
                    f"window (at least {100 * lim.driven_fraction:g} %); the rest came from stored energy (the bed "
                    f"settling or creeping under gravity), so the dissipated power is not the damper's response to "
                    f"this drive"]
        return [f"energy: the drive supplied {100 * share:.3g} % of the {dissipated:.3g} J dissipated over the window "
                f"(at most {100 * (2 - lim.driven_fraction):g} %): the bed stored the rest, so the window is too short "
                f"or too early for a steady dissipated power"]
    return []
