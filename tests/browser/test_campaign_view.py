"""The Campaign view in a real browser: a small campaign runs in the background and shows its map."""
from __future__ import annotations

import pytest
from playwright.sync_api import expect

from pagetools import WORK_TIMEOUT_MS, click_in_figure, screenshot_page, show_tab, slider_value

pytestmark = pytest.mark.browser

CAMPAIGN_TIMEOUT = WORK_TIMEOUT_MS   # a campaign's workers start and run at the machine's speed (issue 18, item 8)

JS_RUNNING_STATE = """() => {
    const models = Array.from(window.Bokeh.documents[0].all_models);
    const classed = (c) => models.find((m) => (m.css_classes || []).includes(c));
    const button = (label) => models.find((m) => m.label === label && 'disabled' in m && 'button_type' in m);
    return {running: classed('ftc-campaign-progress').visible, run_disabled: button('Run campaign').disabled,
            cancel_disabled: button('Cancel').disabled, done: String(classed('ftc-campaign-info').text).includes('Done')};
}"""

JS_MAP_CODES = """() => {
    for (const doc of window.Bokeh.documents) {
        const m = doc.get_model_by_name('campaign_cells');
        if (m) return m.data.image.map(img => Array.from(img));
    }
    return null;
}"""

JS_RUNS = """() => {
    const m = window.Bokeh.documents[0].get_model_by_name('campaign_confusion');
    return m ? Array.from(m.data.runs).reduce((a, b) => a + Number(b), 0) : -1;
}"""

JS_SCROLL_TO = """(name) => {
    const model = window.Bokeh.documents[0].get_model_by_name(name);
    window.Bokeh.index.find_one(model).el.scrollIntoView({block: "center"});
}"""


def test_campaign_runs_in_the_background_and_shows_its_map(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    show_tab(page, "Campaign")
    points = page.locator(".ftc-campaign-points input")
    for typed in ("1000", "1", "-3"):                           # issue 18, item 4: refused, and the box says 11
        points.fill(typed)
        points.press("Enter")
        page.locator(".ftc-campaign-info", has_text=f"Points per axis = {typed} is not allowed").wait_for()
        expect(points).to_have_value("11")
        expect(page.locator(".ftc-campaign-info")).to_contain_text("whole number in [2, 25]")
    points.fill("3")
    points.press("Enter")
    page.locator(".ftc-campaign-info", has_text="9 cases").wait_for()
    page.get_by_role("button", name="Run campaign", exact=True).click()
    # at any speed: while the progress bar shows, Run is disabled and Cancel enabled; then it is done
    page.wait_for_function(f"() => {{ const s = ({JS_RUNNING_STATE})(); return s.running || s.done; }}",
                           timeout=CAMPAIGN_TIMEOUT)
    state = page.evaluate(JS_RUNNING_STATE)
    if state["running"]:
        assert state["run_disabled"] and not state["cancel_disabled"], state
    page.locator(".ftc-campaign-info", has_text="Done").wait_for(timeout=CAMPAIGN_TIMEOUT)
    page.wait_for_function(f"() => ({JS_MAP_CODES})()[0].every(code => code >= 0)", timeout=CAMPAIGN_TIMEOUT)
    page.wait_for_function(f"() => ({JS_RUNS})() === 9", timeout=CAMPAIGN_TIMEOUT)

    codes = page.evaluate(JS_MAP_CODES)[0]
    assert len(codes) == 9                                     # a 3 x 3 image: one cell per case
    assert set(codes) <= {0, 1, 2}                             # tracked, saturated or failed
    assert 0 in codes and 2 in codes                           # the healthy centre tracks; ±S on both fails

    page.evaluate(JS_SCROLL_TO, "campaign_map")
    click_in_figure(page, "campaign_map", 0.5, 0.5)           # the centre cell: F_a = (0, 0)
    page.locator(".ftc-campaign-info", has_text="Loaded the case").wait_for(timeout=CAMPAIGN_TIMEOUT)
    page.locator('.ftc-badge[data-class="no fault"]').wait_for(timeout=CAMPAIGN_TIMEOUT)   # the live run of that case
    assert float(slider_value(page, "Fault amplitude F_a,1")) == 0.0
    assert float(slider_value(page, "Fault amplitude F_a,2")) == 0.0
    assert errors == []
    screenshot_page(page, assets_dir / "campaign_view.png")


def test_cancel_stops_the_campaign_and_shows_what_was_done(open_dashboard):
    page, errors = open_dashboard()
    show_tab(page, "Campaign")
    page.get_by_role("button", name="Run campaign", exact=True).click()            # 11 x 11 cases
    page.locator(".ftc-campaign-info", has_text="cases done").wait_for(timeout=CAMPAIGN_TIMEOUT)
    page.get_by_role("button", name="Cancel", exact=True).click()
    page.locator(".ftc-campaign-info", has_text="Cancelled after").wait_for(timeout=CAMPAIGN_TIMEOUT)
    page.wait_for_function(f"() => ({JS_MAP_CODES})()[0].some(code => code >= 0)", timeout=CAMPAIGN_TIMEOUT)
    codes = page.evaluate(JS_MAP_CODES)[0]
    assert len(codes) == 121 and -1 in codes                   # the whole grid, some cells not run
    assert page.get_by_role("button", name="Run campaign", exact=True).is_enabled()
    assert errors == []
