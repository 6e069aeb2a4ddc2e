"""Progress: a bar with done/total, ETA and the current point on a TTY; log lines otherwise."""
from __future__ import annotations

import io

from tmpd.rig.campaign.progress import Progress, format_duration


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


class TTY(io.StringIO):
    def isatty(self):
        return True


def test_format_duration():
    assert format_duration(0) == "0:00:00" and format_duration(3725.4) == "1:02:05"
    assert format_duration(None) == "--:--:--"


def test_bar_counts_skipped_points_and_extrapolates_eta():
    clock = Clock()
    p = Progress("demo", total=10, skipped=2, stream=io.StringIO(), tty=True, clock=clock)
    assert p.eta() is None
    clock.t += 4.0
    p.point_done("k" * 24, "f=5", "ok", 1.0)
    p.point_done("k" * 24, "f=6", "ok", 1.0)  # 2 computed in 4 s, 6 left -> 12 s
    p.set_current("frequency_hz=6.5 r=0")
    text = p.bar_text(200)
    assert text.startswith("demo [########------------]  4/10  40%  ETA 0:00:12  fail 0 | frequency_hz=6.5 r=0")
    assert len(p.bar_text(30)) == 30


def test_tty_stream_redraws_one_line_and_prints_failures():
    stream = TTY()
    p = Progress("demo", total=2, stream=stream, min_interval=0.0)
    assert p.tty
    p.start(2, "serial (1 worker)")
    p.point_done("a" * 24, "x=1", "failed", 0.1, "ValueError: no")
    p.point_done("b" * 24, "x=2", "ok", 0.1)
    p.close()
    out = stream.getvalue()
    assert "\r\x1b[2K" in out and out.endswith("\n")
    assert "tmpd campaign: failed aaaaaaaaaaaa x=1: ValueError: no\n" in out
    assert "2/2 100%" in out


def test_plain_lines_off_a_tty():
    stream = io.StringIO()
    p = Progress("demo", total=3, skipped=1, stream=stream)
    assert not p.tty
    p.start(2, "processes (2 workers)")
    p.set_current("x=1")
    p.point_done("c" * 24, "x=1", "ok", 0.25)
    p.point_done("d" * 24, "x=2", "failed", 0.5, "boom")
    p.close()
    assert stream.getvalue().splitlines() == [
        "tmpd campaign: demo: 3 points, 1 stored, 2 to run on processes (2 workers)",
        "tmpd campaign: [2/3] ok     cccccccccccc  x=1  (0.25 s)",
        "tmpd campaign: [3/3] failed dddddddddddd  x=2  (0.5 s): boom",
    ]
