"""Every page of the comparison report, in order (:data:`PAGES`).

Each page function takes the :class:`~analysis.figures.layout.Book` and the context the
report hands it (:class:`analysis.derived.Context`: the loaded tables, modal results, the
paper's numbers from ``data/paper_results.toml``, the replica's derived values and each
page's own, such as ``ctx.fig10``) and writes one or more pages.  It draws what it is
handed: it imports nothing from the report's modules, reads no file and derives nothing
beyond unit conversion and layout.  A page whose campaign is not stored is the
missing-campaign page instead: it names the campaign and the command that produces it,
and draws nothing; one whose stored table cannot be used (unreadable, lacking a column,
another campaign's) is an error page saying which file, what is wrong and the command that
regenerates it.  Every page that draws a table opens with the table's flags
(:func:`analysis.results.table_flags`, through :func:`_flags`) as a banner.

Units on the pages: displacement in mm, frequency in Hz, force in N, energy in J (or mJ
where marked), ratios dimensionless.
"""
from __future__ import annotations

import math

import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator, NullFormatter

from tmpd.analysis.figures.layout import BAD, GOOD, WARN, draw_table, missing_page, paginate, text_block, unusable_page

#: metric -> SI unit of the sensitivity metrics (analysis.sensitivity METRIC_SETS, copied: a page imports no derivation)
METRIC_SETS_UNITS = {"baseline_peak": "m", "pd_peak": "m", "tmpd_peak": "m", "pd_reduction": "1",
                     "tmpd_reduction": "1", "pd_frequency": "Hz", "tmpd_f1": "Hz", "tmpd_f2": "Hz",
                     "pd_re_we": "1", "tmpd_re_we": "1"}

#: line style per configuration (the paper's Fig. 10 legend: dashed, solid, dashed, dash-dot)
STYLE = {
    "baseline": dict(color="#333333", ls="--", marker="o", label="1 baseline (empty enclosure)"),
    "pd": dict(color="#1f77b4", ls="-", marker="s", label="2 PD (particles at the host tip)"),
    "absorber": dict(color="#2ca02c", ls=(0, (5, 2)), marker="^", label="3 undamped absorber"),
    "tmpd": dict(color="#d62728", ls="-.", marker="D", label="4 TMPD"),
}
SHORT = {"baseline": "1 baseline", "pd": "2 PD", "absorber": "3 absorber", "tmpd": "4 TMPD"}
#: Figs. 14-15 markers of the paper's three force levels (``fig15.force``), lowest first: (marker, colour, name)
LEVEL_MARKERS = (("^", "#1f77b4", "triangle"), ("x", "#d62728", "cross"), ("o", "#2ca02c", "circle"))
KIND_COLOUR = {"stated": None, "assumed": WARN, "calibrated": "#dbe9f7", "override": BAD}


def _fmt(v, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if isinstance(v, bool):
        return "yes" if v else "no"
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        return f"{x:.{digits}g}"
    return f"{x:.{max(digits - 1, 1)}e}"


def _pct(v, digits: int = 2) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:+.{digits}f} %"


def _rel_colour(rel) -> str | None:
    if rel is None or (isinstance(rel, float) and math.isnan(rel)):
        return None
    a = abs(rel)
    return GOOD if a <= 0.05 else (WARN if a <= 0.25 else BAD)


def _grid(fig, rect, nrows, ncols, **kw):
    """A grid of axes inside ``rect``, leaving room for tick labels, axis labels and titles."""
    left, bottom, right, top = rect
    return fig.add_gridspec(nrows, ncols, left=left + 0.035, right=right - 0.01, bottom=bottom + 0.075,
                            top=top - 0.03, **kw)


def _plain_log(ax, axis: str = "y") -> None:
    """Log axis with plain numbers (0.01, 0.1, 1) and no minor labels."""
    a = ax.yaxis if axis == "y" else ax.xaxis
    a.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    a.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a.set_minor_formatter(NullFormatter())


def _vmark(ax, x, text, colour, y=0.98) -> None:
    """A dotted vertical line with its label written down from the top inside the axes."""
    ax.axvline(x, color=colour, ls=":", lw=1)
    ax.text(x, y, " " + text, rotation=90, fontsize=6.5, color=colour, va="top", ha="right",
            transform=ax.get_xaxis_transform())


def _band(ax, ctx, name: str, x: str, scale: float = 1.0, colour=None, **sel) -> int:
    """Shade the range over the packings of figure ``name`` (``ctx.bands``) at the rows matching ``sel``,
    along column ``x``; returns the number of packings (0: no band drawn)."""
    b = ctx.bands.get(name)
    if b is None or b.empty:
        return 0
    for k, v in sel.items():
        b = b[np.isclose(b[k].astype(float), float(v))] if isinstance(v, (int, float)) else b[b[k] == v]
    b = b.sort_values(x)
    if b.empty:
        return 0
    ax.fill_between(b[x].to_numpy(float), scale * b["lo"].to_numpy(float), scale * b["hi"].to_numpy(float),
                    color=colour, alpha=0.2, lw=0, zorder=1)
    return int(b["n"].max())


def _band_note(ctx, name: str) -> str:
    """The caption's sentence on a figure's ensemble band ('' without one)."""
    b = ctx.bands.get(name)
    if b is None or b.empty:
        return ""
    return (f"Shaded: the range of the {int(b['n'].max())} packings (independent random initial beds: "
            "tmpd replicate --replicates N); lines and markers: their mean.")


def _level_marks(paper) -> dict:
    """``level N -> (marker, colour, name)`` of the paper's Figs. 14-15 levels."""
    return dict(zip(sorted(paper["fig15.force"].value), LEVEL_MARKERS))


def _level_style(level: float, paper):
    for k, v in _level_marks(paper).items():
        if math.isclose(k, level, rel_tol=1e-6):
            return v[:2]
    return ("s", "#7f7f7f")


def _quick_tag(ctx, name: str) -> str:
    t = ctx.rs.get(name)
    if t is None:
        return ""
    note = ctx.note(name)
    return (f"Table {t.path.name} ({t.n_points} points). Fidelity: {note}." if note
            else f"Table {t.path.name} ({t.n_points} points), full fidelity (data/fidelity.toml defaults).")


def _flags(ctx, *names: str) -> dict:
    """``book.page`` arguments for a page drawing the tables of campaigns ``names``: a banner line per
    flag of each (and per unusable one among them), the flagged points in the notes."""
    banner, notes = [], []
    for name in dict.fromkeys(names):
        t = ctx.rs.get(name)
        if t is None:
            if name in ctx.rs.failed:
                banner.append(("bad", f"{name}: stored table unusable, not drawn: {ctx.rs.failed[name].why}"))
            continue
        for f in t.flags:
            banner.append((f.level, f"{t.path.name}: {f.text}"))
            notes += [f"{t.path.name}: {d}" for d in f.details]
    return {"banner": banner, "notes": notes}


def _summary_flags(ctx) -> dict:
    """``book.page`` arguments for the pages that draw from every table (title, comparison): one banner
    line per flagged table, one for the unusable ones and one for those without a provenance record."""
    banner = []
    bad = [n for n in ctx.campaigns if n in ctx.rs.failed]
    if bad:
        banner.append(("bad", "unusable stored tables, not drawn (their pages say why): " + ", ".join(bad)))
    unknown = []
    for name, t in ctx.rs.tables.items():
        red = [f.text for f in t.flags if f.level == "bad"]
        if red:
            banner.append(("bad", f"{t.path.name}: " + "; ".join(red)))
        if any(f.kind == "no_provenance" for f in t.flags):
            unknown.append(t.path.name)
    if unknown:
        banner.append(("unknown", "no provenance record (cannot tell whether they are current): " + ", ".join(unknown)))
    return {"banner": banner}


def _missing(book, ctx, name: str, title: str, extra=()) -> None:
    if name in ctx.rs.failed:
        u = ctx.rs.failed[name]
        unusable_page(book, title, name, u.path, u.why,
                      [ctx.command(name), f"or the full campaign: {ctx.command(name, quick=False)}"])
        return
    why = [ctx.rs.missing.get(name, "not stored"), *extra,
           "Searched: " + ", ".join(str(d) for d in ctx.rs.dirs)]
    missing_page(book, title, f"campaign {name}: {ctx.campaigns[name]}",
                 [ctx.command(name), f"or the full campaign: {ctx.command(name, quick=False)}"], why)


# ----------------------------------------------------------------------------------------- title, inputs
def title_page(book, ctx) -> None:
    cv = ctx.code_version
    commit = (cv.get("git_commit") or "unknown") + (" (working tree modified)" if cv.get("git_dirty") else "")
    total = sum(t.compute_s for t in ctx.rs.tables.values() if not math.isnan(t.compute_s))
    d = ctx.defaults
    cap = [
        "What to look at: which campaigns are stored, from which code, at what fidelity. A --quick table uses "
        "coarse grids, softened contacts (stiffness_scale < 1), fewer steps per cycle and short duration caps, so "
        "its differences from the paper are partly numerical; every figure page repeats the fidelity it used. "
        "Compute time is the sum of the stored points' wall times (the whole peak search for peak campaigns); "
        "span is the elapsed time from the first point's start to the last point's finish (the point manifests): "
        "the campaign's wall time on its workers if it ran in one go, its pauses included if it was resumed.",
        "Seeds: each point's seed derives from its campaign's seed (column 'seed', from data/campaigns/) and the "
        "point's inputs (rig/campaign/spec.py), so a table is the same on any executor. "
        "Full-fidelity defaults (data/fidelity.toml): " + ", ".join(f"{k} = {v:g}" if isinstance(v, (int, float))
                                                                    and not isinstance(v, bool)
                                                                    else f"{k} = {str(v).lower()}" for k, v in d.items()) + ".",
    ]
    with book.page("Replica of the TMPD paper: comparison report", cap, kind="text", **_summary_flags(ctx),
                   subtitle="'On Vibration Suppression and Energy Dissipation Using Tuned Mass Particle Damper': "
                            "the replica (tmpd) beside the paper, figure by figure and number by number") as (fig, rect):
        left, bottom, right, top = rect
        lines = [
            f"tmpd version {cv.get('package') or '?'}; git commit {commit}",
            f"report date {ctx.date}; results from {', '.join(str(p) for p in ctx.rs.dirs)}"
            + ("; -quick tables preferred" if ctx.prefer_quick else "; full tables preferred over -quick"),
            f"campaigns stored: {len(ctx.rs.tables)} of {len(ctx.campaigns)}; summed compute time {total:.0f} s "
            f"({total / 3600:.2f} h)",
            "inputs: data/inputs.toml (stated), data/assumed.toml (assumed), data/calibrated.toml (calibrated; "
            "the next pages list every value)",
        ]
        ref = ctx.rs.reference
        if ref:
            lines.append(_reference_line(ref, ctx))
        text_block(fig, (left, top - 0.15, right, top), lines, fontsize=10)
        header = ["campaign", "what it replicates", "table", "points", "seed", "compute (s)", "span (min)",
                  "fidelity (non-default)", "results from commit"]
        rows, col = [], []
        for name, what in ctx.campaigns.items():
            t = ctx.rs.get(name)
            if t is None:
                state = "unusable" if name in ctx.rs.failed else "missing"
                rows.append([name, what, state, "-", "-", "-", "-", f"produce: {ctx.command(name)}", "-"])
                col.append([None, None, BAD, None, None, None, None, None, None])
                continue
            commits = ", ".join(f"{c['commit']} ({c['points']})" for c in t.commits) or "-"
            span = "-" if math.isnan(t.span_s) else f"{t.span_s / 60:.1f}"
            rows.append([name, what, t.path.name, str(t.n_points), _fmt(t.seed), f"{t.compute_s:.0f}", span,
                         ctx.note(name) or "defaults", commits])
            red = any(f.level == "bad" for f in t.flags)
            col.append([BAD if red else None, None, WARN if t.quick else GOOD, None, None, None, None,
                        WARN if t.quick else None, None])
        draw_table(fig, (left, bottom, right, top - 0.17), header, rows,
                   widths=[0.55, 2.75, 1.35, 0.45, 0.4, 0.75, 0.6, 3.2, 1.3],
                   fontsize=7, colours=col, row_height=0.42, title="Campaigns", wrap_lines={1: 2, 7: 3, 8: 3})
        book.note("campaign table")


def _reference_line(ref: dict, ctx) -> str:
    """The title page's line on a shipped reference (its reference.json): when, from which commit, on
    which machine, and how many of its tables are stale."""
    if ref.get("problem"):
        return f"shipped reference: {ref['problem']}"
    cv, m = ref.get("code_version") or {}, ref.get("machine") or {}
    stale = [n for n, t in ctx.rs.tables.items() if any(f.kind == "stale" for f in t.flags)]
    wall = (ref.get("replicate") or {}).get("wall_s")
    return (f"shipped reference: written {str(ref.get('written_utc', '?'))[:16].replace('T', ' ')} UTC"
            f" (commit {(cv.get('git_commit') or 'unknown')[:10]}{'+dirty' if cv.get('git_dirty') else ''})"
            f" on {m.get('cores', '?')} cores ({m.get('cpu') or 'cpu unknown'}); its tables' commits in the last column"
            + (f", replicate {wall / 3600:.2f} h" if isinstance(wall, (int, float)) else "")
            + (f"; STALE: {len(stale)} of {len(ctx.rs.tables)} tables computed by another model ({', '.join(stale)})"
               if stale else "; every table current"))


def _display(value, unit: str):
    """A value in a readable unit: m -> mm, kg -> g, Pa -> GPa."""
    conv = {"m": ("mm", 1e3), "kg": ("g", 1e3), "Pa": ("GPa", 1e-9)}
    u, f = conv.get(unit, (unit, 1.0))
    if isinstance(value, (tuple, list)):
        return ", ".join(_fmt(v * f) for v in value), u
    if isinstance(value, str):
        return value, ""
    return _fmt(value * f, 6), u


def inputs_pages(book, ctx) -> None:
    entries = ctx.inputs.entries()
    rows, col = [], []
    for e in entries:
        v, u = _display(e.value, e.unit)
        rows.append([e.key, v, u, e.kind, e.note])
        c = KIND_COLOUR.get(e.kind)
        col.append([None, None, None, c, None])
    counts = {k: sum(e.kind == k for e in entries) for k in ("stated", "assumed", "calibrated")}
    cap = (f"Every input of the model: {counts['stated']} stated by the paper (white), {counts['assumed']} assumed "
           f"where it is silent (yellow; plausible ranges in data/assumed.toml) and {counts['calibrated']} fitted by "
           "tmpd calibrate to the paper's natural frequencies and the Fig. 10 baseline peak (blue). Values in mm, g, "
           "GPa where the unit is a length, mass or modulus, else SI. The source column quotes the paper or gives "
           "the reason for an assumption.")
    chunks = paginate(list(zip(rows, col)), 27)
    for i, chunk in enumerate(chunks):
        title = "Inputs: stated, assumed and calibrated" + (" (continued)" if i else "")
        with book.page(title, cap, kind="table") as (fig, rect):
            draw_table(fig, rect, ["input", "value", "unit", "kind", "source (stated) or reason (assumed, calibrated)"],
                       [r for r, _ in chunk], widths=[1.6, 1.6, 0.55, 0.65, 6.6], fontsize=7,
                       colours=[c for _, c in chunk], row_height=0.205)


# ----------------------------------------------------------------------------------------- modal
def modal_page(book, ctx) -> None:
    m = ctx.modal
    pp = ctx.paper
    pa = (pp["modal.absorber_analytic_f1"].value, pp["modal.absorber_analytic_f2"].value)
    rows, col = [], []
    worst_fe = 0.0
    for r in m["configurations"]:
        label = f"{r['config']} ({r['particles']})"
        for md in r["modes"]:
            worst_fe = max(worst_fe, abs(md["fe_rel_diff"]))
            rows.append([label if md["mode"] == 1 else "", str(md["mode"]), f"{md['analytic_hz']:.4f}",
                         f"{md['fe_hz']:.4f}", f"{md['fe_rel_diff']:+.1e}",
                         "-" if md["paper_hz"] is None else f"{md['paper_hz']:.2f}", _pct(md["rel_error"])])
            col.append([None] * 6 + [_rel_colour(md["rel_error"] and md["rel_error"] * 5)])
    fe1, fe2 = m["paper_fe_hz"]
    absorber = next(r for r in m["configurations"] if r["config"] == "absorber")
    a1, a2 = (absorber["modes"][i]["analytic_hz"] for i in (0, 1))
    errs = [md["rel_error"] for r in m["configurations"] for md in r["modes"] if md["rel_error"] is not None]
    cap = [
        f"What to look at: the last column, the calibrated model against the paper's frequencies (worst "
        f"{100 * max(map(abs, errs)):.2f} %; cells green within 1 %). These residuals are what the calibration "
        "cannot fit (next page), not a numerical error: the replica's exact analytic modes and its FE model agree "
        f"within {worst_fe:.1e} on every mode shown.",
        f"The paper's own FE (Fig. 2b) gives {fe1:.2f} / {fe2:.2f} Hz for the absorber, {100 * (fe1 / a1 - 1):+.1f} % / "
        f"{100 * (fe2 / a2 - 1):+.1f} % from the replica's {a1:.3f} / {a2:.3f} Hz and {100 * (fe1 / pa[0] - 1):.1f} % / "
        f"{100 * (fe2 / pa[1] - 1):.1f} % from its own analytic result; the paper does not describe that FE model, "
        "so the replica cannot say which choice "
        "(mesh, block, clamp) moves it. The particles-fixed rows hold the particles as a rigid mass on the floor.",
    ]
    with book.page("Modal results vs the paper (Sec. 2.1, Fig. 2, Sec. 4.1)", cap, kind="figure") as (fig, rect):
        left, bottom, right, top = rect
        mid = left + 0.55 * (right - left)
        draw_table(fig, (left, bottom, mid - 0.02, top), ["configuration (particles)", "mode", "analytic Hz",
                                                               "FE Hz", "FE/analytic-1", "paper Hz", "model/paper-1"],
                        rows, widths=[1.7, 0.5, 0.9, 0.9, 0.9, 0.75, 1.0], fontsize=7.5, colours=col,
                        row_height=0.25, title="Natural frequencies (analytic, FE, paper)",
                        align=["left"] + ["right"] * 6)
        ax2 = fig.add_axes((mid + 0.07, bottom + 0.08, right - mid - 0.08, top - bottom - 0.14))
        ms = ctx.mode_shapes
        x, w = ms.x, ms.shapes
        for r, ls in zip(range(2), ("-", "--")):
            wr = w[r] / np.max(np.abs(w[r]))
            if wr[-1] < 0:
                wr = -wr
            ax2.plot(1e3 * x, wr, ls=ls, lw=1.6, label=f"mode {r + 1}: {ms.frequency[r]:.3f} Hz "
                                                        f"(paper {pa[r]:.2f} Hz)")
        L1 = ms.primary_tip
        ax2.axvline(1e3 * L1, color="grey", lw=0.8, ls=":")
        ax2.axvline(1e3 * ms.segment_start, color="grey", lw=0.8, ls=":")
        ax2.text(1e3 * L1, -1.05, " x = L1 (block)", fontsize=7, color="grey", va="bottom")
        ax2.axhline(0, color="k", lw=0.5)
        ax2.set_xlabel("x along the beam (mm)")
        ax2.set_ylabel("mode shape w(x) / max |w| (-)")
        ax2.set_title("Fig. 2 equivalent: first two mode shapes of the absorber (analytic)", fontsize=9)
        ax2.legend(fontsize=7.5, loc="upper left")
        ax2.grid(alpha=0.3)
        ax2.set_ylim(-1.1, 1.15)


def calibration_page(book, ctx) -> None:
    cal = ctx.calibration
    readings = cal.get("readings", {}) if cal else {}
    if not readings:
        missing_page(book, "Calibration readings and residuals", "data/calibrated.toml [calibration] table",
                     ["tmpd calibrate"], ["The report shows the calibration the project stores; there is none."])
        return
    chosen = cal.get("chosen")
    data_hz = cal.get("data_hz", [])
    names = cal.get("data", [])
    rows, col = [], []
    for name, r in readings.items():
        mark = " (chosen)" if name == chosen else ""
        rows.append([name + mark, r.get("description", ""), f"{100 * r['rms_error']:.2f} %",
                     f"{100 * r['max_error']:.2f} %", "yes" if r.get("plausible") else "no",
                     ", ".join(r.get("at_bound", [])) or "-", "; ".join(r.get("problems", [])) or "-"])
        c = GOOD if name == chosen else None
        col.append([c, c, None, None, GOOD if r.get("plausible") else BAD, None, None])
    dmp = cal.get("damping", {})
    val = cal.get("validation", {})
    cap = [
        "What to look at: the six readings of what the paper leaves unstated, each fitted to the four integrated-system "
        f"frequencies ({', '.join(f'{v:g}' for v in data_hz)} Hz). The kept reading ({chosen}) is the most accurate "
        f"plausible one: rms {100 * cal.get('rms_error', float('nan')):.2f} %, max {100 * cal.get('max_error', float('nan')):.2f} %. "
        "That residual is the floor for every frequency comparison in this report.",
        f"Damping: zeta = {dmp.get('zeta', float('nan')):.5f} pins the baseline's Fig. 10 peak to "
        f"{1e3 * dmp.get('model_peak_m', float('nan')):.2f} mm at {dmp.get('peak_frequency_hz', float('nan')):.3f} Hz, "
        "so the baseline peak of Fig. 10 is matched by construction, not predicted. "
        f"Not fitted: the PD's first mode lies at {val.get('pd_fixed_f1_hz', float('nan')):.3f} Hz (particles fixed) to "
        f"{val.get('pd_free_f1_hz', float('nan')):.3f} Hz (free); the paper's PD peak is "
        f"{val.get('sec4_pd_peak_frequency_hz', float('nan')):.2f} Hz.",
    ]
    with book.page("Calibration readings and residuals", cap, kind="figure") as (fig, rect):
        left, bottom, right, top = rect
        split = bottom + 0.52 * (top - bottom)
        draw_table(fig, (left, split, right, top), ["reading", "description", "rms error", "max error", "plausible",
                                                    "at a bound", "problems"], rows,
                   widths=[1.75, 3.9, 0.7, 0.7, 0.65, 1.9, 2.5], fontsize=7, colours=col, row_height=0.24,
                   title="Readings tested by tmpd calibrate (data/calibrated.toml)")
        ax = fig.add_axes((left + 0.05, bottom + 0.04, right - left - 0.35, split - bottom - 0.1))
        n = len(readings)
        width = 0.8 / max(len(data_hz), 1)
        for j, (key, f0) in enumerate(zip(names, data_hz)):
            errs = [100 * (r["model_hz"][j] / f0 - 1) for r in readings.values()]
            ax.bar(np.arange(n) + (j - (len(data_hz) - 1) / 2) * width, errs, width,
                   label=f"{key.replace('modal.', '')} ({f0:g} Hz)")
        ax.axhline(0, color="k", lw=0.6)
        ax.set_xticks(np.arange(n))
        ax.set_xticklabels([k + ("*" if k == chosen else "") for k in readings], fontsize=7, rotation=12)
        ax.set_ylabel("model / paper - 1 (%)")
        ax.set_title("Residual of each reading per fitted frequency (* kept)", fontsize=9)
        ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
        ax.grid(alpha=0.3, axis="y")


# ----------------------------------------------------------------------------------------- Sec. 3
#: Sec. 3 panels (the paper's Figs. 7-9): (a) the PD beside the baseline, (b) the TMPD beside the baseline
#: and the particles-free absorber
SEC3_PANELS = ((("baseline", "pd"), "(a) PD"), (("baseline", "absorber", "tmpd"), "(b) TMPD"))
#: line style per Sec. 3 base drive (rig/sec3.py: rig = shaker + loop, ideal = prescribed base, fixed = no loop)
BASE_STYLE = {"rig": dict(ls="-", marker="o", ms=2.5), "ideal": dict(ls="--", marker=".", ms=2.5),
              "fixed": dict(ls=":")}


def sec3_pages(book, ctx) -> None:
    """Figs. 7-9 and the control loop from the Sec. 3 table (columns of rig/sec3.py: config, level,
    base, frequency, measured, rms_accel_abs, control_error)."""
    t = ctx.rs.get("sec3")
    title = "Sec. 3 frequency responses (Figs. 7-9) and the control loop"
    if t is None:
        levels = ", ".join(f"{v:.2f}" for v in ctx.inputs["sec3.base_accel_levels"])
        band = f"{ctx.inputs['sec3.sweep_start']:g}-{ctx.inputs['sec3.sweep_stop']:g} Hz"
        _missing(book, ctx, "sec3", title,
                 [f"The Sec. 3 rig campaign (shaker + sine controller, configurations 1-4 at G = {levels} m/s^2, "
                  f"{band}) is not stored; its figures (the RMS absolute tip acceleration vs frequency, rig beside "
                  "ideal base) and the control-loop performance page need its table."])
        return
    df = t.frame
    if "measured" in df.columns:
        df = df[df["measured"].astype(bool)]
    need = ("config", "level", "frequency", "rms_accel_abs")
    if any(c not in df.columns for c in need):
        missing_page(book, title, f"columns {', '.join(c for c in need if c not in df.columns)} of {t.path.name}",
                     [ctx.command("sec3")],
                     [f"The table has: {', '.join(map(str, df.columns[:40]))}"])
        return
    bases = list(dict.fromkeys(df["base"])) if "base" in df.columns else [None]
    levels = sorted(df["level"].dropna().unique())[:3]
    cap = [
        "What to look at: the RMS of the primary structure's absolute tip acceleration against frequency, as in the "
        "paper's Figs. 7-9 (one row per base-acceleration level G): (a) the PD beside the baseline, (b) the TMPD beside "
        "the baseline and the particles-free absorber. The virtual experiment (shaker, loop, sensors: 'rig', solid with "
        "markers) is drawn beside the ideal prescribed base ('ideal', dashed), as the paper draws experiment beside "
        "simulation, and, where stored, the shaker at a fixed drive voltage without the loop ('fixed', dotted: the drive "
        "the loop needed at the first frequency); a gap between rig and ideal is what the shaker and the loop change. "
        "The paper's measured curves are not available as numbers, so none is drawn.", _quick_tag(ctx, "sec3")]
    with book.page("Sec. 3 frequency responses (Figs. 7-9)", cap, **_flags(ctx, "sec3")) as (fig, rect):
        gs = _grid(fig, (rect[0], rect[1], rect[2], rect[3] - 0.055), len(levels), 2, hspace=0.55, wspace=0.2)
        columns: dict[int, list] = {}
        for i, lv in enumerate(levels):
            for j, (cfgs, tag) in enumerate(SEC3_PANELS):
                ax = fig.add_subplot(gs[i, j])
                for cfg in cfgs:
                    for base in bases:
                        sel = df[(df["config"] == cfg) & np.isclose(df["level"].astype(float), lv)]
                        if base is not None:
                            sel = sel[sel["base"] == base]
                        if sel.empty:
                            continue
                        g = sel.groupby("frequency", as_index=False)["rms_accel_abs"].mean().sort_values("frequency")
                        st = STYLE[cfg]
                        ax.plot(g["frequency"], g["rms_accel_abs"], color=st["color"], lw=1.1,
                                label=st["label"].split(" (")[0] + (f", {base}" if base is not None else ""),
                                **BASE_STYLE.get(base, {}))
                ax.set_yscale("log")
                _plain_log(ax)
                ax.set_title(f"{tag}, G = {lv:g} m/s^2", fontsize=9)
                ax.set_xlabel("frequency (Hz)", fontsize=8)
                ax.set_ylabel("RMS tip accel. (m/s^2)", fontsize=8)
                ax.tick_params(labelsize=7)
                ax.grid(alpha=0.3)
                columns.setdefault(j, []).append(ax)
        for axes in columns.values():  # one legend per column, above it, of every curve drawn in any row
            entries = {}
            for ax in axes:
                for h, lab in zip(*ax.get_legend_handles_labels()):
                    entries.setdefault(lab, h)
            pos = axes[0].get_position()
            fig.legend(list(entries.values()), list(entries), loc="lower center", ncol=3, fontsize=6.8,
                       frameon=False, bbox_to_anchor=(0.5 * (pos.x0 + pos.x1), pos.y1 + 0.025))
    _sec3_peak_page(book, ctx, t)
    if "control_error" not in df.columns:
        missing_page(book, "Sec. 3 control-loop performance", f"column control_error in {t.path.name}",
                     [ctx.command("sec3")], ["The rig campaign table has no control_error."])
        return
    err = df["control_error"].astype(float)
    rig = df[df["base"] == "rig"] if "base" in df.columns else df
    worst = float(np.nanmax(np.abs(rig["control_error"].astype(float)))) if len(rig) else float("nan")
    fixed = df[df["base"] == "fixed"] if "base" in df.columns else df.iloc[:0]
    cap = [f"What to look at: the relative deviation of the achieved base acceleration from its target at every measured "
           f"point. Left, the closed loop ('rig') on its own scale, with the loop's +/-2 % bound (green band); right, the "
           f"shaker at a fixed drive ('fixed', open markers: the drive the loop needed at the first frequency), whose "
           f"errors are two orders of magnitude larger. Worst |error| with the loop: {100 * worst:.2f} % over {len(rig)} "
           f"points; all bases: {int(err.notna().sum())} points.", _quick_tag(ctx, "sec3")]
    with book.page("Sec. 3 control-loop performance", cap, **_flags(ctx, "sec3")) as (fig, rect):
        w = rect[2] - rect[0]
        panels = ((rig, (rect[0] + 0.04, rect[1] + 0.08, 0.42 * w, rect[3] - rect[1] - 0.14), "closed loop (rig)"),
                  (fixed, (rect[0] + 0.04 + 0.53 * w, rect[1] + 0.08, 0.42 * w, rect[3] - rect[1] - 0.14),
                   "fixed drive, no loop"))
        for sel, box, name in panels:
            ax = fig.add_axes(box)
            for cfg, g in sel.groupby("config"):
                st = STYLE.get(cfg, {})
                ax.plot(g["frequency"], 100 * g["control_error"].astype(float), ls="none", marker=st.get("marker", "o"),
                        ms=3.0, color=st.get("color"), mfc="none" if name.startswith("fixed") else st.get("color"),
                        label=st.get("label", cfg).split(" (")[0])
            ax.axhspan(-2, 2, color="#d9f2d9", alpha=0.6, label="+/-2 %")
            if name.startswith("closed"):
                lim = max(2.5, 1.15 * 100 * worst) if math.isfinite(worst) else 2.5
                ax.set_ylim(-lim, lim)
            ax.set_xlabel("frequency (Hz)", fontsize=8)
            ax.set_ylabel("control error (%)", fontsize=8)
            ax.set_title(f"Achieved base acceleration / target - 1: {name}", fontsize=9)
            ax.tick_params(labelsize=7)
            if not sel.empty:
                ax.legend(fontsize=6.5, loc="best")
            else:
                ax.text(0.5, 0.5, "no points stored", transform=ax.transAxes, ha="center", fontsize=8)
            ax.grid(alpha=0.3)


def _sec3_peak_page(book, ctx, t) -> None:
    """Sec. 3 peaks with their uncertainty, the shift with level, and the paper's claims (Sec. 3.2)."""
    title = "Sec. 3 peak frequencies, their shift with level, and the paper's claims"
    d = ctx.sec3
    pk, sh, cl = d.peaks, d.shift, d.claims
    if pk.empty:
        missing_page(book, title, f"peaks in {t.path.name}", [ctx.command("sec3")],
                     ["No curve of the table reaches a mode's band."])
        return
    cap = ["What to look at: every resonance peak of the Sec. 3 curves (adaptive plan: the closed-loop peak "
           "search's result, its uncertainty the bracket's half width and the frequency span within the steady "
           "dwell's tolerance of the peak, in quadrature; grid: the SDOF refinement's), the shift of the particle "
           "configurations' peaks from the lowest level with its uncertainty, and whether it points toward the "
           "particles-free frequency (Sec. 3.2) by more than that uncertainty; then the paper's Sec. 3.2 claims, one "
           "per row, each with the numbers behind the verdict.", _quick_tag(ctx, "sec3")]
    rows = []
    key_cols = ["config", "base", "mode"]
    shift_by = {(r.config, r.base, int(r.mode), round(float(r.level), 9)): r for r in sh.itertuples()} \
        if "shift_uncertainty" in sh.columns else {}
    pk = pk[pk["config"].isin(["pd", "tmpd"])]   # the shifts; the linear ones' peaks are in the claims
    for (cfg, base, mode), g in pk.sort_values(key_cols + ["level"]).groupby(key_cols, sort=False):
        f_fix, f_free = float(g["f_fixed"].iloc[0]), float(g["f_free"].iloc[0])
        for r in g.itertuples():
            s = shift_by.get((cfg, base, int(mode), round(float(r.level), 9)))
            shift = "" if s is None or s.shift_uncertainty == 0 else \
                f"{1e3 * s.shift:+.1f} +/- {1e3 * s.shift_uncertainty:.1f}"
            toward = "" if s is None or s.toward_free is None else ("yes" if s.toward_free else "no")
            sig = "" if s is None or s.shift_uncertainty == 0 else ("yes" if s.significant else "no")
            unc = f"{1e3 * r.uncertainty:.1f}" if math.isfinite(r.uncertainty) else "unresolved"
            rows.append([cfg, base, int(mode), f"{r.level:g}", f"{r.frequency:.4f}", unc, r.method,
                         f"{f_fix:.3f} / {f_free:.3f}" if f_fix != f_free else f"{f_fix:.3f}", shift, toward, sig])
    with book.page(title, cap, **_flags(ctx, "sec3")) as (fig, rect):
        left, bottom, right, top = rect
        split = bottom + 0.47 * (top - bottom)
        draw_table(fig, (left, split, right, top),
                   ["config", "base", "mode", "G (m/s^2)", "peak (Hz)", "+/- (mHz)", "method", "fixed / free (Hz)",
                    "shift (mHz)", "toward free", "> uncertainty"], rows,
                   widths=[0.8, 0.6, 0.5, 0.8, 0.9, 0.9, 0.7, 1.4, 1.3, 0.9, 1.0], fontsize=6.5,
                   title="Peaks of configurations 2 and 4 and their shift from the lowest level")
        crow = [[r.claim, r.base, "-" if r.holds is None else ("yes" if r.holds else "no"), r.detail]
                for r in cl.itertuples()]
        col = [[None, None, None if r.holds is None else ("#d9f2d9" if r.holds else "#f7d4d4"), None]
               for r in cl.itertuples()]
        draw_table(fig, (left, bottom, right, split - 0.03), ["claim (Sec. 3.2)", "base", "holds", "numbers"], crow,
                   widths=[3.4, 0.45, 0.45, 6.1], fontsize=5.8, colours=col, row_height=0.19,
                   title="The paper's claims")


def sec3_sweep_page(book, ctx) -> None:
    """The swept sine at three rates beside the stepped sine (Sec. 3.1's "swept sine mode")."""
    title = "Sec. 3 swept sine beside the stepped sine"
    t = ctx.rs.get("sec3_sweep")
    if t is None:
        _missing(book, ctx, "sec3_sweep", title,
                 ["The paper ran its test 'in swept sine mode' (Sec. 3.1) without stating the rate; this page compares "
                  "logarithmic sweeps at three rates with the stepped sine at the same level."])
        return
    df = t.frame
    st = ctx.rs.get("sec3")
    cmp_ = ctx.sec3_sweep
    lv = float(df["level"].iloc[0])
    cap = [f"What to look at: the RMS tip acceleration logged during logarithmic sweeps (4 -> 12 Hz, rig, G = {lv:g} "
           "m/s^2; one point per loop update) at three rates, beside the stepped sine's curve at the same level (black). A "
           "sweep through a lightly damped resonance lags: its peak comes late (above the stepped peak when sweeping up) "
           "and low, the more so the faster the sweep; the table gives each peak's frequency error and RMS ratio against "
           "the stepped sine. A sweep the loop cannot follow ends at the controller's abort band: the table says where. "
           "The paper's sim-vs-test resonance errors (1.26 % / 2.62 %) are what a sweep at the rate whose errors match "
           "would explain." + ("" if st is not None else " The stepped table is not stored: no reference."),
           _quick_tag(ctx, "sec3_sweep")]
    cfgs = [c for c in ("baseline", "pd", "absorber", "tmpd") if c in set(df["config"])]
    rates = sorted(df["sweep_rate"].dropna().unique())
    colours = ("#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd")
    with book.page(title, cap, **_flags(ctx, "sec3_sweep", "sec3")) as (fig, rect):
        left, bottom, right, top = rect
        split = bottom + 0.40 * (top - bottom)
        gs = _grid(fig, (left, split + 0.05, right, top - 0.02), 2, 2, hspace=0.85, wspace=0.2)
        for i, cfg in enumerate(cfgs[:4]):
            ax = fig.add_subplot(gs[i // 2, i % 2])
            if st is not None:
                ref = st.frame
                ref = ref[(ref["config"] == cfg) & (ref["base"] == "rig") & np.isclose(ref["level"], lv)
                          & ref["measured"].astype(bool)].sort_values("frequency")
                ax.plot(ref["frequency"], ref["rms_accel_abs"], color="k", lw=1.0, marker="o", ms=2, label="stepped")
            for k, r in enumerate(rates):
                g = df[(df["config"] == cfg) & np.isclose(df["sweep_rate"], r)].sort_values("frequency")
                ax.plot(g["frequency"], g["rms_accel_abs"], color=colours[k % 4], lw=0.9, label=f"{r:g} oct/min")
            ax.set_yscale("log")
            _plain_log(ax)
            ax.set_title(STYLE.get(cfg, {}).get("label", cfg), fontsize=9)
            ax.set_xlabel("frequency (Hz)", fontsize=8)
            ax.set_ylabel("RMS tip accel. (m/s^2)", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=6.5)
        if cmp_ is not None and len(cmp_):
            rows = [[r.config, int(r.mode), f"{r.sweep_rate:g}", f"{r.f_sweep:.3f}", f"{r.f_stepped:.3f}",
                     f"{100 * r.frequency_error:+.2f}", f"{r.rms_ratio:.3f}"] if r.complete else
                    [r.config, int(r.mode), f"{r.sweep_rate:g}", r.stopped, "", "", ""] for r in cmp_.itertuples()]
            draw_table(fig, (left, bottom, right, split - 0.03),
                       ["config", "mode", "rate (oct/min)", "sweep peak (Hz)", "stepped peak (Hz)", "frequency error (%)",
                        "RMS sweep / stepped"], rows, fontsize=6.5, row_height=0.15,
                       title="Sweep peaks against the stepped sine")


# ----------------------------------------------------------------------------------------- Fig. 10
def fig10_page(book, ctx) -> None:
    title = "Fig. 10: frequency responses of the four configurations, A = 0.11 N"
    t = ctx.rs.get("fig10")
    if t is None:
        _missing(book, ctx, "fig10", title)
        return
    d = ctx.fig10
    curves, peaks, used = d.curves, d.peaks, d.used
    paper = ctx.paper
    pv = {"baseline": paper["sec4.fig10_baseline_peak"].value, "pd": paper["sec4.fig10_pd_peak"].value,
          "tmpd": paper["sec4.fig10_tmpd_peak"].value}
    pred = {"pd": paper["sec4.fig10_pd_reduction"].value, "tmpd": paper["sec4.fig10_tmpd_reduction"].value}
    rows, col, diffs = [], [], []
    base = used["baseline"][0] if "baseline" in used else None
    for cfg in ("baseline", "pd", "absorber", "tmpd"):
        p = peaks.get(cfg)
        if p is None:
            continue
        amp, f, how = used[cfg]
        paper_mm = pv.get(cfg)
        rel = None if paper_mm is None else amp / paper_mm - 1
        red = None if base is None or cfg == "baseline" else 1 - amp / base
        refined = "-" if p.method == "grid" else f"{1e3 * p.amplitude:.2f} +/-{100 * p.amplitude_error:.0f}%"
        rows.append([SHORT[cfg], f"{1e3 * p.grid_amplitude:.3f}", refined,
                     f"{1e3 * amp:.3f}", f"{f:.3f}", "-" if paper_mm is None else f"{1e3 * paper_mm:.2f}", _pct(rel, 1),
                     "-" if red is None else f"{100 * red:.1f} %", "-" if cfg not in pred else f"{100 * pred[cfg]:.2f} %"])
        col.append([None, None, None, GOOD if how.startswith("refined") else WARN, None, None, _rel_colour(rel),
                    None, None])
        if rel is not None:
            diffs.append(f"{cfg} {1e3 * amp:.2f} mm vs {1e3 * paper_mm:.2f} mm ({100 * rel:+.1f} %)")
    absent = [c for c in ("baseline", "pd", "absorber", "tmpd") if c not in curves]
    nf = {cfg: len(f) for cfg, (f, _) in curves.items()}
    cap = [
        "What to look at: the height of each configuration's largest peak against the paper's (short horizontal bars, "
        "labelled): the TMPD's should be far below the PD's, and both below the baseline's. Markers: the replica's grid "
        "points; stars: the peak the table uses, refined between grid points (SDOF fit, analysis.frf.find_peak) when its "
        f"estimated amplitude error is within {d.refine_limit:.0%} (green), else the grid maximum, a lower bound (yellow). "
        f"Grid points per curve: {', '.join(f'{k} {v}' for k, v in nf.items())}."
        + (f" Not in the stored table: {', '.join(absent)} (points failed or not run; rerun the campaign to resume)."
           if absent else ""),
        "Differences: " + ("; ".join(diffs) or "none computed") + ". The baseline is matched by construction (zeta is "
        f"calibrated to {1e3 * pv['baseline']:.2f} mm). For the PD and TMPD the likely reasons are, first, reduced fidelity where marked below "
        "(softened contacts change the bed's impact dynamics; a duration cap short of steady state changes the amplitude; "
        "a coarse grid misses the peak), then the unstated particle inputs (density, Poisson's ratio, the damping mass of "
        "Eq. 16) and the modelling choices of the DEM.",
        _band_note(ctx, "fig10"),
        _quick_tag(ctx, "fig10"),
    ]
    with book.page(title, cap, **_flags(ctx, "fig10")) as (fig, rect):
        left, bottom, right, top = rect
        ax = fig.add_axes((left + 0.04, bottom + 0.07, 0.44, top - bottom - 0.1))
        for cfg in ("baseline", "pd", "absorber", "tmpd"):
            if cfg not in curves:
                continue
            f, a = curves[cfg]
            st = STYLE[cfg]
            _band(ax, ctx, "fig10", "frequency", 1e3, st["color"], config=cfg)
            ax.plot(f, 1e3 * a, color=st["color"], ls=st["ls"], marker=st["marker"], ms=3.5, lw=1.3, label=st["label"])
            p = peaks.get(cfg)
            if p is not None:
                amp, fp, _ = used[cfg]
                ax.plot([fp], [1e3 * amp], marker="*", ms=10, color=st["color"], ls="none")
            if cfg in pv:
                fc = paper["sec4.pd_peak_frequency"].value if cfg == "pd" else (p.frequency if p else 7.0)
                ax.plot([fc - 0.35, fc + 0.35], [1e3 * pv[cfg]] * 2, color=st["color"], lw=3, alpha=0.45)
                ax.annotate(f"paper {1e3 * pv[cfg]:.2f} mm", (fc + 0.38, 1e3 * pv[cfg]), fontsize=7,
                            color=st["color"], va="center")
        ax.plot([], [], marker="*", ms=10, color="k", ls="none", label="replica peak used in the table")
        ax.plot([], [], lw=3, alpha=0.45, color="k", label="paper's peak amplitude (Sec. 4.1)")
        ax.set_xlabel("drive frequency f (Hz)")
        ax.set_ylabel("tip displacement amplitude at x = L1 (mm)")
        ax.set_title("Fig. 10: tip amplitude vs frequency, A = 0.11 N", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
        draw_table(fig, (left + 0.53, bottom + 0.3, right, top),
                   ["config.", "grid max", "refined", "used", "at Hz", "paper", "diff", "red.", "paper red."],
                   rows, widths=[0.8, 0.65, 0.95, 0.65, 0.55, 0.6, 0.7, 0.65, 0.9], fontsize=7, colours=col,
                   row_height=0.3, title="Largest peak per configuration (amplitudes in mm)", align=["left"] + ["right"] * 8)


# ----------------------------------------------------------------------------------------- Fig. 11
def fig11_page(book, ctx) -> None:
    title = "Fig. 11: suppression ratio sigma_r0/sigma_r per force level"
    t = ctx.rs.get("fig11")
    if t is None:
        _missing(book, ctx, "fig11", title)
        return
    d = ctx.fig11
    r = d.ratios
    rep = ctx.replica
    pp = ctx.paper

    def said(key, unit="N"):
        v = rep.get(key)
        return (f"{v.value:.3g} {unit}" if v is not None and v.value is not None else "not computed") + \
            f" (paper {pp[key].value:g} {unit})"

    cap = [
        "What to look at: the ratio of the baseline's peak to each configuration's peak (1: no suppression). The "
        "paper's TMPD curve lies above the PD's at every level, and the PD's is largest at "
        f"{pp['sec4.pd_optimum_force'].value:g} N; the dotted lines mark the levels the paper names. Both TMPD modes "
        "are compared with the baseline's only resonance (baseline_mode = 1; "
        "the paper does not say). Open markers: the peak search ended on its band's edge.",
        f"Replica vs paper: PD optimum {said('sec4.pd_optimum_force')}; TMPD optimum mode 1 "
        f"{said('sec4.tmpd_optimum_force_mode1')}, mode 2 {said('sec4.tmpd_optimum_force_mode2')}; largest TMPD(mode 2)/PD "
        f"ratio {said('sec4.tmpd_vs_pd_max_ratio', '')}. A coarse level grid (below) limits where an optimum can fall.",
        _band_note(ctx, "fig11"),
        _quick_tag(ctx, "fig11"),
    ]
    marks = {1: [(pp["sec4.pd_optimum_force"].value, "PD optimum (paper)", STYLE["pd"]["color"]),
                 (pp["sec4.tmpd_optimum_force_mode1"].value, "TMPD optimum (paper)", STYLE["tmpd"]["color"]),
                 (pp["sec4.absorber_beats_pd_mode1_below"].value, "absorber > PD below (paper)", STYLE["absorber"]["color"]),
                 (pp["sec4.absorber_beats_pd_mode1_above"].value, "absorber > PD above (paper)", STYLE["absorber"]["color"])],
             2: [(pp["sec4.tmpd_optimum_force_mode2"].value, "TMPD optimum (paper)", STYLE["tmpd"]["color"])]}
    with book.page(title, cap, **_flags(ctx, "fig11")) as (fig, rect):
        gs = _grid(fig, (rect[0], rect[1], rect[2], rect[3] - 0.04), 1, 3, wspace=0.3)
        for k, mode in enumerate((1, 2)):
            ax = fig.add_subplot(gs[0, k])
            for cfg in ("baseline", "pd", "absorber", "tmpd"):
                m_use = 1 if cfg in ("baseline", "pd") else mode
                s = r[(r["config"] == cfg) & (r["mode"] == m_use)].sort_values("level")
                if s.empty:
                    continue
                st = STYLE[cfg]
                lab = st["label"] + (" (its only peak)" if mode == 2 and cfg == "pd" else "")
                _band(ax, ctx, "fig11", "level", 1.0, st["color"], config=cfg, mode=m_use)
                ax.plot(s["level"], s["ratio"], color=st["color"], ls=st["ls"], lw=1.2, label=lab)
                edge = s["peak_at_edge"].astype(bool) if "peak_at_edge" in s else np.zeros(len(s), bool)
                ax.plot(s["level"][~edge], s["ratio"][~edge], ls="none", marker=st["marker"], ms=4, color=st["color"])
                ax.plot(s["level"][edge], s["ratio"][edge], ls="none", marker=st["marker"], ms=5, mfc="none",
                        color=st["color"])
            for x, lab, c in marks[mode]:
                _vmark(ax, x, lab, c)
            if mode == 1:
                below = pp["sec4.pd_ineffective_below"].value
                ax.axvspan(0, below, color="#eeeeee", zorder=0)
                ax.text(0.5 * below, 0.5, f"paper: PD has little effect below {below:g} N", fontsize=6.5, rotation=90,
                        ha="center", va="center", transform=ax.get_xaxis_transform())
            ax.set_ylim(bottom=0)
            ax.set_xlabel("force amplitude A (N)")
            ax.set_ylabel("sigma_r0 / sigma_r (-)")
            ax.set_title(f"({'ab'[k]}) mode {mode}", fontsize=9)
            ax.grid(alpha=0.3, which="both")
            ax.set_xlim(0, 0.31)
            if k == 0:
                fig.legend(*ax.get_legend_handles_labels(), loc="upper left", ncol=4, fontsize=7.5, frameon=False,
                           bbox_to_anchor=(rect[0], rect[3] + 0.01))
        ax = fig.add_subplot(gs[0, 2])
        text = []
        if d.shift is not None:
            sh, tr = d.shift, d.trend
            for (cfg, mode), g in sh.groupby(["config", "mode"]):
                st = STYLE[cfg]
                ax.plot(g["level"], g["shift"], color=st["color"], ls="-" if mode == 1 else "--",
                        marker=st["marker"], ms=4, label=f"{cfg.upper()} mode {mode}")
            for _, row in tr.iterrows():
                text.append(f"{row['config'].upper()} m{row['mode']}: {row['frequency_at_min']:.3f} -> "
                            f"{row['frequency_at_max']:.3f} Hz")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("force amplitude A (N)")
        ax.set_ylabel("peak frequency - that at the lowest level (Hz)")
        ax.set_title("(c) peak-frequency shift with level", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="upper left")
        if text:
            ax.text(0.02, 0.02, "\n".join(text), transform=ax.transAxes, fontsize=6.5, va="bottom")


# ----------------------------------------------------------------------------------------- Figs. 12-13
ENERGY_CURVES = (
    ("cum_work_external", "(A) work of the external force", "k", "-"),
    ("cum_dissipation_pp", "(B) interparticle interaction", "#1f77b4", "-"),
    ("cum_dissipation_floor_ceiling_impact", "(C) particle-floor/ceiling impact", "#ff7f0e", "-"),
    ("cum_dissipation_wall_friction", "(D) particle-wall friction", "#2ca02c", "-"),
    ("cum_dissipation_structural", "(E) inherent (structural) damping", "#9467bd", "--"),
    ("cum_energy_primary", "(F) remaining energy of the primary structure", "#d62728", "-."),
)


def energy_history_page(book, ctx) -> None:
    title = "Figs. 12-13: cumulative energies at A = 0.11 N (PD; TMPD modes 1 and 2)"
    t = ctx.rs.get("table3")
    if t is None:
        _missing(book, ctx, "table3", title)
        return
    d = ctx.histories
    hs = d.runs
    if not hs:
        missing_page(book, title, f"per-cycle history rows in {t.path.name}", [ctx.command("table3")],
                     ["The table3 campaign must run with history = true."])
        return
    lv = d.level
    panels = [("pd", 1, "Fig. 12: PD"), ("tmpd", 1, "Fig. 13(a): TMPD, mode 1"), ("tmpd", 2, "Fig. 13(b): TMPD, mode 2")]
    pp = ctx.paper
    onset_txt = []
    for cfg, mode, lab in panels:
        h = hs.get((cfg, mode, lv))
        if h is not None:
            o = d.onsets[(cfg, mode, lv)]
            onset_txt.append(f"{lab.split(': ')[1]} {'%.2f s' % o if o is not None else 'not within the run'}")
    dur = max(float(h["cycle_time"].iloc[-1]) for h in hs.values())
    cap = [
        "What to look at: how fast the particles' dissipation (B-D) grows against the structural damping (E), and how "
        "much energy stays in the primary structure (F). The paper: PD particles dissipate noticeably only after "
        f"{pp['sec4.pd_dissipation_starts_after'].value:g} s and structural damping dominates; TMPD particles start "
        f"before {pp['sec4.tmpd_dissipation_starts_before'].value:g} s, interparticle interaction (B) contributes "
        "significantly, and F is much lower. Logarithmic energy axis (the particle terms span decades).",
        f"Onset of noticeable particle dissipation (report's definition: from then to the end of the run the particles' "
        f"per-cycle dissipation stays above {100 * d.noticeable:.0f} % of the structural damping's): {'; '.join(onset_txt)} (paper: PD after {pp['sec4.pd_dissipation_starts_after'].value:g} s, TMPD "
        f"before {pp['sec4.tmpd_dissipation_starts_before'].value:g} s). Runs last {dur:.3g} s (paper: 10 s)"
        + (f"; level {lv:g} N." if not math.isclose(lv, d.nominal) else "."),
        _quick_tag(ctx, "table3"),
    ]
    with book.page(title, cap, **_flags(ctx, "table3")) as (fig, rect):
        gs = _grid(fig, (rect[0], rect[1], rect[2], rect[3] - 0.04), 1, 3, wspace=0.28)
        legend_done = False
        for k, (cfg, mode, lab) in enumerate(panels):
            ax = fig.add_subplot(gs[0, k])
            h = hs.get((cfg, mode, lv))
            ax.set_title(f"{lab} at {lv:g} N" + ("" if h is not None else " (not stored)"), fontsize=9)
            if h is None:
                ax.text(0.5, 0.5, "not in the stored table3\n(point failed or not run)", ha="center", va="center",
                        transform=ax.transAxes, fontsize=9, color=BAD.replace("#f7d4d4", "#aa0000"))
                ax.set_xticks([])
                ax.set_yticks([])
                continue
            tt = h["cycle_time"].to_numpy(float)
            for c, name, colr, ls in ENERGY_CURVES:
                if c in h.columns:
                    y = h[c].to_numpy(float)
                    ax.plot(tt, np.where(y > 0, y, np.nan), color=colr, ls=ls, lw=1.3, label=name)
            onset = d.onsets[(cfg, mode, lv)]
            if onset is not None:
                ax.axvline(onset, color="#1f77b4", lw=0.8)
                ax.text(onset, 0.02, " replica onset", rotation=90, fontsize=6.5, color="#1f77b4", va="bottom",
                        ha="right", transform=ax.get_xaxis_transform())
            ref = pp["sec4.pd_dissipation_starts_after"].value if cfg == "pd" else pp["sec4.tmpd_dissipation_starts_before"].value
            _vmark(ax, ref, ("paper: after " if cfg == "pd" else "paper: before ") + f"{ref:g} s", "grey")
            ax.set_yscale("log")
            ax.set_xlim(0, max(tt[-1], ref) * 1.05)
            ax.set_xlabel("time from rest (s)")
            ax.set_ylabel("cumulative energy (J)")
            ax.grid(alpha=0.3, which="both")
            if not legend_done:
                fig.legend(*ax.get_legend_handles_labels(), loc="upper left", ncol=3, fontsize=7.5, frameon=False,
                           bbox_to_anchor=(rect[0], rect[3] + 0.015))
                legend_done = True


# ----------------------------------------------------------------------------------------- Table 3
GROUPS = (("PD", "pd"), ("TMPD (mode 1)", "tmpd1"), ("TMPD (mode 2)", "tmpd2"))
QUANTS = (("WE (J)", "we"), ("RE (J)", "re"), ("RE/WE", "re_we"))


def table3_pages(book, ctx) -> None:
    title = "Table 3: work of the force (WE) and remaining energy (RE) at the peaks"
    t = ctx.rs.get("table3")
    if t is None:
        _missing(book, ctx, "table3", title)
        return
    pp = ctx.paper
    d = ctx.table3
    levels, tab, dur = d.levels, d.frame, d.duration_s
    rel_all = []
    rows, col = [], []
    for i, A in enumerate(levels):
        for g, pre in GROUPS:
            for q, suf in QUANTS:
                paper = pp[f"table3.{pre}_{suf}"].value[i]
                rv = float(tab.loc[A, (g, q)]) if (g, q) in tab.columns and A in tab.index else float("nan")
                have = not math.isnan(rv)
                rel = rv / paper - 1 if have else None
                if have:
                    rel_all.append((abs(rel), f"{g} {q} at {A:g} N"))
                rows.append([f"{A:g}", g, q, _fmt(rv) if have else "not run", _fmt(paper),
                             _fmt(rv - paper) if have else "-", _pct(rel, 1)])
                col.append([None, None, None, None if have else "#eeeeee", None, None, _rel_colour(rel)])
    n_have = len(rel_all)
    worst = max(rel_all) if rel_all else None
    cap_common = (f"Replica runs last {dur:.3g} s from rest (the paper's window: the first 10 s); WE grows with the "
                  "window, so a shorter --quick window gives a smaller WE and, the response still building up, a larger RE/WE; "
                  "RE is the primary structure's energy at the end of the run (energy_primary).")
    cap = [
        "What to look at: RE/WE (right), the share of the external work still stored in the primary structure: the "
        "paper's TMPD values are 3-10 times below the PD's at every level. Filled markers: replica; open: paper. "
        f"{n_have} of {3 * 3 * len(levels)} cells computed" + (f"; largest difference {100 * worst[0]:.0f} % ({worst[1]})." if worst else "."),
        cap_common, _quick_tag(ctx, "table3"),
    ]
    with book.page(title, cap, **_flags(ctx, "table3")) as (fig, rect):
        gs = _grid(fig, rect, 1, 3, wspace=0.3)
        for k, (q, suf) in enumerate(QUANTS):
            ax = fig.add_subplot(gs[0, k])
            for (g, pre), colr, mk in zip(GROUPS, ("#1f77b4", "#d62728", "#ff7f0e"), ("s", "D", "o")):
                ax.plot(levels, pp[f"table3.{pre}_{suf}"].value, ls=":", marker=mk, mfc="none", color=colr,
                        label=f"{g} paper")
                if (g, q) in tab.columns:
                    ax.plot(levels, tab[(g, q)].to_numpy(float), ls="-", marker=mk, color=colr, label=f"{g} replica")
            ax.set_yscale("log")
            _plain_log(ax)
            ax.set_xlabel("force amplitude A (N)")
            ax.set_ylabel(q if suf != "re_we" else "RE/WE (-)")
            ax.set_title(f"Table 3 {q}: replica vs paper", fontsize=9)
            ax.grid(alpha=0.3, which="both")
            if k == 0:
                ax.legend(fontsize=6.5)
    cap = ["Each cell of the paper's Table 3 beside the replica's (diff = replica - paper; colour: green within 5 %, "
           "yellow within 25 %, red beyond). 'not run': the level is not in the stored campaign (the --quick table3 "
           "runs 0.11 N only).", cap_common, _quick_tag(ctx, "table3")]
    with book.page(title + " (table)", cap, kind="table", **_flags(ctx, "table3")) as (fig, rect):
        left, bottom, right, top = rect
        half = (len(rows) + 1) // 2
        for j, (lo, hi) in enumerate(((0, half), (half, len(rows)))):
            x0 = left + j * (right - left) / 2
            draw_table(fig, (x0, bottom, x0 + (right - left) / 2 - 0.01, top),
                       ["A (N)", "group", "quantity", "replica", "paper", "diff", "rel. diff"], rows[lo:hi],
                       widths=[0.45, 1.0, 0.65, 0.75, 0.7, 0.75, 0.65], fontsize=7, colours=col[lo:hi],
                       row_height=0.205, align=["left"] * 3 + ["right"] * 4)


# ----------------------------------------------------------------------------------------- Fig. 14 / Table 4
def fig14_page(book, ctx) -> None:
    title = "Fig. 14 and Table 4: enclosure aspect ratio gamma = height / length"
    t = ctx.rs.get("fig14")
    if t is None:
        _missing(book, ctx, "fig14", title)
        return
    d = ctx.fig14
    p, lv, lv4, how4 = d.peaks, d.level, d.table4_level, d.table4_how
    pp = ctx.paper
    level4 = pp["fig14.force"].value
    from_table4 = d.table4_name == "table4"
    rows, col = [], []
    for mode in (1, 2):
        rep = ctx.replica.get(f"table4.re_we_mode{mode}")  # the comparison's values
        gammas, papers = pp[f"table4.gamma_mode{mode}"].value, pp[f"table4.re_we_mode{mode}"].value
        for g, paper, rv in zip(gammas, papers, rep.value if rep is not None else [None] * len(gammas)):
            rel = None if rv is None else rv / paper - 1
            rows.append([str(mode), f"{g:g}", _fmt(rv) if rv is not None else "not run", _fmt(paper), _pct(rel, 0)])
            col.append([None, None, None, None, _rel_colour(rel)])
    g0 = ctx.inputs["enclosure.inner_height"] / ctx.inputs["enclosure.inner_length"]
    t4_gamma, t4_paper = pp["table4.gamma_mode1"].value[0], pp["table4.re_we_mode1"].value[0]
    t3_paper = pp["table3.tmpd1_re_we"].value[list(pp["table3.force"].value).index(level4)]
    marks = ", ".join(f"{name} {k:.2f} N" for k, (_, _, name) in _level_marks(pp).items())
    cap = [
        "What to look at: (a, b) the TMPD's peak amplitude against gamma at the paper's three levels (its markers: "
        f"{marks}): high at small gamma (particles pinned between floor and ceiling "
        "act as added mass), falling to an optimum, then flat once particles no longer reach the ceiling. (c) the "
        f"mode-1 peak frequency at {pp['fig14.force'].value:g} N against the paper's "
        f"{' / '.join(f'{v:g}' for v in pp['fig14.peak_frequency_mode1'].value)} Hz at gamma = "
        f"{', '.join(f'{v:g}' for v in pp['fig14.gamma'].value)}. The paper's "
        f"own enclosure has gamma = {g0:.3f} (dotted).",
        f"Table 4 (right): RE/WE from the {how4} (the paper states neither the level nor the window). Likely reason "
        f"for the mode-1 differences: the paper's Table 4 ({t4_paper:g} at gamma = {t4_gamma:g}) lies "
        f"{t3_paper / t4_paper:.1f} times below its own Table 3 at {level4:g} N (TMPD mode 1, {t3_paper:g}, its "
        f"enclosure of gamma = {g0:.2f}), although RE/WE grows about as the peak amplitude at a given force and the "
        "peaks of panel (a) change far less between those enclosures: the paper's Table 4 is probably at another level "
        "or over another window than its Table 3."
        + ("" if from_table4 else
           " Those runs stop at steady state or the duration cap, not after a fixed time, so WE and RE/WE depend on each "
           "run's length; read the ranking across gamma, not the absolute values; tmpd campaign "
           "data/campaigns/table4.toml runs Table 4 as the paper's window."),
        _band_note(ctx, "fig14"),
        _quick_tag(ctx, "fig14"), *([_quick_tag(ctx, "table4")] if from_table4 else []),
    ]
    with book.page(title, cap, **_flags(ctx, "fig14", *(["table4"] if from_table4 or "table4" in ctx.rs.failed else []))) as (fig, rect):
        left, bottom, right, top = rect
        gs = fig.add_gridspec(1, 3, left=left + 0.04, right=left + 0.7 * (right - left), bottom=bottom + 0.075,
                              top=top - 0.03, wspace=0.5)
        for k, mode in enumerate((1, 2)):
            ax = fig.add_subplot(gs[0, k])
            for lvl, g in p[p["mode"] == mode].groupby("level"):
                mk, colr = _level_style(lvl, pp)
                g = g.sort_values("gamma")
                _band(ax, ctx, "fig14", "gamma", 1e3, colr, level=lvl, mode=mode)
                ax.plot(g["gamma"], 1e3 * g["peak_amplitude"], marker=mk, color=colr, ls="-", lw=1, label=f"{lvl:g} N")
            ax.axvline(g0, color="grey", ls=":", lw=1)
            ax.yaxis.set_major_locator(MaxNLocator(6))
            ax.set_xlabel("gamma = height / length (-)")
            ax.set_ylabel("peak tip amplitude (mm)")
            ax.set_title(f"({'ab'[k]}) Fig. 14, mode {mode}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        ax = fig.add_subplot(gs[0, 2])
        sel = p[(p["mode"] == 1) & np.isclose(p["level"], lv)].sort_values("gamma")
        ax.plot(sel["gamma"], sel["peak_frequency"], marker="x", color="#d62728", label=f"replica, {lv:g} N")
        ax.plot(pp["fig14.gamma"].value, pp["fig14.peak_frequency_mode1"].value, ls="none", marker="o", mfc="none",
                ms=8, color="k", label=f"paper, {pp['fig14.force'].value:g} N")
        ax.set_xlabel("gamma (-)")
        ax.set_ylabel("mode-1 peak frequency (Hz)")
        ax.set_title("(c) mode-1 peak frequency", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        draw_table(fig, (left + 0.72 * (right - left), bottom + 0.2, right, top), ["mode", "gamma", "RE/WE",
                                                                                    "paper", "rel. diff"],
                   rows, widths=[0.5, 0.6, 0.8, 0.8, 0.85], fontsize=7.5, colours=col, row_height=0.28,
                   title=f"Table 4 at {lv4:g} N" if lv4 is not None else "Table 4", align=["left"] + ["right"] * 4)


# ----------------------------------------------------------------------------------------- Fig. 15
def fig15_page(book, ctx) -> None:
    title = "Fig. 15: peak response vs volumetric filling ratio v_g / v_gmax"
    t = ctx.rs.get("fig15")
    if t is None:
        _missing(book, ctx, "fig15", title)
        return
    d = ctx.fig15
    p, found = d.peaks, d.critical
    pp = ctx.paper
    crit = dict(zip(pp["fig15.force"].value, pp["fig15.critical_fill_mode2"].value))
    with_cap = {1: [], 2: []}
    for lvl, mode, c in found:
        paper = next((v for k, v in crit.items() if math.isclose(k, lvl)), None) if mode == 2 else None
        with_cap.setdefault(int(mode), []).append(f"{lvl:g} N: replica {'%.2f' % c if c is not None else 'none in the grid'}"
                                                  + (f" vs paper {paper:g}" if paper is not None else ""))
    paper_crit = f"{' / '.join(f'{v:g}' for v in crit.values())} at {' / '.join(f'{k:.2f}' for k in crit)} N"
    cap = [
        "What to look at: where each curve leaves its flat part and the peak amplitude rises (the suppression goes down). "
        f"The paper's critical ratios for mode 2 ({paper_crit}) are the dotted vertical "
        "lines in (b), coloured like their level; the replica's (open triangles on the axis) are the largest ratio up "
        f"to which every peak stays within {d.rise:.0%} of the smallest so far (the report's definition; the "
        "paper reads its own off the figure).",
        "Mode 2 critical ratios: " + ("; ".join(with_cap[2]) or "no mode-2 rows") + ". Mode 1 (the paper gives no "
        "numbers, only that the critical ratio falls as the level rises): " + ("; ".join(with_cap[1]) or "no mode-1 rows")
        + f". Grid: {', '.join(f'{v:g}' for v in sorted(p['fill_ratio'].unique()))}; a critical ratio can only fall on "
        "a grid point.",
        _band_note(ctx, "fig15"),
        _quick_tag(ctx, "fig15"),
    ]
    with book.page(title, cap, **_flags(ctx, "fig15")) as (fig, rect):
        gs = _grid(fig, rect, 1, 2, wspace=0.22)
        for k, mode in enumerate((1, 2)):
            ax = fig.add_subplot(gs[0, k])
            for lvl, g in p[p["mode"] == mode].groupby("level"):
                mk, colr = _level_style(lvl, pp)
                g = g.sort_values("fill_ratio")
                _band(ax, ctx, "fig15", "fill_ratio", 1e3, colr, level=lvl, mode=mode)
                ax.plot(g["fill_ratio"], 1e3 * g["peak_amplitude"], marker=mk, color=colr, lw=1, label=f"{lvl:g} N")
                c = next((c for l_, m_, c in found if math.isclose(l_, lvl) and m_ == mode), None)
                if c is not None:
                    ax.plot([c], [0.0], marker="^", mfc="none", ms=9, color=colr, ls="none",
                            transform=ax.get_xaxis_transform(), clip_on=False)
            if mode == 2:
                for lvl, v in crit.items():
                    _vmark(ax, v, f"paper critical, {lvl:g} N", _level_style(lvl, pp)[1])
            ax.yaxis.set_major_locator(MaxNLocator(6))
            ax.set_xlabel("v_g / v_gmax (-)")
            ax.set_ylabel("peak tip amplitude (mm)")
            ax.set_title(f"({'ab'[k]}) Fig. 15, mode {mode}", fontsize=9)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper left")


# ----------------------------------------------------------------------------------------- closure, bench
#: the ledger bound tests/test_coupled.py enforces on a TMPD run at 0.11 N (docs/model.md)
CLOSURE_BOUND = 0.005


def closure_page(book, ctx) -> None:
    title = "Energy-ledger closure of every time-marched run"
    rows = ctx.closure
    if not rows:
        missing_page(book, title, "runs with an energy ledger (closure_relative)",
                     ["tmpd replicate --quick"], ["No stored campaign holds a time-marched run."])
        return
    worst = max(r["max"] for r in rows)
    over = [(r["campaign"], int((r["values"] > CLOSURE_BOUND).sum()), r["runs"]) for r in rows]
    over_txt = "; ".join(f"{c}: {n} of {m}" for c, n, m in over if n)
    cap = [
        "What to look at: the ledger residual |WE - (stored energy change) - (everything dissipated)| / WE of every run "
        "that marched in time (closed-form points have no ledger to close: their per-cycle work equals the damping's "
        f"by construction), against the {100 * CLOSURE_BOUND:.1f} % the test suite requires of a TMPD run at 0.11 N "
        f"(tests/test_coupled.py; dotted line). Worst over all campaigns: {100 * worst:.2g} %."
        + (f" Runs above that bound: {over_txt}; the likely reason is reduced fidelity (below), which the test does "
           "not cover: softened contacts and fewer macro steps per cycle make the held particle force a coarser "
           "approximation of the work it does on the beam." if over_txt else " Every run is within it."),
        "The dissipation terms are booked in the DEM kernel (normal damping and friction per contact) and in the modal "
        "damping; the closure is an independent check of their sum, not a fitted quantity. "
        + " ".join(f"{r['campaign']}: {ctx.note(r['campaign']) or 'full fidelity'}." for r in rows),
    ]
    with book.page(title, cap, **_flags(ctx, *(r["campaign"] for r in rows))) as (fig, rect):
        left, bottom, right, top = rect
        tab = [[r["campaign"], str(r["runs"]), f"{100 * r['median']:.3g} %", f"{100 * r['max']:.3g} %",
                f"{n} of {r['runs']}", _fmt(r["max_abs_residual_j"]), r["worst"]] for r, (_, n, _) in zip(rows, over)]
        col = [[None, None, None, BAD if r["max"] > CLOSURE_BOUND else GOOD, None, None, None] for r in rows]
        draw_table(fig, (left, bottom + 0.5 * (top - bottom), right, top),
                   ["campaign", "runs", "median", "max", f"> {100 * CLOSURE_BOUND:.1f} %", "max |residual| (J)",
                    "worst run"], tab, widths=[0.8, 0.5, 0.8, 0.8, 0.8, 1.0, 4.0], fontsize=8, row_height=0.28,
                   colours=col, title="Relative closure per campaign")
        ax = fig.add_axes((left + 0.05, bottom + 0.07, 0.55, 0.42 * (top - bottom) - 0.07))
        for r in rows:
            v = np.log10(np.maximum(r["values"], 1e-16))
            ax.hist(v, bins=20, alpha=0.6, label=f"{r['campaign']} ({r['runs']} runs)")
        ax.axvline(np.log10(CLOSURE_BOUND), color="k", ls=":", lw=1)
        ax.set_xlabel("log10 of the relative closure residual (-)")
        ax.set_ylabel("runs")
        ax.set_title("Distribution of the relative closure residual", fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)


def bench_page(book, ctx) -> None:
    title = "Speed vs error: fidelity settings against the full-fidelity reference"
    if not ctx.rs.bench:
        missing_page(book, title, " or ".join(f"results/{n}/" for n in ctx.benchmarks) + " (the fidelity "
                     "benchmarks)", list(ctx.benchmarks.values()),
                     ["The benchmark runs fidelity settings (contact stiffness scaling, DEM step, macro step, skin, "
                      "modes, the rigid-bed shortcut) against a full-fidelity reference on typical and hard points; "
                      "this page plots CPU time against the worst error once it is stored. Searched: "
                      + ", ".join(str(d) for d in ctx.rs.dirs)])
        return
    d = ctx.bench
    f, summary, per, cmd, need = d.source, d.summary, d.per, d.command, d.need
    if summary is None or not need <= set(summary.columns):
        missing_page(book, title, f"a speed-vs-error summary in {f}", [cmd],
                     ["Found " + ", ".join(str(p) for p in ctx.rs.bench) + "; expected accuracy_summary.csv "
                      "(columns " + ", ".join(sorted(need)) + ") or the campaign's stored table (.parquet)."])
        return
    chosen = d.chosen
    default = ctx.defaults
    summary = summary.sort_values("time")
    t = summary["time"].to_numpy(float)
    worst = summary["worst_err"].to_numpy(float)
    names = [str(x) for x in summary["setting"]]
    pct = lambda v: f"{100 * v:.2f} %"  # noqa: E731
    rows = [[str(i + 1), n + (" *" if n == chosen else ""), _fmt(r.time), _fmt(r.speedup) + "x", pct(r.amplitude_err),
             pct(r.dissipated_err), pct(r.work_err), pct(r.worst_err)]
            for i, (n, r) in enumerate(zip(names, summary.itertuples()))]
    col = [[None] * 7 + [GOOD if e <= 0.01 else BAD] for e in worst]
    points = sorted(per["point_name"].unique()) if per is not None and "point_name" in per else []
    cap = [f"What to look at: the lower-left edge (fast and accurate). Each numbered point is one fidelity setting of "
           f"the table, its worst relative error over tip amplitude, dissipated energy and drive work at every scene "
           f"point ({', '.join(points) or 'see ' + f.name}), against the reference setting run in the same benchmark; "
           "CPU time summed over the points. Dotted: the 1 % criterion. * marks the fastest setting within 1 % "
           f"everywhere (timing ties within 5 % go to the simpler setting): {chosen or 'none'}; data/fidelity.toml's "
           f"default now has stiffness_scale = {default['stiffness_scale']:g}, dem_dt_fraction = "
           f"{default['dem_dt_fraction']:g}"
           + ("" if chosen else " (no setting is within 1 % at every point here: data/fidelity.toml gives the reading "
              "the default was chosen by)")
           + ". Errors of the dissipated energy near 1 % are at the level of the run-to-run "
           "scatter of a granular bed (the paper's stiffness at a coarser step differs from the reference by as much). "
           f"Source: {f}; produced by {cmd}."]
    with book.page(title, cap) as (fig, rect):
        left, bottom, right, top = rect
        ax = fig.add_axes((left + 0.05, bottom + 0.08, 0.36, top - bottom - 0.12))
        ax.semilogx(t, 100 * worst, "o")
        for i, (x, yy) in enumerate(zip(t, 100 * worst)):
            ax.annotate(str(i + 1), (x, yy), fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.axhline(1.0, color="grey", ls=":")
        ax.set_ylim(bottom=0, top=max(1.2, 1.15 * 100 * float(np.nanmax(worst))))
        _plain_log(ax, "x")
        ax.set_xlabel("CPU time over all points (s)")
        ax.set_ylabel("worst relative error (%)")
        ax.set_title("Pareto: CPU time vs worst error", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        draw_table(fig, (left + 0.47, bottom + 0.1, right, top),
                   ["#", "setting", "CPU s", "speed-up", "amplitude", "dissipated", "work", "worst"], rows,
                   widths=[0.3, 1.7, 0.6, 0.6, 0.7, 0.7, 0.6, 0.6], fontsize=7, colours=col, row_height=0.24,
                   title="Settings (errors: worst over the points)",
                   align=["right", "left", "right", "right", "right", "right", "right", "right"])


# ----------------------------------------------------------------------------------------- bounds, comparison
def bounds_page(book, ctx) -> None:
    b = ctx.bounds
    failed = [x for x in b if not x["passed"]]
    rows = [[x["check"], x["name"], f"{100 * x['value']:.4f} %", f"{100 * x['limit']:.4f} %",
             "pass" if x["passed"] else "FAIL", x["detail"]] for x in b]
    col = [[None, None, None, None, GOOD if x["passed"] else BAD, None] for x in b]
    for name in ctx.bounds_skipped:
        rows.append([name, "(every bound of this check)", "-", "-", "not run",
                     "simulates: stored rows needed (tmpd check --json > results/check.json)"])
        col.append([None, None, None, None, WARN, None])
    cap = [f"What to look at: the result column. {len(b) - len(failed)} of {len(b)} bounds hold"
           + (f"; broken: {', '.join(x['name'] for x in failed)}." if failed else ".")
           + " These are the bounds tmpd check enforces in CI (data/check_bounds.toml, rig.check.CHECKS); values "
             f"and limits are relative errors. Source: {ctx.bounds_source}."
           + (f" Not run by the report, because they simulate: {', '.join(ctx.bounds_skipped)}; store them with "
              "'tmpd check --json > results/check.json' (tmpd replicate does) and rebuild the report."
              if ctx.bounds_skipped else "")]
    with book.page("CI bounds (tmpd check)", cap, kind="table") as (fig, rect):
        draw_table(fig, rect, ["check", "name", "value", "limit", "result", "detail"], rows,
                   widths=[1.1, 2.2, 0.8, 0.8, 0.5, 4.6], fontsize=7.5, colours=col, row_height=0.26,
                   align=["left", "left", "right", "right", "left", "left"])


def _interval_cell(r) -> tuple[str, str | None]:
    """A comparison row's interval over the packings and its colour (paper's number inside: green)."""
    if r.get("n") is None:
        return "-", None
    return f"{_fmt(r['lo'], 3)} .. {_fmt(r['hi'], 3)} ({r['n']})", GOOD if r["inside"] else WARN


def comparison_pages(book, ctx) -> None:
    rows = ctx.comparison
    n_num = sum(r["status"] != "coordinate" for r in rows)
    n_comp = sum(r["status"] == "computed" for r in rows)
    within = sum(1 for r in rows if r["status"] == "computed" and r["rel_diff"] is not None and abs(r["rel_diff"]) <= 0.05)
    n_iv = sum(1 for r in rows if r.get("n"))
    n_in = sum(1 for r in rows if r.get("n") and r["inside"])
    body, col = [], []
    for r in rows:
        if r["status"] == "coordinate":
            rep, ad, rd = "coordinate", "-", "-"
        elif r["status"] == "computed":
            rep, ad, rd = _fmt(r["replica"]), _fmt(r["abs_diff"]), _pct(r["rel_diff"], 1)
        else:
            rep, ad, rd = "not computed", "-", "-"
        iv, ivc = _interval_cell(r)
        flags = r.get("flags") or []
        body.append([r["label"], _fmt(r["paper"]), rep, r["unit"], ad, rd, iv,
                     (f"FLAGGED ({', '.join(dict.fromkeys(f.split(':')[0] for f in flags))} table: see the banner); "
                      if flags else "") + r["note"]])
        col.append([BAD if flags else None, None, "#eeeeee" if r["status"] != "computed" else None, None, None,
                    _rel_colour(r["rel_diff"]) if r["status"] == "computed" else None, ivc, None])
    cap = [f"Every number of data/paper_results.toml beside the replica's, in the paper's units: {n_comp} of {n_num} "
           f"numbers have a replica value ({within} within 5 %, green; yellow within 25 %; red beyond). 'not computed' "
           "says why (missing campaign, a level or point not run, or a statement the replica cannot compute); "
           "'coordinate' rows are the study's own levels and ratios, with whether the replica ran them. The note "
           "column says where the replica's number comes from and the likely reason for a difference (calibration, "
           "reduced fidelity, an unstated input); 'FLAGGED' (key in red) means the table it comes from is flagged "
           "(incomplete, stale, renamed or with points its validity check flagged: the banner and that table's page).",
           (f"Interval: the 95 % t-interval of the mean over the packings (their number in brackets; each packing "
            f"derived on its own as above): green where the paper's number lies inside ({n_in} of {n_iv}), yellow "
            "where it does not (a gap that the random packing alone does not explain)." if n_iv else
            "Interval: '-' everywhere: every campaign here ran one packing (tmpd replicate --replicates N gives "
            "each number its interval over N packings).")]
    chunks = paginate(list(zip(body, col)), 24)
    for i, chunk in enumerate(chunks):
        title = "Every reported number vs the replica" + (f" ({i + 1}/{len(chunks)})" if len(chunks) > 1 else "")
        with book.page(title, cap, kind="table", **_summary_flags(ctx)) as (fig, rect):
            draw_table(fig, rect, ["paper key", "paper", "replica", "unit", "diff", "rel. diff", "95 % interval (n)",
                                   "note (where the replica's number comes from; why it differs or is missing)"],
                       [r for r, _ in chunk], widths=[2.3, 0.65, 0.8, 0.35, 0.7, 0.55, 1.25, 4.5], fontsize=6.8,
                       colours=[c for _, c in chunk], row_height=0.255, wrap_lines={7: 2},
                       align=["left", "right", "right", "left", "right", "right", "right", "left"])


# ----------------------------------------------------------------------------------------- how sure
#: metrics drawn on a sensitivity page, in order (analysis.sensitivity METRIC_SETS)
STUDY_METRICS = ("pd_reduction", "tmpd_reduction", "pd_peak", "tmpd_peak", "pd_frequency", "tmpd_f1",
                 "pd_re_we", "tmpd_re_we")
_SHOW = {"m": (1e3, "mm"), "1": (1.0, ""), "Hz": (1.0, "Hz")}


def _metric_display(metric: str, unit: str):
    """(factor, unit shown) of a metric: reductions in %, displacements in mm."""
    if metric.endswith("reduction"):
        return 100.0, "%"
    return _SHOW.get(unit, (1.0, unit))


def ensemble_page(book, ctx) -> None:
    title = "How sure: Fig. 10's peaks at 0.11 N over independent packings"
    t = ctx.rs.get("ensemble_fig10")
    if t is None or ctx.headline is None:
        missing_page(book, title, "the ensemble_fig10 campaign (the headline numbers over N packings)",
                     ["tmpd campaign data/campaigns/ensemble_fig10.toml [--quick] --out results/ensemble_fig10"],
                     ["Every other number of this report comes from one random initial packing of the 210 particles; "
                      "this campaign repeats Fig. 10's peak searches over 8 packings and states each number's interval."])
        return
    per, summ = ctx.headline
    rows, col = [], []
    for _, r in summ.iterrows():
        k, u = _metric_display(r["metric"], r["unit"])
        if not r.get("n"):
            rows.append([r["metric"], _fmt(k * r["paper"]), "-", "-", "-", "-", "0", "-"])
            col.append([None] * 8)
            continue
        rows.append([r["metric"] + (f" ({u})" if u else ""), _fmt(k * r["paper"]), _fmt(k * r["mean"], 5),
                     f"{_fmt(k * r['lo'], 5)} .. {_fmt(k * r['hi'], 5)}", _fmt(k * r["sd"], 3),
                     f"{_fmt(k * r['min'], 5)} .. {_fmt(k * r['max'], 5)}", str(int(r["n"])),
                     "-" if r["inside"] is None else ("yes" if r["inside"] else "no")])
        col.append([None] * 7 + [None if r["inside"] is None else GOOD if r["inside"] else WARN])
    n = int(summ["n"].max()) if len(summ) else 0
    cap = [f"Each row: one number of Fig. 10 from the steady peak searches at A = 0.11 N (baseline, PD, TMPD modes 1 "
           f"and 2), repeated from {n} independent random packings of the particles (replicate 0 is the default bed; "
           "each other replicate draws its own, seeded reproducibly). 'mean' and its 95 % t-interval are over the "
           "packings; 'sd' is one packing's spread (what a single run, or a single filling of the real enclosure, "
           "scatters by); 'paper inside' asks whether the paper's number lies in the interval of the mean. The TMPD "
           "peak is the larger of its two modes' (Fig. 10's global maximum); the reductions are 1 - peak / baseline peak.",
           "Where the paper's number is outside the interval by far more than sd, the random packing does not explain "
           "the gap: an input or a modelling choice must (the sensitivity pages). The peaks come from peak searches, "
           "not Fig. 10's frequency grid, so they can differ from that page's by the grid's resolution.",
           _quick_tag(ctx, "ensemble_fig10")]
    with book.page(title, cap, **_flags(ctx, "ensemble_fig10")) as (fig, rect):
        left, bottom, right, top = rect
        draw_table(fig, (left, bottom + 0.42 * (top - bottom), right, top),
                   ["metric", "paper", "mean", "95 % interval of the mean", "sd (one packing)", "range", "n",
                    "paper inside"], rows, widths=[1.6, 0.8, 0.9, 1.9, 1.0, 1.8, 0.4, 0.8], fontsize=7.5, colours=col,
                   row_height=0.3, align=["left"] + ["right"] * 7)
        ms = [m for m in ("pd_peak", "tmpd_peak", "pd_reduction", "tmpd_reduction") if m in per]
        gs = fig.add_gridspec(1, len(ms), left=left + 0.04, right=right - 0.01, bottom=bottom + 0.04,
                              top=bottom + 0.36 * (top - bottom), wspace=0.45)
        for i, m in enumerate(ms):
            ax = fig.add_subplot(gs[0, i])
            r = summ[summ["metric"] == m].iloc[0]
            k, u = _metric_display(m, r["unit"])
            v = k * per[m].to_numpy(float)
            ax.plot(np.zeros(len(v)) + np.linspace(-0.15, 0.15, len(v)), v, "o", ms=4, color="#1f77b4",
                    label="one packing")
            if r.get("n"):
                ax.errorbar([0.45], [k * r["mean"]], yerr=[[k * (r["mean"] - r["lo"])], [k * (r["hi"] - r["mean"])]],
                            fmt="s", color="k", capsize=4, label="mean, 95 %")
            if math.isfinite(r["paper"]):
                ax.axhline(k * r["paper"], color="#d62728", lw=1.5, ls="--", label="paper")
            ax.set_xlim(-0.5, 0.9)
            ax.set_xticks([])
            ax.set_title(f"{m} ({u})" if u else m, fontsize=8)
            ax.grid(alpha=0.3, axis="y")
            if i == 0:
                ax.legend(fontsize=6.5, loc="best")


def sensitivity_pages(book, ctx) -> None:
    title = "Which input matters: global sensitivity of the headline numbers"
    if not ctx.studies:
        missing_page(book, title, "a sensitivity study (tmpd sensitivity)",
                     ["tmpd sensitivity data/sensitivity/morris_fig10.toml --out results/morris_fig10"],
                     ["Morris screening of Fig. 10's numbers over every unstated input, the stated particle inputs "
                      "within a measurement uncertainty and the modelling choices; then Sobol' indices for the few "
                      "that matter (data/sensitivity/)."])
        return
    for st in ctx.studies:
        doc, idx = st.doc, st.indices
        name = doc.get("study", "?")
        t = f"{title}: {name} ({doc.get('method', '?')})"
        if idx is None or not len(idx):
            missing_page(book, t, f"the indices of study {name} (its campaign has not finished)",
                         [f"tmpd sensitivity {doc.get('file', 'STUDY.toml')} --out {st.path}"])
            continue
        morris = doc.get("method") == "morris"
        metrics = [m for m in STUDY_METRICS if m in set(idx["metric"])][:6]
        units = {m: METRIC_SETS_UNITS.get(m, "") for m in metrics}
        camp = doc.get("campaign") or {}
        wall = doc.get("span_s") if isinstance(doc.get("span_s"), (int, float)) else doc.get("wall_s")
        fac = doc.get("factors") or []
        cap = [(f"{'Morris elementary effects' if morris else 'Sobol indices'} of each metric to each factor "
                f"({len(fac)} factors, {doc.get('rows', '?')} design rows, {camp.get('total', '?')} peak searches; "
                f"design and estimators: SALib). "
                + ("Bars: mu* (the mean absolute change of the metric when the factor moves across its whole range; "
                   "the metric's unit), with its 95 % bootstrap half-width; the dot: sigma (spread of the effects: "
                   "an interaction or a nonlinearity where it is comparable with mu*). Top 8 factors per metric."
                   if morris else "Bars: first-order S1 (light) and total ST (dark) with their 95 % bootstrap "
                   "half-widths: the share of the metric's variance that the factor explains alone / with its "
                   "interactions.")),
               (f"{doc['edge_searches']} of the searches peaked at their band's edge: "
                + ("kept as their best run, a lower bound of the peak (study.edge_peaks = 'keep')."
                   if doc.get("edge_peaks") == "keep" else "their metrics dropped.") if doc.get("edge_searches") else ""),
               f"Study file {doc.get('file', '?')}; results in {st.path} ({st.mtime})"
               + (f"; its points ran over {wall / 60:.1f} min" if isinstance(wall, (int, float)) else "")
               + f". Campaign fidelity: {', '.join(f'{k} = {v}' for k, v in (camp.get('fidelity') or {}).items()) or 'see the study file'}."]
        banner = [("bad" if f.startswith("stale") or f.startswith("incomplete") else "unknown", f"study table: {f}")
                  for f in doc.get("flags") or []]
        with book.page(t, cap, kind="figure", banner=banner) as (fig, rect):
            ncol = 3
            nrow = max(1, math.ceil(len(metrics) / ncol))
            gs = _grid(fig, rect, nrow, ncol, wspace=1.1, hspace=0.45)
            for i, m in enumerate(metrics):
                ax = fig.add_subplot(gs[i // ncol, i % ncol])
                g = idx[idx["metric"] == m]
                k, u = _metric_display(m, units[m])
                if morris:
                    g = g.sort_values("mu_star", ascending=False).head(8).iloc[::-1]
                    y = np.arange(len(g))
                    ax.barh(y, k * g["mu_star"], xerr=k * g["mu_star_conf"], color="#1f77b4", alpha=0.8,
                            error_kw={"lw": 0.8})
                    ax.plot(k * g["sigma"], y, "o", ms=3, color="k")
                    ax.set_xlabel(f"mu* ({u})" if u else "mu*", fontsize=7)
                else:
                    g = g.sort_values("ST", ascending=False).head(8).iloc[::-1]
                    y = np.arange(len(g))
                    ax.barh(y + 0.2, g["ST"], height=0.4, xerr=g["ST_conf"], color="#1f3f77")
                    ax.barh(y - 0.2, g["S1"], height=0.4, xerr=g["S1_conf"], color="#9ecae1")
                    ax.set_xlabel("S1, ST", fontsize=7)
                ax.set_yticks(y)
                ax.set_yticklabels([str(f).replace("fidelity.", "") for f in g["factor"]], fontsize=6)
                ax.tick_params(axis="x", labelsize=6)
                ax.set_title(m, fontsize=8)
                ax.grid(alpha=0.3, axis="x")


def _attribution_runs(ctx, t):
    """Header and rows of the attribution_fig10 campaign's runs: each setting's PD and TMPD reductions."""
    f = t.runs
    base = float(ctx.paper["sec4.fig10_baseline_peak"].value)
    if ctx.headline is not None:
        s = ctx.headline[1].set_index("metric")
        base = float(s.at["baseline_peak", "mean"]) if "baseline_peak" in s.index else base
    ref = {m: float(ctx.headline[1].set_index("metric").at[m, "mean"]) for m in ("pd_reduction", "tmpd_reduction")} \
        if ctx.headline is not None else {}
    rows = []
    spec = (t.spec or {}).get("sweep", {}).get("setting", [])
    for sk, g in f.groupby("setting", sort=True):
        what = spec[int(sk)] if int(sk) < len(spec) else sk
        label = "; ".join(f"{k.split('.')[-1]}={v}" for d in (what.values() if isinstance(what, dict) else [])
                          for k, v in d.items()) if isinstance(what, dict) else str(what)
        red = {c: 1 - float(g[g["config"] == c]["peak_amplitude"].max()) / base for c in ("pd", "tmpd")
               if (g["config"] == c).any()}
        rows.append([label] + [f"{100 * red[c]:.2f} %" + (f" ({100 * (red[c] - ref[c + '_reduction']):+.2f} pts)"
                                                           if c + "_reduction" in ref else "") if c in red else "-"
                               for c in ("pd", "tmpd")])
    return (["setting", "PD reduction (vs ensemble mean)", "TMPD mode-1 reduction (vs ensemble mean)"], rows)


def attribution_pages(book, ctx) -> None:
    """Per stored fig10 study: what could close Fig. 10's gaps (analysis.attribution)."""
    for st, att in ctx.attributions:
        name = st.doc.get("study", "?")
        title = f"Attribution: what could close Fig. 10's gaps ({name})"
        if isinstance(att, BaseException):
            unusable_page(book, title, name, st.path, f"attribution failed: {type(att).__name__}: {att}",
                          [f"tmpd sensitivity {st.doc.get('file', 'STUDY.toml')} --out {st.path}"])
            continue
        sur = att["surrogate"]
        morris = att.get("kind") == "morris"
        src = ("the ensemble_fig10 campaign's means over its packings" if ctx.headline is not None
               else "the fig10 campaign's values (one packing)")
        rows, col = [], []
        for m, r in att["reach"].items():
            k, u = _metric_display(m, METRIC_SETS_UNITS.get(m, ""))
            top = r.head(4)
            gap = next((x["effect"] / x["share_of_gap"] for _, x in top.iterrows() if x["share_of_gap"]), math.nan)
            for i, (_, x) in enumerate(top.iterrows()):
                fit = (f"{x['sigma_ratio']:.2f}" if morris and math.isfinite(x.get("sigma_ratio", math.nan)) else
                       "-" if morris else f"{sur.r2.get(m, math.nan):.2f}")
                rows.append([m if i == 0 else "", (f"{_fmt(k * gap, 3)} {u}" if i == 0 else ""),
                             str(x["factor"]).replace("fidelity.", ""), f"{_fmt(k * x['effect'], 3)} {u}",
                             (f"{_fmt(k * x['mu_star'], 3)} {u}" if morris else "-"), fit, _pct(x["share_of_gap"], 0),
                             "yes" if x["closes_alone"] else "no"])
                col.append([None] * 7 + [GOOD if x["closes_alone"] else None])
        frows, fcol = [], []
        for f in att["fits"]:
            fit = f["fit"]
            ch = ", ".join(f"{k.replace('fidelity.', '')}={v}" for k, v in f["choices"].items()) or "defaults"
            vals = "; ".join(f"{n.split('.')[-1]} {_fmt(v, 4)}" for n, v in fit.values.items())
            res = ", ".join(f"{m} {100 * v:+.1f} pts" for m, v in fit.residual.items())
            frows.append([ch, vals, res, ", ".join(n.split(".")[-1] for n in fit.at_bound) or "none"])
            fcol.append([None, None, GOOD if max(abs(v) for v in fit.residual.values()) < 0.02 else WARN, None])
        cap = [f"Gaps: the paper's number minus the replica's ({src}). For each, the factors of study {name} whose "
               "change over their range moves the metric most: "
               + ("effect = Morris' mean elementary effect mu (signed; a choice: its switch), mu* its mean absolute "
                  "value, sigma/mu* near or above 1: the effect depends on the other factors (the additive estimate is "
                  "rough)" if morris else "the study's linear least-squares surrogate (fit: its r2)")
               + "; share: effect / gap; 'closes alone': same sign and at least as large. The effects are the study's "
               "fidelity's; adding them to the replica's values assumes they transfer: the full-fidelity runs below "
               "test that.",
               "Inverse fit: the particle-side inputs (density, restitution, friction, diameter, count, Poisson's ratio, "
               "enclosure size) within their ranges that bring both reductions closest to the paper's (bounded linear "
               "least squares, scipy.optimize.lsq_linear), the structure at its calibrated values, per modelling "
               "choice; residual in percentage points (green: both within 2 points); 'at bound': inputs the fit "
               "pushed to an end of the plausible range (a fit that wants more than is plausible)."]
        with book.page(title, cap, kind="table") as (fig, rect):
            left, bottom, right, top = rect
            mid = bottom + 0.45 * (top - bottom)
            draw_table(fig, (left, mid, right, top), ["metric", "gap", "factor", "effect", "mu*",
                                                      "sigma/mu*" if morris else "fit r2", "share", "closes alone"],
                       rows, widths=[1.2, 0.9, 2.3, 1.1, 1.0, 0.7, 0.7, 0.8], fontsize=7, colours=col, row_height=0.26,
                       title="Which factor could close each gap (screening)",
                       align=["left", "right", "left", "right", "right", "right", "right", "left"])
            low = bottom + 0.2 * (top - bottom) if ctx.rs.get("attribution_fig10") is not None else bottom
            draw_table(fig, (left, low, right, mid - 0.03), ["modelling choice", "fitted particle-side inputs (SI)",
                                                             "residual", "at bound"],
                       frows, widths=[2.0, 5.0, 2.2, 2.0], fontsize=6.5, colours=fcol, row_height=0.3,
                       wrap_lines={1: 3, 2: 2, 3: 2}, title="Inverse fit to the paper's two reductions (screening surrogate)",
                       align=["left", "left", "left", "left"])
            at = ctx.rs.get("attribution_fig10")
            if at is not None:
                draw_table(fig, (left, bottom, right, low - 0.03), *_attribution_runs(ctx, at), fontsize=6.5,
                           row_height=0.26, title="Full fidelity: the searches themselves (attribution_fig10)")


#: the report's pages, in order
PAGES = (title_page, inputs_pages, modal_page, calibration_page, sec3_pages, sec3_sweep_page, fig10_page, fig11_page,
         energy_history_page, table3_pages, fig14_page, fig15_page, closure_page, ensemble_page, sensitivity_pages,
         attribution_pages,
         bench_page, bounds_page, comparison_pages)
