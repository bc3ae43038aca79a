"""bench_classroom's server and clients: ``panel serve`` with the classroom options on 127.0.0.1, its
processes' memory and CPU, protocol-level students (:class:`Student`: GET, websocket, PULL-DOC,
``document_ready``, slider releases, like Bokeh's JavaScript client) and headless Chromium pages.
Also used by bench_lecture.py, bench_neighbours.py and tests/browser/test_classroom_server.py."""
from __future__ import annotations

import asyncio
import os
import random
import re
import signal
import statistics
import subprocess
import sys
import time
import urllib.request
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from bokeh.client.websocket import WebSocketClientConnectionWrapper
from bokeh.protocol import Protocol
from bokeh.protocol.messages.patch_doc import patch_doc
from bokeh.protocol.receiver import Receiver
from playwright.async_api import async_playwright
from tornado.httpclient import AsyncHTTPClient, HTTPRequest
from tornado.websocket import websocket_connect


TREE_ENV = "FTC_BENCH_TREE"            # the tree whose app a --build-phases child imports
ROOT = Path(os.environ.get(TREE_ENV) or Path(__file__).resolve().parents[1])
sys.path.insert(0, str(ROOT))
from app.serve import classroom_args, classroom_env  # noqa: E402
from bench_dashboard import (CHROMIUM_ARGS, JS_ARM, JS_INSTALL, JS_LATENCY, JS_WAIT, OPEN_POLL_MS,  # noqa: E402
                             SYSTEM_CHROMIUM, free_port)

SLIDER_TITLE = "Fault amplitude F_a,1"
HEAVY_SLIDERS = ("Simulated time [s]", "Estimator window T_win [s]")   # at their ends: the page's budget
SOURCE_NAME = "outputs_source"
FA1_RANGE = (0.05, 0.6)          # values the students choose from (step 0.01)
STARTUP_TIMEOUT = 180.0          # server start, numba warm-up included
OPEN_TIMEOUT = 180.0             # one page open
UPDATE_TIMEOUT = 60.0            # one slider change until its data arrives
DRAIN = 30.0                     # after a phase's end, wait at most this long for changes in flight
# before a one-client phase, wait until the server has dropped the earlier phases' sessions
# (Bokeh's defaults: unused for 15 s, checked every 17 s), so the baselines run on a quiet server
SETTLE = 35.0
MAX_MESSAGE = 100 * 1024 * 1024
DATA_KINDS = {"ColumnDataChanged", "ColumnsStreamed", "ColumnsPatched"}
# what Bokeh's JavaScript client sends once the page is drawn; Panel holds back the
# plots' data updates of a session until it arrives
DOCUMENT_READY = {"kind": "MessageSent", "msg_type": "bokeh_event",
                  "msg_data": {"type": "event", "name": "document_ready", "values": {"type": "map"}}}


# -- the server -------------------------------------------------------------------------------

def start_server(port: int, extra: Sequence[str] = (), root: Path = ROOT,
                 environ: Mapping[str, str] | None = None) -> subprocess.Popen:
    """``panel serve`` of the tree ``root`` with the classroom options (and ``extra`` ones) on
    127.0.0.1:``port``, in ``environ`` (default: this process's); returns once it answers."""
    app, *args = classroom_args("127.0.0.1", port, address="127.0.0.1")
    cmd = [sys.executable, "-m", "panel", "serve", str(root / Path(app).relative_to(ROOT)), *args, *extra]
    env = {**classroom_env(os.environ if environ is None else environ), "PYTHONPATH": str(root)}
    proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + STARTUP_TIMEOUT
    try:
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"panel serve exited with {proc.returncode}")
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/main", timeout=10):
                    return proc
            except OSError:
                if time.monotonic() > deadline:
                    raise TimeoutError("panel serve did not start") from None
                time.sleep(0.5)
    except BaseException:                          # a timeout, or Ctrl-C while waiting
        stop_server(proc)
        raise


def stop_server(proc: subprocess.Popen) -> None:
    """Terminate the server (kill it if it does not stop within 15 s), and any worker it forked:
    with ``--num-procs`` the workers outlive a terminated parent."""
    workers = process_tree(proc.pid)[1:]
    proc.terminate()
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=15)
    for pid in workers:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def process_tree(pid: int) -> list[int]:
    """``pid`` and its descendants (``--num-procs`` forks workers)."""
    pids, k = [pid], 0
    while k < len(pids):
        try:
            with open(f"/proc/{pids[k]}/task/{pids[k]}/children") as f:
                pids += [int(c) for c in f.read().split()]
        except OSError:
            pass
        k += 1
    return pids


def rss_mb(pid: int) -> float:
    """Resident memory [MB] of ``pid`` and its descendants (``VmRSS``)."""
    total = 0
    for p in process_tree(pid):
        try:
            with open(f"/proc/{p}/status") as f:
                total += next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))
        except (OSError, StopIteration):
            pass
    return total / 1024


def cpu_seconds(pid: int) -> float:
    """User + system CPU time [s] of ``pid`` and its descendants (with their children that exited)."""
    total, tick = 0.0, os.sysconf("SC_CLK_TCK")
    for p in process_tree(pid):
        try:
            with open(f"/proc/{p}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += sum(int(x) for x in fields[11:15]) / tick
        except (OSError, IndexError):
            pass
    return total


def machine_jiffies() -> tuple[int, int]:
    """Busy and total CPU time of the whole machine so far, in clock ticks (``/proc/stat``). The
    clients' share is the machine's less the server's: Chromium starts its renderers from a thread
    other than its main one, and ``/proc/PID/task/PID/children`` (:func:`process_tree`) lists only
    the main thread's children, so a process tree from here misses most of the browsers' time."""
    with open("/proc/stat") as f:
        values = [int(x) for x in f.readline().split()[1:9]]
    idle = values[3] + values[4]                   # idle, iowait
    return sum(values) - idle, sum(values)


# -- the clients -------------------------------------------------------------------------------

@dataclass
class Client:
    """What one simulated student saw: page-open time [s] and update latencies [s]."""

    open_time: float | None = None
    latencies: list[float] = field(default_factory=list)
    sent: list[float] = field(default_factory=list)      # perf_counter() at which each change was sent
    skipped: int = 0                 # ticks that fell while a change was still in flight
    timeouts: int = 0
    error: str | None = None


async def move_every(client: Client, period: float, seconds: float, change) -> None:
    """Await ``change(timeout)`` (one slider move: its latency [s], or None after ``timeout`` s)
    every ``period`` s, from a random phase, for ``seconds`` s; stop at the first timeout."""
    start = time.perf_counter()
    end = start + seconds
    tick = start + random.uniform(0, period)
    while tick < end:
        await asyncio.sleep(max(0.0, tick - time.perf_counter()))
        sent = time.perf_counter()
        timeout = min(UPDATE_TIMEOUT, end + DRAIN - sent)
        latency = await change(timeout)
        if latency is None:
            client.timeouts += 1
            client.error = client.error or (f"no new data within {timeout:.0f} s for the change sent "
                                            f"{sent - start:.1f} s into the slider moves (change {len(client.latencies) + 1})")
            return
        client.latencies.append(latency)
        client.sent.append(sent)
        now = time.perf_counter()
        tick += period
        while tick < now:
            tick += period
            client.skipped += 1


def walk_models(node, found: dict[str, dict]) -> None:
    """Collect every model representation (``{"type": "object", "id", "attributes"}``) under ``node``."""
    if isinstance(node, dict):
        if node.get("type") == "object" and "id" in node:
            found[node["id"]] = node
        for value in node.values():
            walk_models(value, found)
    elif isinstance(node, list):
        for value in node:
            walk_models(value, found)


def find_model(models: dict[str, dict], attr: str, value: str) -> dict:
    """The model whose attribute ``attr`` equals ``value``."""
    for rep in models.values():
        if rep.get("attributes", {}).get(attr) == value:
            return rep
    raise LookupError(f"no model with {attr} = {value!r}")


def has_rows(source: dict) -> bool:
    """Whether a serialized ``ColumnDataSource`` holds data (its column ``t`` is not empty)."""
    entries = dict(source.get("attributes", {}).get("data", {}).get("entries", []))
    t = entries.get("t")
    if isinstance(t, dict):
        return bool(t.get("shape", [0])[0]) if "shape" in t else bool(t.get("entries") or t.get("array"))
    return bool(t)


def updates_source(message, source_id: str) -> bool:
    """Whether a server ``PATCH-DOC`` replaces (or patches) the data of ``source_id``."""
    for event in message.content.get("events", []):
        model = event.get("model") or event.get("column_source") or {}
        if model.get("id") == source_id and (event.get("attr") == "data" or event.get("kind") in DATA_KINDS):
            return True
    return False


async def send_events(ws: WebSocketClientConnectionWrapper, events: list[dict]) -> None:
    """Send one ``PATCH-DOC`` carrying ``events`` (serialized document events)."""
    await patch_doc(patch_doc.create_header(), {}, {"events": events}).send(ws)


def new_value(old: float) -> float:
    """A random fault amplitude in ``FA1_RANGE`` on the slider's 0.01 grid, other than ``old``."""
    while (value := round(random.uniform(*FA1_RANGE), 2)) == old:
        pass
    return value


@dataclass
class Student(Client):
    """A protocol-level student: a Bokeh session spoken to over one websocket."""

    heavy: bool = False              # asks for the heaviest run the page allows, then moves as the others
    page: str = "/main"              # the page's URL (a link's values in its query)
    stay_until: float = 0.0          # perf_counter() until which the page stays open after its moves
    open_timeout: float = OPEN_TIMEOUT
    html_bytes: int = 0
    doc_bytes: int = 0               # the pulled document and the patches that bring the plots
    n_models: int = 0
    built_ahead: bool = False        # the page came from the server's pool (its ``X-Ftc-Pool`` header)
    cookie: str = ""                 # the browser's cookies before the page (a browser that was here before)
    _t0: float = 0.0

    async def run(self, base: str, delay: float, seconds: float, period: float) -> None:
        """Open the page after ``delay`` s, then move the slider for ``seconds`` s."""
        await asyncio.sleep(delay)
        ws = reader = None
        try:
            ws, receiver, models = await asyncio.wait_for(self._open(base), self.open_timeout)
            slider, source = await asyncio.wait_for(self._plots(ws, receiver, models), self.open_timeout)
            updated = asyncio.Event()
            reader = asyncio.ensure_future(self._read(ws, receiver, source["id"], updated))
            value = slider["attributes"]["value"]
            if self.heavy:                         # the longest run and window the sliders reach
                events = [{"kind": "ModelChanged", "model": {"id": m["id"]}, "attr": attr, "new": m["attributes"]["end"]}
                          for m in (find_model(models, "title", t) for t in HEAVY_SLIDERS)
                          for attr in ("value", "value_throttled")]
                updated.clear()
                await send_events(ws, events)
                await asyncio.wait_for(updated.wait(), UPDATE_TIMEOUT)

            async def change(timeout: float) -> float | None:
                nonlocal value
                value = new_value(value)
                updated.clear()
                t0 = time.perf_counter()
                await send_events(ws, [{"kind": "ModelChanged", "model": {"id": slider["id"]}, "attr": attr,
                                        "new": value} for attr in ("value", "value_throttled")])
                try:
                    await asyncio.wait_for(updated.wait(), timeout)
                except asyncio.TimeoutError:
                    return None
                return time.perf_counter() - t0

            await move_every(self, period, seconds, change)
            await asyncio.sleep(max(0.0, self.stay_until - time.perf_counter()))
        except Exception as exc:                   # reported with the table, never fatal
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            if reader is not None:
                reader.cancel()
            if ws is not None:
                ws.close()

    async def _open(self, base: str) -> tuple[WebSocketClientConnectionWrapper, Receiver, dict[str, dict]]:
        """GET the page, open its websocket, pull the document; returns its models by id."""
        t0 = time.perf_counter()
        http = AsyncHTTPClient(force_instance=True)     # the shared one queues beyond 10 requests
        try:
            page = await http.fetch(f"{base}{self.page}", connect_timeout=self.open_timeout,
                                    request_timeout=self.open_timeout,
                                    headers={"Cookie": self.cookie} if self.cookie else None)
        finally:
            http.close()
        self.html_bytes = len(page.body)
        self.built_ahead = page.headers.get("X-Ftc-Pool") == "built ahead"
        token = re.search(r'"token":\s*"([^"]+)"', page.body.decode()).group(1)
        # as a browser does: the page's cookies go with its websocket (HAProxy's names the process; app/guard.py
        # binds the session to the browser's)
        given = [c.split(";", 1)[0] for c in page.headers.get_list("Set-Cookie")]
        cookies = "; ".join(filter(None, [self.cookie, *given]))
        request = HTTPRequest(base.replace("http", "ws", 1) + "/main/ws",
                              headers={"Origin": base, **({"Cookie": cookies} if cookies else {})},
                              connect_timeout=self.open_timeout, request_timeout=self.open_timeout)
        connection = await websocket_connect(request, subprotocols=["bokeh", token], max_message_size=MAX_MESSAGE)
        # as browsers do: a message is several frames, and with Nagle's algorithm the frames after the
        # first wait for the server's delayed ACK (40 ms on Linux), which the latency would then include
        connection.protocol.set_nodelay(True)
        ws = WebSocketClientConnectionWrapper(connection)
        receiver = Receiver(Protocol())
        while (await self._next(ws, receiver)).msgtype != "ACK":
            pass
        await Protocol().create("PULL-DOC-REQ").send(ws)
        self.doc_bytes = 0
        while (reply := await self._next(ws, receiver, count=True)).msgtype != "PULL-DOC-REPLY":
            pass
        self._t0 = t0
        models: dict[str, dict] = {}
        walk_models(reply.content["doc"], models)
        self.n_models = len(models)
        return ws, receiver, models

    async def _plots(self, ws: WebSocketClientConnectionWrapper, receiver: Receiver,
                     models: dict[str, dict]) -> tuple[dict, dict]:
        """Say ``document_ready`` and read on until the outputs' source has come (the page sends
        its plots once shown): the page is then open. Returns the slider and that source."""
        await send_events(ws, [DOCUMENT_READY])
        while True:
            try:
                found = find_model(models, "title", SLIDER_TITLE), find_model(models, "name", SOURCE_NAME)
            except LookupError:
                message = await self._next(ws, receiver, count=True)
                if message.msgtype == "PATCH-DOC":
                    walk_models(message.content, models)
                continue
            source_id = found[1]["id"]
            while not has_rows(models[source_id]):         # built before the first result: wait for it
                message = await self._next(ws, receiver, count=True)
                if message.msgtype == "PATCH-DOC" and updates_source(message, source_id):
                    break
            self.open_time = time.perf_counter() - self._t0
            self.n_models = len(models)
            return found

    async def _next(self, ws: WebSocketClientConnectionWrapper, receiver: Receiver, count: bool = False):
        """The next whole message from the server (counting its bytes into ``doc_bytes``)."""
        while True:
            fragment = await ws.read_message()
            if fragment is None:
                raise ConnectionError("websocket closed by the server")
            if count:
                self.doc_bytes += len(fragment)
            message = await receiver.consume(fragment)
            if message is not None:
                return message

    async def _read(self, ws: WebSocketClientConnectionWrapper, receiver: Receiver, source: str,
                    updated: asyncio.Event) -> None:
        """Read every message as it comes; set ``updated`` when one replaces ``source``'s data."""
        while True:
            message = await self._next(ws, receiver)
            if message.msgtype == "PATCH-DOC" and updates_source(message, source):
                updated.set()


async def run_students(base: str, n: int, seconds: float, period: float, heavy: bool = False) -> list[Student]:
    """``n`` students opening their pages 0.1 s one after the other, then moving sliders; with
    ``heavy``, one more (the first) whose every change is the heaviest run the page allows."""
    students = [Student(heavy=True)] * heavy + [Student() for _ in range(n)]
    await asyncio.gather(*(s.run(base, 0.1 * k, seconds, period) for k, s in enumerate(students)))
    return students


JS_RESOURCE_BYTES = ("() => performance.getEntriesByType('navigation').concat(performance.getEntriesByType('resource'))"
                     ".reduce((n, e) => n + (e.encodedBodySize || 0), 0)")


@dataclass
class ChromiumPage(Client):
    """A page in headless Chromium (its own browser context, so its own session)."""

    resource_bytes: int = 0          # page, scripts and style sheets as transferred (websocket apart)

    async def run(self, browser, url: str, seconds: float, period: float) -> None:
        """Open ``url``, then drag the fault-amplitude slider every ``period`` s for ``seconds`` s."""
        ctx = await browser.new_context(viewport={"width": 1680, "height": 1050})
        try:
            page = await ctx.new_page()
            t0 = time.perf_counter()
            await page.goto(url, timeout=OPEN_TIMEOUT * 1000)
            await page.wait_for_function(
                f"window.Bokeh && Bokeh.documents.length > 0 && Bokeh.documents[0].get_model_by_name('{SOURCE_NAME}')"
                f" && Bokeh.documents[0].get_model_by_name('{SOURCE_NAME}').data.t.length > 0",
                timeout=OPEN_TIMEOUT * 1000, polling=OPEN_POLL_MS)
            self.open_time = time.perf_counter() - t0
            self.resource_bytes = await page.evaluate(JS_RESOURCE_BYTES)
            await page.evaluate(JS_INSTALL, [[SOURCE_NAME], None])
            handle = page.locator(".bk-input-group", has_text=SLIDER_TITLE).locator(".noUi-handle").first
            await handle.scroll_into_view_if_needed()
            moves = 0

            async def change(timeout: float) -> float | None:
                nonlocal moves
                box = await handle.bounding_box()
                x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
                await page.evaluate(JS_ARM)
                await page.mouse.move(x, y)
                await page.mouse.down()
                await page.mouse.move(x + (10 if moves % 2 == 0 else -10), y, steps=4)
                await page.mouse.up()
                moves += 1
                if not await page.evaluate(JS_WAIT, timeout * 1000):
                    return None
                total, _ = await page.evaluate(JS_LATENCY)
                return total / 1000

            await move_every(self, period, seconds, change)
        except Exception as exc:                   # reported with the table, never fatal
            self.error = f"{type(exc).__name__}: {exc}"
        finally:
            await ctx.close()


async def run_chromium(url: str, n: int, seconds: float, period: float) -> list[ChromiumPage]:
    """``n`` Chromium pages opened at once, each then moving its slider."""
    pages = [ChromiumPage() for _ in range(n)]
    async with async_playwright() as p:
        exe = SYSTEM_CHROMIUM if os.path.exists(SYSTEM_CHROMIUM) else None
        browser = await p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        try:
            await asyncio.gather(*(page.run(browser, url, seconds, period) for page in pages))
        finally:
            await browser.close()
    return pages


def quantile(values: list[float], q: float) -> float:
    """The ``q``-quantile of ``values`` (nan for none)."""
    if not values:
        return float("nan")
    if len(values) == 1:
        return values[0]
    return statistics.quantiles(values, n=100, method="inclusive")[round(q * 100) - 1]
