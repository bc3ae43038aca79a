"""The package's structure: no import cycle inside ftc_core, no GUI import in the library, a light import."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import ftc_core

PACKAGE = Path(ftc_core.__file__).parent


def _imports() -> dict[str, set[str]]:
    """Module -> the ftc_core modules it imports at its top level (a subpackage counts as one)."""
    graph = {}
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE).with_suffix("").parts
        name = rel[0]
        deps = graph.setdefault(name, set())
        for node in ast.parse(path.read_text()).body:
            if not (isinstance(node, ast.ImportFrom) and node.level):
                continue
            up = len(rel) - node.level              # 0: ftc_core itself, 1: inside the subpackage
            target = (node.module or "").split(".")[0] if up == 0 else rel[0]
            if target and target != name:
                deps.add(target)
    return graph


def test_no_import_cycle():
    graph = _imports()
    done, active = set(), []

    def visit(m):
        assert m not in active, " -> ".join([*active[active.index(m):], m])
        if m in done or m not in graph:
            return
        active.append(m)
        for d in graph[m]:
            visit(d)
        active.pop()
        done.add(m)

    for m in graph:
        if m != "__init__":
            visit(m)
    assert graph["simulation"] >= {"plant", "faults", "model"} and "classification" not in graph["simulation"]
    # only the users of the core: the package, the figures and the campaigns
    assert {m for m, deps in graph.items() if "run" in deps} == {"__init__", "figures", "campaign"}


def test_library_imports_no_gui():
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text())
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        assert not {m for m in names if m.split(".")[0] in ("panel", "bokeh", "holoviews")}, path


def test_import_leaves_the_heavy_optional_modules_for_later():
    # pandas (campaign tables, comparison tables) and scipy.signal (the savgol estimator) are imported
    # where they are used: a script, a notebook or a campaign worker that needs neither skips their
    # import (0.7 of 1.2 s)
    code = ("import sys, ftc_core; "
            "print(','.join(m for m in ('pandas', 'scipy.signal', 'matplotlib', 'dask') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PACKAGE.parent)
    assert out.stdout.strip() == ""
