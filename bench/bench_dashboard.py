"""Latency of the dashboard in a real browser, against the framework floor.

One ``panel serve`` hosts both ``app/main.py`` and ``bench/floor_app.py`` (one
throttled slider, one 20 000-point line). Headless Chromium drags a slider and
releases it, ``REPEATS`` times per page in each of ``ROUNDS`` rounds that alternate the pages (a
busier moment of the shared machine falls on every page alike); each latency runs from the
``pointerup`` of the release to the first animation frame after the last of
the page's watched models has received its new data:

* dashboard: the sources of the outputs, inputs and faults plots, the region
  contours and the status line (the tabs not shown are not built);
* floor: the one line's source;
* floor with as many plots as the dashboard's first screen (``?plots=4``): every
  line's source. What the framework and the browser alone need to redraw that
  many plots, the least the first screen can cost.

Then bursts: ``BURST`` values of the fault slider set at once (a fast drag, key
repeat), against one value set the same way, each timed until the faults plot
shows the last value (the page coalesces: only the newest is computed).

Prints the medians and their ratios, and the burst's ratio to one change. Usage:
``python bench/bench_dashboard.py [--repeats N] [--rounds R]``.
"""
from __future__ import annotations

import argparse
import os
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
SYSTEM_CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
REPEATS, ROUNDS, WARMUP = 5, 4, 3     # 4 rounds of 5 releases: 20 a page
BURST = 10
DASHBOARD_MODELS = ["outputs_source", "inputs_source", "faults_source", "regions_contours"]   # the first screen
DASHBOARD_TEXT = "ftc-status"            # the status line's HTML model, found by its content
FLOOR_MODELS = ["floor_source"]
FIRST_SCREEN_PLOTS = len(DASHBOARD_MODELS)
FLOOR_SCREEN_MODELS = FLOOR_MODELS + [f"floor_source_{k}" for k in range(1, FIRST_SCREEN_PLOTS)]

JS_INSTALL = """([names, textMarker]) => {
    const doc = window.Bokeh.documents[0];
    const bench = window.__bench = {pending: null, t0: null, first: null, done: null, settled: null};
    const mark = (key) => {
        if (bench.pending === null || bench.t0 === null) return;
        if (bench.first === null) bench.first = performance.now();
        bench.pending.delete(key);
        if (bench.pending.size === 0 && bench.done === null) {
            bench.done = -1;
            requestAnimationFrame(() => { bench.done = performance.now(); bench.settled(); });
        }
    };
    const keys = [];
    for (const name of names) {
        const m = doc.get_model_by_name(name);
        if (!m) throw new Error('no model ' + name);
        m.properties.data.change.connect(() => mark(name));
        m.patching.connect(() => mark(name));          // new values patched in place
        keys.push(name);
    }
    if (textMarker) {
        const m = Array.from(doc.all_models).find(
            (m) => m.properties.text && String(m.text).includes(textMarker));
        if (!m) throw new Error('no text model ' + textMarker);
        m.properties.text.change.connect(() => mark('text'));
        keys.push('text');
    }
    bench.keys = keys;
    document.addEventListener('pointerup', () => {
        if (bench.pending !== null && bench.t0 === null) bench.t0 = performance.now();
    }, true);
    return keys.length;
}"""
JS_ARM = ("() => { const b = window.__bench; b.pending = new Set(b.keys); "
          "b.t0 = null; b.first = null; b.done = null; "
          "b.wait = new Promise((resolve) => { b.settled = resolve; }); }")
# waits for the armed change without polling (a page polled every few ms or every frame is a page
# kept busy: with ten of them the harness, not the dashboard, would fill the cores); false on time-out
JS_WAIT = ("(ms) => Promise.race([window.__bench.wait.then(() => true), "
           "new Promise((resolve) => setTimeout(() => resolve(false), ms))])")
OPEN_POLL_MS = 100       # how often a loading page is asked whether its plot has data
JS_LATENCY = "() => [window.__bench.done - window.__bench.t0, window.__bench.first - window.__bench.t0]"


def free_port() -> int:
    """A TCP port nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(port: int) -> subprocess.Popen:
    """``panel serve`` of the dashboard and the floor page, warmed; returns once both answer."""
    cmd = [sys.executable, "-m", "panel", "serve", str(ROOT / "app" / "main.py"),
           str(ROOT / "bench" / "floor_app.py"), "--port", str(port), "--address", "127.0.0.1",
           "--allow-websocket-origin", f"127.0.0.1:{port}", "--warm"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 180
    for path in ("main", "floor_app"):
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"panel serve exited with {proc.returncode}")
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/{path}", timeout=5):
                    break
            except OSError:
                if time.monotonic() > deadline:
                    raise TimeoutError("panel serve did not start") from None
                time.sleep(0.5)
    return proc


def measure(browser, url: str, models: list[str], text_marker: str | None, slider_label: str,
            repeats: int) -> tuple[list[float], list[float]]:
    """Latencies [ms] of ``repeats`` slider releases on the page at ``url``, and for each the
    part until the first watched model changed (server round trip)."""
    page = browser.new_page(viewport={"width": 1680, "height": 1050})
    page.goto(url)
    page.wait_for_function(f"window.Bokeh && Bokeh.documents.length > 0 && "
                           f"Bokeh.documents[0].get_model_by_name('{models[0]}') && "
                           f"Object.values(Bokeh.documents[0].get_model_by_name('{models[0]}').data)[0].length > 0",
                           timeout=60_000, polling=OPEN_POLL_MS)
    page.wait_for_timeout(1500)
    page.evaluate(JS_INSTALL, [models, text_marker])
    handle = page.locator(".bk-input-group", has_text=slider_label).locator(".noUi-handle").first
    handle.scroll_into_view_if_needed()
    latencies, first = [], []
    for k in range(WARMUP + repeats):
        box = handle.bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        dx = 10 if k % 2 == 0 else -10
        page.evaluate(JS_ARM)
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + dx, y, steps=4)
        page.mouse.up()
        if not page.evaluate(JS_WAIT, 30_000):
            raise TimeoutError("the page did not settle within 30 s")
        if k >= WARMUP:
            total, round_trip = page.evaluate(JS_LATENCY)
            latencies.append(total)
            first.append(round_trip)
        page.wait_for_timeout(250)
    page.close()
    return latencies, first


JS_BURST = """([label, values]) => new Promise((resolve) => {
    const doc = window.Bokeh.documents[0];
    const slider = Array.from(doc.all_models).find((m) => m.title === label && 'value_throttled' in m);
    const source = doc.get_model_by_name('faults_source');
    const last = values[values.length - 1], t0 = performance.now();
    const check = () => {
        const fa = source.data.fa1;
        if (fa.length && Math.abs(fa[fa.length - 1] - last) < 1e-6)           // sent as float32
            requestAnimationFrame(() => resolve(performance.now() - t0));
    };
    source.properties.data.change.connect(check);
    source.patching.connect(check);
    setTimeout(() => resolve(-1), 20000);
    for (const v of values) { slider.value = v; slider.value_throttled = v; }
})"""


def bursts(browser, url: str, repeats: int) -> tuple[list[float], list[float]]:
    """Times [ms] until the last value is drawn: of one value set, and of ``BURST`` values set at once."""
    page = browser.new_page(viewport={"width": 1680, "height": 1050})
    page.goto(url)
    page.wait_for_function("window.Bokeh && Bokeh.documents.length > 0 && "
                           "Bokeh.documents[0].get_model_by_name('faults_source') && "
                           "Bokeh.documents[0].get_model_by_name('faults_source').data.fa1.length > 0",
                           timeout=60_000, polling=OPEN_POLL_MS)
    page.wait_for_timeout(1500)
    one, many = [], []
    for k in range(WARMUP + repeats):
        base = 0.1 + 0.02 * (k % 5)
        for n, out in ((1, one), (BURST, many)):
            values = [round(base + 0.01 * j + (0.3 if n == 1 else 0.0), 2) for j in range(n)]
            ms = page.evaluate(JS_BURST, ["Fault amplitude F_a,1", values])
            if ms < 0:
                raise TimeoutError(f"{values} were not drawn within 20 s")
            if k >= WARMUP:
                out.append(ms)
            page.wait_for_timeout(400)
    page.close()
    return one, many


def summary(name: str, ms: list[float]) -> str:
    q = statistics.quantiles(ms, n=10)
    return (f"{name:<10} median {statistics.median(ms):7.1f} ms   p10 {q[0]:7.1f}   p90 {q[-1]:7.1f}   "
            f"min {min(ms):7.1f}   max {max(ms):7.1f}   (n={len(ms)})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=REPEATS, help="slider releases per page and round")
    parser.add_argument("--rounds", type=int, default=ROUNDS, help="rounds of the three pages, alternated")
    args = parser.parse_args()
    port = free_port()
    proc = start_server(port)
    base = f"http://127.0.0.1:{port}"
    pages = {"floor": (f"{base}/floor_app", FLOOR_MODELS, None, "Frequency"),
             f"floor x{FIRST_SCREEN_PLOTS}": (f"{base}/floor_app?plots={FIRST_SCREEN_PLOTS}", FLOOR_SCREEN_MODELS,
                                              None, "Frequency"),
             "dashboard": (f"{base}/main", DASHBOARD_MODELS, DASHBOARD_TEXT, "Fault amplitude F_a,1")}
    total = {name: [] for name in pages}
    round_trip = {name: [] for name in pages}
    try:
        with sync_playwright() as p:
            exe = SYSTEM_CHROMIUM if os.path.exists(SYSTEM_CHROMIUM) else None
            browser = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
            for r in range(args.rounds):         # side by side: a busier moment of the machine falls on every page
                for name in (list(pages) if r % 2 == 0 else list(pages)[::-1]):
                    ms, rt = measure(browser, *pages[name], args.repeats)
                    total[name] += ms
                    round_trip[name] += rt
            one, many = bursts(browser, f"{base}/main", max(5, args.repeats * args.rounds // 2))
            browser.close()
    finally:
        proc.terminate()
        proc.wait(timeout=15)
    median = {name: statistics.median(ms) for name, ms in total.items()}
    screen = f"floor x{FIRST_SCREEN_PLOTS}"
    print(f"slider release -> every watched view updated in the browser ({args.rounds} rounds of the pages, alternated)")
    for name, ms in total.items():
        print(summary(name, ms))
    print("of which release -> first new data in the page (server and network): "
          + ", ".join(f"{name} {statistics.median(rt):.1f} ms" for name, rt in round_trip.items()))
    print(f"ratio dashboard / floor (medians): {median['dashboard'] / median['floor']:.2f}")
    print(f"ratio {screen} / floor (medians): {median[screen] / median['floor']:.2f}"
          f"   dashboard / {screen}: {median['dashboard'] / median[screen]:.2f}")
    print(summary("1 value", one))
    print(summary(f"{BURST} values", many))
    print(f"ratio {BURST} values at once / one value (medians): {statistics.median(many) / statistics.median(one):.2f}")

if __name__ == "__main__":
    main()
