"""The first screen, lighter to build (issue 19): its plots drawn as before from fewer models, a
tab built when first shown drawing the run of that moment, and a page built ahead of its student
opening for that student (and no other browser)."""
from __future__ import annotations

import os
import re
import time
import urllib.request

import pytest

from app.classroom import POOL_HEADER
from app.serve import classroom_args, classroom_env, pool_env
from conftest import free_port, panel_serve, serve_behind_proxy
from pagetools import act, click_button, press_slider, show_tab, source_column
from bokeh.client.websocket import WebSocketClientConnectionWrapper
from bokeh.protocol import Protocol
from bokeh.protocol.receiver import Receiver
from test_classroom_server import TIMEOUT, ProtocolPage, first_message, in_thread, walk_models
from tornado.httpclient import HTTPRequest
from tornado.websocket import websocket_connect

pytestmark = pytest.mark.browser

JS_RENDERERS = """(name) => {
    const fig = Bokeh.documents[0].get_model_by_name(name);
    return fig.renderers.filter((r) => r.type === "GlyphRenderer").map((r) => {
        const view = Bokeh.index.find_one(r);
        const kind = (g) => g === "auto" ? "auto" : g.type;
        return {glyph: r.glyph.type, nonselection: kind(r.nonselection_glyph), muted: kind(r.muted_glyph),
                source: r.data_source.id, source_name: r.data_source.name, visible: r.visible,
                rows: Math.max(0, ...Object.values(r.data_source.data).map((c) => c.length)),
                derived: view != null && view.nonselection_glyph != null && view.muted_glyph != null};
    });
}"""

JS_TITLE = "(name) => Bokeh.documents[0].get_model_by_name(name).title.text"

LINES = {"outputs_fig": 6, "inputs_fig": 8, "faults_fig": 4}     # F, F*, F* original; u, u', +-S; f_a, estimates


def lines_drawn_without_copies(page, name: str) -> list[dict]:
    """The line renderers of figure ``name``: each with data, no selection or muted copy of its glyph
    sent from the server, and BokehJS's own copies built in the page."""
    renderers = page.evaluate(JS_RENDERERS, name)
    for r in renderers:
        assert r["glyph"] == "Line" and r["rows"] > 0, (name, r)
        assert (r["nonselection"], r["muted"], r["derived"]) == ("auto", "auto", True), (name, r)
    return renderers


def test_the_time_series_are_drawn_from_one_glyph_each(open_dashboard):
    page, errors = open_dashboard()
    for name, n in LINES.items():
        assert len(lines_drawn_without_copies(page, name)) == n, name
    assert errors == []


def test_the_regions_legend_keys_share_one_source_with_no_glyph_copies(open_dashboard):
    page, errors = open_dashboard()
    keys = [r for r in page.evaluate(JS_RENDERERS, "regions_fig") if r["source_name"] is None]
    assert len(keys) == 5                                     # three classes, plan infeasible, new target
    assert len({r["source"] for r in keys}) == 1 and keys[0]["rows"] == 1
    assert all((r["glyph"], r["nonselection"], r["muted"], r["derived"]) == ("Scatter", "auto", "auto", True)
               for r in keys), keys
    assert errors == []


def test_the_comparison_built_when_first_shown_draws_the_run_of_then(open_dashboard):
    """A slider moved before the tab was ever shown; then the tab, then replanning: the comparison
    shows the replanned run that the inputs show (min-max decimation keeps each curve's extremes)."""
    page, errors = open_dashboard("?fa1=-0.7&ta1=0.5")        # dynamically severe: replanning postpones
    assert press_slider(page, "Fault amplitude F_a,1", "ArrowRight") == "applied"
    show_tab(page, "Replanning comparison", "compare_source")
    assert page.evaluate(JS_TITLE, "compare_fig") == "Press \u201cApply replanning\u201d to compare"
    assert source_column(page, "compare_source", "t") == []
    assert act(page, lambda: click_button(page, "Apply replanning")) == "applied"
    page.wait_for_function(f"({JS_TITLE})('compare_fig') === \"u': replanned vs. original plan\"")
    lines_drawn_without_copies(page, "compare_fig")
    for i in (1, 2):
        drawn, applied = source_column(page, "compare_source", f"u{i}_with"), source_column(page, "inputs_source",
                                                                                         f"u{i}_free")
        assert max(drawn) == pytest.approx(max(applied)) and min(drawn) == pytest.approx(min(applied))
    assert errors == []


def fetch_page(url: str) -> tuple[str, str, str | None, str]:
    """The session token of the page at ``url``, the cookie it set, its ``X-Ftc-Pool`` header (a page
    built ahead says so, app/classroom/order.py) and its HTML."""
    with urllib.request.urlopen(url, timeout=TIMEOUT) as r:
        cookie = "; ".join(c.split(";", 1)[0] for c in r.headers.get_all("Set-Cookie") or [])
        html = r.read().decode()
        return re.search(r'"token":\s*"([^"]+)"', html).group(1), cookie, r.headers.get(POOL_HEADER), html


def pooled_page(base: str, log) -> tuple[str, str, str]:
    """The token, cookie and HTML of a page built ahead, asked for until the pool has one (it builds
    once no page was asked for in 2 s)."""
    deadline = time.monotonic() + 10 * TIMEOUT
    while True:
        time.sleep(3.0)
        token, cookie, pooled, html = fetch_page(f"{base}/main")
        if pooled == "built ahead":
            return token, cookie, html
        assert time.monotonic() < deadline, log.read_text()[-3000:]


@pytest.mark.server
def test_a_page_built_ahead_opens_for_its_student_and_no_other_browser(tmp_path):
    """``make classroom`` keeps pages built ahead; the one handed to a student was built for the pool's
    own request, and the session-to-browser binding (app/guard.py) refused the student's websocket."""
    port, log = free_port(), tmp_path / "panel.log"
    env = pool_env(classroom_env(os.environ), port, size=1)
    with panel_serve(classroom_args("127.0.0.1", port, address="127.0.0.1"), port, log, env) as base:
        token, cookie, _ = pooled_page(base, log)
        other_token, other, pooled, _ = fetch_page(f"{base}/main?fa1=0.3")   # a link: built for its browser
        assert pooled is None
        assert first_message(base, token, base, {"Cookie": other}) is None    # another browser: refused
        assert "ACK" in (first_message(base, token, base, {"Cookie": cookie}) or "closed")   # its student: served
        assert "ACK" in (first_message(base, other_token, base, {"Cookie": other}) or "closed")
        reply, request = in_thread(pull_reply(base, token, cookie))     # its document, serialised ahead
        assert reply.header["reqid"] == request.header["msgid"]
        models: dict = {}
        walk_models(reply.content["doc"], models)
        assert any(m.get("attributes", {}).get("title") == "Fault amplitude F_a,1" for m in models.values())


TOKEN_LIFETIME = 15    # s, --session-token-expiration of the next test (Bokeh's default: 300 s)


@pytest.mark.server
def test_a_page_built_ahead_outlives_the_token_it_was_built_with(tmp_path):
    """A class may come long after the pool was built: a page built ahead is handed out with a token
    made then (app.compat.fresh_token), which its websocket accepts; the pool keeps the page meanwhile."""
    from bokeh.util.token import get_token_payload

    port, log = free_port(), tmp_path / "panel.log"
    env = pool_env(classroom_env(os.environ), port, size=1)
    args = [*classroom_args("127.0.0.1", port, address="127.0.0.1"), "--session-token-expiration", str(TOKEN_LIFETIME)]
    with panel_serve(args, port, log, env) as base:
        pooled_page(base, log)                                  # the next one is built 2 s later, then waits
        time.sleep(TOKEN_LIFETIME + 5)
        token, cookie, _ = pooled_page(base, log)
        assert get_token_payload(token)["session_expiry"] >= time.time() + TOKEN_LIFETIME - 5
        assert "ACK" in (first_message(base, token, base, {"Cookie": cookie}) or "closed")


@pytest.mark.server
def test_a_page_built_ahead_is_kept_until_its_websocket_pulls_it(tmp_path):
    """Bokeh drops a session that has had no connection for a while (here after 0.1 s, checked every
    0.1 s), and a page built ahead has had none since its build: handed out, it is kept until its
    student's websocket pulls the document, which is the one whose roots the page holds."""
    port, log = free_port(), tmp_path / "panel.log"
    env = pool_env(classroom_env(os.environ), port, size=1)
    args = [*classroom_args("127.0.0.1", port, address="127.0.0.1"),
            "--check-unused-sessions", "100", "--unused-session-lifetime", "100"]
    with panel_serve(args, port, log, env) as base:
        token, cookie, html = pooled_page(base, log)
        time.sleep(1.0)                                         # ten checks for unused sessions
        reply, _ = in_thread(pull_reply(base, token, cookie))
        roots = [root["id"] for root in reply.content["doc"]["roots"]]
        assert roots and all(f'"{root}"' in html for root in roots)


@pytest.mark.server
def test_pages_are_built_ahead_behind_haproxy_too(tmp_path):
    """With ``PROCS=2`` each process keeps its pages built ahead: it asks for them as from the proxy's
    address, which app/guard.py answers (it refused the process's own); a student opens one through
    the proxy."""
    log = tmp_path / "serve.log"
    with serve_behind_proxy(log, pool=1) as base:
        token, cookie, _ = pooled_page(base, log)
        assert "ACK" in (first_message(base, token, base, {"Cookie": cookie}) or "closed")


async def pull_reply(base: str, token: str, cookie: str):
    """The PULL-DOC-REPLY to a PULL-DOC-REQ of the session of ``token``, and the request."""
    page = ProtocolPage(base, "pooled", [])
    page.cookie = cookie
    request = HTTPRequest(base.replace("http", "ws", 1) + "/main/ws", headers={"Origin": base, "Cookie": cookie},
                          request_timeout=10 * TIMEOUT)
    page.ws = WebSocketClientConnectionWrapper(
        await websocket_connect(request, subprotocols=["bokeh", token], max_message_size=1 << 27))
    page.receiver = Receiver(Protocol())
    try:
        while (await page.next()).msgtype != "ACK":
            pass
        pull = Protocol().create("PULL-DOC-REQ")
        await pull.send(page.ws)
        while (reply := await page.next()).msgtype != "PULL-DOC-REPLY":
            pass
        return reply, pull
    finally:
        page.close()
