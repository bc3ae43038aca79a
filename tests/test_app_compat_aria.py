"""Canaries of app/compat/aria.py (app/compat/aria.js) against the shipped BokehJS and Panel: the modules and
methods the script wraps are there, with the fields it reads; the script runs once the page is ready."""
from __future__ import annotations

import re
from pathlib import Path

import bokeh
import panel
from bokeh.document import Document

from app.compat import MEASURED_ON
from app.compat.aria import ARIA_JS, accessible_views

JS = Path(bokeh.__file__).parent / "server" / "static" / "js"


def module(bundle: str, name: str) -> str:
    """The source of BokehJS module ``name`` in ``bundle`` (up to the next module)."""
    js = (JS / bundle).read_text()
    start = js.index(f"/* {name}.js */")
    following = re.compile(r"\n\d+: /\* [^ ]+\.js \*/").search(js, start + 10)
    return js[start:following.start() if following else None]


def test_the_versions_are_those_measured():
    assert bokeh.__version__ == MEASURED_ON["bokeh"] and panel.__version__ == MEASURED_ON["panel"]


def test_bokehjs_slider_handles_have_no_name_and_render_makes_them():
    src = module("bokeh-widgets.js", "models/widgets/sliders/abstract_slider")
    src = src[src.index("class AbstractSliderView extends"):src.index("exports.AbstractSliderView = ")]
    assert "render() {" in src
    assert "this.slider_el = (0, dom_1.div)();" in src                  # the handles live under slider_el
    assert '.querySelectorAll(".noUi-handle")' in src
    assert "aria-label" not in src and "handleAttributes" not in src   # nothing names them upstream
    assert '"models/widgets/sliders/abstract_slider":' in (JS / "bokeh-widgets.js").read_text()


def test_bokehjs_spin_buttons_have_no_text_and_render_input_makes_them():
    src = module("bokeh-widgets.js", "models/widgets/spinner")
    assert "class SpinnerView extends" in src and "_render_input() {" in src
    assert 'this.btn_up_el = (0, dom_1.button)({ class: "bk-spin-btn bk-spin-btn-up" });' in src
    assert 'this.btn_down_el = (0, dom_1.button)({ class: "bk-spin-btn bk-spin-btn-down" });' in src
    assert "return this.wrapper_el;" in src


def test_bokehjs_tab_headers_are_divs_without_roles_or_keys():
    src = module("bokeh.js", "models/layouts/tabs")
    headers = src[src.index("_update_headers() {"):src.index("change_active(i) {")]
    assert "(0, dom_1.div)({ class: [tabs.tab, i == active ? tabs.active : null], tabIndex: 0 }" in headers
    assert "this.header_els = headers;" in headers and "this.headers_wrapper_el.append(...headers);" in headers
    assert "role" not in headers and "keydown" not in headers           # what app/compat/aria.js adds
    assert "update_active() {" in src and "change_active(i) {" in src
    assert '"models/layouts/tabs":' in (JS / "bokeh.js").read_text()


def test_bokehjs_redraws_a_button_on_a_new_label_or_disabled():
    src = module("bokeh-widgets.js", "models/widgets/abstract_button")
    assert re.search(r"this\.on_change\(\[button_type, disabled\], \(\) => \{\s*this\.rerender\(\);", src)
    assert "this.button_el = this._render_button(this.label_view?.el);" in src
    assert "this.group_el = (0, dom_1.div)({ class: buttons.btn_group }, this.button_el);" in src


def test_bokehjs_lists_its_views_and_its_modules():
    js = (JS / "bokeh.js").read_text()
    assert "*all_views() {" in js and "exports.index = new Proxy(new view_manager_1.ViewManager()" in js
    assert "main.require = require;" in js


def test_the_script_wraps_those_methods_and_runs_once_the_page_is_ready():
    for wrapped in ("AbstractSliderView", "SpinnerView", "TabsView", "AbstractButtonView", "_update_headers",
                    "update_active", "_render_input", "Bokeh.index.all_views()"):
        assert wrapped in ARIA_JS
    doc = Document()
    accessible_views(doc)
    (callback,), = doc.callbacks.js_event_callbacks.values()
    assert list(doc.callbacks.js_event_callbacks) == ["document_ready"] and callback.code == ARIA_JS
