"""For the back row and the lecturer (issue 33): presentation mode (larger type, thicker lines, one switch,
in the link), *Copy link*, *Pin this run* (before and after on one plot) and the browser's back and
forward buttons stepping through the page's earlier scenarios."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from conftest import ROOT
from pagetools import (FA1, FA2, act, button, figure_title, message_text, release_slider, settle, slider,
                       source_column, url_params, wait_drawn, wait_message, wait_url)

pytestmark = pytest.mark.browser

JS_LINE_WIDTHS = """(name) => Bokeh.documents[0].get_model_by_name(name).renderers
    .filter((r) => r.glyph.type === "Line")
    .map((r) => (typeof r.glyph.line_width === "object" ? r.glyph.line_width.value : r.glyph.line_width))"""
JS_FONT_SIZE = """(selector) => {               // the computed font size of the first match, through shadow roots
    const find = (root) => {
        const hit = root.querySelector(selector);
        if (hit) return hit;
        for (const e of root.querySelectorAll("*")) {
            const inner = e.shadowRoot && find(e.shadowRoot);
            if (inner) return inner;
        }
        return null;
    };
    return parseFloat(getComputedStyle(find(document)).fontSize);
}"""
JS_LEGEND = """(name) => {
    const fig = Bokeh.documents[0].get_model_by_name(name);
    return [...fig.below, ...fig.center].find((m) => m.type === "Legend").items
        .map((i) => ({label: i.label.value, visible: i.visible}));
}"""
JS_SAME_COLUMN = """([name, column, want]) => {
    const m = Bokeh.documents[0].get_model_by_name(name);
    const now = m && m.data[column];
    return Boolean(now) && now.length === want.length
        && Array.from(now).every((v, i) => (v !== v && (want[i] === null || want[i] !== want[i])) || Math.abs(v - want[i]) <= 1e-6);
}"""
COPIED = "Link copied \u2713"


@pytest.fixture(scope="module")
def screens_dir(tmp_path_factory) -> Path:
    """``docs/screens`` with ``FTC_SCREENSHOTS=assets`` (``make screenshots``), else a temporary folder."""
    if os.environ.get("FTC_SCREENSHOTS") == "assets":
        return ROOT / "docs" / "screens"
    return tmp_path_factory.mktemp("screens")


def font_size(page, selector: str) -> float:
    return page.evaluate(JS_FONT_SIZE, selector)


def pinned_legend(page, name: str) -> list[dict]:
    return [i for i in page.evaluate(JS_LEGEND, name) if i["label"].startswith("pinned")]


def wait_column(page, name: str, column: str, want: list) -> None:
    """Wait until the named source's ``column`` holds ``want`` (float32 on the page: to 1e-6)."""
    page.wait_for_function(JS_SAME_COLUMN, arg=[name, column, want])


def test_presentation_mode_is_one_switch_in_the_link(open_dashboard, screens_dir):
    plain, errors = open_dashboard()
    page, errors_present = open_dashboard("?present=true&fa2=0.3&ta2=3", width=1024, height=768)
    settle(page)
    assert page.evaluate("document.documentElement.classList.contains('ftc-present')")
    # the plots: titles and axis labels larger, lines twice as thick; the page's text larger
    big, small = figure_title(page, "outputs_fig")["font"], figure_title(plain, "outputs_fig")["font"]
    assert float(big.split("pt")[0].split()[-1]) >= 1.4 * float(small.split("pt")[0].split()[-1]), (big, small)
    widths, plain_widths = page.evaluate(JS_LINE_WIDTHS, "outputs_fig"), plain.evaluate(JS_LINE_WIDTHS, "outputs_fig")
    assert widths == [pytest.approx(2 * w) for w in plain_widths]
    for selector in (".bk-slider-title", ".ftc-explain", ".ftc-badge"):
        assert font_size(page, selector) >= 1.3 * font_size(plain, selector), selector
    theme = button(page, "\u263e Dark theme").bounding_box()
    assert theme["x"] + theme["width"] <= 1024                            # the header's buttons in sight
    page.screenshot(path=str(screens_dir / "dashboard_present_1024.png"))
    # the switch turns it off (and says so), the link follows, the plots are as on any page again
    switch = button(page, "Presentation mode: on")
    switch.click()
    button(page, "Presentation mode: off").wait_for()
    page.wait_for_function("!document.documentElement.classList.contains('ftc-present')")
    page.wait_for_function("new URL(location.href).searchParams.get('present') === 'false'")
    page.wait_for_function(f"({JS_LINE_WIDTHS})('outputs_fig').every((w, i) => w === {plain_widths}[i])")
    assert figure_title(page, "outputs_fig")["font"] == small
    assert url_params(page)["fa2"] == "0.3"                                 # the scenario stays
    button(page, "Presentation mode: off").click()
    page.wait_for_function("new URL(location.href).searchParams.get('present') === 'true'")
    page.wait_for_function("document.documentElement.classList.contains('ftc-present')")
    assert errors == [] and errors_present == []


def test_a_presentation_value_the_link_cannot_hold_is_named(open_dashboard):
    page, errors = open_dashboard("?present=yes&fa1=0.2")
    wait_message(page, "Presentation mode")
    assert "Presentation mode = 'yes' is not allowed: it must be true or false" in message_text(page)
    assert not page.evaluate("document.documentElement.classList.contains('ftc-present')")
    assert slider(page, FA1)["value"] == pytest.approx(0.2)                # the rest of the link is kept
    assert errors == []


def test_copy_link_puts_the_scenario_on_the_clipboard(open_dashboard, server_url):
    page, errors = open_dashboard("?present=true")
    page.context.grant_permissions(["clipboard-read", "clipboard-write"], origin=server_url)
    assert act(page, lambda: release_slider(page, FA1, 0.5)) == "applied"
    copy = button(page, "Copy link")
    copy.focus()                                                            # by keyboard
    page.keyboard.press("Enter")
    button(page, COPIED).wait_for()
    page.locator(".ftc-copied[role=status][aria-live=polite]", has_text="Link copied").wait_for()
    link = page.evaluate("navigator.clipboard.readText()")
    assert link.startswith(f"{server_url}/main?") and "fa1=0.5" in link
    assert "present" not in link                                            # the scenario, not this screen's view
    other, other_errors = open_dashboard(link[len(f"{server_url}/main"):])
    assert slider(other, FA1)["value"] == pytest.approx(0.5)
    assert source_column(other, "outputs_source", "F1") == source_column(page, "outputs_source", "F1")
    assert errors == [] and other_errors == []


def test_a_pinned_run_stays_drawn_beside_the_next_until_unpinned(open_dashboard):
    page, errors = open_dashboard("?fa1=0.5")
    before = {k: source_column(page, "outputs_source", k) for k in ("t", "F1", "F2")}
    applied = source_column(page, "inputs_source", "u1")
    button(page, "Pin this run").click()
    wait_column(page, "outputs_pinned", "F1", before["F1"])
    assert source_column(page, "outputs_pinned", "t") == before["t"]
    wait_column(page, "inputs_pinned", "u1", applied)
    assert pinned_legend(page, "outputs_fig") == [{"label": "pinned: F_a,1 = 0.5", "visible": True}]
    # a new run: drawn as usual, the pinned one beside it, and the words say both
    assert act(page, lambda: release_slider(page, FA1, 0.1)) == "applied"
    now = source_column(page, "outputs_source", "F1")
    assert now != before["F1"]
    assert source_column(page, "outputs_pinned", "F1") == before["F1"]
    assert pinned_legend(page, "inputs_fig") == [{"label": "pinned: F_a,1 = 0.5", "visible": True}]
    words = page.locator(".ftc-described p").all_inner_texts()
    assert any(t.startswith("In words. Outputs: F1 ") and "Dashed, the pinned run (F_a,1 = 0.5, now 0.1): F1 " in t
               for t in words), words
    assert any("Inputs: u1\u2032" in t and "Dashed, the pinned run (F_a,1 = 0.5, now 0.1): u1\u2032" in t
               for t in words), words
    # unpinned: gone from the plots, the legends and the words
    button(page, "Unpin").click()
    page.wait_for_function("Bokeh.documents[0].get_model_by_name('outputs_pinned').data.t.length === 0")
    page.wait_for_function("Bokeh.documents[0].get_model_by_name('inputs_pinned').data.t.length === 0")
    assert pinned_legend(page, "outputs_fig") == [{"label": "pinned: F_a,1 = 0.5", "visible": False}]
    page.locator(".ftc-described p", has_text="pinned").first.wait_for(state="detached")
    assert source_column(page, "outputs_source", "F1") == now
    assert button(page, "Unpin").is_disabled()
    assert errors == []


def test_back_and_forward_step_through_the_earlier_scenarios(open_dashboard):
    page, errors = open_dashboard()
    length = page.evaluate("history.length")
    seen = [source_column(page, "outputs_source", "F1")]
    assert act(page, lambda: release_slider(page, FA1, 0.5)) == "applied"
    wait_url(page, "fa1", 0.5)
    seen.append(source_column(page, "outputs_source", "F1"))
    assert act(page, lambda: release_slider(page, FA2, -0.4)) == "applied"
    wait_url(page, "fa2", -0.4)
    seen.append(source_column(page, "outputs_source", "F1"))
    assert page.evaluate("history.length") == length + 2                   # one entry per scenario shown
    page.go_back()                                                          # fa1 = 0.5, fa2 the default
    wait_column(page, "outputs_source", "F1", seen[1])
    assert (slider(page, FA1)["value"], slider(page, FA2)["value"]) == (pytest.approx(0.5), pytest.approx(-0.2))
    assert url_params(page) == {"fa1": "0.5"}
    page.go_back()                                                          # the defaults
    wait_column(page, "outputs_source", "F1", seen[0])
    assert slider(page, FA1)["value"] == pytest.approx(0.3)
    assert url_params(page) == {}
    page.go_forward()
    wait_column(page, "outputs_source", "F1", seen[1])
    assert slider(page, FA1)["value"] == pytest.approx(0.5)
    page.go_forward()
    wait_column(page, "outputs_source", "F1", seen[2])
    assert slider(page, FA2)["value"] == pytest.approx(-0.4)
    wait_drawn(page)
    assert page.evaluate("history.length") == length + 2                   # going there added no entry
    assert errors == []
