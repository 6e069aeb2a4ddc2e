"""Progress of a campaign: a one-line bar on a terminal, plain log lines otherwise.

On a TTY the bar reads::

    sdof_demo [##########----------]  45/90  50%  ETA 0:00:12  fail 0 | frequency_hz=5.5 r=0

(points done, counting skipped ones, of the total; the ETA extrapolates the
rate of the points computed in this run).  Elsewhere each finished point is
one line::

    tmpd campaign: [45/90] ok     3f2a…  frequency_hz=5.5 r=0  (0.012 s)
"""
from __future__ import annotations

import shutil
import sys
import time
from typing import IO


def format_duration(seconds: float | None) -> str:
    """``H:MM:SS``, or ``--:--:--`` when unknown."""
    if seconds is None or seconds != seconds or seconds < 0 or seconds > 1e8:
        return "--:--:--"
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


class Progress:
    """Report points as they finish.

    Parameters
    ----------
    name : str
        Campaign name, shown on the bar.
    total : int
        Points in the campaign.
    skipped : int
        Points already stored and valid (counted as done from the start).
    stream : file, optional
        Where to write (default ``sys.stderr``).
    tty : bool, optional
        Force bar (True) or log lines (False); default: ``stream.isatty()``.
    min_interval : float
        Seconds between redraws of the bar (s).
    named : bool
        Name the campaign on every log line (several campaigns share the stream).
    """

    def __init__(self, name: str, total: int, skipped: int = 0, stream: IO[str] | None = None,
                 tty: bool | None = None, min_interval: float = 0.1, clock=time.monotonic, named: bool = False):
        self.name = name
        self.named = named
        self.total = int(total)
        self.skipped = int(skipped)
        self.stream = stream if stream is not None else sys.stderr
        if tty is None:
            isatty = getattr(self.stream, "isatty", None)
            tty = bool(isatty and isatty())
        self.tty = tty
        self.min_interval = min_interval
        self.clock = clock
        self.t0 = clock()
        self.computed = 0
        self.failed = 0
        self.current = ""
        self._last_draw = -1e9
        self._drawn = False

    @property
    def done(self) -> int:
        return self.skipped + self.computed

    def eta(self) -> float | None:
        """Seconds left, from this run's rate; ``None`` before the first computed point."""
        left = self.total - self.done
        if left <= 0:
            return 0.0
        if self.computed == 0:
            return None
        return (self.clock() - self.t0) / self.computed * left

    def start(self, todo: int, executor: str) -> None:
        """Announce the run."""
        msg = (f"tmpd campaign: {self.name}: {self.total} points, {self.skipped} stored, "
               f"{todo} to run on {executor}")
        self._line(msg)
        if self.tty:
            self._draw(force=True)

    def set_current(self, label: str) -> None:
        """The point shown as running."""
        self.current = label
        if self.tty:
            self._draw()

    def point_done(self, key: str, label: str, status: str, wall_s: float, error: str | None = None) -> None:
        """One point finished (``status`` is ``"ok"`` or ``"failed"``)."""
        self.computed += 1
        if status != "ok":
            self.failed += 1
        if self.tty:
            if status != "ok":
                self._line(f"tmpd campaign: failed {key[:12]} {label}: {error}")
            self._draw(force=self.done >= self.total)
        else:
            line = f"tmpd campaign: {self.name + ' ' if self.named else ''}[{self.done}/{self.total}] {status:<6} {key[:12]}  {label}  ({wall_s:.3g} s)"
            if error:
                line += f": {error}"
            self._line(line)

    def close(self) -> None:
        """End the bar's line."""
        if self.tty and self._drawn:
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False

    # ----------------------------------------------------------------- rendering

    def bar_text(self, width: int = 80) -> str:
        """The bar as text fitted to ``width`` columns."""
        frac = self.done / self.total if self.total else 1.0
        n = 20
        fill = int(frac * n + 1e-9)
        digits = len(str(self.total))
        head = (f"{self.name} [{'#' * fill}{'-' * (n - fill)}] {self.done:>{digits}}/{self.total} "
                f"{frac * 100:3.0f}%  ETA {format_duration(self.eta())}  fail {self.failed}")
        if self.current and self.done < self.total:
            head += f" | {self.current}"
        return head if len(head) <= width else head[: max(width - 1, 0)] + "…"

    def _draw(self, force: bool = False) -> None:
        now = self.clock()
        if not force and now - self._last_draw < self.min_interval:
            return
        self._last_draw = now
        width = shutil.get_terminal_size((100, 24)).columns - 1
        self.stream.write("\r\x1b[2K" + self.bar_text(width))
        self.stream.flush()
        self._drawn = True

    def _line(self, text: str) -> None:
        if self.tty and self._drawn:
            self.stream.write("\r\x1b[2K")
        self.stream.write(text + "\n")
        self.stream.flush()
        if self.tty and self._drawn:
            self._drawn = False
            self._draw(force=True)
