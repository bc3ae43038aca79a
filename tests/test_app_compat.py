"""Canaries of app/compat.py: every Panel or Bokeh private name the dashboard uses, on the real upstream
object. A failure here after an upgrade names the workaround to revisit (measured on panel 1.9.6,
bokeh 3.9.2)."""
from __future__ import annotations

import hashlib
import inspect
import os
import subprocess
import sys
import weakref
from pathlib import Path

import bokeh
import panel as pn
import panel.io.resources
import pytest
from bokeh.document import Document
from bokeh.protocol import Protocol
from bokeh.resources import CDN
from bokeh.server.connection import ServerConnection
from bokeh.server.contexts import BokehSessionContext
from bokeh.server.session import ServerSession
from bokeh.server.tornado import BokehTornado
from panel.io.application import Application
from panel.io.server import DocHandler
from panel.io.state import set_curdoc, state
from panel.reactive import Syncable

from app.compat import MEASURED_ON, KeptStyleSheets, NoDebounce, collected_patches, locked_session, skip_mathjax
from app.widgets import HTML, Alert, Markdown, ReleaseSlider
from test_app_hold import locked, served_session

UPSTREAM_UPDATE_SHA256 = "613bc39eb9e70c3b234aee371f2d00eb3964a3cb8fb27bb1f0fe0c994c18036d"
"""``HTMLBasePane._update`` of panel 1.9.6, which :class:`KeptStyleSheets` replaces."""


def minor(version: str) -> tuple[int, int]:
    return tuple(int(x) for x in version.split(".")[:2])


def test_the_installed_versions_are_the_measured_minor_versions():
    assert minor(pn.__version__) == minor(MEASURED_ON["panel"])
    assert minor(bokeh.__version__) == minor(MEASURED_ON["bokeh"])


# -- Bokeh's ServerSession (app.hold) ----------------------------------------------------------------
def test_server_session_queues_its_writes_while_locked_and_only_then():
    doc, session, sockets, _source, _x = served_session(clients=1)
    assert session._pending_writes is None and locked_session(doc) is None      # outside a callback
    seen = []
    locked(session, lambda: seen.append((type(session._pending_writes), locked_session(doc))))
    assert seen == [(list, session)]                                              # inside: a list of writes
    assert doc.session_context.session is session                               # public: the context's session


def test_server_session_receives_the_documents_changes_through_its_document_patched():
    doc, session, sockets, source, _x = served_session(clients=1)
    assert list(inspect.signature(ServerSession._document_patched).parameters) == ["self", "event"]
    caught = []

    def change():
        with collected_patches(session) as patched:                             # looked up on the instance
            source.data = {"y": [3.0]}
        caught.extend(patched)
        assert session._pending_writes == []                                     # nothing sent meanwhile
    locked(session, change)
    assert [e.kind for e in caught] == ["ColumnDataChanged"] and sockets[0].sent == []
    assert "_document_patched" not in vars(session)


def test_server_session_knows_its_connections_their_sockets_and_the_patching_one():
    _doc, session, sockets, _source, _x = served_session(clients=2)
    assert isinstance(session._subscribed_connections, set)
    conns = list(session._subscribed_connections)
    assert all(isinstance(c, ServerConnection) for c in conns)
    assert {id(c._socket) for c in conns} == {id(s) for s in sockets}
    assert session._current_patch_connection is None
    assert "_current_patch_connection" in inspect.getsource(ServerSession._handle_patch)
    assert all(isinstance(c.protocol, Protocol) for c in conns)


# -- Panel's MathJax bundle (app.main) ----------------------------------------------------------------
def test_panel_decides_on_mathjax_by_its_panel_use_mathjax(monkeypatch):
    assert list(inspect.signature(panel.io.resources._panel_use_mathjax).parameters) == ["roots"]
    root = pn.pane.HTML("x").get_root(Document())

    def mathjax() -> list[str]:
        return [str(f) for f in panel.io.resources.bundle_resources([root], CDN).js_files if "mathjax" in str(f)]
    assert panel.io.resources._panel_use_mathjax([root]) and mathjax()        # an HTML pane brings MathJax
    monkeypatch.setattr(panel.io.resources, "_panel_use_mathjax", panel.io.resources._panel_use_mathjax)
    skip_mathjax()
    assert mathjax() == []


# -- Panel's debounce (app.widgets.ReleaseSlider) ---------------------------------------------------------
class ServedDocument(Document):
    """A document with a session context, recording the time-outs it is asked for."""

    session_context = True

    def __init__(self):
        super().__init__()
        self.timeouts = []

    def add_timeout_callback(self, callback, timeout_milliseconds):
        self.timeouts.append(timeout_milliseconds)


@pytest.mark.parametrize("slider, wait", [(pn.widgets.FloatSlider, 50), (ReleaseSlider, 0)])
def test_a_browser_change_waits_the_widgets_debounce(slider, wait):
    assert pn.widgets.FloatSlider._debounce == 50 and issubclass(ReleaseSlider, NoDebounce)
    doc, widget = ServedDocument(), slider(start=0, end=1, value=0.5)
    model = widget.get_root(doc)
    widget._server_change(doc, model.ref["id"], None, "value_throttled", 0.5, 0.7)
    assert doc.timeouts == [wait]
    assert "self._debounce" in inspect.getsource(Syncable._server_change)


# -- Panel's update of an HTML pane (app.widgets) -----------------------------------------------------------
def test_the_text_panes_update_is_upstreams_as_measured():
    for pane in (pn.pane.HTML, pn.pane.Markdown, pn.pane.Alert):
        assert pane._update.__qualname__ == "HTMLBasePane._update"
    source = inspect.getsource(pn.pane.HTML._update)
    assert hashlib.sha256(source.encode()).hexdigest() == UPSTREAM_UPDATE_SHA256, source
    assert list(inspect.signature(pn.pane.HTML._get_properties).parameters) == ["self", "doc"]
    for ours in (HTML, Markdown, Alert):
        assert ours._update is KeptStyleSheets._update


@pytest.mark.parametrize("pane, kept", [(pn.pane.HTML, False), (HTML, True)])
def test_a_text_change_in_a_template_changes_upstreams_style_sheets_not_ours(pane, kept):
    doc = Document()
    with set_curdoc(doc):
        text = pane("a")
        pn.template.BootstrapTemplate(main=[text]).server_doc(doc)
        models = [model for model, _parent in text._models.values()]
        before = [list(m.stylesheets) for m in models]
        text.object = "b"
    assert models and all(m.text == "b" for m in models)
    assert ([list(m.stylesheets) for m in models] == before) is kept


ROOT = Path(__file__).resolve().parents[1]


# -- classroom: pages built in arrival order, off the event loop -----------------------------------

def test_panel_builds_the_page_in_the_handlers_get_session():
    assert inspect.iscoroutinefunction(inspect.unwrap(DocHandler.get))
    assert inspect.iscoroutinefunction(inspect.unwrap(DocHandler.get_session))
    assert "await self.get_session()" in inspect.getsource(DocHandler.get)
    assert "self.write(page)" in inspect.getsource(DocHandler.get)


def test_bokeh_awaits_the_session_created_hook_before_building_on_the_loop():
    source = inspect.getsource(__import__("bokeh.server.contexts", fromlist=["x"]).ApplicationContext
                               .create_session_if_needed)
    assert source.index("await self._application.on_session_created") < source.index(
        "self._application.initialize_document(doc)")
    assert inspect.iscoroutinefunction(Application.on_session_created)
    assert "_document" in inspect.getsource(BokehSessionContext.__init__)


def test_panel_keys_a_documents_thread_on_state_thread_id():
    assert isinstance(state._thread_id_, weakref.WeakKeyDictionary)
    assert "state._thread_id_[doc] = threading.get_ident()" in inspect.getsource(Application.initialize_document)


def test_bokeh_pull_is_a_classmethod_awaited_per_message():
    assert isinstance(inspect.getattr_static(ServerSession, "pull"), classmethod)
    assert hasattr(ServerSession, "block_expiration") and hasattr(ServerSession, "unblock_expiration")
    assert "session_token_expiration" in inspect.signature(BokehTornado.__init__).parameters


@pytest.mark.slow
def test_installed_once_and_idempotent():
    """In a process of its own: the patches stay out of this one, whose canaries read upstream."""
    code = """
import inspect
from app import compat
from bokeh.server.session import ServerSession
from panel.io.application import Application
from panel.io.server import DocHandler
upstream = DocHandler.get
compat.serve_pages_in_order()
get, initialize = DocHandler.get, Application.initialize_document
compat.serve_pages_in_order()
assert get is not upstream and DocHandler.get is get and Application.initialize_document is initialize
assert isinstance(inspect.getattr_static(ServerSession, "pull"), classmethod)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr
