"""The package's structure: no import cycle inside ftc_core, no GUI import in the library, a light import;
the wheel (no top-level ``app``) and its commands; the summaries results show in Jupyter."""
from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

import ftc_core

PACKAGE = Path(ftc_core.__file__).parent


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` (as :func:`ast.walk`) but the bodies of ``if TYPE_CHECKING:``."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            yield from (n for child in node.orelse for n in (child, *_runtime_nodes(child)))
            continue
        yield node
        yield from _runtime_nodes(node)


def _imports(package: Path = PACKAGE) -> dict[str, set[str]]:
    """Module -> the ftc_core modules it imports (a subpackage counts as one), at its top level or inside a
    function (an import deferred to call time is still a cycle): every ``import`` and ``from`` node, relative
    or absolute, but those under ``if TYPE_CHECKING:`` (never run)."""
    graph = {}
    for path in package.rglob("*.py"):
        rel = path.relative_to(package).with_suffix("").parts
        name = rel[0]
        deps = graph.setdefault(name, set())
        for node in _runtime_nodes(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name.split(".")[1] for a in node.names if a.name.startswith("ftc_core.")]
            elif isinstance(node, ast.ImportFrom) and node.level:
                up = len(rel) - node.level          # 0: ftc_core itself, 1: inside the subpackage
                if up > 0:
                    targets = [rel[0]]
                else:                               # "from .x import y", or "from . import x, y"
                    targets = [node.module.split(".")[0]] if node.module else [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("ftc_core."):
                targets = [node.module.split(".")[1]]
            else:
                continue
            deps.update(t for t in targets if t != name)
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


def test_the_import_graph_sees_imports_inside_functions_but_not_type_checking_ones(tmp_path):
    # issue 34: ekf.py imported recursive.py inside ekf_record (recursive.py imports ekf.py at its top level),
    # a cycle a top-level-only reading missed
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("from .b import x\n")
    (tmp_path / "b.py").write_text("def f():\n    from .a import y\n    import ftc_core.c\n")
    (tmp_path / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .a import y\n"
                                   "else:\n    from ftc_core.d import z\n")
    (tmp_path / "sub" / "e.py").write_text("from . import k\nfrom ..a import y\nfrom .. import b, c\n")
    assert _imports(tmp_path) == {"a": {"b"}, "b": {"a", "c"}, "c": {"d"}, "sub": {"a", "b", "c"}}


def test_library_imports_no_gui():
    # the one exception: ftc_core.plot and the notebook's extension it loads import HoloViews and Panel inside
    # the functions, for Jupyter
    notebook = {"plot", "notebook_extension", "_inline_style_sheets"}
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text())
        if path.name == "display.py":
            tree.body = [n for n in tree.body if not (isinstance(n, ast.FunctionDef) and n.name in notebook)]
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
        assert not {m for m in names if m.split(".")[0] in ("panel", "bokeh", "holoviews")}, path


@pytest.mark.slow
def test_import_leaves_the_heavy_optional_modules_for_later():
    # pandas (campaign tables, comparison tables) and scipy.signal (the savgol estimator) are imported
    # where they are used: a script, a notebook or a campaign worker that needs neither skips their
    # import (0.7 of 1.2 s)
    code = ("import sys, ftc_core; "
            "print(','.join(m for m in ('pandas', 'scipy.signal', 'matplotlib', 'dask', 'holoviews', 'bokeh', 'panel') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=PACKAGE.parent)
    assert out.stdout.strip() == ""


# --- the installed package (issue 21): a clean wheel, its commands, the Jupyter summaries ---------------------

ROOT = PACKAGE.parent
COMMANDS = ("ftc-dashboard", "ftc-classroom", "ftc-campaign")


def _site_packages(python: Path) -> Path:
    out = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                         capture_output=True, text=True, check=True)
    return Path(out.stdout.strip())


def test_packages_listed_are_the_folders():
    # pyproject lists the packages by hand (app/ is mapped to ftc_dashboard): a new subpackage must be added
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {".".join(p.parent.relative_to(ROOT).parts).replace("app", "ftc_dashboard", 1)
               for top in ("ftc_core", "app") for p in (ROOT / top).rglob("__init__.py")}
    assert set(config["packages"]) == folders
    assert config["package-dir"]["ftc_dashboard"] == "app"


def test_the_python_the_readme_names_is_the_one_required_and_tested():
    # issue 30: README and pyproject say one version, and it is the one this suite runs on
    required = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    lowest = re.fullmatch(r">=(\d+)\.(\d+)", required)
    claimed = re.search(r"Python (\d+)\.(\d+) or newer", (ROOT / "README.md").read_text())
    assert lowest and claimed and lowest.groups() == claimed.groups(), (required, claimed)
    assert sys.version_info[:2] >= tuple(map(int, lowest.groups()))


def test_app_imports_itself_relatively():
    # installed as ftc_dashboard, an "from app.x import y" would fail (tools/relative_imports.py fixes them)
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "relative_imports.py"), "--check"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout


@pytest.mark.slow
def test_wheel_has_no_app_package_and_its_commands_run(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
                   check=True, capture_output=True)
    (wheel,) = tmp_path.glob("flatness_ftc-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith((".dist-info", ".data"))}
    assert tops == {"ftc_core", "ftc_dashboard"}
    assert "ftc_dashboard/main.py" in names and "ftc_dashboard/views/status.py" in names
    # the licence text ships with the wheel (issue 30)
    (licence,) = [n for n in names if n.endswith(".dist-info/licenses/LICENSE")]
    text = zipfile.ZipFile(wheel).read(licence).decode()
    assert "BSD 3-Clause License" in text and "the flatness-ftc developers" in text
    entry_points = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("entry_points.txt"))).decode()
    assert all(f"{c} = " in entry_points for c in COMMANDS)

    # a fresh venv holding only the wheel; its dependencies come from this env's site-packages (a .pth line,
    # which does not run this env's editable-install hooks), so nothing is downloaded
    env = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env)], check=True)
    python = env / "bin" / "python"
    clean = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}     # the tree must not be on the path
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q", str(wheel)],
                   check=True, capture_output=True, env=clean)
    (_site_packages(python) / "deps.pth").write_text(str(_site_packages(Path(sys.executable))) + "\n")
    work = tmp_path / "elsewhere"               # not the source tree: nothing of it on sys.path
    work.mkdir()
    for command in COMMANDS:
        out = subprocess.run([str(env / "bin" / command), "--help"], cwd=work, capture_output=True, text=True,
                             env=clean)
        assert out.returncode == 0 and f"usage: {command}" in out.stdout, out.stderr
    code = ("import ftc_dashboard.dashboard, ftc_dashboard.serve, ftc_core; "
            "from pathlib import Path; import importlib.util as u; "
            "print(Path(ftc_core.__file__).parent.parent == Path(ftc_dashboard.serve.APP).parent.parent, "
            "u.find_spec('app') is None)")
    out = subprocess.run([str(python), "-c", code], cwd=work, capture_output=True, text=True, env=clean)
    assert out.stdout.split() == ["True", "True"], out.stderr


@pytest.mark.slow
def test_plot_is_one_call_and_imports_holoviews_only_then():
    code = ("import sys, ftc_core as fc; assert 'holoviews' not in sys.modules; "
            "layout = fc.plot(fc.simulate(fc.Scenario(T_end=8.0))); "
            "print(type(layout).__name__, len(layout), 'holoviews' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.split() == ["Layout", "3", "True"], out.stderr
