"""Canaries of app/compat/ (the fence): every Panel or Bokeh private name the dashboard uses, on the real upstream
object. A failure here after an upgrade names the workaround to revisit (measured on panel 1.9.6,
bokeh 3.9.2)."""
from __future__ import annotations

import asyncio
import hashlib
import inspect
import os
import subprocess
import sys
import weakref
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import bokeh
import panel as pn
import panel.io.resources
import panel.io.server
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

from app.compat import (MEASURED_ON, SAME_STYLE_KEPT_JS, KeptStyleSheets, NoDebounce, collected_patches, keep_same_style_sheets,
                        locked_session, skip_mathjax)
from app.widgets import HTML, Alert, Markdown, ReleaseSlider
from test_app_hold import locked, served_session

UPSTREAM_UPDATE_SHA256 = "613bc39eb9e70c3b234aee371f2d00eb3964a3cb8fb27bb1f0fe0c994c18036d"
"""``HTMLBasePane._update`` of panel 1.9.6, which :class:`KeptStyleSheets` replaces."""
UPSTREAM_DEFAULTS_SHA256 = {
    "PropertyDescriptor._get_default": "6173b5a328b12fc37a7b37c843dc858d2854de88cc2de73dbc20f05ece204918",
    "PropertyDescriptor.instance_default": "25b04bb55f48691353db147b9b05735d8bd414f6b2e1cb3ebd3b79e22aedcbb3",
    "Property.themed_default": "6285cc20a790587563ce1bcf3807381b5f906df6cf36137d811fad549590304c",
}
"""What a property's default is made of in bokeh 3.9.2, which :func:`keep_stable_defaults` keeps."""
UPSTREAM_QUERY_SHA256 = "e864a09d384658f4dc59d87fbba3c4893d7f5f60cfa6960edc35c91ec03bc4d8"
"""``HasProps.query_properties_with_values`` of bokeh 3.9.2, which :func:`serialise_set_values_only` reorders."""
UPSTREAM_PATCH_CSS_SHA256 = "d2cdf392b550b503c474f5fc3d982213e59353c00646cfe0520629da1d20f61b"
"""``panel.io.resources.patch_model_css`` of panel 1.9.6, which :func:`patch_css_from_the_index` feeds."""
UPSTREAM_MODIFIERS_SHA256 = "c0320644de96a982ca0e76b635e7989ff577dbd96cb55340f068a8570925f6d0"
"""``Design._get_modifiers`` of panel 1.9.6, whose answers :func:`keep_design_modifiers` keeps."""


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


# -- BokehJS's InlineStyleSheet (app.main): the shipped BokehJS, as the page runs it ------------------------
BOKEH_JS = Path(bokeh.__file__).parent / "server" / "static" / "js" / "bokeh.js"


def test_bokehjs_rewrites_a_renderers_style_sheet_on_every_paint_through_its_update():
    js = BOKEH_JS.read_text()
    start = js.index("class InlineStyleSheet extends StyleSheet {\n        constructor(css, id")   # core/dom's
    sheet = js[start:js.index("class GlobalInlineStyleSheet", start)]
    assert "_update(css) {\n            this.el.textContent = css;\n        }" in sheet      # the write skipped
    assert "replace(css, styles) {\n            this._update(this._to_css(css, styles));" in sheet
    paint = js[js.index("paint(ctx) {\n            // It would be better to update geometry"):]    # RendererView's
    assert paint.index("this.update_position();") < paint.index("this._paint(ctx);")          # on each paint
    position = paint[paint.index("update_position() {"):]
    assert position.index("position.replace(`") < position.index("\n        }\n")            # a new text each time
    assert "main.require = require;" in js                           # its modules, as Bokeh.require
    assert '"core/dom":' in js


def test_the_same_style_patch_runs_once_the_page_is_ready():
    doc = Document()
    keep_same_style_sheets(doc)
    (callback,), = doc.callbacks.js_event_callbacks.values()
    assert list(doc.callbacks.js_event_callbacks) == ["document_ready"]
    assert callback.code == SAME_STYLE_KEPT_JS and "InlineStyleSheet.prototype" in callback.code
    assert "callbacks" in doc.to_json().content                             # sent with the page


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
from app.classroom import serve_pages_in_order
from bokeh.server.session import ServerSession
from panel.io.application import Application
from panel.io.server import DocHandler
upstream = DocHandler.get
serve_pages_in_order()
get, initialize = DocHandler.get, Application.initialize_document
serve_pages_in_order()
assert get is not upstream and DocHandler.get is get and Application.initialize_document is initialize
assert isinstance(inspect.getattr_static(ServerSession, "pull"), classmethod)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr


def in_own_process(code: str) -> None:
    """Run ``code`` in a Python process of its own (the patches stay out of this one)."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 0, done.stderr


# -- Bokeh's property defaults (app.main) -------------------------------------------------------------
def test_a_property_default_is_made_from_its_class_and_the_documents_theme_only():
    from bokeh.core.property.bases import Property
    from bokeh.core.property.descriptors import PropertyDescriptor

    for f in (PropertyDescriptor._get_default, PropertyDescriptor.instance_default, Property.themed_default):
        assert hashlib.sha256(inspect.getsource(f).encode()).hexdigest() == UPSTREAM_DEFAULTS_SHA256[f.__qualname__]
    assert list(inspect.signature(PropertyDescriptor._get_default).parameters) == ["self", "obj"]
    assert list(inspect.signature(PropertyDescriptor.has_unstable_default).parameters) == ["self", "obj"]


def test_stable_defaults_are_worked_out_once_per_class_and_read_as_before():
    in_own_process("""
from bokeh.core.property.descriptors import PropertyDescriptor
from bokeh.document import Document
from bokeh.models import ColumnDataSource, GlyphRenderer, Line, Span
from bokeh.plotting import figure
from bokeh.themes import Theme
from app.compat import keep_stable_defaults

def everything(models):
    return [sorted((k, repr(v)) for k, v in m.properties_with_values(include_defaults=True).items()
                   if k not in ("id",)) for m in models]

p = figure(); p.line([1, 2], [3, 4]); p.scatter([1], [2])
before = everything(p.references())
worked = []
upstream = PropertyDescriptor.instance_default
PropertyDescriptor.instance_default = lambda self, obj: worked.append(self.name) or upstream(self, obj)
keep_stable_defaults()
keep_stable_defaults()                                   # idempotent
assert everything(p.references()) == before              # every value read as before
worked.clear()
assert [Span().line_dash for _ in range(3)] == [[]] * 3 and worked.count("line_dash") == 1   # once per class
a, b = GlyphRenderer(), GlyphRenderer()                  # unstable defaults: one each, as before
assert a.view is not b.view and a.tags is not b.tags
line = Line(); line.line_width = 3
assert line.line_width == 3 and Line().line_width == 1
doc = Document(); themed = Line(); doc.add_root(GlyphRenderer(data_source=ColumnDataSource(), glyph=themed))
doc.theme = Theme(json={"attrs": {"Line": {"line_width": 7}}})   # the document's theme still wins
assert themed.line_width == 7 and Line().line_width == 1
""")


# -- Panel's design modifiers (app.main) ---------------------------------------------------------------
def test_design_modifiers_are_made_from_the_design_the_viewables_class_and_the_theme():
    from panel.theme.base import Design
    from panel.viewable import Viewable

    source = inspect.getsource(Design._get_modifiers)
    assert hashlib.sha256(source.encode()).hexdigest() == UPSTREAM_MODIFIERS_SHA256, source
    assert list(inspect.signature(Design._get_modifiers).parameters) == ["viewable", "theme", "isolated"]
    assert hasattr(inspect.getattr_static(Viewable, "_instantiate_design").__func__, "cache_info")  # one theme each


def test_panel_says_whether_it_runs_in_pyodide_by_state_is_pyodide():
    """``keep_design_modifiers`` keys its answers on whether the page is served, worked out as
    ``Design._get_modifiers`` itself does from ``state._is_pyodide`` and ``state.curdoc``."""
    from panel.theme.base import Design

    assert state._is_pyodide is False                         # a Python server, not a browser's Pyodide
    assert "state._is_pyodide" in inspect.getsource(Design._get_modifiers)


def test_design_modifiers_are_worked_out_once_and_answered_as_before():
    in_own_process("""
import panel as pn
from bokeh.document import Document
from panel.io.state import set_curdoc
from panel.theme.base import Design
from app.compat import keep_design_modifiers

panes = [pn.pane.HTML("a"), pn.pane.Markdown("b"), pn.Column(), pn.widgets.FloatSlider(), pn.pane.Bokeh(None)]
design = pn.theme.Bootstrap(theme="default")
def answers():
    return [design._get_modifiers(v, design.theme, isolated) for v in panes for isolated in (True, False)]
with set_curdoc(Document()):
    before = answers()
    keep_design_modifiers()
    keep_design_modifiers()                               # idempotent
    assert answers() == before
    first = design._get_modifiers(panes[0], design.theme)[0]
    first["stylesheets"].append("x.css"); first["margin"] = 99   # a caller's changes stay its own
    assert answers() == before
assert len(Design._ftc_kept_modifiers) == len(before)
""")


# -- Bokeh's document validation (app.main) --------------------------------------------------------------
def test_pages_are_checked_here_not_on_each_build():
    from bokeh.core.validation import check_integrity

    from app.dashboard import Dashboard

    in_own_process("""
import runpy
from bokeh.settings import settings
assert settings.perform_document_validation() and settings.perform_error_diagnostics()
runpy.run_path("app/main.py", run_name="__main__")
assert not settings.perform_document_validation() and not settings.perform_error_diagnostics()
""")
    from bokeh.settings import settings

    assert settings.perform_error_diagnostics()           # so every model callback's signature is checked below
    doc = Document()
    with set_curdoc(doc):
        dashboard = Dashboard()
        dashboard.template().server_doc(doc)
        first = check_integrity(list(doc.models))
        for tabs in (dashboard.left_tabs, dashboard.right_tabs):     # the views built when first shown
            for k in range(len(tabs)):
                tabs.active = k
        every = check_integrity(list(doc.models))
    assert (first.error, first.warning, every.error, every.warning) == ([], [], [], [])


# -- Bokeh's serialisation (app.main) ------------------------------------------------------------------
def test_bokeh_serialises_a_model_from_its_query_of_values_without_defaults():
    from bokeh.core.has_props import HasProps

    source = inspect.getsource(HasProps.query_properties_with_values)
    assert hashlib.sha256(source.encode()).hexdigest() == UPSTREAM_QUERY_SHA256, source
    assert "properties_with_values(include_defaults=settings.serialize_include_defaults())" in inspect.getsource(
        HasProps.to_serializable)
    assert not bokeh.settings.settings.serialize_include_defaults()


def test_a_model_keeps_its_set_values_and_its_unstable_defaults_read_in_their_own_dicts():
    """``serialise_set_values_only`` selects the properties to read from ``HasProps._property_values`` (the
    values set), ``._unstable_default_values`` (a mutable default once read: a list, a dict) and the
    theme's; it walks ``properties(_with_props=True)``, the names in the class's order."""
    from bokeh.core.has_props import HasProps
    from bokeh.models import Div

    div = Div(text="set")
    assert div._property_values == {"text": "set"}
    assert "css_classes" in div._unstable_default_values and "css_classes" not in div._property_values   # a list
    assert "width" not in div._unstable_default_values and "width" not in div._property_values          # stable
    div.css_classes = ["set too"]                             # once set, a value of its own
    assert div._property_values["css_classes"] == ["set too"] and "css_classes" not in div._unstable_default_values
    names = div.properties(_with_props=True)
    assert isinstance(names, dict) and list(names) == list(Div.properties(_with_props=True))
    assert set(names) == div.properties() and "text" in names
    assert "_with_props" in inspect.signature(HasProps.properties).parameters


def test_a_page_serialises_as_before_reading_only_what_is_sent():
    in_own_process("""
from bokeh.core.property.descriptors import PropertyDescriptor
from bokeh.document import Document
from panel.io.state import set_curdoc
from app.compat import serialise_set_values_only
from app.dashboard import Dashboard

def models(doc):
    \"\"\"Every model the document's JSON holds, by id: its type and attributes (references by id, buffers as
    bytes; the order a model first appears in varies from call to call upstream).\"\"\"
    found = {}
    def norm(x):
        if isinstance(x, dict):
            if x.get("type") == "object" and "id" in x:
                if "attributes" in x or "name" in x:
                    found.setdefault(x["id"], (x.get("name"), norm(x.get("attributes", {}))))
                return {"ref": x["id"]}
            return {k: norm(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [norm(v) for v in x]
        return bytes(x.data) if type(x).__name__ == "Buffer" else x
    norm(doc.to_json().content)
    return found

doc = Document()
with set_curdoc(doc):
    dashboard = Dashboard()
    dashboard.template().server_doc(doc)
    for tabs in (dashboard.left_tabs, dashboard.right_tabs):
        for k in range(len(tabs)):
            tabs.active = k
read = []
upstream = PropertyDescriptor.get_value
PropertyDescriptor.get_value = lambda self, obj: read.append(self.name) or upstream(self, obj)
before, n_before = models(doc), len(read)
serialise_set_values_only()
serialise_set_values_only()                               # idempotent
read.clear()
assert models(doc) == before and len(before) > 500
assert len(read) < n_before / 2, (len(read), n_before)
""")


# -- Panel's style sheets of a served page (app.main) ------------------------------------------------------
def test_a_served_page_rewrites_its_style_sheets_one_root_at_a_time():
    source = inspect.getsource(panel.io.resources.patch_model_css)
    assert hashlib.sha256(source.encode()).hexdigest() == UPSTREAM_PATCH_CSS_SHA256, source
    assert "root.select({'type': ImportedStyleSheet})" in source and "root.document" in source
    served = inspect.getsource(panel.io.server.server_html_page_for_session)
    assert "for root in doc.roots:\n        patch_model_css(root, dist_url=dist_url)" in served


def test_style_sheets_are_found_in_the_documents_index_and_rewritten_as_before(monkeypatch):
    from bokeh.model import Model
    from bokeh.models import ImportedStyleSheet

    from app.compat import patch_css_from_the_index

    def page() -> Document:
        doc = Document()
        with set_curdoc(doc):
            pn.template.BootstrapTemplate(main=[pn.pane.HTML("a"), pn.Column(pn.widgets.FloatSlider())],
                                          sidebar=[pn.pane.Markdown("b")]).server_doc(doc)
        return doc

    def urls(doc: Document) -> list[str]:
        return sorted(m.url for m in doc.models if isinstance(m, ImportedStyleSheet))

    upstream, ours, untouched = page(), page(), urls(page())
    for root in upstream.roots:
        panel.io.server.patch_model_css(root, "static/extensions/panel/")
    monkeypatch.setattr(panel.io.server, "patch_model_css", panel.io.server.patch_model_css)
    patch_css_from_the_index()
    patch_css_from_the_index()                                # idempotent
    monkeypatch.setattr(Model, "select", lambda *a: pytest.fail("a root's graph walked"))
    for root in ours.roots:
        panel.io.server.patch_model_css(root, "static/extensions/panel/")
    assert urls(ours) == urls(upstream) != untouched


# -- the interpreter's switch interval while a page is built (app.compat) ------------------------------
def test_a_build_hands_the_interpreter_over_sooner_and_only_while_it_runs():
    from app.classroom import BUILD_SWITCH_INTERVAL, handing_over_sooner

    idle = sys.getswitchinterval()
    assert BUILD_SWITCH_INTERVAL < idle
    with handing_over_sooner():
        assert sys.getswitchinterval() == pytest.approx(BUILD_SWITCH_INTERVAL)
    assert sys.getswitchinterval() == idle
    with pytest.raises(RuntimeError), handing_over_sooner():
        raise RuntimeError("a failed build")
    assert sys.getswitchinterval() == idle
    from app.classroom import order

    assert "build_documents_in(BUILDER, handing_over_sooner)" in inspect.getsource(order.serve_pages_in_order)


# -- a pooled page's PULL-DOC-REPLY made ahead, sent in turn (app.compat) -------------------------------

def small_document() -> Document:
    import numpy as np
    from bokeh.models import ColumnDataSource
    from bokeh.plotting import figure

    doc, plot = Document(), figure(title="ahead")
    plot.line("x", "y", source=ColumnDataSource({"x": np.arange(50.0), "y": np.arange(50.0) ** 2}))
    doc.add_root(plot)
    return doc


def sent_form(reply) -> tuple[str, list[bytes]]:
    """A reply's content as sent, its buffers' ids replaced by their order, and its buffers' bytes."""
    text = reply.content_json
    for k, buffer in enumerate(reply.buffers):
        text = text.replace(f'"{buffer.id}"', f'"buffer-{k}"')
    return text, [bytes(b.to_bytes()) for b in reply.buffers]


def test_bokeh_makes_a_pull_reply_from_the_document_and_sends_its_cached_json_text():
    from bokeh.protocol.message import Message
    from bokeh.protocol.messages.pull_doc_reply import pull_doc_reply
    from bokeh.server.views.ws import WSHandler

    assert list(inspect.signature(pull_doc_reply.create).parameters)[:2] == ["request_id", "document"]
    reply = pull_doc_reply.create("r1", small_document())
    assert reply.header["reqid"] == "r1" and reply._header_json is None      # the header's text made when sent
    assert reply.content_json is reply.content_json                           # worked out once, then kept
    assert "self.content_json" in inspect.getsource(Message.send)
    assert "await message.send(self)" in inspect.getsource(WSHandler.send_message)
    assert "self.header_json" in inspect.getsource(Message.send)


def test_a_pooled_pages_pull_uses_the_reply_made_ahead_equal_to_a_fresh_one_and_only_once():
    from bokeh.protocol.messages.pull_doc_reply import pull_doc_reply

    from app.classroom import reply_made_ahead, serialise_ahead

    doc = small_document()
    serialise_ahead(doc)
    reply = reply_made_ahead(doc, "pull-1", asyncio.Lock())
    assert reply is not None and reply.header["reqid"] == "pull-1"
    assert sent_form(reply) == sent_form(pull_doc_reply.create("pull-1", doc))
    assert reply_made_ahead(doc, "pull-2", asyncio.Lock()) is None           # a second pull serialises again
    assert not doc.callbacks.change_callbacks()                               # nothing left on the document


def test_a_reply_made_ahead_is_dropped_once_the_document_changed():
    from app.classroom import reply_made_ahead, serialise_ahead

    doc = small_document()
    serialise_ahead(doc)
    doc.roots[0].title.text = "changed since"
    assert reply_made_ahead(doc, "pull-1", asyncio.Lock()) is None
    assert not doc.callbacks.change_callbacks()


def test_a_reply_made_ahead_outlives_a_session_callback_added_and_removed():
    # a timeout callback (the link's write after a result) is no change of what the reply holds; counting
    # it made every pooled page's pull serialise on the event loop (30 at once: page open p95 0.50 -> 2.87 s)
    from bokeh.protocol.messages.pull_doc_reply import pull_doc_reply

    from app.classroom import reply_made_ahead, serialise_ahead

    doc = small_document()
    serialise_ahead(doc)
    doc.remove_timeout_callback(doc.add_timeout_callback(lambda: None, 300))
    reply = reply_made_ahead(doc, "pull-1", asyncio.Lock())
    assert reply is not None and sent_form(reply) == sent_form(pull_doc_reply.create("pull-1", doc))


class Socket:
    """Stands for a WSHandler in ``Message.send``: records what it is sent, a loop turn a message."""

    def __init__(self, name: str, sent: list[str]) -> None:
        from tornado.locks import Lock

        self.name, self.sent, self.write_lock = name, sent, Lock()

    async def write_message(self, message, binary: bool = False, locked: bool = True) -> None:
        self.sent.append(self.name)
        await asyncio.sleep(0)


def run_apart(coro):
    """``asyncio.run(coro)`` on an event loop in a thread of its own (the browser tests leave one running
    in the main thread)."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        return pool.submit(asyncio.run, coro).result()


def test_replies_made_ahead_are_sent_one_after_the_other_in_the_order_of_the_pulls():
    from app.classroom import reply_made_ahead, serialise_ahead

    async def pull_three() -> list[str]:
        sent: list[str] = []
        turns, docs = asyncio.Lock(), [small_document() for _ in range(3)]
        for doc in docs:
            serialise_ahead(doc)
        replies = [reply_made_ahead(doc, f"pull-{k}", turns) for k, doc in enumerate(docs)]
        await asyncio.gather(*(r.send(Socket(str(k), sent)) for k, r in enumerate(replies)))
        return sent

    sent = run_apart(pull_three())
    assert len(sent) > 3 * 3                                  # header, metadata, content and buffers each
    assert sent == sorted(sent)                               # all of the first page's, then the second's, ...


@pytest.mark.parametrize("arriving", [True, False], ids=["students-arriving", "students-in"])
def test_the_pool_builds_no_page_while_a_students_update_is_pending_and_does_once_they_are_quiet(monkeypatch,
                                                                                                 arriving):
    import time

    from tornado.httpclient import AsyncHTTPClient

    from app.classroom.policy import POOL_IDLE, UPDATES_QUIET
    from app.classroom.pool import _Pages

    fetched: list[str] = []

    class Refused:
        code, reason, body = 503, "refused by the test", b""

    async def fetch(self, url, **kwargs):
        fetched.append((url, kwargs["headers"].get("Host")))
        return Refused()                                      # the pool stops on a failed build

    monkeypatch.setattr(AsyncHTTPClient, "fetch", fetch)
    pages, quiet = _Pages(), [0.0]
    pages.size, pages.url = 1, "http://127.0.0.1:9/main"
    pages.host = "127.0.0.1:5006"                             # the proxy's, behind HAProxy
    pages.updates_quiet = lambda: quiet[0]
    if arriving:
        pages.demand.arrived(time.monotonic())                # a burst: built in the students' shortest pause
    pause = UPDATES_QUIET if arriving else POOL_IDLE          # once they are in, only in a longer one

    async def run() -> None:
        refill = asyncio.ensure_future(pages.refill())
        for _ in range(10):                                   # an update pending all along: no build
            await asyncio.sleep(0.06)
        quiet[0] = 0.9 * pause                                # not quiet long enough yet: no build
        for _ in range(3):
            await asyncio.sleep(0.06)
        assert fetched == [] and not refill.done()
        quiet[0] = pause                                      # the students' updates are over: it builds
        await asyncio.wait_for(refill, 30)

    run_apart(run())
    assert fetched == [("http://127.0.0.1:9/main", "127.0.0.1:5006")]


def test_a_slow_students_reply_made_ahead_does_not_hold_back_the_next_ones():
    from app.classroom import reply_made_ahead, serialise_ahead

    class Stuck(Socket):
        async def write_message(self, message, binary: bool = False, locked: bool = True) -> None:
            self.sent.append(self.name)
            await asyncio.Event().wait()                      # a student who never reads

    async def pull_two() -> list[str]:
        sent: list[str] = []
        turns, docs = asyncio.Lock(), [small_document() for _ in range(2)]
        for doc in docs:
            serialise_ahead(doc)
        slow, next_one = (reply_made_ahead(doc, f"pull-{k}", turns) for k, doc in enumerate(docs))
        stuck = asyncio.ensure_future(slow.send(Stuck("slow", sent)))
        await asyncio.wait_for(next_one.send(Socket("next", sent)), 30)
        stuck.cancel()
        return sent

    sent = run_apart(pull_two())
    assert sent[0] == "slow" and sent.count("slow") == 1 and sent.count("next") > 3


# -- a pooled page's session token made again as it is handed out (app.compat) ----------------------------

class TokenApp:
    """What :func:`fresh_token` reads of Bokeh's ``BokehTornado``: its secret and token lifetime."""

    secret_key, sign_sessions, session_token_expiration = b"a" * 32, True, 300


def signed_session(expiration: int) -> ServerSession:
    from bokeh.util.token import generate_jwt_token, generate_session_id

    session_id = generate_session_id(secret_key=TokenApp.secret_key, signed=True)
    token = generate_jwt_token(session_id, secret_key=TokenApp.secret_key, signed=True, expiration=expiration,
                               extra_payload={"headers": {}, "cookies": {}, "arguments": {"x": [b"1"]}})
    return ServerSession(session_id, small_document(), token=token)


def test_panels_websocket_refuses_an_expired_token_of_a_session_that_exists():
    # why a page built ahead cannot keep the token it was built with: the pool outlives it
    session = signed_session(expiration=-1)
    with pytest.raises(RuntimeError, match="expired"):
        panel.io.server._validate_token_for_resign(session.token, TokenApp.secret_key, True)
    assert "_validate_token_for_resign(" in inspect.getsource(panel.io.server.WSHandler._async_open)


def test_a_served_page_holds_its_session_token_once_in_its_render_item():
    from bokeh.resources import Resources

    session = signed_session(expiration=300)
    html = panel.io.server.server_html_page_for_session(session, Resources(mode="cdn"), "a page")
    assert html.count(session.token) == 1 and f'"token":"{session.token}"' in html.replace(" ", "")
    assert "token = session.token" in inspect.getsource(DocHandler.get)     # a new session's page: its own token


def test_a_page_built_ahead_is_handed_out_with_a_token_made_now_for_the_same_session():
    import time

    from bokeh.util.token import check_token_signature, get_session_id, get_token_payload

    from app.classroom.pool import _Ready

    session = signed_session(expiration=-600)                # built long before its student came
    html = f'<script>{{"token":"{session.token}","roots":{{}}}}</script>'.encode()
    before = time.time()
    handed = _Ready(html, session).handed_out(TokenApp).decode()
    token = handed.split('"token":"', 1)[1].split('"', 1)[0]
    assert handed == html.decode().replace(session.token, token) and token != session.token
    assert check_token_signature(token, secret_key=TokenApp.secret_key, signed=True)
    assert get_session_id(token) == session.id
    payload, old = get_token_payload(token), get_token_payload(session.token)
    assert before + 300 - 1 <= payload.pop("session_expiry") <= time.time() + 300
    old.pop("session_expiry")
    assert payload == old
    panel.io.server._validate_token_for_resign(token, TokenApp.secret_key, True)    # Panel's websocket takes it


def test_bokeh_drops_an_unconnected_session_by_the_time_since_its_last_connection_unless_blocked():
    # a page built ahead had no connection since its build: once handed out, the next check (every 17 s)
    # would drop it before its student's websocket came, unless it is kept until then (app.classroom.pool._Pages)
    from bokeh.server.contexts import ApplicationContext

    source = inspect.getsource(ApplicationContext._cleanup_sessions)
    assert "session.connection_count == 0" in source and "session.milliseconds_since_last_unsubscribe >" in source
    assert "not session.expiration_blocked" in source
    assert "self._last_unsubscribe_time = current_time()" in inspect.getsource(ServerSession.__init__)


def test_a_page_handed_out_is_kept_until_its_student_pulls_it_then_may_expire():
    from app.classroom.pool import _Pages, _Ready

    async def hand_out_then_pull() -> list[bool]:
        pages, session = _Pages(), signed_session(expiration=300)
        session.block_expiration()                             # as the pool keeps it
        pages.hand_out(_Ready(f'"token":"{session.token}"'.encode(), session), TokenApp)
        kept = [session.expiration_blocked]
        pages.pulled_by_student(session)
        pages.pulled_by_student(session)                       # a second pull: nothing more to release
        pages.pulled_by_student(signed_session(expiration=300))     # not a page handed out: a no-op
        return [*kept, session.expiration_blocked, bool(pages.handed)]

    assert run_apart(hand_out_then_pull()) == [True, False, False]


def test_a_page_handed_out_and_never_pulled_may_expire_once_its_token_has():
    from app.classroom.pool import _Pages, _Ready

    class ShortLived(TokenApp):
        session_token_expiration = 0.05

    async def hand_out_and_wait() -> list[bool]:
        pages, session = _Pages(), signed_session(expiration=300)
        session.block_expiration()
        pages.hand_out(_Ready(f'"token":"{session.token}"'.encode(), session), ShortLived)
        kept = session.expiration_blocked
        await asyncio.sleep(0.3)
        return [kept, session.expiration_blocked, bool(pages.handed)]

    assert run_apart(hand_out_and_wait()) == [True, False, False]


def test_panel_binds_a_request_to_its_user_with_bind_request_user():
    """``app.compat.hand_over`` gives a page built ahead to its student with Panel's
    ``panel.io.server.bind_request_user(request, user)``, which keeps the user as the request's
    ``_panel_session_user`` (Panel's undocumented API; no public one binds a session to a user)."""
    from types import SimpleNamespace

    from app.compat import hand_over, session_user

    assert list(inspect.signature(panel.io.server.bind_request_user).parameters) == ["request", "user"]
    request = SimpleNamespace(arguments={}, cookies={}, headers={}, path="/main", uri="/main", query="")
    panel.io.server.bind_request_user(request, "digest-1")
    assert request._panel_session_user == "digest-1"
    doc = SimpleNamespace(session_context=SimpleNamespace(request=request))
    hand_over(SimpleNamespace(document=doc), "digest-2")
    assert session_user(doc) == "digest-2"


def test_session_user_is_the_user_panel_binds_the_session_to():
    """app.compat.session_user reads Panel's private ``_panel_session_user`` of a session context's request:
    the user bound by ``bind_request_user`` (from app.guard's digest, or at the pool's hand-out), kept by the
    ``RequestProxy`` that Panel puts in Bokeh's place, and the one Panel checks a websocket against."""
    import bokeh.server.contexts
    from types import SimpleNamespace

    from app.compat import session_user

    assert bokeh.server.contexts._RequestProxy is panel.io.server.RequestProxy
    request = SimpleNamespace(arguments={}, cookies={}, headers={}, path="/main", uri="/main", query="")
    panel.io.server.bind_request_user(request, "digest-1")
    proxy = bokeh.server.contexts._RequestProxy(request)
    doc = SimpleNamespace(session_context=SimpleNamespace(request=proxy))
    assert session_user(doc) == "digest-1"
    panel.io.server.bind_request_user(proxy, "digest-2")          # the pool's hand-out rebinds the proxy
    assert session_user(doc) == "digest-2"
    session = SimpleNamespace(document=doc)
    assert panel.io.server.session_user_allowed(session, SimpleNamespace(_panel_session_user="digest-2"))
    assert not panel.io.server.session_user_allowed(session, SimpleNamespace(_panel_session_user="digest-1"))
    assert session_user(None) is None and session_user(SimpleNamespace(session_context=None)) is None
    assert pn.state.user is None                                  # what the page cannot use instead


# -- the fence stands alone: nothing in app/compat/ imports another module of the app ---------------------------
def test_the_fence_imports_no_other_module_of_the_app():
    """The parts that use an adapter (the views, app.hold, app.classroom) import the fence, not the other way
    round: every import in app/compat/ is of the fence itself (``from .x``), of the standard library or upstream;
    local imports inside functions included."""
    import ast

    fence = ROOT / "app" / "compat"
    above = []
    for path in sorted(fence.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.level > 1 or (node.module or "").split(".")[0] in ("app", "ftc_dashboard")):
                above.append(f"{path.name}:{node.lineno}")
            elif isinstance(node, ast.Import) and any(a.name.split(".")[0] in ("app", "ftc_dashboard") for a in node.names):
                above.append(f"{path.name}:{node.lineno}")
    assert len(list(fence.glob("*.py"))) >= 7 and above == []
