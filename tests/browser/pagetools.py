"""Reading the dashboard in the browser: named Bokeh models, sliders, badge, clicks, screenshots.

The page computes in the background and publishes a change in two steps (the
run, then the regions), so a test that acts waits with :func:`act` for the
whole answer: a new result with its regions, or a message.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

WORK_TIMEOUT_MS = float(os.environ.get("FTC_BROWSER_WORK_TIMEOUT_S", "900")) * 1000
"""How long a test waits for the page's long work (a campaign) [ms]: a setting
(``FTC_BROWSER_WORK_TIMEOUT_S``), generous by default, since a test asserts what the page does,
not how fast a shared machine does it."""

JS_SOURCE_LENGTH = """(name) => {
    const docs = (window.Bokeh && window.Bokeh.documents) || [];
    for (const doc of docs) {
        const m = doc.get_model_by_name(name);
        if (m) { const k = Object.keys(m.data)[0]; return m.data[k] ? m.data[k].length : 0; }
    }
    return -1;
}"""

JS_SOURCE_DATA = """([name, column]) => {
    for (const doc of window.Bokeh.documents) {
        const m = doc.get_model_by_name(name);
        if (m) return Array.from(m.data[column]);
    }
    return null;
}"""


def wait_drawn(page, timeout: float = 60_000) -> None:
    """Wait until the page shows a complete result: the run, and its regions (``regions_target``
    always has its point, even where no contour exists)."""
    page.locator('.ftc-badge:not([data-results="0"])').wait_for(timeout=timeout)
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('outputs_source') > 0", timeout=timeout)
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('regions_target') > 0", timeout=timeout)


def source_column(page, name: str, column: str) -> list:
    """A column of the named ``ColumnDataSource`` as the page holds it."""
    return page.evaluate(JS_SOURCE_DATA, [name, column])


def badge_text(page) -> str:
    """Text of the fault-class badge."""
    return page.locator(".ftc-badge").inner_text()


def slider_value(page, label: str) -> str:
    """The value shown in the title of the slider labelled ``label``."""
    return page.locator(".bk-slider-title", has_text=label).locator(".bk-slider-value").inner_text()


def drag_slider(page, label: str, dx: float) -> None:
    """Drag the handle of the slider labelled ``label`` by ``dx`` pixels and release it."""
    handle = page.locator(".bk-input-group", has_text=label).locator(".noUi-handle").first
    handle.scroll_into_view_if_needed()
    box = handle.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + dx / 2, y, steps=3)
    page.mouse.move(x + dx, y, steps=3)
    page.mouse.up()


def wait_changed(page, name: str, column: str, before: list, timeout: float = 30_000) -> list:
    """Wait until a column of a named source differs from ``before``; return it."""
    page.wait_for_function(
        """([name, column, before]) => {
            const m = window.Bokeh.documents[0].get_model_by_name(name);
            const now = Array.from(m.data[column]);
            return now.length !== before.length || now.some((v, i) => !(v === before[i] || (v !== v && before[i] !== before[i])));
        }""", arg=[name, column, before], timeout=timeout)
    return source_column(page, name, column)


def click_button(page, label: str) -> None:
    """Click the button whose text (its accessible name) is exactly ``label``."""
    page.get_by_role("button", name=label, exact=True).click()


def wait_class(page, kind: str) -> None:
    """Wait until the badge is about ``kind`` (a fault class, ``"plan infeasible"``, ``"ftc off"``)."""
    page.locator(f'.ftc-badge[data-class="{kind}"]').wait_for()


JS_CLICK_POINT = """([name, fx, fy]) => {
    const model = window.Bokeh.documents[0].get_model_by_name(name);
    const view = window.Bokeh.index.find_one(model);
    const r = view.el.getBoundingClientRect(), f = view.frame.bbox;
    return [r.left + f.left + fx * f.width, r.top + f.top + fy * f.height];
}"""


def click_in_figure(page, name: str, fx: float, fy: float) -> None:
    """Click the figure ``name`` at the fraction ``(fx, fy)`` of its frame (from the top left)."""
    x, y = page.evaluate(JS_CLICK_POINT, [name, fx, fy])
    page.mouse.click(x, y)


JS_DATA_POINT = """([name, x, y]) => {
    const model = window.Bokeh.documents[0].get_model_by_name(name);
    const view = window.Bokeh.index.find_one(model);
    const r = view.el.getBoundingClientRect(), f = view.frame.bbox;
    const fx = (x - model.x_range.start) / (model.x_range.end - model.x_range.start);
    const fy = (model.y_range.end - y) / (model.y_range.end - model.y_range.start);
    return [r.left + f.left + fx * f.width, r.top + f.top + fy * f.height];
}"""


def click_at(page, name: str, x: float, y: float) -> None:
    """Click the figure ``name`` at the data coordinates ``(x, y)``."""
    px, py = page.evaluate(JS_DATA_POINT, [name, x, y])
    page.mouse.click(px, py)


JS_FRAME = """(name) => {
    const model = window.Bokeh.documents[0].get_model_by_name(name);
    const f = window.Bokeh.index.find_one(model).frame.bbox;
    return {width: f.width, height: f.height, x0: model.x_range.start, x1: model.x_range.end,
            y0: model.y_range.start, y1: model.y_range.end};
}"""


def frame(page, name: str) -> dict:
    """The plotting frame of figure ``name``: its size in pixels and its data ranges."""
    return page.evaluate(JS_FRAME, name)


def text_width(page, text: str, font: str) -> float:
    """Width in pixels of ``text`` drawn in the CSS ``font`` (as a canvas label is)."""
    return page.evaluate("""([text, font]) => {
        const ctx = document.createElement("canvas").getContext("2d");
        ctx.font = font;
        return ctx.measureText(text).width;
    }""", [text, font])


def bbox(page, name: str) -> dict:
    """The bounding box of the Bokeh figure ``name`` in the viewport."""
    return page.evaluate("""(name) => {
        const v = window.Bokeh.index.find_one(window.Bokeh.documents[0].get_model_by_name(name));
        const r = v.el.getBoundingClientRect();
        return {x: r.left, y: r.top, width: r.width, height: r.height};
    }""", name)


def screenshot_page(page, path: Path) -> None:
    """Screenshot of the whole dashboard: the viewport grows to the scrolled content first."""
    height = page.evaluate("Math.max(...Array.from(document.querySelectorAll('#main, #sidebar, body'))"
                           ".map(e => e.scrollHeight))")
    width = page.viewport_size["width"]
    page.set_viewport_size({"width": width, "height": int(height) + 80})
    page.mouse.move(width - 5, 5)                     # no tooltip in the picture
    page.wait_for_timeout(1500)
    page.screenshot(path=str(path))


def show_tab(page, title: str, model: str | None = None, timeout: float = 60_000) -> None:
    """Open the dashboard tab ``title`` (its plots are built when first shown); wait until the
    named Bokeh ``model`` of the tab has arrived from the server, if given."""
    tab = page.locator(".bk-tab", has_text=title).first
    tab.scroll_into_view_if_needed()
    tab.click()
    if model is not None:
        page.wait_for_function(f"({JS_SOURCE_LENGTH})('{model}') >= 0", timeout=timeout)
    page.wait_for_timeout(500)


# -- reading the page --------------------------------------------------------------------------

JS_MODEL = """([name, attrs]) => {
    for (const doc of window.Bokeh.documents) {
        const m = doc.get_model_by_name(name);
        if (m) return Object.fromEntries(attrs.map((a) => [a, m[a]]));
    }
    return null;
}"""

JS_SLIDER = """(title) => {
    for (const doc of window.Bokeh.documents)
        for (const m of doc.all_models)
            if (m.type === "Slider" && m.title === title)
                return {start: m.start, end: m.end, value: m.value, step: m.step};
    return null;
}"""

JS_SLIDER_TITLES = """() => Array.from(window.Bokeh.documents[0].all_models)
    .filter((m) => m.type === "Slider").map((m) => m.title)"""


def model_attrs(page, name: str, *attrs: str) -> dict:
    """Attributes of the named Bokeh model (a ``Label``, a ``Span``, ...) as the page holds them."""
    return page.evaluate(JS_MODEL, [name, list(attrs)])


def slider(page, label: str) -> dict:
    """``start``, ``end``, ``value`` and ``step`` of the page's slider titled ``label``."""
    state = page.evaluate(JS_SLIDER, label)
    assert state is not None, f"no slider titled {label!r}"
    return state


def slider_titles(page) -> list[str]:
    """Titles of all the page's sliders, in the sidebar's order."""
    return page.evaluate(JS_SLIDER_TITLES)


def message_text(page) -> str:
    """The message of a refused change, ``""`` while none is shown."""
    box = page.locator(".ftc-message")
    if not box.is_visible():
        return ""
    return " ".join(page.locator(".ftc-message p").all_inner_texts()).strip()


def badge_class(page) -> str:
    """What the badge is about: a fault class, ``"plan infeasible"`` or ``"ftc off"``."""
    return page.locator(".ftc-badge").get_attribute("data-class")


def outcome(page) -> tuple[str, str]:
    """The observed outcome chip: its verdict (tracked, saturated, failed) and its words."""
    chip = page.locator(".ftc-outcome")
    return chip.get_attribute("data-verdict"), chip.inner_text()


def timeline(page) -> list[dict]:
    """The rows of the event timeline: class, whether decisive, and the cells' texts."""
    rows = page.locator("table.ftc-timeline tr[data-class]")
    return [{"class": r.get_attribute("data-class"), "decisive": r.get_attribute("data-decisive") == "1",
             "cells": r.locator("td").all_inner_texts()} for r in rows.all()]


# -- acting and waiting ------------------------------------------------------------------------

def shown(page) -> str:
    """How many complete results (with their regions) the page has received: the badge's ``data-results``."""
    return page.locator(".ftc-badge").get_attribute("data-results")


def act(page, action, timeout: float = 45.0) -> str:
    """Do ``action()`` and wait until the page answers: ``"applied"`` once a new complete result is
    drawn (with its regions), ``"refused"`` once a new message shows."""
    before, message = shown(page), message_text(page)
    action()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if shown(page) != before:
            return "applied"
        text = message_text(page)
        if text and text != message:
            return "refused"
        page.wait_for_timeout(100)
    sliders = page.evaluate("""() => Array.from(window.Bokeh.documents[0].all_models)
        .filter((m) => m.type === "Slider").map((m) => `${m.title}=${m.value}`)""")
    raise TimeoutError(f"the page did not answer within {timeout:.0f} s: {shown(page)} results shown (was {before}), "
                       f"badge {badge_text(page)!r}, message {message_text(page)!r}, sliders {sliders}")


def slider_handle(page, label: str):
    """The handle of the slider labelled ``label`` (focusable: arrows, Page Up/Down, Home, End)."""
    return page.locator(".bk-input-group", has_text=label).locator(".noUi-handle").first


def press_slider(page, label: str, key: str) -> str:
    """Focus the slider ``label`` and press ``key`` (``"Home"``, ``"End"``, ...); see :func:`act`."""
    handle = slider_handle(page, label)
    handle.scroll_into_view_if_needed()
    handle.focus()
    return act(page, lambda: handle.press(key))


def open_card(page, title: str) -> None:
    """Expand the sidebar card titled ``title`` if it is collapsed."""
    header = page.locator("button.card-header", has_text=title)
    if header.locator(".icon-tabler-chevron-right").count():
        header.click()
        header.locator(".icon-tabler-chevron-down").wait_for()


def screenshot_viewport(page, path: Path) -> None:
    """Screenshot of what the viewport shows (a projector's screen), without a tooltip."""
    page.mouse.move(page.viewport_size["width"] - 5, 5)
    page.wait_for_timeout(1500)
    page.screenshot(path=str(path))


def screenshot_both(page, folder: Path, name: str) -> None:
    """``name.png``: the whole page 1600 px wide; ``name_1024.png``: what a 1024 x 768 projector shows."""
    page.set_viewport_size({"width": 1600, "height": page.viewport_size["height"]})
    wait_drawn(page)
    screenshot_page(page, folder / f"{name}.png")
    page.set_viewport_size({"width": 1024, "height": 768})
    page.evaluate("window.scrollTo(0, 0)")
    screenshot_viewport(page, folder / f"{name}_1024.png")
