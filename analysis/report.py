r"""``tmpd report``: the PDF that sets the replica beside the paper, figure by figure, number by number.

:func:`build_report` is the build step: it loads the stored results (:mod:`analysis.results`: the
campaign tables, ``check.json``, the benchmark folders; it never simulates), derives the
replica's values and the comparison with the paper (:mod:`analysis.derived`; the natural
frequencies come from :func:`analysis.modes_report.compute` and the modal CI bounds from
:mod:`analysis.bounds`, both a few seconds of modal analysis), hands each page of
:mod:`analysis.figures.pages` the :class:`analysis.derived.Context` it draws from and writes a
multi-page PDF with matplotlib.  Pages, in order:

1.  title and provenance (version, commit, date, campaigns, seeds, fidelity, compute time)
2.  inputs: every input, stated / assumed / calibrated (one or more pages)
3.  modal results vs the paper, with the calibration readings and their residuals, Fig. 2
4.  Sec. 3 frequency responses (Figs. 7–9) and the control loop, or the missing-campaign page
5.  Fig. 10, Fig. 11, Figs. 12–13, Table 3 (figure and table), Fig. 14 / Table 4, Fig. 15
6.  energy-ledger closure, speed vs error, the CI bounds, every reported number vs the replica

A campaign that is not stored gets a page naming it and the command that produces it.

Nothing silently wrong: every page is drawn on its own (a page that raises becomes an error
page, the others are drawn), and so is each campaign's derivation of the replica's values (one
that raises is in :attr:`Report.derivation_failed`; its comparison rows say so).  A stored table
that cannot be used (unreadable, lacking a column of :data:`analysis.results.REQUIRED`, or whose
provenance record names another campaign) gets an error page naming the file, what is wrong and
the command that regenerates it (:attr:`Report.failed`).  A usable table's flags
(:func:`analysis.results.table_flags`: incomplete, stale, renamed, points flagged by their
``validity`` column, no provenance record) open every page that draws it as a banner, and are in
:attr:`Report.campaigns` and the page notes.  :attr:`Report.problems` lists what makes
``tmpd report`` exit 1.
"""
from __future__ import annotations

import datetime as _dt
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import tmpd.analysis.modes_report as modes_report
from tmpd.analysis.derived import Context, ci_bounds, comparison_rows, replica_values
from tmpd.analysis.attribution import GAP_KEYS, attribution
from tmpd.analysis.ensemble import bands, ensemble_values, headline
from tmpd.analysis.sensitivity import SIZE
from tmpd.analysis.figures import pages
from tmpd.analysis.figures.layout import Book, error_page
from tmpd.analysis.results import (CAMPAIGNS, calibration_info, campaign_file, fidelity_defaults,
                              load_bench, load_bounds_config, load_check, load_results_dirs, paper_results,
                              paper_units)
from tmpd.sim.parameters import load_inputs
from tmpd.sim.provenance import code_version

__all__ = ["CAMPAIGNS", "Report", "build_report", "campaign_file"]


@dataclass
class Report:
    """What :func:`build_report` wrote: the PDF, its pages, and the numbers on them."""

    pdf: Path
    pages: list  # PageInfo
    campaigns: dict
    missing: dict
    comparison: list
    bounds: list
    code_version: dict
    wall_s: float  # s, the whole build
    failed: dict = field(default_factory=dict)  # campaign -> {table, why, command}: stored but unusable
    derivation_failed: dict = field(default_factory=dict)  # campaign -> why its replica values were not derived
    model: dict = field(default_factory=dict)  # the model_digest() the tables' provenance was checked against

    @property
    def titles(self) -> list[str]:
        return [p.title for p in self.pages]

    @property
    def figure_titles(self) -> list[str]:
        return [f for p in self.pages for f in p.figures]

    @property
    def problems(self) -> list[str]:
        """One line per thing that went wrong (``tmpd report`` exits 1 if any): each page not drawn
        (an error page), each unusable table no page names, each campaign whose values did not derive."""
        out = [f"page {p.number} ({p.title}) not drawn: {'; '.join(p.notes)}" for p in self.pages if p.kind == "error"]
        named = " ".join(n for p in self.pages if p.kind == "error" for n in p.notes)
        out += [f"table {f['table']} unusable: {f['why']}; regenerate it with: {f['command']}"
                for name, f in self.failed.items() if f"unusable: {name}:" not in named]
        out += [f"replica values of {name} not derived: {why}" for name, why in self.derivation_failed.items()]
        return out

    def to_dict(self) -> dict:
        return {"pdf": str(self.pdf), "page_count": len(self.pages), "pages": [p.to_dict() for p in self.pages],
                "campaigns": self.campaigns, "missing": self.missing, "failed": self.failed,
                "derivation_failed": self.derivation_failed, "problems": self.problems, "model": self.model,
                "comparison": self.comparison, "bounds": self.bounds, "code_version": self.code_version,
                "wall_s": self.wall_s}


def _attributions(studies, head, replica: dict, inputs, defaults: dict, paper: dict) -> list:
    """analysis.attribution.attribution of each stored fig10 Morris study with metrics and indices (the
    screening over every factor: its mean effects are the first-order estimate the attribution uses; a
    Sobol' study of a few factors has none), from the replica's values: the ensemble_fig10 means when
    stored (``head``), else the fig10 campaign's values. ``[(study, result or the exception)]``."""
    out = []
    vals = {}
    if head is not None:
        vals = {r["metric"]: r["mean"] for _, r in head[1].iterrows() if r.get("n")}
    else:
        for m, k in GAP_KEYS.items():
            v = replica.get(k)
            if v is not None and isinstance(v.value, (int, float)):
                vals[m] = float(v.value)
    pv = {m: float(paper[k].value) for m, k in GAP_KEYS.items() if k in paper}
    for st in studies:
        if (st.doc.get("metrics_set") != "fig10" or st.doc.get("method") != "morris" or st.metrics is None
                or st.design is None or st.indices is None):
            continue
        nominal = {}
        for f in st.doc.get("factors", []):
            n = f["name"]
            nominal[n] = (defaults.get(n.split(".", 1)[1]) if n.startswith("fidelity.") else 0.0 if n == SIZE
                          else inputs[n] if n in inputs else None)
        try:
            out.append((st, attribution(st.doc, st.design, st.metrics, vals, pv, nominal, st.indices)))
        except Exception as exc:  # noqa: BLE001 - the page says why; the others go on
            out.append((st, exc))
    return out


def _headline(rs, paper):
    """analysis.ensemble.headline of the stored ensemble_fig10 table (None without it)."""
    t = rs.get("ensemble_fig10")
    return None if t is None else headline(t, paper)


def build_report(results_dirs: Sequence[str | Path] | str | Path, out_pdf: str | Path, *,
                 prefer_quick: bool = False, n_modes: int = 4) -> Report:
    """Write the comparison PDF from the stored results in ``results_dirs``.

    Parameters
    ----------
    results_dirs : path or sequence of paths
        Folders holding campaign results (``DIR/<campaign>/<campaign>[-quick].parquet``); the
        first that holds a campaign's table wins.
    out_pdf : path
        The PDF to write (its folder is created).
    prefer_quick : bool
        Take a campaign's ``-quick`` table when both it and the full table are stored
        (default: the full one).
    n_modes : int
        Modes per configuration on the modal page.

    Returns
    -------
    Report
        The PDF path, every page's title, kind and axes titles, the campaigns used and
        missing, the comparison rows and the CI bounds.
    """
    t0 = time.monotonic()
    if isinstance(results_dirs, (str, Path)):
        results_dirs = [results_dirs]
    # load
    rs = load_results_dirs(results_dirs, prefer_quick, spec_file=campaign_file)
    defaults = fidelity_defaults()
    calibration = calibration_info()
    paper = paper_results()
    bounds_cfg, bounds_problems = load_bounds_config()
    stored_check = load_check(rs.dirs)
    try:
        bench_files = load_bench(rs.bench)
    except Exception as exc:  # noqa: BLE001 - the bench page reports it; the other pages go on
        bench_files = exc
    # derive
    modal = modes_report.compute(n_modes)
    replica, derivation_failed = replica_values(rs, modal, defaults, paper, calibration)
    intervals = ensemble_values(rs, modal, defaults, paper, calibration)
    head = _headline(rs, paper)
    comparison = comparison_rows(rs, replica, paper, paper_units(), derivation_failed, intervals)
    bounds, bounds_source, bounds_skipped = ci_bounds(bounds_cfg, bounds_problems, stored_check)
    cv = code_version()
    date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    ctx = Context(rs, modal, calibration, load_inputs(), paper, defaults, replica, comparison,
                  bounds, cv, date, prefer_quick, bounds_source, bounds_skipped, bench_files, intervals, bands(rs),
                  rs.studies, head)
    ctx.attributions = _attributions(rs.studies, head, replica, ctx.inputs, defaults, paper)
    # draw
    commit = (cv.get("git_commit") or "unknown")[:10] + ("+dirty" if cv.get("git_dirty") else "")
    footer = f"tmpd {cv.get('package') or '?'} · commit {commit} · {date}"
    meta = {"Title": "tmpd replica vs paper: On Vibration Suppression and Energy Dissipation Using TMPD",
            "Subject": "comparison report", "Keywords": "tmpd replica report"}
    with Book(out_pdf, footer, meta) as book:
        for draw in pages.PAGES:
            try:
                draw(book, ctx)
            except Exception as exc:  # noqa: BLE001 - one page's failure must not lose the others
                error_page(book, f"Page not drawn: {draw.__name__}", exc)
    campaigns = {name: {"table": str(t.path), "quick": t.quick, "points": t.n_points, "rows": int(len(t.frame)),
                        "compute_s": t.compute_s, "span_s": t.span_s, "seed": t.seed, "fidelity": t.fidelity(),
                        "commits": t.commits, "provenance": t.provenance, "flags": [f.to_dict() for f in t.flags]}
                 for name, t in rs.tables.items()}
    missing = {name: {"why": why, "command": rs.command(name)} for name, why in rs.missing.items()}
    failed = {name: {"table": str(u.path), "why": u.why, "command": rs.command(name)}
              for name, u in rs.failed.items()}
    return Report(Path(out_pdf), book.pages, campaigns, missing, comparison, bounds, cv, time.monotonic() - t0,
                  failed, derivation_failed, rs.model)
