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
"""
from __future__ import annotations

import datetime as _dt
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import tmpd.analysis.modes_report as modes_report
from tmpd.analysis.derived import Context, ci_bounds, comparison_rows, replica_values
from tmpd.analysis.figures import pages
from tmpd.analysis.figures.layout import Book, error_page
from tmpd.analysis.results import (CAMPAIGNS, calibration_info, campaign_command, campaign_file, fidelity_defaults,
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

    @property
    def titles(self) -> list[str]:
        return [p.title for p in self.pages]

    @property
    def figure_titles(self) -> list[str]:
        return [f for p in self.pages for f in p.figures]

    def to_dict(self) -> dict:
        return {"pdf": str(self.pdf), "page_count": len(self.pages), "pages": [p.to_dict() for p in self.pages],
                "campaigns": self.campaigns, "missing": self.missing, "comparison": self.comparison,
                "bounds": self.bounds, "code_version": self.code_version, "wall_s": self.wall_s}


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
    replica = replica_values(rs, modal, defaults, paper, calibration)
    comparison = comparison_rows(rs, replica, paper, paper_units())
    bounds, bounds_source, bounds_skipped = ci_bounds(bounds_cfg, bounds_problems, stored_check)
    cv = code_version()
    date = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    ctx = Context(rs, modal, calibration, load_inputs(), paper, defaults, replica, comparison,
                  bounds, cv, date, prefer_quick, bounds_source, bounds_skipped, bench_files)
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
                        "compute_s": t.compute_s, "span_s": t.span_s, "seed": t.seed, "fidelity": t.fidelity(), "commits": t.commits}
                 for name, t in rs.tables.items()}
    missing = {name: {"why": why, "command": campaign_command(name)} for name, why in rs.missing.items()}
    return Report(Path(out_pdf), book.pages, campaigns, missing, comparison, bounds, cv, time.monotonic() - t0)
