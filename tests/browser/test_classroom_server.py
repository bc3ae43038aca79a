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
import json
from concurrent.futures import ThreadPoolExecutor
import re
import urllib.error
import urllib.request

import pytest
from bokeh.util.token import (check_session_id_signature, check_token_signature, generate_jwt_token,
                              get_session_id, get_token_payload)
from bokeh.client.websocket import WebSocketClientConnectionWrapper
from bokeh.protocol import Protocol
from bokeh.protocol.messages.patch_doc import patch_doc
from bokeh.protocol.receiver import Receiver
from tornado.httpclient import AsyncHTTPClient, HTTPClientError, HTTPRequest
from tornado.websocket import websocket_connect

from pagetools import drag_slider, source_column, wait_drawn

pytestmark = pytest.mark.server
TIMEOUT = 60
PROXY_TIMEOUT = 300                # two servers and a browser on a small shared machine
# what Bokeh's page sends once drawn; the dashboard computes nothing for a page before it
DOCUMENT_READY = {"kind": "MessageSent", "msg_type": "bokeh_event",
                  "msg_data": {"type": "event", "name": "document_ready", "values": {"type": "map"}}}


def page_token(url: str, headers: dict[str, str] | None = None) -> str:
    """The session token embedded in the page at ``url``."""
    request = urllib.request.Request(url, headers=headers or {})
    with urllib.request.urlopen(request, timeout=TIMEOUT) as r:
        return re.search(r'"token":\s*"([^"]+)"', r.read().decode()).group(1)


def first_message(base: str, token: str, origin: str) -> str | None:
    """The first websocket frame the server sends for ``token`` (None: it closed the socket)."""
    async def talk():
        request = HTTPRequest(base.replace("http", "ws", 1) + "/main/ws", headers={"Origin": origin},
                              connect_timeout=TIMEOUT, request_timeout=TIMEOUT)
        ws = await websocket_connect(request, subprotocols=["bokeh", token])
        try:
            return await asyncio.wait_for(ws.read_message(), TIMEOUT)
        finally:
            ws.close()
    return in_thread(talk())


def drag_and_see_new_faults(page, timeout: float = TIMEOUT) -> None:
    """Drag *Fault amplitude F_a,1* and wait (at most ``timeout`` s) until the page holds the new faults."""
    before = source_column(page, "faults_source", "fa1")
    drag_slider(page, "Fault amplitude F_a,1", 40)
    page.wait_for_function("""(before) => {
        const now = Array.from(Bokeh.documents[0].get_model_by_name('faults_source').data.fa1);
        return now.some((v, i) => v !== before[i]);
    }""", arg=before, timeout=timeout * 1000)


def in_thread(coroutine):
    """Run ``coroutine`` in a thread of its own (Playwright's sync API may run a loop in this one)."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        return pool.submit(asyncio.run, coroutine).result()


def models_of(node, found: dict) -> dict:
    """Every serialized model under ``node``, by id."""
    if isinstance(node, dict):
        if node.get("type") == "object" and "id" in node:
            found[node["id"]] = node
        for value in node.values():
            models_of(value, found)
    elif isinstance(node, list):
        for value in node:
            models_of(value, found)
    return found


class ProtocolPage:
    """A page as Bokeh's client opens it (GET, websocket, PULL-DOC), writing what reaches it into
    ``events``, a list shared by several pages, in the order it happens."""

    def __init__(self, base: str, name: str, events: list):
        self.base, self.name, self.events = base, name, events
        self.ws = self.receiver = None
        self.models: dict = {}

    async def get(self) -> str:
        http = AsyncHTTPClient(force_instance=True)
        try:
            page = await http.fetch(f"{self.base}/main", request_timeout=10 * TIMEOUT)
        finally:
            http.close()
        self.events.append(("page", self.name))
        return re.search(r'"token":\s*"([^"]+)"', page.body.decode()).group(1)

    async def pull(self, token: str) -> None:
        request = HTTPRequest(self.base.replace("http", "ws", 1) + "/main/ws", headers={"Origin": self.base},
                              request_timeout=10 * TIMEOUT)
        self.ws = WebSocketClientConnectionWrapper(
            await websocket_connect(request, subprotocols=["bokeh", token], max_message_size=1 << 27))
        self.receiver = Receiver(Protocol())
        while (await self.next()).msgtype != "ACK":
            pass
        await Protocol().create("PULL-DOC-REQ").send(self.ws)
        while (reply := await self.next()).msgtype != "PULL-DOC-REPLY":
            pass
        models_of(reply.content["doc"], self.models)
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
def test_two_processes_behind_haproxy(browser, classroom_behind_proxy):
    """Two pages reach the two processes; each page's websocket reaches the process that built the
    page (its document has the page's root models), and a slider change on each is drawn."""
    base = classroom_behind_proxy
    contexts, processes = [], []
    try:
        for _ in range(2):
            ctx = browser.new_context(viewport={"width": 1680, "height": 1050})
            contexts.append(ctx)
            page = ctx.new_page()
            errors = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            html = page.goto(f"{base}/main", wait_until="load", timeout=PROXY_TIMEOUT * 1000).text()
            wait_drawn(page, timeout=PROXY_TIMEOUT * 1000)
            built = json.loads(re.search(r'"root_ids":\s*(\[[^\]]*\])', html).group(1))
            assert page.evaluate("Bokeh.documents[0].roots().map((r) => r.id)") == built
            drag_and_see_new_faults(page, PROXY_TIMEOUT)
            assert errors == []
            processes += [c["value"] for c in ctx.cookies() if c["name"] == "FTCPROC"]
        assert sorted(processes) == ["p1", "p2"]            # the second student went to the idle process
    finally:
        for ctx in contexts:
            ctx.close()


def test_client_chosen_session_id_is_refused(classroom_server):
    base, _ = classroom_server
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(f"{base}/main?bokeh-session-id=chosen-by-a-student", timeout=TIMEOUT)
    assert refused.value.code == 403
    forged = generate_jwt_token("chosen-by-a-student", signed=False)
    assert first_message(base, forged, base) is None              # closed before any ACK


def test_sessions_are_signed_and_the_token_carries_no_cookie_or_header(classroom_server):
    base, secret = classroom_server
    token = page_token(f"{base}/main?fa1=0.4", {"Cookie": "jupyter-token=secret; other=1",
                                                 "Authorization": "Bearer secret", "X-Student": "alice"})
    key = secret.encode()
    assert check_token_signature(token, secret_key=key, signed=True)
    assert check_session_id_signature(get_session_id(token), secret_key=key, signed=True)
    payload = get_token_payload(token)
    assert payload["cookies"] == {} and payload["headers"] == {}
    assert payload["arguments"] == {"fa1": [b"0.4"]}              # the shared-link state still arrives
    assert "secret" not in str(payload)
    assert "ACK" in first_message(base, token, base)


def test_foreign_websocket_origin_is_refused(classroom_server):
    base, _ = classroom_server
    token = page_token(f"{base}/main")
    with pytest.raises(HTTPClientError) as refused:
        first_message(base, token, "http://elsewhere.example")
    assert refused.value.code == 403


@pytest.mark.browser
def test_dashboard_works_with_the_classroom_options(browser, classroom_server):
    base, _ = classroom_server
    ctx = browser.new_context(viewport={"width": 1680, "height": 1050})
    try:
        page = ctx.new_page()
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(f"{base}/main", wait_until="load")
        wait_drawn(page)
        drag_and_see_new_faults(page)
        assert errors == []
    finally:
        ctx.close()
