"""A ``panel serve`` with the options of ``make classroom`` (bound to 127.0.0.1).

It refuses a session id chosen by the client (in the URL or in a forged
websocket token), refuses websocket origins other than its own, copies no
cookie and no header into the session token, and still serves a working
dashboard to Chromium.
"""
from __future__ import annotations

import asyncio
from concurrent.futures import ThreadPoolExecutor
import re
import urllib.error
import urllib.request

import pytest
from bokeh.util.token import (check_session_id_signature, check_token_signature, generate_jwt_token,
                              get_session_id, get_token_payload)
from tornado.httpclient import HTTPClientError, HTTPRequest
from tornado.websocket import websocket_connect

from pagetools import drag_slider, source_column, wait_drawn

pytestmark = pytest.mark.server
TIMEOUT = 60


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
    # in a thread of its own: Playwright's sync API may already run an event loop in this one
    with ThreadPoolExecutor(max_workers=1) as pool:
        return pool.submit(asyncio.run, talk()).result()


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
        before = source_column(page, "faults_source", "fa1")
        drag_slider(page, "Fault amplitude F_a,1", 40)
        page.wait_for_function("""(before) => {
            const now = Array.from(Bokeh.documents[0].get_model_by_name('faults_source').data.fa1);
            return now.some((v, i) => v !== before[i]);
        }""", arg=before, timeout=TIMEOUT * 1000)
        assert errors == []
    finally:
        ctx.close()
