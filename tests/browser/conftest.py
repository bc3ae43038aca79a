"""Real-browser fixtures: a ``panel serve`` of the dashboard and a headless Chromium.

The server runs ``app/main.py`` on a free localhost port with ``--warm`` (numba
compiled before the first page). Chromium is Debian's ``/usr/bin/chromium``
when present, else Playwright's own. Each test gets a fresh browser context
(separate session); console errors and page errors are collected and checked.
"""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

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


def wait_http(url: str, proc: subprocess.Popen, timeout: float) -> None:
    """Wait until ``url`` answers 200 (or fail with the server's output)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}:\n{proc.stdout.read()}")
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                if r.status == 200:
                    return
        except OSError:
            time.sleep(0.5)
    raise TimeoutError(f"{url} did not answer within {timeout:.0f} s")


@pytest.fixture(scope="session")
def server_url():
    """Base URL of a ``panel serve app/main.py`` started for the test session."""
    port = free_port()
    cmd = [sys.executable, "-m", "panel", "serve", str(ROOT / "app" / "main.py"), "--port", str(port),
           "--address", "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}", "--warm"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        wait_http(f"http://127.0.0.1:{port}/main", proc, STARTUP_TIMEOUT)
        yield f"http://127.0.0.1:{port}"
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()


@pytest.fixture(scope="session")
def browser():
    """Headless Chromium: the system one if installed, else Playwright's."""
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as p:
        exe = SYSTEM_CHROMIUM if os.path.exists(SYSTEM_CHROMIUM) else None
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        yield b
        b.close()


class PageErrors(list):
    """Console errors and uncaught exceptions of a page."""

    def attach(self, page) -> None:
        page.on("console", lambda m: self.append(f"console: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: self.append(f"pageerror: {e}"))


@pytest.fixture
def open_dashboard(browser, server_url):
    """``open_dashboard(query="", theme=None) -> (page, errors)``: a new session, loaded and drawn."""
    contexts = []

    def _open(query: str = "", width: int = 1680, height: int = 1050):
        ctx = browser.new_context(viewport={"width": width, "height": height})
        contexts.append(ctx)
        page = ctx.new_page()
        errors = PageErrors()
        errors.attach(page)
        page.goto(f"{server_url}/main{query}", wait_until="load")
        wait_drawn(page)
        return page, errors

    yield _open
    for ctx in contexts:
        ctx.close()


JS_SOURCE_LENGTH = """(name) => {
    const docs = (window.Bokeh && window.Bokeh.documents) || [];
    for (const doc of docs) {
        const m = doc.get_model_by_name(name);
        if (m) { const k = Object.keys(m.data)[0]; return m.data[k] ? m.data[k].length : 0; }
    }
    return -1;
}"""

JS_SOURCE_DATA = """([name, column]) => {
    for (const doc of window.Bokeh.documents) {
        const m = doc.get_model_by_name(name);
        if (m) return Array.from(m.data[column]);
    }
    return null;
}"""


def wait_drawn(page, timeout: float = 60_000) -> None:
    """Wait until the page's Bokeh document holds the dashboard's data."""
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('outputs_source') > 0", timeout=timeout)
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('regions_contours') > 0", timeout=timeout)


def source_column(page, name: str, column: str) -> list:
    """A column of the named ``ColumnDataSource`` as the page holds it."""
    return page.evaluate(JS_SOURCE_DATA, [name, column])


def badge_text(page) -> str:
    """Text of the fault-class badge."""
    return page.locator(".ftc-badge").inner_text()


def slider_value(page, label: str) -> str:
    """The value shown in the title of the slider labelled ``label``."""
    return page.locator(".bk-slider-title", has_text=label).locator(".bk-slider-value").inner_text()


def drag_slider(page, label: str, dx: float) -> None:
    """Drag the handle of the slider labelled ``label`` by ``dx`` pixels and release it."""
    handle = page.locator(".bk-input-group", has_text=label).locator(".noUi-handle").first
    handle.scroll_into_view_if_needed()
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx / 2, y, steps=3)
    page.mouse.move(x + dx, y, steps=3)
    page.mouse.up()


JS_CLICK_POINT = """([name, fx, fy]) => {
    const model = window.Bokeh.documents[0].get_model_by_name(name);
    const view = window.Bokeh.index.find_one(model);
    const r = view.el.getBoundingClientRect(), f = view.frame.bbox;
    return [r.left + f.left + fx * f.width, r.top + f.top + fy * f.height];
}"""


def click_in_figure(page, name: str, fx: float, fy: float) -> None:
    """Click the figure ``name`` at the fraction ``(fx, fy)`` of its frame (from the top left)."""
    x, y = page.evaluate(JS_CLICK_POINT, [name, fx, fy])
    page.mouse.click(x, y)


def screenshot_page(page, path: Path) -> None:
    """Screenshot of the whole dashboard: the viewport grows to the scrolled content first."""
    height = page.evaluate("Math.max(...Array.from(document.querySelectorAll('#main, #sidebar, body'))"
                           ".map(e => e.scrollHeight))")
    width = page.viewport_size["width"]
    page.set_viewport_size({"width": width, "height": int(height) + 80})
    page.mouse.move(width - 5, 5)                     # no tooltip in the picture
    page.wait_for_timeout(1500)
    page.screenshot(path=str(path))


@pytest.fixture(scope="session")
def assets_dir() -> Path:
    """Where the screenshots go (the README shows them)."""
    ASSETS.mkdir(exist_ok=True)
    return ASSETS
