"""The Campaign view in a real browser: a small campaign runs in the background and shows its map."""
from __future__ import annotations

import pytest
from playwright.sync_api import expect

from pagetools import (FA1, FA2, WORK_TIMEOUT_MS, button, click_button, click_in_figure, screenshot_page, show_tab,
                       slider, source_image, type_value)

pytestmark = pytest.mark.browser

JS_RUNNING_STATE = """() => {
    const models = Array.from(window.Bokeh.documents[0].all_models);
    const classed = (c) => models.find((m) => (m.css_classes || []).includes(c));
    const button = (label) => models.find((m) => m.label === label && 'disabled' in m && 'button_type' in m);
    return {running: classed('ftc-campaign-progress').visible, run_disabled: button('Run campaign').disabled,
            cancel_disabled: button('Cancel').disabled, done: String(classed('ftc-campaign-info').text).includes('Done')};
}"""

JS_RUNS = """() => {
    const m = window.Bokeh.documents[0].get_model_by_name('campaign_confusion');
    return m ? Array.from(m.data.runs).reduce((a, b) => a + Number(b), 0) : -1;
}"""

JS_MAP_DONE = """(all) => {
    const m = window.Bokeh.documents[0].get_model_by_name('campaign_cells');
    const codes = Array.from(m.data.image[0]);
    return all ? codes.every((code) => code >= 0) : codes.some((code) => code >= 0);
}"""


def wait_info(page, text: str) -> None:
    """Wait (as long as a campaign may take) until the campaign's info line says ``text``."""
    page.locator(".ftc-campaign-info", has_text=text).wait_for(timeout=WORK_TIMEOUT_MS)


def test_campaign_runs_in_the_background_and_shows_its_map(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    show_tab(page, "Campaign")
    points = page.locator(".ftc-campaign-points input")
    for typed in ("1000", "1", "-3"):                           # issue 18, item 4: refused, and the box says 11
        type_value(points, typed)
        wait_info(page, f"Points per axis = {typed} is not allowed")
        expect(points).to_have_value("11")
        expect(page.locator(".ftc-campaign-info")).to_contain_text("whole number in [2, 25]")
    type_value(points, "3")
    wait_info(page, "9 cases")
    click_button(page, "Run campaign")
    # at any speed: while the progress bar shows, Run is disabled and Cancel enabled; then it is done
    page.wait_for_function(f"() => {{ const s = ({JS_RUNNING_STATE})(); return s.running || s.done; }}",
                           timeout=WORK_TIMEOUT_MS)
    state = page.evaluate(JS_RUNNING_STATE)
    if state["running"]:
        assert state["run_disabled"] and not state["cancel_disabled"], state
    wait_info(page, "Done")
    page.wait_for_function(JS_MAP_DONE, arg=True, timeout=WORK_TIMEOUT_MS)
    page.wait_for_function(f"() => ({JS_RUNS})() === 9", timeout=WORK_TIMEOUT_MS)

    codes = source_image(page, "campaign_cells")
    assert len(codes) == 9                                     # a 3 x 3 image: one cell per case
    assert set(codes) <= {0, 1, 2}                             # tracked, saturated or failed
    assert 0 in codes and 2 in codes                           # the healthy centre tracks; ±S on both fails

    click_in_figure(page, "campaign_map", 0.5, 0.5)           # the centre cell: F_a = (0, 0)
    wait_info(page, "Loaded the case")
    page.locator('.ftc-badge[data-class="no fault"]').wait_for(timeout=WORK_TIMEOUT_MS)   # the live run of that case
    assert slider(page, FA1)["value"] == 0.0
    assert slider(page, FA2)["value"] == 0.0
    assert errors == []
    screenshot_page(page, assets_dir / "campaign_view.png")


def test_cancel_stops_the_campaign_and_shows_what_was_done(open_dashboard):
    page, errors = open_dashboard()
    show_tab(page, "Campaign")
    click_button(page, "Run campaign")                                              # 11 x 11 cases
    wait_info(page, "cases done")
    click_button(page, "Cancel")
    wait_info(page, "Cancelled after")
    page.wait_for_function(JS_MAP_DONE, arg=False, timeout=WORK_TIMEOUT_MS)
    codes = source_image(page, "campaign_cells")
    assert len(codes) == 121 and -1 in codes                   # the whole grid, some cells not run
    assert button(page, "Run campaign").is_enabled()
    assert errors == []
