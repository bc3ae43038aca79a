"""A ``panel serve`` with the options of ``make classroom`` (bound to 127.0.0.1).

It refuses a session id chosen by the client (in the URL or in a forged
websocket token), refuses websocket origins other than its own, copies no
cookie and no header into the session token, and still serves a working
dashboard to Chromium. A class arriving together is served in arrival order, and
the students already in keep working while pages are built (protocol-level
clients that do what Bokeh's page does: GET, websocket, pull). Behind HAProxy
(``make classroom PROCS=2``) each page's websocket reaches the process that built
the page.
"""
from __future__ import annotations

import asyncio
import contextlib
import json
import os
import re
import shlex
import sys
import threading
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor

import pytest
from bokeh.client.websocket import WebSocketClientConnectionWrapper
from bokeh.protocol import Protocol
from bokeh.protocol.messages.patch_doc import patch_doc
from bokeh.protocol.receiver import Receiver
from bokeh.util.token import (check_session_id_signature, check_token_signature, generate_jwt_token,
                              get_session_id, get_token_payload)
from tornado.httpclient import AsyncHTTPClient, HTTPClientError, HTTPRequest
from tornado.websocket import websocket_connect

from app.diagnostics import COUNTED
from app.serve import classroom_args, classroom_env, guard_args
from conftest import ROOT, free_port, panel_serve
from pagetools import FA1, act, drag_slider, source_column, wait_changed

sys.path.insert(0, str(ROOT / "bench"))
from bench_classroom_client import run_students, walk_models  # noqa: E402  (the benchmark's protocol client)

pytestmark = pytest.mark.server
TIMEOUT = 60
# what Bokeh's page sends once drawn; the dashboard computes nothing for a page before it
DOCUMENT_READY = {"kind": "MessageSent", "msg_type": "bokeh_event",
                  "msg_data": {"type": "event", "name": "document_ready", "values": {"type": "map"}}}


def open_page(url: str, headers: dict[str, str] | None = None) -> tuple[str, str]:
    """The session token embedded in the page at ``url``, and the cookie the page set (as a
    ``Cookie`` header: what the browser sends back)."""
    request = urllib.request.Request(url, headers=headers or {})
    with urllib.request.urlopen(request, timeout=TIMEOUT) as r:
        cookie = "; ".join(c.split(";", 1)[0] for c in r.headers.get_all("Set-Cookie") or [])
        return re.search(r'"token":\s*"([^"]+)"', r.read().decode()).group(1), cookie


def page_token(url: str, headers: dict[str, str] | None = None) -> str:
    """The session token embedded in the page at ``url``."""
    return open_page(url, headers)[0]


def first_message(base: str, token: str, origin: str, headers: dict[str, str] | None = None) -> str | None:
    """The first websocket frame the server sends for ``token`` (None: it closed the socket)."""
    async def talk():
        request = HTTPRequest(base.replace("http", "ws", 1) + "/main/ws", headers={"Origin": origin, **(headers or {})},
                              connect_timeout=TIMEOUT, request_timeout=TIMEOUT)
        ws = await websocket_connect(request, subprotocols=["bokeh", token])
        try:
            return await asyncio.wait_for(ws.read_message(), TIMEOUT)
        finally:
            ws.close()
    return in_thread(talk())


def drag_and_see_new_faults(page) -> None:
    """Drag *Fault amplitude F_a,1* and wait until the page holds the new faults."""
    before = source_column(page, "faults_source", "fa1")
    assert act(page, lambda: drag_slider(page, FA1, 40)) == "applied"
    wait_changed(page, "faults_source", "fa1", before)


def in_thread(coroutine):
    """Run ``coroutine`` in a thread of its own (Playwright's sync API may run a loop in this one)."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        return pool.submit(asyncio.run, coroutine).result()


class ProtocolPage:
    """A page as Bokeh's client opens it (GET, websocket, PULL-DOC), writing what reaches it into
    ``events``, a list shared by several pages, in the order it happens."""

    def __init__(self, base: str, name: str, events: list):
        self.base, self.name, self.events = base, name, events
        self.ws = self.receiver = None
        self.models: dict = {}
        self.cookie = ""                  # the page's cookies: its session is bound to them (app/guard.py)

    async def get(self) -> str:
        http = AsyncHTTPClient(force_instance=True)
        try:
            page = await http.fetch(f"{self.base}/main", request_timeout=10 * TIMEOUT)
        finally:
            http.close()
        self.cookie = "; ".join(c.split(";", 1)[0] for c in page.headers.get_list("Set-Cookie"))
        self.events.append(("page", self.name))
        return re.search(r'"token":\s*"([^"]+)"', page.body.decode()).group(1)

    async def pull(self, token: str) -> None:
        request = HTTPRequest(self.base.replace("http", "ws", 1) + "/main/ws",
                              headers={"Origin": self.base, "Cookie": self.cookie}, request_timeout=10 * TIMEOUT)
        self.ws = WebSocketClientConnectionWrapper(
            await websocket_connect(request, subprotocols=["bokeh", token], max_message_size=1 << 27))
        self.receiver = Receiver(Protocol())
        while (await self.next()).msgtype != "ACK":
            pass
        await Protocol().create("PULL-DOC-REQ").send(self.ws)
        while (reply := await self.next()).msgtype != "PULL-DOC-REPLY":
            pass
        walk_models(reply.content["doc"], self.models)
        self.events.append(("document", self.name))
        await self.send_events([DOCUMENT_READY])             # the page is drawn

    async def open(self) -> None:
        await self.pull(await self.get())

    async def next(self):
        while True:
            fragment = await asyncio.wait_for(self.ws.read_message(), 10 * TIMEOUT)
            assert fragment is not None, f"{self.name}: websocket closed by the server"
            if (message := await self.receiver.consume(fragment)) is not None:
                return message

    async def send_events(self, events: list[dict]) -> None:
        """One ``PATCH-DOC`` carrying ``events`` (serialized document events)."""
        await patch_doc(patch_doc.create_header(), {}, {"events": events}).send(self.ws)

    def model(self, attr: str, value: str) -> dict:
        return next(m for m in self.models.values() if m.get("attributes", {}).get(attr) == value)

    async def move_slider(self, value: float) -> None:
        """Move *Fault amplitude F_a,1* to ``value`` (as on a release) and wait for the new outputs."""
        slider, source = self.model("title", "Fault amplitude F_a,1")["id"], self.model("name", "outputs_source")["id"]
        events = [{"kind": "ModelChanged", "model": {"id": slider}, "attr": a, "new": value}
                  for a in ("value", "value_throttled")]
        await self.send_events(events)
        while True:
            message = await self.next()
            if message.msgtype == "PATCH-DOC" and any(
                    (e.get("model") or e.get("column_source") or {}).get("id") == source
                    for e in message.content.get("events", [])):
                self.events.append(("update", self.name))
                return

    def close(self) -> None:
        if self.ws is not None:
            self.ws.close()


def test_a_class_arriving_together_is_served_in_arrival_order(classroom_server):
    """The first page's document is sent before the last page is built (it used to wait for all)."""
    base, _ = classroom_server
    events: list = []

    async def arrive():
        pages = [ProtocolPage(base, f"student {k}", events) for k in range(4)]
        try:
            await asyncio.gather(*(p.open() for p in pages))
        finally:
            for p in pages:
                p.close()

    in_thread(arrive())
    first = next(name for kind, name in events if kind == "page")
    assert events.index(("document", first)) < max(i for i, (kind, _) in enumerate(events) if kind == "page"), events


def test_students_already_in_keep_working_while_pages_are_built(classroom_server):
    """A slider move made as others arrive is answered before their pages are built."""
    base, _ = classroom_server
    events: list = []

    async def lesson():
        inside = ProtocolPage(base, "inside", events)
        arriving = [ProtocolPage(base, f"arriving {k}", events) for k in range(2)]
        try:
            await inside.open()
            await inside.move_slider(0.35)                  # its first run is done: the session is live
            gets = [asyncio.ensure_future(p.get()) for p in arriving]
            await asyncio.sleep(0)                          # the GETs are on their way
            await inside.move_slider(0.45)
            await asyncio.gather(*gets)
        finally:
            for p in [inside, *arriving]:
                p.close()

    in_thread(lesson())
    assert events.index(("update", "inside"), events.index(("document", "inside")) + 2) < events.index(
        ("page", "arriving 0")), events


@pytest.mark.browser
def test_two_processes_behind_haproxy(open_url, classroom_behind_proxy):
    """Two pages reach the two processes; each page's websocket reaches the process that built the
    page (its document has the page's root models), and a slider change on each is drawn."""
    processes = []
    for _ in range(2):
        page, errors = open_url(f"{classroom_behind_proxy}/main")
        built = json.loads(re.search(r'"root_ids":\s*(\[[^\]]*\])', page.content()).group(1))
        assert page.evaluate("Bokeh.documents[0].roots().map((r) => r.id)") == built
        drag_and_see_new_faults(page)
        assert errors == []
        processes += [c["value"] for c in page.context.cookies() if c["name"] == "FTCPROC"]
    assert sorted(processes) == ["p1", "p2"]                # the second student went to the idle process


def test_a_page_is_built_and_closed_without_an_error_in_the_server(tmp_path):
    """The script's every line runs on a served page (a hook Bokeh refused once raised after the page
    was sent: the page worked, its session-destroyed hook was never registered)."""
    port, log = free_port(), tmp_path / "panel.log"
    with panel_serve(classroom_args("127.0.0.1", port, address="127.0.0.1"), port, log,
                     classroom_env(os.environ)) as base:
        async def visit_once():
            page = ProtocolPage(base, "one", [])
            try:
                await page.open()
            finally:
                page.close()

        in_thread(visit_once())
    text = log.read_text()
    assert "Error running application handler" not in text and "Traceback" not in text, text[-3000:]


def test_client_chosen_session_id_is_refused(classroom_server):
    base, _ = classroom_server
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(f"{base}/main?bokeh-session-id=chosen-by-a-student", timeout=TIMEOUT)
    assert refused.value.code == 403
    forged = generate_jwt_token("chosen-by-a-student", signed=False)
    assert first_message(base, forged, base) is None              # closed before any ACK


def test_sessions_are_signed_and_the_token_carries_no_cookie_or_header(classroom_server):
    base, secret = classroom_server
    token, cookie = open_page(f"{base}/main?fa1=0.4", {"Cookie": "jupyter-token=secret; other=1",
                                                        "Authorization": "Bearer secret", "X-Student": "alice"})
    key = secret.encode()
    assert check_token_signature(token, secret_key=key, signed=True)
    assert check_session_id_signature(get_session_id(token), secret_key=key, signed=True)
    payload = get_token_payload(token)
    assert payload["cookies"] == {} and payload["headers"] == {}
    assert payload["arguments"] == {"fa1": [b"0.4"]}              # the shared-link state still arrives
    assert "secret" not in str(payload)
    assert "ACK" in first_message(base, token, base, {"Cookie": cookie})


def test_foreign_websocket_origin_is_refused(classroom_server):
    base, _ = classroom_server
    token = page_token(f"{base}/main")
    with pytest.raises(HTTPClientError) as refused:
        first_message(base, token, "http://elsewhere.example")
    assert refused.value.code == 403


@pytest.mark.stock
@pytest.mark.browser
def test_dashboard_works_with_the_classroom_options(open_url, classroom_server):
    base, _ = classroom_server
    page, errors = open_url(f"{base}/main")
    drag_and_see_new_faults(page)
    assert errors == []


# -- app/guard.py: the hosts served, a session kept to its browser (issue 22, item 5) --------------

def status_of(url: str, headers: dict[str, str] | None = None) -> tuple[int, str]:
    """HTTP status and body of a GET of ``url``."""
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}), timeout=TIMEOUT) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as refused:
        return refused.code, refused.read().decode()


def test_page_for_a_foreign_host_is_refused(classroom_server):
    base, _ = classroom_server
    port = base.rsplit(":", 1)[1]
    code, body = status_of(f"{base}/main", {"Host": f"rebound.example:{port}"})   # a DNS-rebinding page
    assert code == 403 and "rebound.example" in body and f"127.0.0.1:{port}" in body
    for host in (f"localhost:{port}", f"127.0.0.1:{port}"):
        assert status_of(f"{base}/main", {"Host": host})[0] == 200


def test_an_ipv6_host_is_refused_by_name(classroom_server):
    # issue 30, item 4: Host [::1]:PORT passed the guard, then Panel's Location split it on ':' (an empty page)
    base, _ = classroom_server
    port = base.rsplit(":", 1)[1]
    code, body = status_of(f"{base}/main", {"Host": f"[::1]:{port}"})
    assert code == 403 and f"open localhost:{port} or 127.0.0.1:{port} instead" in body
    assert "Traceback" not in body and "too many values" not in body


def test_websocket_for_a_foreign_host_is_refused(classroom_server):
    base, _ = classroom_server
    port = base.rsplit(":", 1)[1]
    token, cookie = open_page(f"{base}/main")
    rebound = f"rebound.example:{port}"
    with pytest.raises(HTTPClientError) as refused:         # its Origin equals its Host, as a rebound page's
        first_message(base, token, f"http://{rebound}", {"Host": rebound, "Cookie": cookie})
    assert refused.value.code == 403


@contextlib.contextmanager
def connected(base: str, token: str, cookie: str):
    """The session of ``token`` with its browser's websocket open (so in use: the server drops
    only unused sessions) until the block ends."""
    loop = asyncio.new_event_loop()
    thread = threading.Thread(target=loop.run_forever, daemon=True)
    thread.start()

    async def connect():
        request = HTTPRequest(base.replace("http", "ws", 1) + "/main/ws", headers={"Origin": base, "Cookie": cookie},
                              connect_timeout=TIMEOUT, request_timeout=TIMEOUT)
        ws = await websocket_connect(request, subprotocols=["bokeh", token])
        assert "ACK" in await asyncio.wait_for(ws.read_message(), TIMEOUT)
        return ws

    ws = asyncio.run_coroutine_threadsafe(connect(), loop).result(TIMEOUT)
    try:
        yield
    finally:
        loop.call_soon_threadsafe(ws.close)
        loop.call_soon_threadsafe(loop.stop)
        thread.join(TIMEOUT)


@pytest.mark.stock
def test_another_browser_cannot_join_a_session(classroom_server):
    base, _ = classroom_server
    token, cookie = open_page(f"{base}/main")
    session_id = get_session_id(token)
    other = open_page(f"{base}/main")[1]                                     # another browser's cookie
    with connected(base, token, cookie):
        for headers in ({}, {"Cookie": other}):
            code, body = status_of(f"{base}/main?bokeh-session-id={session_id}", headers)
            assert code == 403 and "Not authorized to access this session" in body
            assert first_message(base, token, base, headers) is None        # closed before any ACK
        assert status_of(f"{base}/main?bokeh-session-id={session_id}", {"Cookie": cookie})[0] == 200
        assert "ACK" in first_message(base, token, base, {"Cookie": cookie})   # its own browser still can


def dashboard_args(port: int) -> list[str]:
    """The arguments of ``panel serve`` that the Makefile's dashboard recipe (``ftc-dashboard``) runs,
    on ``port``."""
    from app import cli

    recipe = re.search(r"^dashboard:.*\n\t(.*)$", (ROOT / "Makefile").read_text(), re.MULTILINE).group(1)
    words = shlex.split(recipe.replace("$${PORT:-5006}", str(port)).replace("$${ADDRESS:-localhost}", "localhost")
                        .replace("$${ORIGIN:-localhost:%d}" % port, f"localhost:{port}"))
    assert words[0] == "$(BIN)/ftc-dashboard", words
    args, extra = cli.parser().parse_known_args(words[1:])
    return [*cli.dashboard_args(args.port, args.address, args.allow_websocket_origin), *extra]


@pytest.fixture(scope="module")
def dashboard_server(tmp_path_factory):
    """Base URL of the Makefile's ``make dashboard`` command on a free port (bound to localhost)."""
    port = free_port()
    args = dashboard_args(port)
    guard = guard_args()
    assert f"--allow-websocket-origin=localhost:{port}" in args and any(
        args[k:k + len(guard)] == guard for k in range(len(args))), args     # the hosts, the cookie, no headers
    with panel_serve(args, port, tmp_path_factory.mktemp("dashboard") / "panel.log",
                     {**os.environ, "PYTHONPATH": str(ROOT)}) as url:
        yield url.replace("127.0.0.1", "localhost")


def test_make_dashboard_copies_no_header_or_cookie_and_keeps_to_its_hosts(dashboard_server):
    base = dashboard_server
    token, cookie = open_page(f"{base}/main?fa1=0.4", {"Cookie": "jupyter-token=secret", "Authorization": "Bearer secret"})
    payload = get_token_payload(token)
    assert payload["headers"] == {} and payload["cookies"] == {} and "secret" not in str(payload)
    assert payload["arguments"] == {"fa1": [b"0.4"]}
    assert "ACK" in first_message(base, token, base, {"Cookie": cookie})
    assert first_message(base, token, base) is None                         # not another browser
    port = base.rsplit(":", 1)[1]
    assert status_of(f"{base}/main", {"Host": f"rebound.example:{port}"})[0] == 403


# -- app/memory.py: a closed page's session leaves nothing behind (issue 22, item 6) -----------------

SETTLE_S = 600.0         # Bokeh drops a closed page's session within this (1 s unused, checked every 1 s):
#                          a bound for a busy machine, not a speed. A guard against sessions kept alive (a
#                          page's build thread kept the last document); counted after a full collection, so
#                          garbage not collected yet is not counted (app.memory's own collection:
#                          tests/test_app_memory.py)


@pytest.fixture(scope="module")
def counted_server(tmp_path_factory):
    """``make classroom``'s server with the loopback count of what it holds (app/diagnostics.py),
    dropping a session 1 s after its page closed (Bokeh's default: 15 s, checked every 17 s)."""
    port = free_port()
    args = [*classroom_args("127.0.0.1", port, address="127.0.0.1"), "--plugins", "app.diagnostics",
            "--check-unused-sessions", "1000", "--unused-session-lifetime", "1000"]
    env = {**classroom_env(os.environ), "PYTHONPATH": str(ROOT)}
    with panel_serve(args, port, tmp_path_factory.mktemp("counted") / "panel.log", env) as url:
        yield url


def held(base: str, collect: bool = False) -> dict[str, float]:
    """What the server holds (``collect``: after a full collection, only what is still referenced)."""
    with urllib.request.urlopen(f"{base}/ftc-live{'?collect=1' if collect else ''}", timeout=TIMEOUT) as r:
        return json.loads(r.read())


def visit(base: str, n: int, at_once: int = 5) -> None:
    """``n`` students (bench/bench_classroom.py's protocol client), ``at_once`` at a time, each opening
    its page and moving its slider for 2 s, then closing it."""
    for _ in range(0, n, at_once):
        students = in_thread(run_students(base, at_once, seconds=2.0, period=0.5))   # not asyncio.run: see in_thread
        assert not [s.error for s in students if s.error]


def test_diagnostics_answer_this_machine_only(counted_server):
    port = counted_server.rsplit(":", 1)[1]
    assert status_of(f"{counted_server}/ftc-live", {"Host": f"rebound.example:{port}"})[0] == 403
    assert set(held(counted_server)) == {*COUNTED, "rss_mb"}


def test_closed_sessions_leave_no_document_behind(counted_server):
    base = counted_server
    start = held(base, collect=True)      # the warm-up's session and state
    allowed = {k: start[k] + 1 for k in COUNTED}   # and one page's, which Panel or Bokeh keeps referenced
    allowed["documents"] += 1             # a bare Document (no session, state or views) is kept now and then: not traced
    visit(base, 30)
    deadline = time.monotonic() + SETTLE_S
    while not all((after := held(base, collect=True))[k] <= allowed[k] for k in COUNTED) \
            and time.monotonic() < deadline:
        time.sleep(5.0)
    assert all(after[k] <= allowed[k] for k in COUNTED), (start, after)
