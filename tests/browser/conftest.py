"""Real-browser fixtures: a ``panel serve`` of the dashboard and a headless Chromium.

The server runs ``app/main.py`` on a free localhost port with ``--warm`` (numba
compiled before the first page); ``classroom_server`` runs it with the options
of ``make classroom``, and ``classroom_behind_proxy`` runs ``make classroom PROCS=2``
(two processes behind HAProxy; skipped where HAProxy is not installed). Chromium is Debian's ``/usr/bin/chromium``
when present, else Playwright's own. Each test gets a fresh browser context
(separate session), opened by :func:`pagetools.open_page`; console errors and page errors are
collected and checked.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from app.serve import classroom_args, classroom_env
from playwright.sync_api import expect

from pagetools import TIMEOUT_MS, open_page

# Playwright's assertions wait 5 s by default: a bound a loaded CI machine can pass (the comparison table
# came after 3.5 s at load 19); every other wait of the suite is bounded by TIMEOUT_MS, so these are too
expect.set_options(timeout=TIMEOUT_MS)

ROOT = Path(__file__).resolve().parents[2]
ASSETS = ROOT / "assets"
SYSTEM_CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
STARTUP_TIMEOUT = 180.0


def free_port() -> int:
    """A TCP port nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_http(url: str, proc: subprocess.Popen, log: Path, timeout: float) -> None:
    """Wait until ``url`` answers 200 (or fail with the server's output)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}:\n{log.read_text()}")
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.5)
    raise TimeoutError(f"{url} did not answer within {timeout:.0f} s")


def stop(proc: subprocess.Popen, timeout: float = 15) -> None:
    """Terminate ``proc`` (if it still runs), killed if it has not ended ``timeout`` s later."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()


@contextlib.contextmanager
def panel_serve(args: list[str], port: int, log: Path, env: dict[str, str] | None = None):
    """Run ``panel serve *args`` (listening on 127.0.0.1:``port``, output to the file ``log``, never a
    pipe that nobody reads: a full pipe would block the server) until the block ends."""
    cmd = [sys.executable, "-m", "panel", "serve", *args]
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, text=True,
                                env={**(env or os.environ), "PYTHONUNBUFFERED": "1"})
    try:
        # a static file, not /main: a probe that opened a session would compute a page nobody reads
        wait_http(f"http://127.0.0.1:{port}/static/js/bokeh.min.js", proc, log, STARTUP_TIMEOUT)
        yield f"http://127.0.0.1:{port}"
    finally:
        stop(proc)


@pytest.fixture(scope="session")
def server_log(tmp_path_factory) -> Path:
    """The dashboard server's output."""
    return tmp_path_factory.mktemp("server") / "panel.log"


@pytest.fixture(scope="session")
def server_url(server_log):
    """Base URL of a ``panel serve app/main.py`` started for the test session."""
    port = free_port()
    with panel_serve([str(ROOT / "app" / "main.py"), "--port", str(port), "--address", "127.0.0.1",
                      "--allow-websocket-origin", f"127.0.0.1:{port}", "--warm"], port, server_log) as url:
        yield url


@pytest.fixture(scope="session")
def classroom_server(tmp_path_factory):
    """``(base URL, secret key)`` of a ``panel serve`` with the options of ``make classroom``,
    bound to 127.0.0.1."""
    port = free_port()
    env = classroom_env(os.environ)
    log = tmp_path_factory.mktemp("classroom") / "panel.log"
    with panel_serve(classroom_args("127.0.0.1", port, address="127.0.0.1"), port, log, env) as url:
        yield url, env["BOKEH_SECRET_KEY"]


@contextlib.contextmanager
def serve_behind_proxy(log: Path, pool: int):
    """Base URL of ``python -m app.serve --procs 2 --pool <pool>`` on 127.0.0.1 (two processes behind
    HAProxy, each keeping ``pool`` pages built ahead), its output in ``log``. Skips without HAProxy."""
    if shutil.which("haproxy") is None:
        pytest.skip("haproxy is not installed: tools/install-proxy.sh installs Debian's package (as root, "
                    "with apt-get; `make test` runs it); elsewhere install it with the package manager")
    port = free_port()
    cmd = [sys.executable, "-m", "app.serve", "--port", str(port), "--address", "127.0.0.1", "--procs", "2",
           "--pool", str(pool)]
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, text=True,
                                env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        wait_http(f"http://127.0.0.1:{port}/static/js/bokeh.min.js", proc, log, 2 * STARTUP_TIMEOUT)
        yield f"http://127.0.0.1:{port}"
    finally:
        stop(proc, timeout=30)            # app.serve stops its processes and HAProxy


@pytest.fixture(scope="session")
def classroom_behind_proxy(tmp_path_factory):
    """Base URL of ``python -m app.serve --procs 2`` on 127.0.0.1: two processes behind HAProxy, no
    pages built ahead (each page is built when asked for). Skipped without HAProxy."""
    with serve_behind_proxy(tmp_path_factory.mktemp("proxy") / "serve.log", pool=0) as url:
        yield url


@pytest.fixture(scope="session")
def browser():
    """Headless Chromium: the system one if installed, else Playwright's."""
    from playwright.sync_api import sync_playwright      # a missing Playwright fails, never skips

    with sync_playwright() as p:
        exe = SYSTEM_CHROMIUM if os.path.exists(SYSTEM_CHROMIUM) else None
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def open_url(browser):
    """``open_url(url, width=1680, height=1050, log=None) -> (page, errors)``: :func:`pagetools.open_page`,
    closed after the test; a page not drawn fails with the last lines of the server's ``log``."""
    pages = []

    def _open(url: str, width: int = 1680, height: int = 1050, log: Path | None = None):
        try:
            page, errors = open_page(browser, url, width, height)
        except AssertionError as exc:                     # say what the server said meanwhile
            tail = "\n".join(log.read_text().splitlines()[-30:]) if log else ""
            raise AssertionError(f"{exc}; server log:\n{tail}") from exc
        pages.append(page)
        return page, errors

    yield _open
    for page in pages:
        page.context.close()


@pytest.fixture
def open_dashboard(open_url, server_url, server_log):
    """``open_dashboard(query="", width=1680, height=1050) -> (page, errors)``: a new session of the
    test session's dashboard at ``/main{query}``, loaded and drawn."""
    return lambda query="", width=1680, height=1050: open_url(f"{server_url}/main{query}", width, height,
                                                              server_log)


@pytest.fixture(scope="session")
def assets_dir(tmp_path_factory) -> Path:
    """Where the screenshots go: ``assets/`` (shown by the README) when the environment has
    ``FTC_SCREENSHOTS=assets`` (``make screenshots``), else a temporary folder, so that a
    test run leaves the working tree as it was."""
    if os.environ.get("FTC_SCREENSHOTS") == "assets":
        ASSETS.mkdir(exist_ok=True)
        return ASSETS
    return tmp_path_factory.mktemp("screenshots")
