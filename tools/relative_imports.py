"""Make the dashboard's own imports relative: ``from app.x import y`` -> ``from .x import y``.

The ``app/`` folder is installed as the package ``ftc_dashboard`` (pyproject.toml), so that a
wheel puts no ``app`` into site-packages; inside the package every import of its own modules
must therefore be relative. ``app/main.py`` is run as a script by ``panel serve`` and sets
``__package__`` from its folder's name before its (relative) imports.

Idempotent: run it after merging a branch that added ``from app.x import y`` lines::

    python tools/relative_imports.py          # rewrites app/**/*.py in place, prints what changed
    python tools/relative_imports.py --check  # exit status 1 if an absolute import is left
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

APP = Path(__file__).resolve().parents[1] / "app"
# "from app.views.x import y", "from app import x", "import app.x as y" at any indentation
FROM = re.compile(r"^(\s*)from app(\.[\w.]+)? import ", re.M)
IMPORT = re.compile(r"^(\s*)import app\.([\w.]+) as (\w+)\s*$", re.M)


def relative(module: str, depth: int) -> str:
    """``module`` (``"views.x"``, ``""`` for the package) relative to a file ``depth`` folders below app/."""
    return "." * (depth + 1) + module


def convert(text: str, depth: int) -> str:
    """``text`` of a module ``depth`` folders below ``app/`` with its ``app`` imports made relative."""
    text = FROM.sub(lambda m: f"{m[1]}from {relative((m[2] or '')[1:], depth)} import ", text)
    return IMPORT.sub(lambda m: f"{m[1]}from {relative(m[2].rpartition('.')[0], depth)} import "
                                f"{m[2].rpartition('.')[2]} as {m[3]}", text)


def main(argv: list[str]) -> int:
    """Rewrite (or, with ``--check``, only list) the modules of ``app/`` with absolute ``app`` imports."""
    changed = []
    for path in sorted(APP.rglob("*.py")):
        text = path.read_text()
        new = convert(text, len(path.relative_to(APP).parts) - 1)
        if new != text:
            changed.append(path.relative_to(APP.parent))
            if "--check" not in argv:
                path.write_text(new)
    for path in changed:
        print(("absolute import of app in " if "--check" in argv else "made relative: ") + str(path))
    return 1 if changed and "--check" in argv else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
