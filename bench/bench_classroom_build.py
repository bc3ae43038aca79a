"""bench_classroom's ``--build-phases``: where a page's server time goes, thread CPU per phase of a build."""
from __future__ import annotations

import asyncio
import collections
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from bench_classroom_client import ROOT, TREE_ENV, Student, free_port


# -- where a page's server time goes: thread CPU per phase of a build -------------------------------

COMMAND = Path(__file__).with_name("bench_classroom.py")   # the child runs the command line, in the tree measured

PHASES = (("build thread", None), ("  Dashboard()", ("app.dashboard", "Dashboard", "__init__")),
          ("  first run", ("app.state", "DashboardState", "settle_first")),
          ("  servable (Panel's get_root)", ("panel.template.base", "BaseTemplate", "servable")),
          ("pull (serialise)", ("bokeh.document.document", "Document", "to_json")),
          ("HTML", ("panel.io.server", None, "server_html_page_for_session")))
REST = "  the rest (document set-up)"


def build_phases_here(pages: int) -> dict[str, float]:
    """Thread CPU [s] per phase of a page, the mean over ``pages`` pages opened one after another
    (after one to warm up) from an in-process server of the tree on ``sys.path``; and its models."""
    import importlib

    from panel.io.application import build_single_handler_application
    from panel.io.server import get_server

    try:
        from app.classroom import BUILDER
    except ImportError:                                 # a tree from before app/classroom/ (issue 34)
        from app.compat import BUILDER

    spent: collections.Counter = collections.Counter()

    def timed(label: str, owner, name: str) -> None:
        upstream = getattr(owner, name)

        def run(*args, **kwargs):
            t0 = time.thread_time()
            try:
                return upstream(*args, **kwargs)
            finally:
                spent[label] += time.thread_time() - t0
        setattr(owner, name, run)

    for label, where in PHASES[1:]:
        module = importlib.import_module(where[0])
        timed(label, getattr(module, where[1]) if where[1] else module, where[2])
    submit = BUILDER.submit
    BUILDER.submit = lambda fn, *args: submit(_cpu, spent, fn, *args)
    port = free_port()
    app = build_single_handler_application(str(ROOT / "app" / "main.py"))
    server = get_server({"main": app}, port=port, address="127.0.0.1", start=False, show=False,
                        websocket_origin=[f"127.0.0.1:{port}"])
    models = []

    async def open_pages() -> None:
        for k in range(pages + 1):
            if k == 1:
                spent.clear()
            student = Student(stay_until=0.0)
            await student.run(f"http://127.0.0.1:{port}", 0.0, 0.0, 1.0)
            models.append(student.n_models)
            await asyncio.sleep(0.2)
    server.io_loop.run_sync(open_pages)
    mean = {label: spent[label] / pages for label, _ in PHASES}
    mean[REST] = mean["build thread"] - sum(mean[label] for label, _ in PHASES[1:4])
    return {**mean, "models": models[-1]}


def _cpu(spent: collections.Counter, fn, *args):
    """``fn(*args)``, its thread CPU added to the build thread's."""
    t0 = time.thread_time()
    try:
        return fn(*args)
    finally:
        spent["build thread"] += time.thread_time() - t0


def build_phases(before: Path | None, pages: int) -> None:
    """:func:`build_phases_here` for the tree of ``before`` (if given) and this one, each in a process
    of its own, alternating; prints both and their ratios."""
    rows = {}
    for name, tree in [("before", before)] * (before is not None) + [("after", ROOT)]:
        done = subprocess.run([sys.executable, str(COMMAND), "--build-phases-child", str(pages)], cwd=tree,
                              env={**os.environ, TREE_ENV: str(tree), "PYTHONPATH": str(tree)},
                              capture_output=True, text=True, timeout=1800, check=True)
        rows[name] = json.loads(done.stdout.strip().splitlines()[-1])
    print(f"thread CPU of one page [ms], the mean of {pages} pages opened one after another "
          f"(load average {os.getloadavg()[0]:.1f})")
    print(f"{'phase':<30} " + " ".join(f"{n:>8}" for n in rows) + ("    ratio" if len(rows) == 2 else ""))
    for label in [label for label, _ in PHASES[:4]] + [REST] + [label for label, _ in PHASES[4:]] + ["models"]:
        values = [rows[n][label] * (1 if label == "models" else 1000) for n in rows]
        ratio = f" {values[1] / values[0]:>8.2f}" if len(values) == 2 and values[0] else ""
        print(f"{label:<30} " + " ".join(f"{v:>8.0f}" for v in values) + ratio)
