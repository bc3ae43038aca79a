"""Reading the dashboard in the browser: named Bokeh models, sliders, badge, clicks, screenshots."""
from __future__ import annotations

from pathlib import Path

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
    """Wait until the page's Bokeh document holds the dashboard's data."""
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('outputs_source') > 0", timeout=timeout)
    page.wait_for_function(f"({JS_SOURCE_LENGTH})('regions_contours') > 0", timeout=timeout)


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
