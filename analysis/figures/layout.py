"""Page mechanics of the PDF report: titled A4 landscape pages, captions, tables, missing pages, banners.

A :class:`Book` wraps :class:`matplotlib.backends.backend_pdf.PdfPages`.  Every page is
opened with :meth:`Book.page` (a context manager yielding the figure and the rectangle
left for the content, in figure fractions) and records a :class:`PageInfo`: its number,
title, kind and the titles of its axes, so a caller (and the test suite) can check what
the PDF holds without a PDF reader.  A page can open with a banner (:meth:`Book.page`'s
``banner``): one coloured line per flag of the tables it draws, above its title, red for what
is wrong (incomplete, stale, flagged points) and amber for what cannot be checked.

Only the Agg-based PDF backend is used; nothing here opens a window: importing this module
selects the Agg backend before pyplot is imported.
"""
from __future__ import annotations

import contextlib
import textwrap
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Iterator, Sequence

import matplotlib

matplotlib.use("Agg")  # before pyplot: the pages are written to a PDF, never shown
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.backends.backend_pdf import PdfPages  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

#: A4 landscape (inches)
PAGE_SIZE = (11.69, 8.27)
#: left and right page margins (figure fraction)
LEFT, RIGHT = 0.055, 0.965
#: top of the content area (below the title and subtitle)
CONTENT_TOP = 0.885
#: caption font size (pt) and the characters per caption line at that size
CAPTION_PT = 8.5
CAPTION_CHARS = 168  # a line of wide characters (m, w, capitals) at 175 ran past the right margin
#: colours of pass / fail / neutral / note cells
GOOD, BAD, WARN, HEAD = "#d9f2d9", "#f7d4d4", "#fff2cc", "#e6e6e6"
#: banner: level -> (face colour, text colour); font size (pt), characters per line, at most this many lines
BANNER = {"bad": (BAD, "#a00000"), "unknown": (WARN, "#7a5200")}
BANNER_PT, BANNER_CHARS, BANNER_LINES = 8.0, 150, 8  # 150 bold characters fit the page width


@dataclass
class PageInfo:
    """What one page holds: number (1-based), title, kind, axes titles, notes."""

    number: int
    title: str
    kind: str  # "text", "table", "figure", "missing" or "error"
    figures: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    flags: list[str] = field(default_factory=list)  # the banner's lines: what is wrong with the tables drawn

    def to_dict(self) -> dict:
        return asdict(self)


class Book:
    """A multi-page PDF being written.

    Parameters
    ----------
    path : path
        The PDF to write (its folder is created).
    footer : str
        Text printed at the bottom of every page, before the page number.
    metadata : dict, optional
        PDF document information (Title, Author, Subject, Keywords).
    """

    def __init__(self, path: str | Path, footer: str = "", metadata: dict | None = None):
        matplotlib.use("Agg", force=True)  # another module may have switched the backend since the import
        matplotlib.rcParams["axes.formatter.useoffset"] = False
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.footer = footer
        self.pages: list[PageInfo] = []
        self._pdf = PdfPages(self.path, metadata=metadata or {})

    def close(self) -> None:
        self._pdf.close()

    def __enter__(self) -> "Book":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextlib.contextmanager
    def page(self, title: str, caption: str | Sequence[str] = "", *, kind: str = "figure",
             subtitle: str = "", banner: Sequence[tuple[str, str]] = (),
             notes: Sequence[str] = ()) -> Iterator[tuple[object, tuple[float, float, float, float]]]:
        """Open one page; yields ``(figure, (left, bottom, right, top))`` of the content area.

        The caption (a string or a list of paragraphs) is wrapped at the page width and set
        at the bottom; the content area ends above it.  ``banner`` is ``(level, text)`` per
        flag (level a key of :data:`BANNER`), drawn above the title (which moves down to make
        room) and kept in the page's ``flags`` and ``notes``; ``notes`` are kept in the page's
        notes.  On exit the page is saved and the titles of every visible axes are recorded in
        :attr:`pages`.
        """
        fig = plt.figure(figsize=PAGE_SIZE)
        number = len(self.pages) + 1
        drop = draw_banner(fig, banner)
        fig.text(LEFT, 0.955 - drop, title, fontsize=15, fontweight="bold", va="top", ha="left")
        if subtitle:
            fig.text(LEFT, 0.918 - drop, subtitle, fontsize=9, va="top", ha="left", color="#333333")
        lines = wrap(caption)
        line_h = CAPTION_PT * 1.32 / 72 / PAGE_SIZE[1]
        cap_top = 0.035 + line_h * len(lines)
        if lines:
            fig.text(LEFT, cap_top, "\n".join(lines), fontsize=CAPTION_PT, va="top", ha="left",
                     linespacing=1.25)
        fig.text(LEFT, 0.012, self.footer, fontsize=7, color="#666666", ha="left", va="bottom")
        fig.text(RIGHT, 0.012, f"page {number}", fontsize=7, color="#666666", ha="right", va="bottom")
        info = PageInfo(number, title, kind, notes=[f"flag: {text}" for _, text in banner] + list(notes),
                        flags=[text for _, text in banner])
        bottom = cap_top + (0.035 if lines else 0.04)
        try:
            yield fig, (LEFT, bottom, RIGHT, (CONTENT_TOP if not subtitle else CONTENT_TOP - 0.01) - drop)
        except BaseException:
            plt.close(fig)  # a page that failed is not written
            raise
        for ax in fig.axes:
            for loc in ("center", "left", "right"):
                t = ax.get_title(loc=loc)
                if t and ax.get_visible():
                    info.figures.append(t)
        self._pdf.savefig(fig)
        plt.close(fig)
        self.pages.append(info)

    def note(self, text: str) -> None:
        """Attach a note to the last page written (kept in :attr:`pages`, not printed)."""
        if self.pages:
            self.pages[-1].notes.append(text)


def draw_banner(fig, banner: Sequence[tuple[str, str]]) -> float:
    """Draw ``(level, text)`` flags as coloured full-width lines at the top of ``fig`` (the one place
    banners are drawn); returns how far (figure fraction) the title must move down to clear them."""
    if not banner:
        return 0.0
    line_h = BANNER_PT * 1.5 / 72 / PAGE_SIZE[1]
    y, left = 0.992, 0
    for level, text in banner:
        parts = textwrap.wrap(text, BANNER_CHARS) or [""]
        if left + len(parts) > BANNER_LINES:
            parts = parts[: max(BANNER_LINES - left, 1)]
            parts[-1] = _fit(parts[-1] + " ...", BANNER_CHARS)
        face, ink = BANNER.get(level, BANNER["bad"])
        h = line_h * len(parts) + 0.004
        fig.add_artist(Rectangle((LEFT - 0.006, y - h), RIGHT - LEFT + 0.012, h, transform=fig.transFigure,
                                 facecolor=face, edgecolor=ink, linewidth=0.6))
        fig.text(LEFT, y - 0.002, "\n".join(parts), fontsize=BANNER_PT, color=ink, va="top", ha="left",
                 fontweight="bold", linespacing=1.2)
        y -= h + 0.002
        left += len(parts)
        if left >= BANNER_LINES:
            break
    return max(0.0, 0.955 - (y - 0.014))


def wrap(text: str | Sequence[str], width: int = CAPTION_CHARS) -> list[str]:
    """Paragraphs wrapped to ``width`` characters, a blank line between paragraphs."""
    paras = [text] if isinstance(text, str) else list(text)
    out: list[str] = []
    for p in paras:
        if not p:
            continue
        if out:
            out.append("")
        out.extend(textwrap.wrap(p, width) or [""])
    return out


def _fit(text: str, chars: int) -> str:
    text = str(text)
    return text if len(text) <= chars else text[: max(chars - 1, 1)] + "\u2026"


def draw_table(fig, rect: tuple[float, float, float, float], header: Sequence[str],
               rows: Sequence[Sequence[object]], *, widths: Sequence[float] | None = None,
               fontsize: float = 7.5, colours: Sequence[Sequence[str | None]] | None = None,
               row_height: float | None = None, title: str = "", align: Sequence[str] | None = None,
               wrap_lines: dict[int, int] | None = None):
    """Draw a table in ``rect`` (left, bottom, right, top), anchored at its top.

    Cell text longer than its column is cut with an ellipsis, or, for the columns of
    ``wrap_lines`` (column -> lines), wrapped onto up to that many lines first.  ``colours``
    gives a face colour per cell (None: white).  Returns the axes.
    """
    left, bottom, right, top = rect
    ax = fig.add_axes((left, bottom, right - left, top - bottom))
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=10, loc="left", fontweight="bold")
    n_col = len(header)
    widths = list(widths) if widths is not None else [1.0] * n_col
    tot = float(sum(widths))
    widths = [w / tot for w in widths]
    width_in = (right - left) * PAGE_SIZE[0]
    chars = [max(4, int(w * width_in * 72 / (fontsize * 0.56))) for w in widths]
    wrap_lines = wrap_lines or {}

    def cell(c, j):
        n = wrap_lines.get(j, 1)
        if n <= 1:
            return _fit(c, chars[j])
        parts = textwrap.wrap(str(c), chars[j]) or [""]
        if len(parts) > n:
            parts = parts[: n - 1] + [_fit(" ".join(parts[n - 1:]), chars[j])]
        return "\n".join(parts)

    text = [[cell(c, j) for j, c in enumerate(r)] for r in rows]
    height_in = (top - bottom) * PAGE_SIZE[1]
    rh = row_height if row_height is not None else fontsize * 1.75 / 72
    frac = min(1.0, rh * (len(rows) + 1) / height_in)
    tab = ax.table(cellText=text or [[""] * n_col], colLabels=[_fit(h, chars[j]) for j, h in enumerate(header)],
                   colWidths=widths, bbox=(0, 1 - frac, 1, frac), cellLoc="left")
    tab.auto_set_font_size(False)
    tab.set_fontsize(fontsize)
    for (i, j), cell in tab.get_celld().items():
        cell.set_linewidth(0.3)
        cell.PAD = 0.03
        if i == 0:
            cell.set_facecolor(HEAD)
            cell.set_text_props(fontweight="bold")
        elif colours is not None and i - 1 < len(colours) and colours[i - 1][j]:
            cell.set_facecolor(colours[i - 1][j])
        if align is not None and i > 0 and align[j] == "right":
            cell.set_text_props(ha="right")
            cell._loc = "right"
    return ax


def paginate(rows: Sequence, per_page: int) -> list[Sequence]:
    """Split rows into chunks of at most ``per_page`` (at least one chunk, maybe empty)."""
    if not rows:
        return [rows]
    return [rows[i: i + per_page] for i in range(0, len(rows), per_page)]


def text_block(fig, rect: tuple[float, float, float, float], lines: Sequence[str], *, fontsize: float = 9,
               family: str | None = None, title: str = "", width: int | None = None):
    """Set wrapped lines of text at the top of ``rect``; returns the axes."""
    left, bottom, right, top = rect
    ax = fig.add_axes((left, bottom, right - left, top - bottom))
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=10, loc="left", fontweight="bold")
    if width is None:
        width = int((right - left) * PAGE_SIZE[0] * 72 / (fontsize * (0.62 if family == "monospace" else 0.55)))
    out: list[str] = []
    for ln in lines:
        out.extend(textwrap.wrap(ln, width, subsequent_indent="   ") or [""])
    ax.text(0, 1, "\n".join(out), fontsize=fontsize, va="top", ha="left", family=family,
            transform=ax.transAxes, linespacing=1.3)
    return ax


def missing_page(book: Book, title: str, what: str, commands: Sequence[str], why: Sequence[str] = ()) -> None:
    """A page that says which result is missing and the command that produces it (no figure)."""
    cap = ("No figure is drawn on this page: the report shows only stored results and never "
           "re-simulates or substitutes a placeholder.")
    with book.page(title, cap, kind="missing") as (fig, rect):
        lines = [f"Missing: {what}", ""] + list(why) + ["", "Produce it with:"]
        lines += [f"    {c}" for c in commands]
        lines += ["", "then rebuild this report (tmpd report RESULTS... -o reports/NAME.pdf)."]
        text_block(fig, rect, lines, fontsize=11, family="monospace")
    book.note(f"missing: {what}")


def unusable_page(book: Book, title: str, name: str, path, why: str, commands: Sequence[str]) -> None:
    """A page saying that campaign ``name``'s stored table at ``path`` cannot be used, why, and the
    command that regenerates it (kind "error": the report is built, and exits 1)."""
    cap = ("No figure is drawn on this page: the stored table it would draw cannot be used, and the report never "
           "re-simulates or substitutes a placeholder. The rest of the report is built without it.")
    with book.page(title, cap, kind="error") as (fig, rect):
        lines = [f"Unusable: the stored table of campaign {name}", "", f"File: {path}", "", f"What is wrong: {why}",
                 "", "Regenerate it with:"] + [f"    {c}" for c in commands]
        lines += ["", "then rebuild this report (tmpd report RESULTS... -o reports/NAME.pdf)."]
        text_block(fig, rect, lines, fontsize=10, family="monospace")
    book.note(f"unusable: {name}: {why}")


def error_page(book: Book, title: str, exc: BaseException) -> None:
    """A page saying that a page could not be drawn, and why (the report goes on)."""
    tb = traceback.format_exception(type(exc), exc, exc.__traceback__)
    with book.page(title, "This page could not be drawn from the stored results; the rest of the report is "
                   "unaffected. Please report the error with the results it was built from.", kind="error") as (fig, rect):
        text_block(fig, rect, [f"Error while drawing this page: {type(exc).__name__}: {exc}", ""]
                   + [ln.rstrip() for ln in "".join(tb[-6:]).splitlines()], fontsize=8, family="monospace")
    book.note(f"error: {type(exc).__name__}: {exc}")
