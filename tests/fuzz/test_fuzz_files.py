"""Fuzz tier: the files the console reads, mutated by hypothesis, each case judged by the console's
contract (fuzz_helpers.judge).

* campaign files: ``tmpd campaign FILE --dry-run --out TMP`` over mutations of every file of
  data/campaigns/ (first cut down to one point a file, so that a dry run validates in milliseconds):
  a value replaced by one of another type, a key deleted, an unknown key added, sweep values
  duplicated, huge ranges; or the bytes themselves: binary garbage, invalid UTF-8, text cut short;
* data files: data/*.toml copied to a temporary folder (``$TMPD_DATA_DIR``), one entry mutated (a
  value of the wrong type, unit or range, a field or the entry missing, an unknown field, garbage
  bytes), then ``tmpd run`` (closed form), ``tmpd modes`` and ``tmpd shake`` (refused by its
  duration);
* result folders: ``tmpd report`` on folders of small campaign tables damaged on disk (cut short,
  garbage, columns dropped or of another type, a provenance record of garbage), and the loader
  beneath it (analysis.results.load_results_dirs) on many more.
"""
from __future__ import annotations

import copy
import datetime as dt
import itertools
import json
import math
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
from hypothesis import given
from hypothesis import strategies as st

from fuzz_helpers import CAMPAIGNS, DATA, TooCostly, call, event, fuzz_settings, judge, no_long_work, safe_text

_counter = itertools.count()


def fresh(root: Path, what: str) -> Path:
    """A new empty folder under ``root`` (the examples of one test share its tmp_path)."""
    p = root / f"{what}{next(_counter)}"
    p.mkdir(parents=True)
    return p


# ------------------------------------------------------------------------------------------ TOML text
def _string(s: str) -> str:
    """A TOML basic string (control characters and DEL escaped; astral characters kept, not as JSON's
    surrogate pairs)."""
    body = "".join(f"\\u{ord(c):04x}" if ord(c) < 0x20 or ord(c) == 0x7F else "\\\\" if c == "\\" else '\\"'
                   if c == '"' else c for c in s)
    return f'"{body}"'


def _key(k: str) -> str:
    return k if k and all(c.isascii() and (c.isalnum() or c in "_-") for c in k) else _string(k)


def toml_value(v) -> str:
    """``v`` as a TOML value (inline tables and arrays; floats with nan/inf; datetimes as TOML's)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (dt.datetime, dt.date, dt.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_text(doc: dict) -> str:
    """A document of top-level tables (each a ``[section]`` of ``key = value`` lines) and values."""
    lines = [f"{_key(k)} = {toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{_key(k)}]")
            lines += [f"{_key(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


#: any TOML value, of every type (the mutations' replacements)
toml_scalars = st.one_of(
    st.booleans(), st.integers(min_value=-2**63, max_value=2**63 - 1), st.integers(),
    st.floats(allow_nan=True, allow_infinity=True), safe_text,
    st.sampled_from([0, -1, 0.0, -0.0, 1e308, 1e-308, 5e-324, float("nan"), float("inf"), "", "nan", "1e999",
                     2**63, -2**63 - 1, 10**30]),
    st.datetimes(min_value=dt.datetime(1, 1, 1), max_value=dt.datetime(9999, 12, 31)),
    st.dates(), st.times())
toml_values = st.recursive(toml_scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.dictionaries(safe_text, inner, max_size=3)), max_leaves=6)


def type_name(v) -> str:
    return "table" if isinstance(v, dict) else "list" if isinstance(v, list) else type(v).__name__


def paths(doc, prefix=()):
    """Every (path, value) of a parsed document, tables and list items included."""
    items = doc.items() if isinstance(doc, dict) else enumerate(doc)
    for k, v in items:
        yield prefix + (k,), v
        if isinstance(v, (dict, list)):
            yield from paths(v, prefix + (k,))


def get_parent(doc, path):
    for k in path[:-1]:
        doc = doc[k]
    return doc


# ------------------------------------------------------------------------------------------ campaigns
def _one(spec):
    """A sweep entry cut down to one value (a range to its start; a list to its first item)."""
    if isinstance(spec, dict) and {"start", "stop", "step"} <= set(spec):
        return {**spec, "stop": spec["start"]}
    if isinstance(spec, list) and spec:
        return [_one(spec[0]) if isinstance(spec[0], dict) and "start" in spec[0] else spec[0]]
    return spec


def small(doc: dict) -> dict:
    """A campaign document cut down to one point (one replicate): every sweep entry, also in [quick],
    to its first value."""
    doc = copy.deepcopy(doc)
    for sweep in (doc.get("sweep", {}), doc.get("quick", {}).get("sweep", {})):
        for k in list(sweep):
            sweep[k] = _one(sweep[k])
    for camp in (doc.get("campaign", {}), doc.get("quick", {}).get("campaign", {})):
        if "replicates" in camp:
            camp["replicates"] = 1
    return doc


BASES = {p.stem: small(tomllib.loads(p.read_text())) for p in sorted(CAMPAIGNS.glob("*.toml"))}


@st.composite
def campaign_case(draw):
    """``(file bytes, names, quick)``: a cut-down real campaign file with one or two mutations; ``names``
    what an error may name (None: anything, for text cut short)."""
    name = draw(st.sampled_from(sorted(BASES)))
    doc = copy.deepcopy(BASES[name])
    names = []
    for _ in range(draw(st.sampled_from([1, 1, 1, 2]))):
        all_paths = list(paths(doc))
        kind = draw(st.sampled_from(["replace", "replace", "delete", "unknown", "duplicate", "huge", "none"]))
        if kind == "replace" and all_paths:
            path, old = draw(st.sampled_from(all_paths))
            new = draw(toml_values.filter(lambda v: type_name(v) != type_name(old)))
            if path[:2] in (("campaign", "modules"), ("campaign", "task")) and isinstance(new, str):
                new = "zz_fuzz_" + new  # never a module that exists (import has side effects)
            get_parent(doc, path)[path[-1]] = new
        elif kind == "delete" and all_paths:
            path, old = draw(st.sampled_from(all_paths))
            parent = get_parent(doc, path)
            del parent[path[-1]]
        elif kind == "unknown":
            tables = [()] + [p for p, v in paths(doc) if isinstance(v, dict)]
            path = draw(st.sampled_from(tables))
            key = draw(st.one_of(st.sampled_from(["bogus", "Level", "frequency_hz", "fidelity", "previous", "seed"]),
                                 safe_text.filter(bool)))
            parent = get_parent(doc, path + (key,))
            if key in parent:
                continue
            parent[key] = draw(toml_values)
            path = path + (key,)
        elif kind == "duplicate" and isinstance(doc.get("sweep"), dict) and doc["sweep"]:
            key = draw(st.sampled_from(sorted(doc["sweep"])))
            spec = doc["sweep"][key]
            vals = spec if isinstance(spec, list) else [spec]
            if not vals:
                continue
            v = vals[0]
            twin = float(v) if isinstance(v, int) and not isinstance(v, bool) else v
            doc["sweep"][key] = vals + [twin]
            path = ("sweep", key)
        elif kind == "huge" and isinstance(doc.get("sweep"), dict) and doc["sweep"]:
            key = draw(st.sampled_from(sorted(doc["sweep"])))
            doc["sweep"][key] = draw(st.sampled_from([
                {"start": 0, "stop": 2**62, "step": 1}, {"start": 0.0, "stop": 1e300, "step": 1e-300},
                {"start": -1e308, "stop": 1e308, "step": 1e-308}, {"start": 1.0, "stop": 2.0, "step": 1e-7},
                {"start": 0, "stop": 10**7, "step": 1}, [{"start": 0, "stop": 600000, "step": 1}] * 2,
                {"start": 1.0, "stop": 2.0, "step": 5e-324}, {"start": 1.0, "stop": 0.5, "step": 0.1},
                {"start": 1.0, "stop": 2.0, "step": 0.0}, {"start": 1.0, "stop": 2.0, "step": -0.1}]))
            path = ("sweep", key)
        else:
            continue
        names += [str(k) for k in path if not isinstance(k, int)]
        if kind in ("replace", "delete"):  # what the old value held may now be missing: may be named
            names += [str(p[-1]) for p, _ in paths(old) if not isinstance(p[-1], int)] if isinstance(old, (dict, list)) else []
    text = toml_text(doc).encode()
    corrupt = draw(st.sampled_from(["none"] * 6 + ["garbage", "utf8", "cut", "flip"]))
    if corrupt == "garbage":
        text = draw(st.binary(min_size=0, max_size=300))
        names = None  # bytes can be valid TOML (none, blanks): anything may be named
    elif corrupt == "utf8":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.sampled_from([b"\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\x80\x80"])) + text[at:]
        names = ["campaign file"]
    elif corrupt in ("cut", "flip"):
        at = draw(st.integers(0, len(text)))
        text = text[:at] if corrupt == "cut" else text[:at] + draw(st.binary(min_size=1, max_size=4)) + text[at + 1:]
        names = None
    return name, text, names, draw(st.booleans())


def _cheap(path: Path, quick: bool) -> None:
    """Raise TooCostly for a file that loads with more points than a dry run validates in a moment."""
    from tmpd.rig.campaign.spec import load_campaign

    try:
        camp = load_campaign(path, quick=quick)
    except Exception:  # noqa: BLE001 - the console's run shows what it is
        return
    limit = 20_000 if camp.kind.name.startswith("sdof") else 8
    if camp.n_points() > limit:
        raise TooCostly(f"{camp.n_points()} points to validate")


@fuzz_settings(500)
@given(case=campaign_case())
def test_campaign_files_dry_run(case, tmp_path, capsys):
    name, text, names, quick = case
    d = fresh(tmp_path, "camp")
    f = d / f"{name}.toml"
    f.write_bytes(text)
    argv = ["campaign", str(f), "--dry-run", "--out", str(d / "out")] + (["--quick"] if quick else [])
    try:
        _cheap(f, quick)
    except TooCostly as exc:
        event(f"skipped: {exc}"[:40])
        return
    with no_long_work():  # a fill_ratio point's bed height needs a settled bed: skipped
        o = call(capsys, argv, note=repr(text[:3000]))
    judge(o, "campaign", names or (), json_out=False)
    if o.code == 0:  # a dry run that passes names its points and ran none
        assert "points valid" in o.out and "to run" in o.out, o.out


# ------------------------------------------------------------------------------------------ data files
#: the data files each command reads (fidelity.toml and validity.toml by run; paper_results.toml by
#: modes; dem_numerics.toml by shake)
DATA_FILES = {"inputs.toml": ("run", "modes", "shake"), "assumed.toml": ("run", "modes", "shake"),
              "calibrated.toml": ("run", "modes"), "fidelity.toml": ("run",), "validity.toml": ("run", "shake"),
              "paper_results.toml": ("modes",), "dem_numerics.toml": ("shake",)}
COMMANDS = {
    "run": [["run", "--config=baseline", "--force=0.11", "--freq=7.14", "--json"],
            ["run", "--config=absorber", "--base-accel=0.3", "--freq=5.6", "--json"],
            ["run", "--config=tmpd", "--particles=glued", "--force=0.11", "--freq=5.7", "--json"]],
    "modes": [["modes", "--modes=2", "--elements=4", "--json"]],
    "shake": [["shake", "--freq=10", "--accel=1", "--duration=1e300", "--json"]],
}
ENTRY_FIELDS = ("value", "unit", "min", "max", "source", "reason", "applies")
UNITS = ["m", "mm", "kg", "g", "Pa", "GPa", "kg/m^3", "1", "%", "N/m^2", "m/s^2", "Hz", "s", "N", "J", "kg*m^2",
         "g*mm^2", "N*m/rad", "choice", "-", "", "furlong", "MM", "m/s"]


def entries(doc):
    """Every (dotted key, table) of a data file that holds a ``value``, and the other tables."""
    out = []
    for p, v in paths(doc):
        if isinstance(v, dict) and all(not isinstance(k, int) for k in p):
            out.append((p, v))
    return out


@st.composite
def data_case(draw):
    """``(file, bytes, command argv, names)``: one data file with one entry mutated."""
    fname = draw(st.sampled_from(sorted(DATA_FILES)))
    raw = (DATA / fname).read_bytes()
    doc = tomllib.loads(raw.decode())
    command = draw(st.sampled_from(DATA_FILES[fname]))
    argv = draw(st.sampled_from(COMMANDS[command]))
    names = [fname]
    what = ""
    corrupt = draw(st.sampled_from(["entry"] * 8 + ["garbage", "utf8", "cut"]))
    if corrupt == "entry":
        tables = entries(doc)
        path, tab = draw(st.sampled_from(tables))
        names += [".".join(path), path[-1]]
        kind = draw(st.sampled_from(["value", "value", "value", "unit", "range", "drop_field", "drop_entry",
                                     "unknown_field", "not_a_table"]))
        parent = get_parent(doc, path)
        if kind == "value" and tab:
            field = draw(st.sampled_from(sorted(tab)))
            tab[field] = draw(toml_values.filter(lambda v: type_name(v) != type_name(tab[field])))
            names.append(field)
        elif kind == "unit":
            tab["unit"] = draw(st.one_of(st.sampled_from(UNITS), safe_text))
            names.append("unit")
        elif kind == "range" and "value" in tab:
            old = tab["value"]
            new = draw(st.sampled_from([0, -1, 0.0, -1e-9, 1e308, -1e308, float("nan"), float("inf"), 1e-308,
                                        10**20, 1.5, 0.74, 0.75, 2]))
            tab["value"] = [new] * len(old) if isinstance(old, list) else new
            names.append("value")
        elif kind == "drop_field" and tab:
            field = draw(st.sampled_from(sorted(tab)))
            del tab[field]
            names.append(field)
        elif kind == "drop_entry":
            del parent[path[-1]]
            names.append("missing")
        elif kind == "unknown_field":
            tab[draw(st.one_of(st.sampled_from(["bogus", "Value", "units"]), safe_text.filter(bool)))] = draw(toml_values)
        elif kind == "not_a_table":
            parent[path[-1]] = draw(toml_scalars)
        text = toml_text_nested(doc).encode()
        what = f"{kind} of {'.'.join(path)}: " + repr(get_parent(doc, path).get(path[-1], "<deleted>"))[:300]
    elif corrupt == "garbage":
        text = draw(st.binary(max_size=200))
        names = None  # bytes can be valid TOML (none, blanks): anything may be named
    elif corrupt == "utf8":
        at = draw(st.integers(0, len(raw)))
        text = raw[:at] + b"\xff\xfe" + raw[at:]
        names += ["UTF-8"]
    else:
        text = raw[: draw(st.integers(0, len(raw)))]
        names = None  # a cut can leave a valid file without some keys: anything may be named
    what = what or f"{corrupt}: {text[-80:]!r}"
    if names is not None and argv[0] == "shake":
        names.append("duration")  # the command's own refusal, where the mutation changed nothing that matters
    return fname, text, argv, names, what


def toml_text_nested(doc: dict, prefix: str = "") -> str:
    """A data file's document as TOML (nested tables as ``[a.b]`` headers)."""
    out = "".join(f"{_key(k)} = {toml_value(v)}\n" for k, v in doc.items() if not isinstance(v, dict))
    for k, v in doc.items():
        if isinstance(v, dict):
            name = prefix + _key(k)
            out += f"[{name}]\n" + toml_text_nested(v, name + ".")
    return out


@fuzz_settings(300)
@given(case=data_case())
def test_data_files(case, tmp_path, capsys, monkeypatch):
    fname, text, argv, names, what = case
    d = fresh(tmp_path, "data")
    for p in DATA.glob("*.toml"):
        shutil.copy(p, d / p.name)
    (d / fname).write_bytes(text)
    monkeypatch.setenv("TMPD_DATA_DIR", str(d))
    with no_long_work():
        o = call(capsys, argv, note=f"{fname}: {what}")
    judge(o, argv[0], names or (), json_out=True, validity_1=True)


def test_data_file_writer_round_trips():
    """The fuzz's TOML writer gives back every data and campaign file as parsed (its mutations are
    of the documents, never of the writer)."""
    for p in sorted(DATA.glob("*.toml")):
        doc = tomllib.loads(p.read_text())
        assert tomllib.loads(toml_text_nested(doc)) == doc, p.name
    for name, doc in BASES.items():
        assert tomllib.loads(toml_text(doc)) == doc, name


# ------------------------------------------------------------------------------------------ result folders
def _record(campaign: str, table: str, n: int) -> dict:
    from tmpd.analysis.results import PROVENANCE_FORMAT
    from tmpd.sim.provenance import model_digest

    return {"format": PROVENANCE_FORMAT, "campaign": campaign, "table": table, "quick": False, "points_total": n,
            "points_ok": n, "complete": True, "points_sha256": "0" * 64, "context": {**model_digest(), "task": "0" * 16},
            "written_utc": "2025-01-01T00:00:00+00:00"}


def _tables() -> dict[str, pd.DataFrame]:
    """Small stand-ins of the replica's tables (the columns analysis.results.REQUIRED names)."""
    f = np.linspace(4.0, 12.0, 17)
    fig10 = pd.DataFrame([{"key": f"k{c}{x}", "config": c, "frequency": x, "amplitude": 1e-3 / (1 + (x - 7) ** 2),
                           "validity": "ok"} for c in ("baseline", "pd", "absorber", "tmpd") for x in f])
    peaks = []
    for c, mode in (("baseline", 1), ("pd", 1), ("absorber", 1), ("absorber", 2), ("tmpd", 1), ("tmpd", 2)):
        for lv in (0.05, 0.11, 0.24):
            peaks.append({"key": f"k{c}{mode}{lv}", "config": c, "level": lv, "band": json.dumps({"mode": mode}),
                          "mode": mode, "peak_amplitude": 1e-3 * lv, "peak_frequency": 5.0 + mode,
                          "work_external": 0.01 * lv, "energy_primary": 0.005 * lv, "validity": "ok"})
    fig11 = pd.DataFrame(peaks).drop(columns=["band"])
    fig15 = pd.DataFrame([{**r, "config": "tmpd", "fill_ratio": fr} for r in peaks if r["config"] == "tmpd"
                          for fr in (0.3, 0.5, 0.8)]).drop(columns=["band"])
    fig15["key"] = [f"k{i}" for i in range(len(fig15))]
    sec3 = pd.DataFrame([{"key": f"k{c}{lv}{b}", "config": c, "level": lv, "base": b, "frequency": x, "measured": True,
                          "rms_accel_abs": lv * (1 + 5 / (1 + (x - 6.5) ** 2)), "control_error": 0.0, "run_wall_s": 1.0}
                         for c in ("baseline", "pd", "absorber", "tmpd") for lv in (0.15, 0.3) for b in ("rig", "ideal")
                         for x in f[::4]])
    return {"fig10": fig10, "fig11": fig11, "fig15": fig15, "sec3": sec3}


TABLES = _tables()


def _write(frame: pd.DataFrame, path: Path, record) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    if record is not None:
        raw = record if isinstance(record, bytes) else json.dumps(record).encode()
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), b"tmpd": raw})
    pq.write_table(table, path)


@st.composite
def damaged_table(draw, name: str):
    """``(frame or None, record, bytes edit)`` for campaign ``name``: its table with one thing wrong."""
    frame = TABLES[name].copy()
    record = _record(name, name, len(frame))
    kind = draw(st.sampled_from(["cut", "garbage", "flip", "drop_column", "retype", "nan", "empty", "record",
                                 "record_field", "validity", "fine"]))
    edit = None
    if kind == "cut":
        edit = ("cut", draw(st.floats(0, 1)))
    elif kind == "garbage":
        edit = ("garbage", draw(st.binary(max_size=400)))
    elif kind == "flip":
        edit = ("flip", draw(st.floats(0, 1)), draw(st.binary(min_size=1, max_size=8)))
    elif kind == "drop_column":
        frame = frame.drop(columns=[draw(st.sampled_from(sorted(frame.columns)))])
    elif kind == "retype":
        col = draw(st.sampled_from(sorted(frame.columns)))
        frame[col] = draw(st.sampled_from([["x"] * len(frame), [None] * len(frame), [True] * len(frame),
                                           list(range(len(frame))), [1e308] * len(frame), [-1.0] * len(frame)]))
    elif kind == "nan":
        col = draw(st.sampled_from([c for c in frame.columns if frame[c].dtype.kind == "f"]))
        frame.loc[frame.index[:: draw(st.integers(1, 5))], col] = draw(st.sampled_from([np.nan, np.inf, -np.inf, 0.0]))
    elif kind == "empty":
        frame = frame.iloc[:0]
    elif kind == "record":
        record = draw(st.one_of(st.binary(max_size=50), toml_values.map(lambda v: json.dumps(v, default=str).encode())))
    elif kind == "record_field":
        k = draw(st.sampled_from(sorted(record)))
        record[k] = draw(toml_values.map(lambda v: json.loads(json.dumps(v, default=str))))
    elif kind == "validity" and "validity" in frame.columns:
        frame.loc[frame.index[0], "validity"] = draw(st.one_of(safe_text, st.just("small_deflection: huge")))
    return kind, frame, record, edit


def _store(root: Path, name: str, case) -> None:
    kind, frame, record, edit = case
    path = root / name / f"{name}.parquet"
    _write(frame, path, record)
    if edit is not None:
        data = path.read_bytes()
        if edit[0] == "cut":
            data = data[: int(edit[1] * len(data))]
        elif edit[0] == "garbage":
            data = edit[1]
        else:
            at = int(edit[1] * (len(data) - 1))
            data = data[:at] + edit[2] + data[at + len(edit[2]):]
        path.write_bytes(data)


@st.composite
def result_folder(draw):
    names = draw(st.lists(st.sampled_from(sorted(TABLES)), min_size=1, max_size=4, unique=True))
    return {n: draw(damaged_table(n)) for n in names}


@fuzz_settings(150)
@given(folder=result_folder())
def test_results_loader(folder, tmp_path):
    """analysis.results.load_results_dirs on damaged tables: never an exception; a table is usable
    (its flags made), unusable (failed, with why naming its file) or empty (missing, saying so)."""
    from tmpd.analysis.results import load_results_dirs

    root = fresh(tmp_path, "res")
    for name, case in folder.items():
        _store(root, name, case)
    rs = load_results_dirs([root])
    for name, (kind, *_rest) in folder.items():
        event(f"{kind}: {'failed' if name in rs.failed else 'missing' if name in rs.missing else 'usable'}")
        if name in rs.failed:
            assert f"{name}.parquet" in rs.failed[name].why, rs.failed[name]
        elif name in rs.missing:
            assert f"{name}.parquet" in rs.missing[name] or "no table" in rs.missing[name]
        else:
            t = rs.get(name)
            assert t is not None
            if kind in ("record", "record_field"):
                assert t.flags or t.provenance is not None  # a record that does not parse is flagged
            if kind == "validity" and "validity" in t.frame.columns:
                assert any(f.kind == "validity" for f in t.flags) or t.frame["validity"].iloc[0] in ("", "ok")


@fuzz_settings(2)
@given(folder=result_folder())
def test_report_on_damaged_results(folder, tmp_path, capsys):
    """``tmpd report RESULTS -o PDF --json`` on damaged tables (about 12 s a case: two cases): exit 0 or
    1, the JSON parses, every damaged table that is not usable is named on stderr and in the JSON."""
    root = fresh(tmp_path, "rep")
    for name, case in folder.items():
        _store(root, name, case)
    pdf = root / "r.pdf"
    o = call(capsys, ["report", str(root), "-o", str(pdf), "--json"])
    judge(o, "report", json_out=False, allow_1=True)
    assert o.code in (0, 1)
    doc = json.loads(o.out)
    assert pdf.is_file() and doc["page_count"] == len(doc["pages"])
    lines = [ln for ln in o.err.splitlines() if ln.strip()]
    assert all(ln.startswith("tmpd report: ") for ln in lines), lines
    assert (o.code == 1) == bool(doc["problems"]) == bool(lines)
    for name in doc["failed"]:
        assert any(name in ln for ln in lines), (name, lines)
