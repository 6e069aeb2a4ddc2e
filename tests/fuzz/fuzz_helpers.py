"""Helpers of the fuzz tier: call the console in-process, judge the outcome, keep every case cheap.

:func:`call` runs ``tmpd.rig.console.main(argv)`` with pytest's ``capsys`` (an argparse usage error's
``SystemExit`` is caught and must carry code 2; any other exception escaping ``main`` is the fuzz's
finding and fails the test with its traceback). :func:`judge` asserts the console's contract
(rig/console/__init__.py) on what came back:

* never a traceback on stdout or stderr, never a Python warning (an extra stderr line);
* exit 0: nothing on stderr; with ``--json`` stdout parses, and a ``validity`` key says ``"ok"``;
* exit 1: only where the command allows it (``allow_1``; a result outside the model's validity:
  ``validity`` then names a limit, ``<limit>: <what>``, and stderr says so);
* exit 2 or 3: one line on stderr, ``tmpd <command>: error: ...`` (``stopped: ...``), that names
  one of ``names`` (the fields and options the case set), and nothing on stdout;
* exit 4 (environment fault) and any other code fail: the cases here write only to ``tmp_path``.

:func:`no_long_work` is the guard of the cheap-case rule: while it is active a DEM settle or DEM
state, a time march of more than :data:`MARCH_BUDGET` macro steps, or a modal analysis or FE
model above :data:`MODES_BUDGET` modes or :data:`ELEMENTS_BUDGET` elements per segment, raises :class:`TooCostly`
(or, for a case that must be refused before any work, fails the test), so no generated case can
start a long simulation.

Run with ``TMPD_FUZZ_COLLECT=FILE`` to append every failed judgement to ``FILE`` (one JSON line
each) instead of stopping at the first: a triage mode for a fuzz campaign, never used by CI; with
``TMPD_FUZZ_SCALE=K`` for K times the examples and ``TMPD_FUZZ_SEED=N`` for other cases than CI's.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings
from hypothesis import event as _event
from hypothesis.control import currently_in_test_context
from hypothesis import strategies as st

from tmpd.rig.console import main, one_line

#: hypothesis settings of every fuzz test: reproducible (CI sees the same cases every run), no
#: deadline (a first call compiles and imports), function-scoped fixtures (capsys, tmp_path,
#: monkeypatch) shared by the examples on purpose
FUZZ = dict(deadline=None, derandomize=True, database=None, print_blob=True,
            suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                   HealthCheck.data_too_large, HealthCheck.filter_too_much])

#: the most macro steps a generated time march may take (about 0.1 s of the modal march)
MARCH_BUDGET = 200_000

#: the most modes of an exact modal analysis, and FE elements per segment, a generated case may ask for
MODES_BUDGET = 6
ELEMENTS_BUDGET = 60

COLLECT = os.environ.get("TMPD_FUZZ_COLLECT")

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "data"
CAMPAIGNS = DATA / "campaigns"


#: ``TMPD_FUZZ_SCALE=K``: K times the examples of every test (a longer fuzz campaign; CI runs K = 1)
SCALE = float(os.environ.get("TMPD_FUZZ_SCALE", "1"))
#: ``TMPD_FUZZ_SEED=N``: random (not derandomized) generation from seed N, other cases than CI's
SEED = os.environ.get("TMPD_FUZZ_SEED")


def fuzz_settings(n: int):
    """The hypothesis settings of a fuzz test of ``n`` examples (see SCALE, SEED)."""
    s = settings(max_examples=max(1, int(n * SCALE)), **{**FUZZ, "derandomize": SEED is None})
    if SEED is None:
        return s
    from hypothesis import seed

    return lambda f: seed(int(SEED))(s(f))


def event(text: str) -> None:
    """hypothesis' ``event`` (the statistics of ``--hypothesis-show-statistics``), outside a test a no-op."""
    if currently_in_test_context():
        _event(text)


# ------------------------------------------------------------------------------------------ calling
class TooCostly(Exception):
    """A generated case that would start long work (the case is skipped, never run)."""


class NotRefusedUpFront(AssertionError):
    """A case that must be refused before any work reached the DEM or a march."""


@dataclass
class Outcome:
    argv: list
    code: int | None
    out: str
    err: str
    usage: bool  # argparse's SystemExit
    warned: list = field(default_factory=list)
    skipped: str | None = None  # TooCostly: why
    note: str = ""  # what the case is, beyond argv (the mutated file)
    known: tuple = ()  # KNOWN_OUTCOMES


#: the findings not fixed (in files this tier's fixes may not touch): ``(what, predicate(exc))`` for an
#: exception escaping ``main``, ``(what, predicate(outcome))`` for an outcome; a case matching one is
#: counted (a hypothesis event, ``--hypothesis-show-statistics``), not failed. Each is reported with its
#: reproducer in docs/house.md, "The fuzz tier".
def _innermost(exc: BaseException) -> tuple[str, str]:
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    return (Path(tb.tb_frame.f_code.co_filename).as_posix(), tb.tb_frame.f_code.co_name) if tb else ("", "")


KNOWN_EXCEPTIONS: list = []  # none left: Fidelity.load and ControllerSettings refuse their bad values now
KNOWN_OUTCOMES = [
    ("sim/parameters.py INPUT_SCHEMA: an input of absurd magnitude (1e308, 1e-308, 1e20) inside a range open "
     "to inf is taken, and refused by a derived quantity's check that names no input key (segment EI = inf)",
     lambda o, why: why.startswith("the message names none") and o.code == 2
     and o.note.split(":")[0] in ("inputs.toml", "assumed.toml", "calibrated.toml")
     and any(t in o.note for t in ("e+308", "e-308", "e+20", "e-324", "100000000000000000000"))),
]


def call(capsys, argv: list[str], note: str = "") -> Outcome:
    """``main(argv)`` in this process; stdout and stderr from ``capsys`` (emptied first); ``note``
    says what the case is beyond ``argv`` (shown when it fails)."""
    capsys.readouterr()
    usage, skipped = False, None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:
            code, usage = exc.code, True
        except TooCostly as exc:
            code, skipped = None, str(exc)
        except BaseException as exc:  # the finding itself: fails the test with its traceback
            known = [what for what, pred in KNOWN_EXCEPTIONS if pred(exc)]
            if known:
                capsys.readouterr()
                event(f"known, not fixed: {known[0]}")
                return Outcome(list(argv), None, "", "", False, skipped="known", note=note)
            if not COLLECT or isinstance(exc, KeyboardInterrupt):
                raise
            out, err = capsys.readouterr()
            import traceback
            o = Outcome(list(argv), None, out, err + "".join(traceback.format_exception(exc)), False, note=note)
            _fail(o, f"an exception escaped main: {type(exc).__name__}: {exc}"[:300])
            o.skipped = "collected"
            return o
    out, err = capsys.readouterr()
    event(f"exit {code}" + (" (argparse)" if usage else "") + (" (skipped: too costly)" if skipped else ""))
    warned = [f"{w.category.__name__}: {w.message} ({'/'.join(Path(w.filename).parts[-2:])}:{w.lineno})" for w in caught]
    return Outcome(list(argv), code, out, err, usage, warned, skipped, note)


@contextlib.contextmanager
def no_long_work(refused_up_front: bool = False):
    """While active: a DEM settle or DEM state, or a march above :data:`MARCH_BUDGET` macro steps,
    raises :class:`TooCostly`; with ``refused_up_front`` any DEM work or march fails the test
    (:class:`NotRefusedUpFront`): the case had to be refused before it."""
    import tmpd.sim.coupled as coupled
    import tmpd.sim.dem.initial as initial
    import tmpd.sim.dem.shake as shake
    from tmpd.sim.dem import DemState

    monkeypatch = pytest.MonkeyPatch()

    def stop(what):
        def f(*a, **k):
            if refused_up_front:
                raise NotRefusedUpFront(f"{what}: the case was not refused before any work")
            raise TooCostly(what)
        return f

    for mod in (coupled, initial, shake):
        if hasattr(mod, "settle"):
            monkeypatch.setattr(mod, "settle", stop("a DEM settle"))
    monkeypatch.setattr(DemState, "create", staticmethod(stop("a DEM state")))
    orig_init = coupled._Marcher.__init__

    def guarded_init(self, scene, *a, **k):
        if refused_up_front:
            raise NotRefusedUpFront(f"a {scene.config} march (particles {scene.particles}): "
                                    "the case was not refused before any work")
        if scene.uses_dem:
            raise TooCostly("a DEM march")
        fid, f = scene.fidelity, scene.excitation.frequency
        cap = getattr(guarded_init, "cap", None)
        if fid.steps_per_cycle * (cap if cap is not None else fid.duration_cap) * f > MARCH_BUDGET:
            raise TooCostly(f"a march of {fid.steps_per_cycle} steps per cycle over "
                            f"{cap if cap is not None else fid.duration_cap} s at {f:g} Hz")
        orig_init(self, scene, *a, **k)

    orig_run = coupled.Scene.run

    def guarded_run(self, duration=None, *a, **k):
        guarded_init.cap = duration if isinstance(duration, (int, float)) and math.isfinite(duration) else None
        return orig_run(self, duration, *a, **k)

    from tmpd.sim.beam import SegmentedBeam
    import tmpd.sim.fe as fe

    orig_modes, orig_assemble = SegmentedBeam.modes, fe.assemble

    def guarded_modes(self, n_modes=4):
        if isinstance(n_modes, int) and n_modes > MODES_BUDGET:
            raise TooCostly(f"an exact modal analysis of {n_modes} modes")
        return orig_modes(self, n_modes)

    def guarded_assemble(beam, elements_per_segment=40):
        if isinstance(elements_per_segment, int) and elements_per_segment > ELEMENTS_BUDGET:
            raise TooCostly(f"an FE model of {elements_per_segment} elements per segment")
        return orig_assemble(beam, elements_per_segment)

    monkeypatch.setattr(SegmentedBeam, "modes", guarded_modes)
    monkeypatch.setattr(fe, "assemble", guarded_assemble)
    monkeypatch.setattr(coupled._Marcher, "__init__", guarded_init)
    monkeypatch.setattr(coupled.Scene, "run", guarded_run)
    try:
        yield
    finally:
        monkeypatch.undo()


# ------------------------------------------------------------------------------------------ judging
def _fail(o: Outcome, why: str) -> None:
    for what, pred in o.known:
        if pred(o, why):
            event(f"known, not fixed: {what}"[:120])
            return
    if COLLECT:
        with open(COLLECT, "a") as fh:
            fh.write(json.dumps({"why": why, "argv": o.argv, "code": o.code, "err": o.err[-3000:],
                                 "out": o.out[:500], "warned": o.warned, "note": o.note}, default=str) + "\n")
        return
    raise AssertionError(f"{why}\n  argv: {o.argv!r}\n  exit: {o.code}\n  stderr: {o.err!r}\n"
                         f"  stdout: {o.out[:800]!r}\n  warnings: {o.warned}" + (f"\n  case: {o.note}" if o.note else ""))


def names_one(text: str, names) -> bool:
    """Whether ``text`` names one of ``names`` (case-insensitive; ``-`` and ``_`` alike)."""
    t = text.lower().replace("_", "-")
    return any(n and one_line(n).lower().replace("_", "-") in t for n in names)


def judge(o: Outcome, command: str, names=(), json_out: bool = False, allow_1: bool = False,
          validity_1: bool = False, result=None, known=tuple(KNOWN_OUTCOMES)) -> None:
    """Assert the console's contract on ``o`` (module docstring); ``names``: what an error may name;
    ``validity_1``: an exit 1 is a result outside the model's validity (run, shake); ``result(doc, code)``:
    what is wrong with a parsed ``--json`` result (None: nothing); ``known``: ``(name, predicate(o, why))``
    of the findings not fixed (docs/house.md, "The fuzz tier", gives each one's reproducer): a case
    matching one is counted (hypothesis event), not failed."""
    o.known = tuple(known)
    if o.skipped is not None:
        return
    both = o.out + o.err
    if "Traceback" in both:
        return _fail(o, "a traceback")
    if o.warned:
        return _fail(o, "a Python warning reached the user (an extra stderr line)")
    lines = [ln for ln in o.err.splitlines() if ln.strip()]
    if o.usage:
        if o.code != 2:
            return _fail(o, f"argparse exit {o.code!r}, expected 2")
        if not lines or not lines[-1].startswith(f"tmpd {command}: error: ") and not lines[-1].startswith("tmpd: error: "):
            return _fail(o, "argparse error without its 'tmpd X: error:' line")
        return None
    if not isinstance(o.code, int) or isinstance(o.code, bool):
        return _fail(o, f"main returned {o.code!r}, not an int exit code")
    if o.code == 0:
        if lines:
            return _fail(o, "exit 0 with text on stderr")
        if json_out:
            try:
                doc = json.loads(o.out)
            except ValueError as exc:
                return _fail(o, f"exit 0 but --json output does not parse: {exc}")
            if isinstance(doc, dict) and "validity" in doc and doc["validity"] != "ok":
                return _fail(o, f"exit 0 with validity {doc['validity']!r}")
            if result is not None and (why := result(doc, 0)):
                return _fail(o, f"exit 0 with a wrong result: {why}")
        return None
    if o.code == 1:
        if not (allow_1 or validity_1):
            return _fail(o, "exit 1 where no point, page or bound can fail")
        if validity_1:
            if not lines or not lines[0].startswith(f"tmpd {command}: outside the model's validity: "):
                return _fail(o, "exit 1 without 'outside the model's validity' on stderr")
            if len(lines) != 1:
                return _fail(o, "exit 1 with more than one stderr line")
            limit = lines[0].split("validity: ", 1)[1]
            if ":" not in limit:
                return _fail(o, "the validity does not name a limit ('<limit>: <what>')")
            if json_out:
                try:
                    doc = json.loads(o.out)
                except ValueError as exc:
                    return _fail(o, f"exit 1 but --json output does not parse: {exc}")
                if doc.get("validity") in (None, "ok") or doc["validity"] != limit:
                    return _fail(o, f"exit 1 but the JSON's validity is {doc.get('validity')!r}")
                if result is not None and (why := result(doc, 1)):
                    return _fail(o, f"exit 1 with a wrong result: {why}")
        return None
    if o.code in (2, 3):
        word = "error" if o.code == 2 else "stopped"
        if len(lines) != 1:
            return _fail(o, f"exit {o.code} with {len(lines)} stderr lines, expected one")
        if not lines[0].startswith(f"tmpd {command}: {word}: "):
            return _fail(o, f"exit {o.code} without 'tmpd {command}: {word}:'")
        if o.out.strip():
            return _fail(o, f"exit {o.code} with output on stdout")
        if names and not names_one(lines[0].split(f": {word}: ", 1)[1], names):
            return _fail(o, f"the message names none of {sorted(set(names))}")
        return None
    return _fail(o, f"exit {o.code}")


# ------------------------------------------------------------------------------------------ strategies
#: text an option's value can be: no NUL (an OS argv cannot hold one), no lone surrogates
safe_text = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12)

#: the awkward numbers, as a user would type them
SPECIAL_NUMBERS = ["0", "-0", "0.0", "nan", "-nan", "NaN", "inf", "-inf", "Infinity", "1e308", "-1e308", "1.7976931348623157e308",
                   "1e-308", "-1e-308", "5e-324", "1e999", "-1e999", "1e-999", "1_000", " 7 ", "7.", ".5", "1e3",
                   "0x10", "1,5", "", " ", "abc", "--", "१२", "99999999999999999999999999999", "-99999999999999999999999",
                   "1" * 400, "+5", "5e", "e5"]


def _weighted(good, awkward, sensible: int, out_of: int):
    """``good`` in ``sensible`` of ``out_of`` draws, else ``awkward``."""
    return st.integers(0, out_of - 1).flatmap(lambda i: good if i < sensible else awkward)


def number_text(lo: float = 1e-3, hi: float = 1e3, sensible: int = 4):
    """A number option's value: the awkward ones, any float, huge integers, plain text, and (in
    ``sensible`` of ``sensible + 4`` draws) a sensible value in ``[lo, hi]``, so that valid cases run too."""
    awkward = st.one_of(
        st.sampled_from(SPECIAL_NUMBERS),
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(min_value=-10**30, max_value=10**30).map(str),
        safe_text,
    )
    return _weighted(st.floats(min_value=lo, max_value=hi).map(lambda x: f"{x:.6g}"), awkward, sensible, sensible + 4)


def int_text(lo: int = 0, hi: int = 10, sensible: int = 3):
    """An integer option's value: awkward text, floats, huge integers, and (in ``sensible`` of
    ``sensible + 3`` draws) one in ``[lo, hi]``."""
    awkward = st.one_of(
        st.sampled_from(SPECIAL_NUMBERS + ["1.5", "2.0", "-1", "0", "1e2", str(2**63), str(-2**63 - 1), str(10**400)]),
        st.integers(min_value=-10**25, max_value=10**25).map(str),
        safe_text,
    )
    return _weighted(st.integers(min_value=lo, max_value=hi).map(str), awkward, sensible, sensible + 3)
