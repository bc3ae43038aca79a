"""Reading and driving the dashboard in the browser: the one way the browser tests open a page, wait
for its answer, read a view's data, move a slider, and read the badge and the message.

Every wait is on a condition (a result counted, a message shown, a model arrived, frames painted),
never a pause. How long a wait may last is one setting, :data:`TIMEOUT_MS` (the default timeout of
every page opened by :func:`open_page`), since a test asserts what the page does, not how fast a
shared machine does it. The page computes in the background and publishes a change in two steps
(the run, then the regions), so a test that acts waits with :func:`act` for the whole answer: a new
result with its regions, or a message.
"""
from __future__ import annotations

import math
import os
import time
from pathlib import Path

TIMEOUT_MS = float(os.environ.get("FTC_BROWSER_TIMEOUT_S", "300")) * 1000
"""The longest any wait of a browser test lasts [ms] (``FTC_BROWSER_TIMEOUT_S``): a bound for a
busy machine, not a speed."""

WORK_TIMEOUT_MS = float(os.environ.get("FTC_BROWSER_WORK_TIMEOUT_S", "900")) * 1000
"""How long a test waits for the page's long work (a campaign) [ms] (``FTC_BROWSER_WORK_TIMEOUT_S``):
its workers start and run at the machine's speed."""

# the labels and links several modules use
TF = "Desired transfer time T_f [s]"
FA1, FA2 = "Fault amplitude F_a,1", "Fault amplitude F_a,2"
FTC = "Fault compensation (FTC)"
TWO_EVENTS = "?fa2=0.3&ta2=3&fa1=0.1&ta1=12"        # a severe fault at 3 s, then an accommodable one at 12 s
TWO_SEVERE = "?fa2=0.3&ta2=3&fa1=-1&ta1=12"         # two severe faults: the first one decides

_FIND = """const find = (name) => {
    for (const doc of (window.Bokeh && window.Bokeh.documents) || []) {
        const m = doc.get_model_by_name(name);
        if (m) return m;
    }
    return null;
};"""


def _js(args: str, body: str) -> str:
    """A page function of ``args`` whose ``body`` may call ``find(name)``: the named Bokeh model."""
    return f"({args}) => {{ {_FIND} {body} }}"


JS_SOURCE_LENGTH = _js("name", """const m = find(name);
    if (!m || !m.data) return -1;
    const k = Object.keys(m.data)[0];
    return m.data[k] ? m.data[k].length : 0;""")
JS_SHOWN = _js("name", """const m = find(name);
    if (!m || "data" in m) return m !== null;                // a source: it has arrived
    const v = window.Bokeh.index.find_one(m);                // a figure: its view is on the page
    return Boolean(v && v.el.isConnected && v.el.getBoundingClientRect().height > 0);""")
JS_SOURCE_DATA = _js("[name, column]", "const m = find(name); return m ? Array.from(m.data[column]) : null;")
JS_SOURCE_IMAGE = _js("[name, column, k]", """const m = find(name);
    return m ? Array.from(m.data[column][k]) : null;""")
JS_CHANGED = _js("[name, column, before]", """const m = find(name);
    const now = Array.from(m.data[column]);
    const same = (v, w) => v === w || (v !== v && w !== w);
    return now.length !== before.length || now.some((v, i) => !same(v, before[i]));""")
JS_LAST_IS = _js("[name, column, value]", """const m = find(name);
    const v = m && m.data[column];
    return Boolean(v && v.length && Math.abs(v[v.length - 1] - value) < 1e-6);""")
JS_MODEL = _js("[name, attrs]", """const m = find(name);
    return m ? Object.fromEntries(attrs.map((a) => [a, m[a]])) : null;""")
JS_TITLE = _js("name", """const t = find(name).title;
    return {text: t.text, font: `${t.text_font_style} ${t.text_font_size} ${t.text_font}`};""")
JS_FRAME = _js("name", """const model = find(name);
    const f = window.Bokeh.index.find_one(model).frame.bbox;
    return {width: f.width, height: f.height, x0: model.x_range.start, x1: model.x_range.end,
            y0: model.y_range.start, y1: model.y_range.end};""")
JS_BBOX = _js("name", """const r = window.Bokeh.index.find_one(find(name)).el.getBoundingClientRect();
    return {x: r.left, y: r.top, width: r.width, height: r.height};""")
JS_FIGURE_POINT = _js("[name, fx, fy]", """const view = window.Bokeh.index.find_one(find(name));
    view.el.scrollIntoView({block: "nearest"});
    const r = view.el.getBoundingClientRect(), f = view.frame.bbox;
    return [r.left + f.left + fx * f.width, r.top + f.top + fy * f.height];""")
JS_SLIDERS = """() => Array.from(window.Bokeh.documents[0].all_models).filter((m) => m.type === "Slider")
    .map((m) => ({title: m.title, start: m.start, end: m.end, value: m.value, step: m.step}))"""
JS_RELEASE = """([label, values]) => {
    const doc = window.Bokeh.documents[0];
    const slider = Array.from(doc.all_models).find((m) => m.title === label && 'value_throttled' in m);
    for (const v of values) { slider.value = v; slider.value_throttled = v; }
}"""
JS_URL_IS = """([k, v]) => {                       // up to the binary noise of a slider's float (0.30000000000000004)
    const text = new URL(window.location.href).searchParams.get(k);
    return text !== null && Math.abs(Number(text) - v) <= 1e-9 * Math.max(1, Math.abs(v));
}"""
JS_TEXT_WIDTH = """([text, font]) => {
    const ctx = document.createElement("canvas").getContext("2d");
    ctx.font = font;
    return ctx.measureText(text).width;
}"""
JS_FRAMES = """(n) => document.fonts.ready.then(() => new Promise((done) => {
    const step = (k) => (k ? requestAnimationFrame(() => step(k - 1)) : done());
    step(n);
}))"""


# -- opening a page --------------------------------------------------------------------------------

class PageErrors(list):
    """Console errors and uncaught exceptions of a page."""

    def attach(self, page) -> None:
        page.on("console", lambda m: self.append(f"console: {m.text}") if m.type == "error" else None)
        page.on("pageerror", lambda e: self.append(f"pageerror: {e}"))


def open_page(browser, url: str, width: int = 1680, height: int = 1050):
    """``(page, errors)``: ``url`` in a new browser context (a session of its own), loaded and drawn
    (:func:`wait_drawn`); ``errors`` collects its console errors and uncaught exceptions. Close it
    with ``page.context.close()``; a page not drawn is closed and fails with its errors."""
    ctx = browser.new_context(viewport={"width": width, "height": height})
    ctx.set_default_timeout(TIMEOUT_MS)
    page = ctx.new_page()
    errors = PageErrors()
    errors.attach(page)
    try:
        page.goto(url, wait_until="load")
        wait_drawn(page)
    except Exception as exc:
        ctx.close()
        raise AssertionError(f"{url} was not drawn ({exc}); page errors {list(errors)}") from exc
    return page, errors


# -- waiting for the page ----------------------------------------------------------------------------

def wait_drawn(page, timeout: float = TIMEOUT_MS) -> None:
    """Wait until the page shows a complete result: the run, and its regions (``regions_target``
    always has its point, even where no contour exists)."""
    page.locator('.ftc-badge:not([data-results="0"])').wait_for(timeout=timeout)
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('outputs_source') > 0", timeout=timeout)
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('regions_target') > 0", timeout=timeout)


def shown(page) -> str:
    """How many complete results (with their regions) the page has received: the badge's ``data-results``."""
    return page.locator(".ftc-badge").get_attribute("data-results")


def act(page, action, timeout: float = TIMEOUT_MS) -> str:
    """Do ``action()`` and wait (at most ``timeout`` ms) until the page answers: ``"applied"`` once a
    new complete result is drawn (with its regions), ``"refused"`` once a new message shows."""
    before, message = shown(page), message_text(page)
    action()
    deadline = time.monotonic() + timeout / 1000
    while time.monotonic() < deadline:
        if shown(page) != before:
            return "applied"
        text = message_text(page)
        if text and text != message:
            return "refused"
        page.wait_for_timeout(100)                    # polling the condition, not waiting it out
    sliders = [f"{s['title']}={s['value']}" for s in page.evaluate(JS_SLIDERS)]
    raise TimeoutError(f"the page did not answer: {shown(page)} results shown (was {before}), "
                       f"badge {badge_text(page)!r}, message {message_text(page)!r}, sliders {sliders}")


def wait_class(page, kind: str) -> None:
    """Wait until the badge is about ``kind`` (a fault class, ``"plan infeasible"``, ``"ftc off"``)."""
    page.locator(f'.ftc-badge[data-class="{kind}"]').wait_for()


def wait_badge(page, text: str) -> None:
    """Wait until the badge says ``text``."""
    page.locator(".ftc-badge", has_text=text).wait_for()


def wait_message(page, text: str) -> None:
    """Wait until the message of a refused change says ``text``."""
    page.locator(".ftc-message", has_text=text).wait_for()


def wait_no_message(page) -> None:
    """Wait until no message of a refused change is shown."""
    page.locator(".ftc-message").wait_for(state="hidden")


def wait_changed(page, name: str, column: str, before: list, timeout: float = TIMEOUT_MS) -> list:
    """Wait until a column of a named source differs from ``before``; return it."""
    page.wait_for_function(JS_CHANGED, arg=[name, column, before], timeout=timeout)
    return source_column(page, name, column)


def wait_last(page, name: str, column: str, value: float) -> None:
    """Wait until the last value of a column of a named source is ``value`` (the plotted end of a
    fault step, say)."""
    page.wait_for_function(JS_LAST_IS, arg=[name, column, value])


def wait_rows(page, name: str, n: int) -> None:
    """Wait until the named source has ``n`` rows."""
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('{name}') === {n}")


def wait_url(page, key: str, value: float) -> None:
    """Wait until the page's link says ``key=value`` (the value the page shows, as a number)."""
    page.wait_for_function(JS_URL_IS, arg=[key, value])


def settle(page, frames: int = 5) -> None:
    """Wait until the page has painted ``frames`` more frames (after a resize, a tab shown, the
    pointer moved), its fonts loaded."""
    page.evaluate(JS_FRAMES, frames)


# -- reading the page --------------------------------------------------------------------------------

def source_column(page, name: str, column: str) -> list | None:
    """A column of the named ``ColumnDataSource`` as the page holds it (``None``: no such source yet)."""
    return page.evaluate(JS_SOURCE_DATA, [name, column])


def finite(values) -> list[float]:
    """The finite numbers of a plotted column (a gap is NaN or ``None``)."""
    return [v for v in values if v is not None and math.isfinite(v)]


def source_image(page, name: str, column: str = "image", k: int = 0) -> list | None:
    """The ``k``-th image of an image column of the named source, flat (row after row)."""
    return page.evaluate(JS_SOURCE_IMAGE, [name, column, k])


def model_attrs(page, name: str, *attrs: str) -> dict:
    """Attributes of the named Bokeh model (a ``Label``, a ``Span``, ...) as the page holds them."""
    return page.evaluate(JS_MODEL, [name, list(attrs)])


def figure_title(page, name: str) -> dict:
    """The title of figure ``name``: its ``text`` and its CSS ``font``."""
    return page.evaluate(JS_TITLE, name)


def frame(page, name: str) -> dict:
    """The plotting frame of figure ``name``: its size in pixels and its data ranges."""
    return page.evaluate(JS_FRAME, name)


def bbox(page, name: str) -> dict:
    """The bounding box of the Bokeh figure ``name`` in the viewport."""
    return page.evaluate(JS_BBOX, name)


def label_box(page, fig: dict, x: float, y: float, text: str, align: str, x_offset: float, y_offset: float,
              font: str) -> tuple[float, float, float, float]:
    """Pixel box (left, right, bottom, top from the lower left of ``fig``, a :func:`frame`) of a canvas
    label at data ``(x, y)``."""
    px = (x - fig["x0"]) / (fig["x1"] - fig["x0"]) * fig["width"] + x_offset
    py = (y - fig["y0"]) / (fig["y1"] - fig["y0"]) * fig["height"] + y_offset
    w = text_width(page, text, font)
    left = {"left": px, "center": px - w / 2, "right": px - w}[align]
    return left, left + w, py, py + 18


def text_width(page, text: str, font: str) -> float:
    """Width in pixels of ``text`` drawn in the CSS ``font`` (as a canvas label is)."""
    return page.evaluate(JS_TEXT_WIDTH, [text, font])


def sliders(page) -> list[dict]:
    """The page's sliders in the sidebar's order: ``title``, ``start``, ``end``, ``value``, ``step``."""
    return page.evaluate(JS_SLIDERS)


def slider(page, label: str) -> dict:
    """``start``, ``end``, ``value`` and ``step`` of the page's slider titled ``label``."""
    state = next((s for s in sliders(page) if s["title"] == label), None)
    assert state is not None, f"no slider titled {label!r}"
    return state


def slider_titles(page) -> list[str]:
    """Titles of all the page's sliders, in the sidebar's order."""
    return [s["title"] for s in sliders(page)]


def slider_value(page, label: str) -> str:
    """The value as the title of the slider labelled ``label`` shows it (its format: ``"0.30"``)."""
    return page.locator(".bk-slider-title", has_text=label).locator(".bk-slider-value").inner_text()


def url_params(page) -> dict[str, str]:
    """The parameters of the page's link, as written."""
    return page.evaluate("() => Object.fromEntries(new URL(window.location.href).searchParams)")


def badge_text(page) -> str:
    """Text of the fault-class badge."""
    return page.locator(".ftc-badge").inner_text()


def message_text(page) -> str:
    """The message of a refused change, ``""`` while none is shown."""
    box = page.locator(".ftc-message")
    if not box.is_visible():
        return ""
    return " ".join(page.locator(".ftc-message p").all_inner_texts()).strip()


def outcome(page) -> tuple[str, str]:
    """The observed outcome chip: its verdict (tracked, saturated, failed) and its words."""
    chip = page.locator(".ftc-outcome")
    return chip.get_attribute("data-verdict"), chip.inner_text()


def timeline(page) -> list[dict]:
    """The rows of the event timeline: class, whether decisive, and the cells' texts."""
    rows = page.locator("table.ftc-timeline tr[data-class]")
    return [{"class": r.get_attribute("data-class"), "decisive": r.get_attribute("data-decisive") == "1",
             "cells": r.locator("td").all_inner_texts()} for r in rows.all()]


# -- acting on the page ------------------------------------------------------------------------------

def button(page, label: str):
    """The button whose text (its accessible name) is exactly ``label``."""
    return page.get_by_role("button", name=label, exact=True)


def click_button(page, label: str) -> None:
    """Click the button whose text (its accessible name) is exactly ``label``."""
    button(page, label).click()


def slider_handle(page, label: str):
    """The handle of the slider labelled ``label`` (focusable: arrows, Page Up/Down, Home, End)."""
    return page.locator(".bk-input-group", has_text=label).locator(".noUi-handle").first


def drag_slider(page, label: str, dx: float) -> None:
    """Drag the handle of the slider labelled ``label`` by ``dx`` pixels and release it."""
    handle = slider_handle(page, label)
    handle.scroll_into_view_if_needed()
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx / 2, y, steps=3)
    page.mouse.move(x + dx, y, steps=3)
    page.mouse.up()


def press_slider(page, label: str, key: str) -> str:
    """Focus the slider ``label`` and press ``key`` (``"Home"``, ``"End"``, ...); see :func:`act`."""
    handle = slider_handle(page, label)
    handle.scroll_into_view_if_needed()
    handle.focus()
    return act(page, lambda: handle.press(key))


def release_slider(page, label: str, *values: float) -> None:
    """Release the slider labelled ``label`` at each of ``values`` in turn, as fast as the page can:
    its Bokeh model gets each ``value_throttled`` (what a release sends), from the page's own BokehJS."""
    page.evaluate(JS_RELEASE, [label, list(values)])


def type_value(box, text: str) -> None:
    """Type ``text`` into the input ``box`` (a locator) and press Enter."""
    box.fill(text)
    box.press("Enter")


def click_in_figure(page, name: str, fx: float, fy: float) -> None:
    """Click the figure ``name`` at the fraction ``(fx, fy)`` of its frame (from the top left),
    scrolled into view first."""
    x, y = page.evaluate(JS_FIGURE_POINT, [name, fx, fy])
    page.mouse.click(x, y)


def click_at(page, name: str, x: float, y: float) -> None:
    """Click the figure ``name`` at the data coordinates ``(x, y)``."""
    f = frame(page, name)
    click_in_figure(page, name, (x - f["x0"]) / (f["x1"] - f["x0"]), (f["y1"] - y) / (f["y1"] - f["y0"]))


def show_tab(page, title: str, model: str | None = None, timeout: float = TIMEOUT_MS) -> None:
    """Open the dashboard tab ``title`` (its plots are built when first shown); wait until the
    named Bokeh ``model`` of the tab is there, if given (a source: arrived from the server; a figure:
    drawn on the page), and the tab is painted."""
    tab = page.locator(".bk-tab", has_text=title).first
    tab.scroll_into_view_if_needed()
    tab.click()
    if model is not None:
        page.wait_for_function(JS_SHOWN, arg=model, timeout=timeout)
    settle(page)


def open_card(page, title: str) -> None:
    """Expand the sidebar card titled ``title`` if it is collapsed."""
    header = page.locator("button.card-header", has_text=title)
    if header.locator(".icon-tabler-chevron-right").count():
        header.click()
        header.locator(".icon-tabler-chevron-down").wait_for()


# -- screenshots -------------------------------------------------------------------------------------

def screenshot_viewport(page, path: Path) -> None:
    """Screenshot of what the viewport shows (a projector's screen), without a tooltip."""
    page.mouse.move(page.viewport_size["width"] - 5, 5)
    settle(page)
    page.screenshot(path=str(path))


def screenshot_page(page, path: Path) -> None:
    """Screenshot of the whole dashboard: the viewport grows to the scrolled content first."""
    height = page.evaluate("Math.max(...Array.from(document.querySelectorAll('#main, #sidebar, body'))"
                           ".map(e => e.scrollHeight))")
    page.set_viewport_size({"width": page.viewport_size["width"], "height": int(height) + 80})
    screenshot_viewport(page, path)


def screenshot_both(page, folder: Path, name: str) -> None:
    """``name.png``: the whole page 1600 px wide; ``name_1024.png``: what a 1024 x 768 projector shows."""
    page.set_viewport_size({"width": 1600, "height": page.viewport_size["height"]})
    wait_drawn(page)
    screenshot_page(page, folder / f"{name}.png")
    page.set_viewport_size({"width": 1024, "height": 768})
    page.evaluate("window.scrollTo(0, 0)")
    screenshot_viewport(page, folder / f"{name}_1024.png")
