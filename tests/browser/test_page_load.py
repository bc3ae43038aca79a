"""The page as it loads: its scripts, its plots filled, the tabs built when first shown, both themes,
and legends whose entries are drawn."""
from __future__ import annotations

import pytest

from pagetools import TWO_SEVERE, badge_text, screenshot_page, show_tab, source_column, source_image
from app.stock import stock_mode

pytestmark = pytest.mark.browser

JS_LEGEND = """(name) => {
    const fig = Bokeh.documents[0].get_model_by_name(name);
    const legends = [...fig.below, ...fig.center, ...fig.right, ...fig.above].filter((m) => m.type === "Legend");
    return legends.flatMap((l) => l.items.filter((it) => it.visible).map((it) => ({
        label: it.label.value !== undefined ? it.label.value : null, field: it.label.field || null,
        renderers: it.renderers.map((r) => ({glyph: r.glyph ? r.glyph.type : null,
            rows: r.data_source ? Math.max(0, ...Object.values(r.data_source.data).map((c) => c.length)) : 0}))})));
}"""


@pytest.mark.stock
def test_page_loads_without_console_errors(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    assert "ACCOMMODABLE" in badge_text(page)
    scripts = page.evaluate("Array.from(document.scripts).map((s) => s.src)")
    assert any("bokeh.min.js" in s for s in scripts)
    # 1.8 MB spared by app.compat.skip_mathjax, a performance patch: stock mode (app/stock.py) sends Panel's bundle
    assert any("mathjax" in s for s in scripts) is stock_mode()
    columns = {"outputs_source": "t", "inputs_source": "t", "faults_source": "t", "regions_contours": "xs",
               "regions_shading": "image", "regions_target": "x"}
    for name, column in columns.items():
        assert len(source_column(page, name, column)) > 0, name
    for tab, name in (("Tolerance map", "tolerance_cells"), ("Replanning comparison", "compare_source")):
        assert source_column(page, name, "x") is None, name          # built when its tab is first shown
        show_tab(page, tab, name)
    assert len(source_image(page, "tolerance_cells")) > 0
    assert source_column(page, "compare_source", "t") == []            # filled by replanning
    show_tab(page, "Faults", "faults_fig")
    assert errors == []
    screenshot_page(page, assets_dir / "dashboard_light.png")


def test_dark_theme_loads_without_console_errors(open_dashboard, assets_dir):
    page, errors = open_dashboard("?theme=dark")
    assert page.locator("button", has_text="Light theme").count() == 1      # the switch back, with its icon
    assert errors == []
    screenshot_page(page, assets_dir / "dashboard_dark.png")


def test_legend_entries_have_a_drawn_glyph(open_dashboard):
    for query in ("", TWO_SEVERE):                                    # TWO_SEVERE: no region left, no contour
        page, errors = open_dashboard(query)
        show_tab(page, "Tolerance map", "tolerance_cells")               # built when first shown
        for name in ("regions_fig", "tolerance_fig"):
            items = page.evaluate(JS_LEGEND, name)
            labelled = [it for it in items if it["label"] is not None]
            assert len(labelled) >= 5, (query, name, items)
            for item in labelled:                                     # an entry with a symbol and something drawn
                assert item["renderers"], (query, name, item)
                assert all(r["glyph"] and r["rows"] > 0 for r in item["renderers"]), (query, name, item)
        assert errors == []
