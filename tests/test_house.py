"""The house reads one way: console -> lab -> analysis -> physics, read from the code's own imports.

Floors, lowest first: ``sim`` (physics), ``analysis`` (pure functions over signals and stored
tables), ``rig`` (the lab), ``rig.console`` (the ``tmpd`` command).  Every import of the product
code must point to its own floor or one below, the module graph must have no circle, imports sit at
the top of modules, and only the console parses arguments or prints.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.invariant

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sim", "analysis", "rig")
#: floor of a module by its dotted name's prefix (longest prefix wins)
FLOORS = {"sim": 0, "analysis": 1, "rig": 2, "rig.console": 3}


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(p.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = p
    return out


MODULES = _modules()


def _project_name(name: str) -> str | None:
    """``name`` as a project module (the ``tmpd.`` namespace stripped), or None for another package."""
    if name.startswith("tmpd."):
        name = name[len("tmpd."):]
    return name if name.split(".")[0] in PACKAGES else None


def _resolve(module: str, node: ast.ImportFrom) -> list[str]:
    if node.level:
        base = module.split(".")
        is_pkg = MODULES[module].name == "__init__.py"
        base = base[: len(base) - node.level + (1 if is_pkg else 0)]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    target = _project_name(target)
    if target is None:
        return []
    # "from pkg import sub" imports the submodule pkg.sub when it is one
    subs = [f"{target}.{a.name}" for a in node.names if f"{target}.{a.name}" in MODULES]
    return subs or [target]


def _imports(module: str) -> list[tuple[str, int, bool]]:
    """``(target module, line, inside a function)`` for every project import of ``module``."""
    tree = ast.parse(MODULES[module].read_text())
    out = []

    def visit(node, in_func):
        for ch in ast.iter_child_nodes(node):
            f = in_func or isinstance(ch, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(ch, ast.Import):
                out.extend((t, ch.lineno, f) for a in ch.names if (t := _project_name(a.name)))
            elif isinstance(ch, ast.ImportFrom):
                out.extend((t, ch.lineno, f) for t in _resolve(module, ch))
            visit(ch, f)

    visit(tree, False)
    return out


def _floor(module: str) -> int:
    return max(v for k, v in FLOORS.items() if module == k or module.startswith(k + "."))


def _known(target: str) -> str:
    """The module a dotted import target names (an attribute import resolves to its module)."""
    while target not in MODULES and "." in target:
        target = target.rsplit(".", 1)[0]
    return target


def test_every_import_points_down():
    up = [f"{m} (floor {_floor(m)}) line {line} imports {t} (floor {_floor(t)})"
          for m in MODULES for t, line, _ in _imports(m) if _floor(_known(t)) > _floor(m)]
    assert not up, "imports that run back up:\n" + "\n".join(up)


def test_no_circle():
    graph = {m: sorted({_known(t) for t, _, _ in _imports(m)} - {m}) for m in MODULES}
    state, stack, circles = {}, [], []

    def walk(m):
        state[m] = "open"
        stack.append(m)
        for t in graph.get(m, []):
            if state.get(t) == "open":
                circles.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                walk(t)
        stack.pop()
        state[m] = "done"

    for m in graph:
        if m not in state:
            walk(m)
    # a package importing its own submodule is not a circle through its parent's __init__
    circles = [c for c in circles if not all(x.startswith(c.split(" -> ")[0]) for x in c.split(" -> "))]
    assert not circles, "circles:\n" + "\n".join(circles)


def test_imports_at_the_top():
    local = []
    for m, p in MODULES.items():
        tree = ast.parse(p.read_text())
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    local.append(f"{m} line {node.lineno}: {ast.unparse(node)}")
    assert not local, f"{len(local)} function-local imports:\n" + "\n".join(local)


@pytest.mark.parametrize("floor", ["sim", "analysis", "rig"])
def test_only_the_console_parses_and_prints(floor):
    found = []
    for m, p in MODULES.items():
        if not (m == floor or m.startswith(floor + ".")) or m.startswith("rig.console"):
            continue
        tree = ast.parse(p.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = [a.name for a in node.names] + [getattr(node, "module", None) or ""]
                if "argparse" in names:
                    found.append(f"{m} line {node.lineno}: imports argparse")
            # progress lines written to a stream the caller hands in (file=stream) are allowed in the
            # lab; a bare print to stdout is the console's
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print"
                    and (floor != "rig" or not any(k.arg == "file" for k in node.keywords))):
                found.append(f"{m} line {node.lineno}: print")
    assert not found, "\n".join(found)


def test_imports_use_the_tmpd_namespace():
    """The folders install as ``tmpd.sim``, ``tmpd.rig``, ``tmpd.analysis``: an import of a bare ``sim``
    (or ``rig``, ``analysis``) would load a second copy from the working folder, or fail elsewhere."""
    bare = []
    for p in sorted(ROOT.glob("*/**/*.py")):
        if p.relative_to(ROOT).parts[0] not in PACKAGES + ("tests",):
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module else [])
            bare += [f"{p.relative_to(ROOT)} line {node.lineno}: {n}" for n in names if n.split(".")[0] in PACKAGES]
    assert not bare, "imports outside the tmpd namespace:\n" + "\n".join(bare)
