"""The dashboard in a real browser: Playwright drives headless Chromium against ``panel serve``.

Plotted data is read from the page's Bokeh document (named sources), so the
tests check what the browser holds, not what the server meant to send.
Screenshots go to ``assets/`` (shown in the README).
"""
from __future__ import annotations

import pytest

from pagetools import (act, badge_text, click_button, click_in_figure, drag_slider, message_text, outcome,
                       screenshot_page, show_tab, slider, slider_value, source_column, wait_changed, wait_class)

pytestmark = pytest.mark.browser


def test_page_loads_without_console_errors(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    assert "ACCOMMODABLE" in badge_text(page)
    scripts = page.evaluate("Array.from(document.scripts).map((s) => s.src)")
    assert any("bokeh.min.js" in s for s in scripts) and not any("mathjax" in s for s in scripts)   # 1.8 MB spared
    columns = {"outputs_source": "t", "inputs_source": "t", "faults_source": "t", "regions_contours": "xs",
               "regions_shading": "image", "regions_target": "x"}
    for name, column in columns.items():
        assert len(source_column(page, name, column)) > 0, name
    for tab, name in (("Tolerance map", "tolerance_cells"), ("Replanning comparison", "compare_source")):
        assert source_column(page, name, "x") is None, name          # built when its tab is first shown
        show_tab(page, tab)
        page.wait_for_function(f"window.Bokeh.documents[0].get_model_by_name('{name}') !== null")
    assert len(source_column(page, "tolerance_cells", "image")) > 0
    assert source_column(page, "compare_source", "t") == []            # filled by replanning
    show_tab(page, "Faults")
    assert errors == []
    screenshot_page(page, assets_dir / "dashboard_light.png")


def test_dark_theme_loads_without_console_errors(open_dashboard, assets_dir):
    page, errors = open_dashboard("?theme=dark")
    assert page.locator("button", has_text="Light theme").count() == 1
    assert errors == []
    screenshot_page(page, assets_dir / "dashboard_dark.png")


def test_fault_slider_changes_plotted_data(open_dashboard):
    page, errors = open_dashboard()
    fault = source_column(page, "faults_source", "fa1")
    contours = page.evaluate("Bokeh.documents[0].get_model_by_name('regions_contours').data.xs.length")
    old_value = slider_value(page, "Fault amplitude F_a,1")
    assert act(page, lambda: drag_slider(page, "Fault amplitude F_a,1", -60)) == "applied"   # run and regions
    new_fault = wait_changed(page, "faults_source", "fa1", fault)
    new_value = float(slider_value(page, "Fault amplitude F_a,1"))
    assert new_value < float(old_value)
    assert min(new_fault) == pytest.approx(new_value, abs=1e-6)         # the plotted step is the new amplitude
    show_tab(page, "Tolerance map")
    page.wait_for_function("window.Bokeh.documents[0].get_model_by_name('tolerance_current') !== null")
    assert source_column(page, "tolerance_current", "x") == [pytest.approx(new_value)]
    assert page.evaluate("Bokeh.documents[0].get_model_by_name('regions_contours').data.xs.length") > 0
    assert contours > 0
    assert errors == []


def test_replan_button_changes_badge_and_reference(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    click_button(page, "Dynamically severe")
    wait_class(page, "dynamically severe")
    before_badge = badge_text(page)
    reference = source_column(page, "outputs_source", "F1_ref")
    click_button(page, "Apply replanning")
    page.locator(".ftc-badge", has_text="replanned").wait_for()
    assert badge_text(page) != before_badge
    new_reference = wait_changed(page, "outputs_source", "F1_ref", reference)
    original = source_column(page, "outputs_source", "F1_orig")
    assert new_reference != reference
    assert original == pytest.approx(reference, nan_ok=True)        # the original plan, dashed
    assert any(v == v for v in source_column(page, "compare_source", "u1_with"))   # comparison filled
    assert errors == []
    screenshot_page(page, assets_dir / "replanning.png")


def test_preset_loads(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    click_button(page, "Severe")
    wait_class(page, "severe")
    assert slider_value(page, "Fault amplitude F_a,2") == "0.30"
    page.wait_for_function("Bokeh.documents[0].get_model_by_name('regions_new_target').data.x.length === 1")
    page.locator(".ftc-preset-note", has_text="new target is proposed").wait_for()
    assert errors == []
    screenshot_page(page, assets_dir / "severe.png")


def test_click_in_plane_moves_target(open_dashboard):
    page, errors = open_dashboard()
    before = source_column(page, "regions_target", "x")
    click_in_figure(page, "regions_fig", 0.25, 0.5)
    after = wait_changed(page, "regions_target", "x", before)
    assert after[0] < before[0]
    assert float(slider_value(page, "Target F1(T_f)")) == pytest.approx(after[0])
    assert errors == []


def test_two_sessions_keep_separate_state(open_dashboard):
    page_a, errors_a = open_dashboard()
    page_b, errors_b = open_dashboard()
    fault_b = source_column(page_b, "faults_source", "fa1")
    fault_a = source_column(page_a, "faults_source", "fa1")
    drag_slider(page_a, "Fault amplitude F_a,1", 80)
    wait_changed(page_a, "faults_source", "fa1", fault_a)
    page_b.wait_for_timeout(1000)
    assert source_column(page_b, "faults_source", "fa1") == fault_b
    assert slider_value(page_b, "Fault amplitude F_a,1") == "0.30"
    assert slider_value(page_a, "Fault amplitude F_a,1") != "0.30"
    assert errors_a == [] and errors_b == []


def test_url_state_is_shared(open_dashboard):
    page, errors = open_dashboard("?fa1=-0.7&ta1=1.5&fa2=0.0&replan=true")
    assert slider_value(page, "Fault amplitude F_a,1") == "-0.70"
    page.locator(".ftc-badge", has_text="replanned").wait_for()
    drag_slider(page, "Fault time T_a,2 [s]", 30)
    page.wait_for_function("!window.location.search.includes('ta2=10')")
    assert "fa1=-0.7" in page.evaluate("window.location.search")
    assert errors == []


def test_rejected_values_show_a_message(open_dashboard):
    page, errors = open_dashboard("?Tf=16")
    page.locator(".ftc-message", has_text="Tf must be <= Tf_max").wait_for()
    message = message_text(page)
    assert "Desired transfer time T_f [s]" in message                # said by its label
    assert message.endswith("Back to Desired transfer time T_f [s] = 6.")   # and rolled back
    assert slider_value(page, "Desired transfer time T_f") == "6"   # the slider shows what is plotted
    assert slider(page, "Desired transfer time T_f [s]")["value"] == 6
    page.wait_for_function(JS_URL_HAS, arg=["Tf", "6.0"])              # the link shows what is kept
    assert "Traceback" not in page.content()
    page_b, errors_b = open_dashboard("?S1=-3&fa1=0.1")
    page_b.locator(".ftc-message", has_text="S1").wait_for()
    assert "Saturation S1 of u1" in message_text(page_b) and "must be in (0, 10]" in message_text(page_b)
    assert slider_value(page_b, "Fault amplitude F_a,1") == "0.10"
    assert slider_value(page_b, "Saturation S1 of u1") == "1"
    # a value the link breaks together with the others: the rest of the link is kept, in page and URL
    page_c, errors_c = open_dashboard("?Tf=16&fa1=0.2")
    page_c.locator(".ftc-message", has_text="must be in [0.1, 15] now").wait_for()
    assert slider(page_c, "Fault amplitude F_a,1")["value"] == pytest.approx(0.2)
    assert source_column(page_c, "outputs_source", "t")                    # and drawn
    page_c.wait_for_function(JS_URL_HAS, arg=["Tf", "6.0"])
    page_c.wait_for_function(JS_URL_HAS, arg=["fa1", "0.2"])
    assert errors == [] and errors_b == [] and errors_c == []


JS_URL_HAS = "([k, v]) => new URL(window.location.href).searchParams.get(k) === v"


def test_csv_download(open_dashboard):
    page, errors = open_dashboard()
    with page.expect_download() as info:
        page.locator("a, button", has_text="Download the run").first.click()
    text = open(info.value.path()).read()
    lines = text.splitlines()
    header = next(line for line in lines if not line.startswith("#"))
    assert header.startswith("t,x1,x2,x3")
    assert len(lines) > 20_000
    events = [line for line in lines if line.startswith("# event ")]       # the page's timeline, row by row
    assert [e.split(":")[0] for e in events] == ["# event 1", "# event 2"]
    assert "class = accommodable" in events[0] and events[0].endswith(", decisive")
    verdict, words = outcome(page)
    assert f"# verdict = {verdict}" in lines
    assert f"# badge = {badge_text(page)} | {words}" in lines             # says what the page says
    assert errors == []


def test_projector_shows_badge_outputs_and_regions_together(open_dashboard, assets_dir):
    # issue 7: at 1024 x 768 the badge, the outputs and the regions are in sight without scrolling
    page, errors = open_dashboard(width=1024, height=768)
    box = page.evaluate("""(names) => names.map((n) => {
        const v = window.Bokeh.index.find_one(window.Bokeh.documents[0].get_model_by_name(n));
        const r = v.el.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; })""",
                        ["outputs_fig", "regions_fig"])
    (o_left, o_top, o_right, o_bottom), (r_left, r_top, r_right, r_bottom) = box
    assert o_right <= r_left + 5                                        # side by side
    assert max(o_bottom, r_top + 0.6 * (r_bottom - r_top)) <= 768 and min(o_left, r_left) >= 0 and r_right <= 1024
    badge = page.locator(".ftc-badge").bounding_box()
    assert badge["y"] >= 0 and badge["y"] + badge["height"] <= 768
    assert errors == []
    page.mouse.move(1020, 5)
    page.screenshot(path=str(assets_dir / "dashboard_projector.png"))


@pytest.mark.parametrize("width, height, suffix", [(1600, 1000, ""), (1024, 768, "_1024")])
def test_two_events_and_an_infeasible_plan_are_said_as_plotted(open_dashboard, assets_dir, width, height, suffix):
    # issue 7: the badge names the decisive (first, severe) event, the timeline lists both events,
    # and the outcome chip agrees with the plotted free input
    page, errors = open_dashboard("?fa2=0.3&ta2=3&fa1=0.1&ta1=12", width=width, height=height)
    wait_class(page, "severe")
    assert "t_r = 3.2" in badge_text(page)
    rows = page.locator("table.ftc-timeline tr[data-class]")
    assert rows.count() == 2
    assert rows.nth(0).get_attribute("data-class") == "severe" and rows.nth(0).get_attribute("data-decisive") == "1"
    assert rows.nth(1).get_attribute("data-class") == "accommodable"
    assert page.locator(".ftc-outcome").get_attribute("data-verdict") == "saturated"
    page.wait_for_function("Bokeh.documents[0].get_model_by_name('regions_new_target').data.x.length === 1")
    u2 = source_column(page, "inputs_source", "u2_free")
    assert max(u2) > 0.6                                                # u2' beyond S2: the cut the chip reports
    page.mouse.move(width - 5, 5)
    page.screenshot(path=str(assets_dir / f"two_events{suffix}.png"))

    page, errors_b = open_dashboard("?Tf=3", width=width, height=height)
    wait_class(page, "plan infeasible")
    text = badge_text(page)
    assert "PLAN INFEASIBLE" in text and "4.51 s" in text and "ACCOMMODABLE" not in text
    assert max(source_column(page, "inputs_source", "u2_free")) > 0.6
    assert page.locator(".ftc-outcome").get_attribute("data-verdict") != "tracked"
    page.mouse.move(width - 5, 5)
    page.screenshot(path=str(assets_dir / f"infeasible_plan{suffix}.png"))
    assert errors == [] and errors_b == []
