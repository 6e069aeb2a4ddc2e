"""The report's pages draw what they are handed: ``analysis/figures`` imports nothing from the report's
modules (nor from the lab or the physics) and reads no file, and the report's modules import one way
(report -> derived -> results; report -> figures), each at the top of its module."""
from __future__ import annotations

import ast
from pathlib import Path

import tmpd.analysis

ANALYSIS = Path(tmpd.analysis.__file__).resolve().parent
FIGURES = sorted((ANALYSIS / "figures").glob("*.py"))
#: what a figures module may import: the standard library's few, numpy, matplotlib, its own package
ALLOWED = ("__future__", "contextlib", "math", "textwrap", "traceback", "dataclasses", "pathlib", "typing",
           "numpy", "matplotlib", "tmpd.analysis.figures")
#: calls that read files or look at folders
READS = {"open", "read_text", "read_bytes", "read_csv", "read_parquet", "read_json", "load", "loads", "glob",
         "rglob", "iterdir", "is_file", "is_dir", "exists", "stat", "listdir", "scandir", "walk"}


def _imports(tree: ast.AST) -> list[tuple[str, ast.AST]]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            out.append(("." * node.level + (node.module or ""), node))
    return out


def _allowed(name: str) -> bool:
    return any(name == a or name.startswith(a + ".") for a in ALLOWED)


def test_figures_import_only_drawing_modules():
    assert FIGURES
    for path in FIGURES:
        bad = [name for name, _ in _imports(ast.parse(path.read_text())) if not _allowed(name)]
        assert bad == [], f"{path.name} imports {bad}"


def test_figures_read_no_file():
    for path in FIGURES:
        tree = ast.parse(path.read_text())
        calls = []
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else None
                if name in READS:
                    calls.append(f"{name} (line {node.lineno})")
        assert calls == [], f"{path.name} calls {calls}"


def test_report_modules_import_one_way_at_the_top():
    layers = {"results": set(), "derived": {"results"}, "report": {"derived", "results", "figures"}}
    for mod, may in layers.items():
        tree = ast.parse((ANALYSIS / f"{mod}.py").read_text())
        top = {id(n) for n in tree.body}
        for name, node in _imports(tree):
            assert id(node) in top, f"analysis/{mod}.py imports {name} inside a function (line {node.lineno})"
            parts = name.split(".")
            if parts[0] == "analysis" and len(parts) > 1 and parts[1] in layers | {"figures": None}:
                assert parts[1] in may, f"analysis/{mod}.py imports {name}"
    for path in FIGURES:
        tree = ast.parse(path.read_text())
        top = {id(n) for n in tree.body}
        for name, node in _imports(tree):
            assert id(node) in top, f"{path.name} imports {name} inside a function (line {node.lineno})"
