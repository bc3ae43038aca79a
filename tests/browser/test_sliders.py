"""Sliders and number boxes: a move is drawn, every slider end is a valid value, the page stays live
after each, a dragged value is on the slider's grid, and a box refuses what the scenario cannot hold."""
from __future__ import annotations

import pytest
from playwright.sync_api import expect

from pagetools import (FA1, FA2, TF, act, click_button, drag_slider, message_text, model_attrs, open_card, outcome,
                       press_slider, show_tab, shown, slider, slider_handle, slider_titles, source_column, type_value,
                       url_params, wait_changed, wait_message, wait_url)

pytestmark = pytest.mark.browser

# The sliders whose two ends are driven, from the defaults. All 24 take about 170 s (some 70 runs); these 14
# cover every range that follows other parameters (T_f, T_f,max, T_end, t_start, T_win, Ts, eps, S), the six ends
# known to diverge (F_a,2, loss of u1 and of u2, target F2, S1, S2) and an off-grid default (K3 = 2.25 on a 0.1
# grid). The other 10 have fixed ranges (their soft bounds), as tests/test_controls.py checks headless.
SLIDERS_AT_ENDS = [FA2, "Loss of effectiveness of u1 (from T_a,1)",
                   "Loss of effectiveness of u2 (from T_a,2)", "Target F2(T_f)", TF,
                   "Maximum transfer time T_f,max [s]", "Saturation S1 of u1", "Saturation S2 of u2", "Margin ε2 of u2",
                   "Estimator window T_win [s]", "Gain K3", "Sampling period Ts [s]", "Transfer start [s]",
                   "Simulated time [s]"]
DIVERGING_ENDS = {(FA2, "End"), ("Loss of effectiveness of u1 (from T_a,1)", "End"),
                  ("Loss of effectiveness of u2 (from T_a,2)", "End"), ("Target F2(T_f)", "End"),
                  ("Saturation S1 of u1", "Home"), ("Saturation S2 of u2", "Home")}


@pytest.mark.stock
def test_fault_slider_changes_plotted_data(open_dashboard):
    page, errors = open_dashboard()
    fault = source_column(page, "faults_source", "fa1")
    old_value = slider(page, FA1)["value"]
    assert act(page, lambda: drag_slider(page, FA1, -60)) == "applied"   # run and regions
    new_fault = wait_changed(page, "faults_source", "fa1", fault)
    new_value = slider(page, FA1)["value"]
    assert new_value < old_value
    assert min(new_fault) == pytest.approx(new_value, abs=1e-6)         # the plotted step is the new amplitude
    assert len(source_column(page, "regions_contours", "xs")) > 0
    show_tab(page, "Tolerance map", "tolerance_current")
    assert source_column(page, "tolerance_current", "x") == [pytest.approx(new_value)]
    assert errors == []


def test_a_dragged_slider_writes_its_steps_value(open_dashboard):
    # issue 18, item 3: a mouse drag of F_a,2 wrote ?fa2=-0.020000000000000018
    page, errors = open_dashboard()
    for dx in (37, -61, 23):
        assert act(page, lambda: drag_slider(page, FA2, dx)) == "applied"
        wait_url(page, "fa2", slider(page, FA2)["value"])                  # the link follows what is drawn
        value = url_params(page)["fa2"]
        assert len(value.split(".")[-1]) <= 2, value                      # on the 0.01 grid, as written
        assert slider(page, FA2)["value"] == pytest.approx(float(value), abs=1e-12)   # its float, not echoed
    assert errors == []


def test_a_pressed_handle_changes_colour_at_once(open_dashboard):
    # the theme faded the handle's colour over 0.15 s after a release: each frame of the fade repainted and
    # composited the whole page, on the cores that compute the released value's run (app.widgets)
    page, errors = open_dashboard()
    handle = slider_handle(page, FA1)
    handle.scroll_into_view_if_needed()
    colour = lambda: handle.evaluate("el => getComputedStyle(el).backgroundColor")
    running = lambda: handle.evaluate("el => el.getAnimations().length")
    at_rest = colour()
    box = handle.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    assert colour() != at_rest and running() == 0                  # the pressed colour, already there
    page.mouse.up()
    assert colour() == at_rest and running() == 0
    assert errors == []


@pytest.mark.stock
def test_slider_end_is_accepted_and_the_page_stays_live(open_dashboard):
    page, errors = open_dashboard()
    tf = slider(page, TF)
    assert tf["end"] == 15                                           # T_f <= T_f,max (and <= T_end - t_start)
    reference = source_column(page, "outputs_source", "F1_ref")
    assert press_slider(page, TF, "End") == "applied"                # noUiSlider: End jumps to the end
    assert message_text(page) == ""
    assert slider(page, TF)["value"] == 15
    assert source_column(page, "outputs_source", "F1_ref") != reference
    arrival = model_attrs(page, "outputs_arrival", "location")["location"]
    assert arrival == pytest.approx(1 + 15)                           # t_start + T_f: the plot follows
    assert "(T_f = 15 s" in page.locator(".ftc-status").inner_text()
    # another slider still works
    fault = slider(page, FA1)["value"]
    assert press_slider(page, FA1, "ArrowLeft") == "applied"
    new = slider(page, FA1)["value"]
    assert new == pytest.approx(fault - 0.01)
    assert source_column(page, "faults_source", "fa1")[-1] == pytest.approx(new, abs=1e-6)   # the plotted step
    assert errors == []


def test_every_slider_end_is_valid(open_dashboard):
    """A slider at its start and at its end, in every card (Advanced too): accepted, no message, the
    slider there. A run that diverges is a result too (issue 18, item 2): the outcome says where it
    failed and the plots mark it. One slider at a time from the defaults (the "Figs. 1-3" preset
    resets between sliders)."""
    page, errors = open_dashboard()
    open_card(page, "Advanced")
    titles = slider_titles(page)
    assert len(titles) == 24 and set(SLIDERS_AT_ENDS) <= set(titles)
    diverged = set()
    for title in SLIDERS_AT_ENDS:
        default = slider(page, title)["value"]
        for key in ("Home", "End"):
            before = slider(page, title)
            goal = before["start"] if key == "Home" else before["end"]
            if before["value"] == pytest.approx(goal, rel=1e-9, abs=1e-12):
                assert message_text(page) == "", title
                continue
            try:
                answer = press_slider(page, title, key)
            except TimeoutError as exc:
                raise AssertionError(f"{title}, {key}: {before} -> {slider(page, title)}") from exc
            assert answer == "applied" and message_text(page) == "", (title, key, message_text(page))
            assert slider(page, title)["value"] == pytest.approx(goal, rel=1e-9, abs=1e-12), (title, key)
            verdict, words = outcome(page)
            marker = model_attrs(page, "outputs_diverged", "visible", "location")
            if words.startswith("FAILED \u2014 diverged at t = "):
                assert verdict == "failed" and marker["visible"], (title, key, words)
                assert f"diverged at t = {marker['location']:.2f} s" in words
                diverged.add((title, key))
            else:
                assert not marker["visible"], (title, key, words)
        if slider(page, title)["value"] != pytest.approx(default) or message_text(page):
            try:
                assert act(page, lambda: click_button(page, "Figs. 1–3")) == "applied"   # back to the defaults
            except TimeoutError as exc:
                raise AssertionError(f"reset after {title}: {slider(page, title)}, {message_text(page)!r}, "
                                     f"{shown(page)}") from exc
    assert diverged == DIVERGING_ENDS                   # the ends where F1 reaches 0 show their run
    assert errors == []


def test_a_number_box_shows_what_the_scenario_holds(open_dashboard):
    # issue 18, item 4: -5 or 4294967296 stayed in the seed box with no message; "1.5" became 15
    page, errors = open_dashboard()
    open_card(page, "Advanced")
    box = page.locator(".bk-input-group", has_text="Noise seed").locator("input")
    for typed in ("-5", "4294967296", "1.5"):
        type_value(box, typed)
        wait_message(page, f"Noise seed = {typed} is not allowed")
        assert "whole number in [0, 4294967295]" in message_text(page)
        expect(box).to_have_value("0")                                  # the box shows what the scenario holds
    assert act(page, lambda: type_value(box, "7")) == "applied"
    wait_url(page, "seed", 7)                                          # the link follows what is drawn
    assert box.input_value() == "7" and url_params(page)["seed"] == "7"
    assert errors == []
