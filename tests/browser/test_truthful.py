"""The dashboard tells the truth (issue 7), checked in a real browser.

Each test reads what the page *says* (badge, observed outcome, timeline,
message, slider values) and holds it against what the page *plots* (the named
sources and annotations of its Bokeh document): the two must agree.
"""
from __future__ import annotations

import math
import re

import pytest
from playwright.sync_api import expect

from pagetools import (act, badge_text, bbox, click_at, click_button, frame, message_text,
                       model_attrs, open_card, outcome, press_slider, screenshot_both, show_tab, shown, slider,
                       slider_titles, source_column, text_width, timeline, wait_class)

pytestmark = pytest.mark.browser

TWO_EVENTS = "?fa2=0.3&ta2=3&fa1=0.1&ta1=12"        # a severe fault at 3 s, then an accommodable one at 12 s
TWO_SEVERE = "?fa2=0.3&ta2=3&fa1=-1&ta1=12"         # two severe faults: the first one decides
FTC = "Fault compensation (FTC)"
TF = "Desired transfer time T_f [s]"


def t_r_of(text: str) -> float:
    """The replanning instant the badge names."""
    match = re.search(r"t_r = ([0-9.]+) s", text)
    assert match, f"no t_r in the badge {text!r}"
    return float(match.group(1))


def finite(values) -> list[float]:
    return [v for v in values if v is not None and math.isfinite(v)]


def share_outside(values: list[float], S: float) -> float:
    """Share of the plotted samples beyond ``±S``."""
    return sum(abs(v) > S for v in values) / len(values)


def leaves_band(page, i: int) -> bool:
    """Whether the plotted free input ``u_i'`` leaves its band ``±S_i`` somewhere."""
    S = slider(page, f"Saturation S{i} of u{i}")["value"]
    return any(abs(v) > S + 1e-6 for v in finite(source_column(page, "inputs_source", f"u{i}_free")))


def test_two_events_badge_timeline_outcome_and_regions_agree(open_dashboard, assets_dir):
    page, errors = open_dashboard(TWO_EVENTS)
    wait_class(page, "severe")
    text = badge_text(page)
    assert "SEVERE" in text and "ACCOMMODABLE" not in text
    t_r = t_r_of(text)
    assert t_r == pytest.approx(3.23, abs=0.02)                       # the decisive (first) event's
    line = model_attrs(page, "outputs_t_r", "location", "visible")     # the plotted t_r line is there too
    assert line["visible"] and line["location"] == pytest.approx(t_r, abs=0.006)
    rows = timeline(page)
    assert [r["class"] for r in rows] == ["severe", "accommodable"]
    assert [r["decisive"] for r in rows] == [True, False]
    assert "★ decisive" in rows[0]["cells"][0] and "★" not in rows[1]["cells"][0]
    assert rows[0]["cells"][1].endswith(f"→ {t_r:.2f} s")            # same t_r as the badge
    assert rows[1]["cells"][1].startswith("12.")                       # the second fault, at 12 s
    verdict, words = outcome(page)
    assert verdict == "saturated" and words.startswith("observed: saturated")
    assert leaves_band(page, 1) or leaves_band(page, 2)                # and the plotted u' is cut indeed
    # the proposed new target: one star, where the timeline says, with the arrow from the target to it
    star = source_column(page, "regions_new_target", "x"), source_column(page, "regions_new_target", "y")
    assert len(star[0]) == 1
    proposed = re.search(r"new target \(([-0-9.]+), ([-0-9.]+)\)", rows[0]["cells"][4])
    assert proposed and rows[0]["cells"][4].startswith("proposed:")
    assert (star[0][0], star[1][0]) == (pytest.approx(float(proposed.group(1)), abs=0.006),
                                        pytest.approx(float(proposed.group(2)), abs=0.006))
    arrow = model_attrs(page, "regions_arrow", "visible", "x_end", "y_end")
    end = tuple(a["value"] if isinstance(a, dict) else a for a in (arrow["x_end"], arrow["y_end"]))
    assert arrow["visible"] and end == (pytest.approx(star[0][0]), pytest.approx(star[1][0]))
    assert source_column(page, "regions_target", "label") == ["severe"]
    assert errors == []
    screenshot_both(page, assets_dir, "two_events")


def test_two_severe_events_badge_names_the_first(open_dashboard):
    page, errors = open_dashboard(TWO_SEVERE)
    wait_class(page, "severe")
    t_r = t_r_of(badge_text(page))
    assert t_r == pytest.approx(3.23, abs=0.02)                       # the earliest of the worst, not 12.2 s
    rows = timeline(page)
    assert [r["class"] for r in rows] == ["severe", "severe"]
    assert [r["decisive"] for r in rows] == [True, False]
    assert rows[1]["cells"][1].startswith("12.")                       # the second fault, at 12 s
    assert model_attrs(page, "outputs_t_r", "location")["location"] == pytest.approx(t_r, abs=0.006)
    verdict, words = outcome(page)
    assert verdict == "failed" and "tracked" not in words
    assert errors == []


def test_infeasible_plan_is_said_and_plotted(open_dashboard, assets_dir):
    page, errors = open_dashboard("?Tf=3")
    wait_class(page, "plan infeasible")
    text = badge_text(page)
    assert "PLAN INFEASIBLE" in text and "4.51 s" in text and "T_f = 3 s" in text
    assert "ACCOMMODABLE" not in text.upper()
    assert slider(page, TF)["value"] == 3
    # the plot shows why: even the free input u2' asks for more than S2 = 0.6 somewhere
    assert slider(page, "Saturation S2 of u2")["value"] == pytest.approx(0.6)
    u2 = finite(source_column(page, "inputs_source", "u2_free"))
    assert max(abs(v) for v in u2) > 0.6
    verdict, words = outcome(page)
    assert verdict != "tracked" and "tracked" not in words             # the chip agrees with the plot
    assert verdict == "saturated" and "cut" in words
    assert source_column(page, "regions_target", "label") == ["plan infeasible"]
    assert model_attrs(page, "regions_target_label", "text")["text"] == "plan infeasible"
    assert errors == []
    screenshot_both(page, assets_dir, "infeasible_plan")


def test_ftc_off_badge_outcome_and_outputs_agree(open_dashboard):
    page, errors = open_dashboard()
    wait_class(page, "accommodable")
    toggle = page.get_by_role("button", name=f"{FTC}: on", exact=True)
    assert act(page, toggle.click) == "applied"
    page.get_by_role("button", name=f"{FTC}: off", exact=True).wait_for()
    assert page.get_by_role("button", name=f"{FTC}: on", exact=True).count() == 0
    wait_class(page, "ftc off")
    assert badge_text(page).startswith("FTC OFF")
    verdict, words = outcome(page)
    assert verdict == "failed" and words == "observed: failed, target missed by 0.30"
    # the plotted outputs miss their references at the end by what the chip says
    missed = float(words.rsplit(" ", 1)[1])
    ends = [abs(source_column(page, "outputs_source", f"F{i}")[-1] - source_column(page, "outputs_source",
                                                                                     f"F{i}_ref")[-1])
            for i in (1, 2)]
    assert max(ends) == pytest.approx(missed, abs=0.02)
    assert max(ends) == pytest.approx(0.30, abs=0.02)
    # and back on: compensated again
    assert act(page, page.get_by_role("button", name=f"{FTC}: off", exact=True).click) == "applied"
    wait_class(page, "accommodable")
    assert outcome(page)[0] == "tracked"
    assert errors == []


def test_a_dragged_slider_writes_its_steps_value(open_dashboard):
    # issue 18, item 3: a mouse drag of F_a,2 wrote ?fa2=-0.020000000000000018
    from pagetools import drag_slider

    page, errors = open_dashboard()
    for dx in (37, -61, 23):
        assert act(page, lambda: drag_slider(page, "Fault amplitude F_a,2", dx)) == "applied"
        query = page.evaluate("window.location.search")
        value = re.search(r"fa2=([^&]*)", query).group(1)
        assert len(value.split(".")[-1]) <= 2, query                     # on the 0.01 grid, as written
        assert slider(page, "Fault amplitude F_a,2")["value"] == float(value)
    assert errors == []


def test_a_number_box_shows_what_the_scenario_holds(open_dashboard):
    # issue 18, item 4: -5 or 4294967296 stayed in the seed box with no message; "1.5" became 15
    page, errors = open_dashboard()
    open_card(page, "Advanced")
    box = page.locator(".bk-input-group", has_text="Noise seed").locator("input")
    for typed in ("-5", "4294967296", "1.5"):
        box.fill(typed)
        box.press("Enter")
        page.locator(".ftc-message", has_text=f"Noise seed = {typed} is not allowed").wait_for()
        assert "whole number in [0, 4294967295]" in message_text(page)
        expect(box).to_have_value("0")                                  # the box shows what the scenario holds
    assert act(page, lambda: (box.fill("7"), box.press("Enter"))) == "applied"
    assert box.input_value() == "7" and "seed=7" in page.evaluate("window.location.search")
    assert errors == []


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
    fault = slider(page, "Fault amplitude F_a,1")["value"]
    assert press_slider(page, "Fault amplitude F_a,1", "ArrowLeft") == "applied"
    new = slider(page, "Fault amplitude F_a,1")["value"]
    assert new == pytest.approx(fault - 0.01)
    assert source_column(page, "faults_source", "fa1")[-1] == pytest.approx(new, abs=1e-6)   # the plotted step
    assert errors == []


def test_link_beyond_the_range_is_rolled_back_and_the_page_stays_live(open_dashboard):
    page, errors = open_dashboard("?Tf=19.5")
    page.locator(".ftc-message", has_text=TF).wait_for()
    message = message_text(page)
    assert "19.5" in message or "20.5" in message                     # what was asked
    assert "T_end = 20 s" in message                                  # the limit it broke
    assert message.endswith(f"Back to {TF} = 6.")
    assert slider(page, TF)["value"] == 6                             # the default, as plotted
    assert model_attrs(page, "outputs_arrival", "location")["location"] == pytest.approx(1 + 6)
    assert press_slider(page, "Fault amplitude F_a,1", "ArrowRight") == "applied"
    assert message_text(page) == ""                                   # a later change clears it
    assert slider(page, "Fault amplitude F_a,1")["value"] == pytest.approx(0.31)
    assert errors == []


def test_link_refusal_names_the_allowed_range(open_dashboard):
    page, errors = open_dashboard("?Tf=19.5")
    page.locator(".ftc-message", has_text=TF).wait_for()
    assert "must be in [0.1, 15] now" in message_text(page)


# The sliders whose two ends are driven, from the defaults. All 24 take about 170 s (some 70 runs); these 14
# cover every range that follows other parameters (T_f, T_f,max, T_end, t_start, T_win, Ts, eps, S), the six ends
# known to diverge (F_a,2, loss of u1 and of u2, target F2, S1, S2) and an off-grid default (K3 = 2.25 on a 0.1
# grid). The other 10 have fixed ranges (their soft bounds), as tests/test_controls.py checks headless.
SLIDERS_AT_ENDS = ["Fault amplitude F_a,2", "Loss of effectiveness of u1 (from T_a,1)",
                   "Loss of effectiveness of u2 (from T_a,2)", "Target F2(T_f)", TF,
                   "Maximum transfer time T_f,max [s]", "Saturation S1 of u1", "Saturation S2 of u2", "Margin ε2 of u2",
                   "Estimator window T_win [s]", "Gain K3", "Sampling period Ts [s]", "Transfer start [s]",
                   "Simulated time [s]"]
DIVERGING_ENDS = {("Fault amplitude F_a,2", "End"), ("Loss of effectiveness of u1 (from T_a,1)", "End"),
                  ("Loss of effectiveness of u2 (from T_a,2)", "End"), ("Target F2(T_f)", "End"),
                  ("Saturation S1 of u1", "Home"), ("Saturation S2 of u2", "Home")}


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


def test_a_click_on_a_diverging_target_shows_its_run(open_dashboard):
    page, errors = open_dashboard()
    target = source_column(page, "regions_target", "x"), source_column(page, "regions_target", "y")
    assert target == ([2.0], [2.5])
    assert act(page, lambda: click_at(page, "regions_fig", 1.25, 5.0)) == "applied"   # F1 reaches 0
    assert message_text(page) == ""
    assert (source_column(page, "regions_target", "x"), source_column(page, "regions_target", "y")) == \
        ([pytest.approx(1.25)], [pytest.approx(5.0)])
    assert slider(page, "Target F1(T_f)")["value"] == pytest.approx(1.25)
    assert slider(page, "Target F2(T_f)")["value"] == pytest.approx(5.0)
    verdict, words = outcome(page)
    assert verdict == "failed" and words.startswith("FAILED \u2014 diverged at t = ")
    # a normal click moves the marker and both sliders together
    assert act(page, lambda: click_at(page, "regions_fig", 3.0, 1.5)) == "applied"
    assert message_text(page) == ""
    x, y = source_column(page, "regions_target", "x")[0], source_column(page, "regions_target", "y")[0]
    assert (x, y) == (pytest.approx(3.0), pytest.approx(1.5))
    assert slider(page, "Target F1(T_f)")["value"] == pytest.approx(x)
    assert slider(page, "Target F2(T_f)")["value"] == pytest.approx(y)
    assert not model_attrs(page, "outputs_diverged", "visible")["visible"]
    assert errors == []


def test_a_link_whose_run_diverges_keeps_every_value(open_dashboard, assets_dir):
    # issue 18, item 2: this link lost all four values (the harmless fa1 = 0.1 too) and its URL was rewritten
    page, errors = open_dashboard("?fa2=0.5&ta2=3&fa1=0.1&ta1=12")
    verdict, words = outcome(page)
    assert verdict == "failed" and words.startswith("FAILED \u2014 diverged at t = 8.44 s: F1 reached 0")
    assert message_text(page) == ""
    assert slider(page, "Fault amplitude F_a,1")["value"] == pytest.approx(0.1)
    assert slider(page, "Fault amplitude F_a,2")["value"] == pytest.approx(0.5)
    query = page.evaluate("window.location.search")
    for pair in ("fa2=0.5", "ta2=3", "fa1=0.1", "ta1=12"):
        assert pair in query, query
    for name in ("outputs", "inputs", "faults"):
        marker = model_attrs(page, f"{name}_diverged", "visible", "location")
        assert marker["visible"] and marker["location"] == pytest.approx(8.44, abs=0.005), name
        assert max(source_column(page, f"{name}_source", "t")) < 8.44          # the plots stop there
    # an invalid value beside them is named, the others are kept
    page2, errors2 = open_dashboard("?fa2=0.5&ta2=3&fa1=100&ta1=12")
    page2.locator(".ftc-message", has_text="F_a,1").wait_for()
    assert "F_a,2" not in message_text(page2)
    assert slider(page2, "Fault amplitude F_a,2")["value"] == pytest.approx(0.5)
    assert slider(page2, "Fault amplitude F_a,1")["value"] == pytest.approx(0.3)
    assert errors == [] and errors2 == []
    screenshot_both(page, assets_dir, "diverged")


def test_the_regions_follow_the_reference_family(open_dashboard):
    # issue 18, item 1: with the quintic family the page drew the Bezier map, the target outside its 4 s contour
    page, errors = open_dashboard("?family=quintic&Tf=4&fa1=0&fa2=0")
    wait_class(page, "no fault")
    caption = page.locator(".ftc-explain", has_text="Reachable regions")
    expect(caption).to_contain_text("C2 quintic transfer")
    expect(caption).not_to_contain_text("Bézier")
    # the target (2, 2.5) needs T_min = 3.37 s of the quintic: inside the 4 s region, shaded so
    F1, F2 = (source_column(page, "regions_shading", k)[0] for k in ("x", "y"))
    dw, dh = (source_column(page, "regions_shading", k)[0] for k in ("dw", "dh"))
    image = page.evaluate("""() => {
        const m = window.Bokeh.documents[0].get_model_by_name('regions_shading');
        const img = m.data.image[0]; return [Array.from(img), img.shape || null];
    }""")
    values, n = image[0], 100
    col, row = round((2.0 - F1) / dw * (n - 1)), round((2.5 - F2) / dh * (n - 1))
    assert values[row * n + col] == pytest.approx(3.37, abs=0.08)
    assert errors == []


def test_two_quick_clicks_move_the_target_to_the_second_point(open_dashboard):
    # BokehJS calls a click within 300 ms of the one before a double tap, wherever it lands
    page, errors = open_dashboard()

    def two_clicks():
        click_at(page, "regions_fig", 3.5, 1.0)
        click_at(page, "regions_fig", 3.0, 1.5)

    assert act(page, two_clicks) == "applied"
    page.wait_for_function("""() => { const m = window.Bokeh.documents[0].get_model_by_name("regions_target");
        return m.data.x[0] === 3.0 && m.data.y[0] === 1.5; }""", timeout=30_000)
    assert slider(page, "Target F1(T_f)")["value"] == pytest.approx(3.0)
    assert slider(page, "Target F2(T_f)")["value"] == pytest.approx(1.5)
    assert errors == []


def _label_box(page, fig: dict, x: float, y: float, text: str, align: str, x_offset: float, y_offset: float,
               font: str) -> tuple[float, float, float, float]:
    """Pixel box (left, right, bottom, top from the frame's lower left) of a canvas label."""
    px = (x - fig["x0"]) / (fig["x1"] - fig["x0"]) * fig["width"] + x_offset
    py = (y - fig["y0"]) / (fig["y1"] - fig["y0"]) * fig["height"] + y_offset
    w = text_width(page, text, font)
    left = {"left": px, "center": px - w / 2, "right": px - w}[align]
    return left, left + w, py, py + 18


@pytest.mark.parametrize("width", [1680, 1024])
def test_contour_and_target_labels_are_readable_and_inside(open_dashboard, width):
    for query in ("?Tf=3", TWO_EVENTS, "?F1_target=3.9"):
        page, errors = open_dashboard(query, width=width, height=768 if width == 1024 else 1050)
        fig = frame(page, "regions_fig")
        xs, ys = source_column(page, "regions_level_labels", "x"), source_column(page, "regions_level_labels", "y")
        texts = source_column(page, "regions_level_labels", "text")
        assert texts, query
        for text in texts:                                            # rounded: "6 s", "9.5 s", "12.3 s"
            assert re.fullmatch(r"\d+(\.\d+)? s", text), text
            assert len(text[:-2].replace(".", "").lstrip("0")) <= 3, text
        u = [((x - fig["x0"]) / (fig["x1"] - fig["x0"]), (y - fig["y0"]) / (fig["y1"] - fig["y0"]))
             for x, y in zip(xs, ys)]
        for i, (a, b) in enumerate(u):
            assert 0.03 <= a <= 0.97 and 0.03 <= b <= 0.97, (query, texts[i], a, b)   # off the edges
            for j in range(i):
                assert math.hypot(a - u[j][0], b - u[j][1]) > 0.05, (query, texts[i], texts[j])
            left, right, bottom, top = _label_box(page, fig, xs[i], ys[i], texts[i], "left", -14, -9,
                                                  "bold 12pt sans-serif")
            assert left >= 0 and right <= fig["width"] and bottom >= 0 and top <= fig["height"], (query, texts[i])
        label = model_attrs(page, "regions_target_label", "x", "y", "text", "text_align", "x_offset", "y_offset")
        left, right, _, _ = _label_box(page, fig, label["x"], label["y"], label["text"], label["text_align"],
                                       label["x_offset"], label["y_offset"], "bold 12pt sans-serif")
        assert left >= 0 and right <= fig["width"], (query, width, label, fig)   # the target's class: inside
        if query.endswith("F1_target=3.9"):
            assert label["x"] == pytest.approx(3.9)
            assert label["text_align"] == "right" and label["x_offset"] < 0   # flipped near the right edge
        else:
            assert label["text_align"] == "center"                      # target F1 = 2, mid-plane
        assert errors == []


JS_LEGEND = """(name) => {
    const fig = Bokeh.documents[0].get_model_by_name(name);
    const legends = [...fig.below, ...fig.center, ...fig.right, ...fig.above].filter((m) => m.type === "Legend");
    return legends.flatMap((l) => l.items.filter((it) => it.visible).map((it) => ({
        label: it.label.value !== undefined ? it.label.value : null, field: it.label.field || null,
        renderers: it.renderers.map((r) => ({glyph: r.glyph ? r.glyph.type : null,
            rows: r.data_source ? Math.max(0, ...Object.values(r.data_source.data).map((c) => c.length)) : 0}))})));
}"""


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


def test_toggles_are_named_by_their_state(open_dashboard):
    page, errors = open_dashboard()
    assert page.get_by_role("button", name=f"{FTC}: on", exact=True).count() == 1
    assert page.get_by_role("button", name="Replan automatically: off", exact=True).count() == 1
    assert act(page, lambda: click_button(page, "Replan automatically: off")) == "applied"
    page.get_by_role("button", name="Replan automatically: on", exact=True).wait_for()
    page.locator(".ftc-badge", has_text="plan kept, no adaptation needed").wait_for()   # it replans, and says so
    assert page.get_by_role("button", name="Apply replanning", exact=True).is_disabled()
    assert errors == []


def test_preset_note_goes_once_a_slider_moves(open_dashboard):
    page, errors = open_dashboard()
    note = page.locator(".ftc-preset-note", has_text="a new target is proposed")
    assert act(page, lambda: click_button(page, "Severe")) == "applied"
    note.wait_for()
    assert press_slider(page, "Fault time T_a,2 [s]", "ArrowRight") == "applied"   # no longer the preset
    note.wait_for(state="hidden")
    assert page.locator(".ftc-preset-note", has_text="Severe").count() == 0
    assert errors == []


def test_figs_6_7_preset_replans_also_after_another_replanned_run(open_dashboard):
    page, errors = open_dashboard()
    compare_title = "u': replanned vs. original plan"
    for before in (None, "Dynamically severe"):
        if before:                                                    # another replanned run first
            assert act(page, lambda: click_button(page, before)) == "applied"
            assert act(page, lambda: click_button(page, "Apply replanning")) == "applied"
            page.locator(".ftc-badge", has_text="replanned").wait_for()
            assert slider(page, "Target F1(T_f)")["value"] == 2.0
        assert act(page, lambda: click_button(page, "Figs. 6–7")) == "applied"
        assert slider(page, "Target F1(T_f)")["value"] == 3.5         # the README's set-up
        assert slider(page, "Fault amplitude F_a,1")["value"] == pytest.approx(-0.7)
        assert slider(page, "Fault time T_a,1 [s]")["value"] == 1
        wait_class(page, "dynamically severe")
        assert "replanned: arrival" in badge_text(page)
        with_ = finite(source_column(page, "compare_source", "u1_with"))
        without = finite(source_column(page, "compare_source", "u1_without"))
        assert with_ and without and with_ != without                  # the comparison is drawn
        assert page.evaluate("Bokeh.documents[0].get_model_by_name('compare_fig').title.text") == compare_title
        # the plotted original plan cuts u1' for a good part of the run, the replanned one hardly ever
        S1 = slider(page, "Saturation S1 of u1")["value"]
        assert share_outside(without, S1) > 0.1 and share_outside(with_, S1) < 0.01
    assert errors == []


@pytest.mark.parametrize("query", [TWO_EVENTS, "?Tf=3"])
def test_projector_shows_badge_outputs_and_regions_at_once(open_dashboard, query):
    page, errors = open_dashboard(query, width=1024, height=768)
    badge = page.locator(".ftc-badge").bounding_box()
    out, reg = bbox(page, "outputs_fig"), bbox(page, "regions_fig")
    for name, box in (("badge", badge), ("outputs", out), ("regions", reg)):
        assert box["x"] >= 0 and box["x"] + box["width"] <= 1024, (name, box)   # no scrolling needed
        assert box["y"] >= 0 and box["y"] + box["height"] <= 768, (name, box)
    assert page.evaluate("window.scrollY") == 0
    assert reg["x"] >= out["x"] + out["width"] - 5 and abs(reg["y"] - out["y"]) < 40   # side by side
    assert out["width"] > 300 and reg["width"] > 300
    assert errors == []
    # the t_r and arrival labels of the outputs keep inside its frame (?Tf=3: t_r just after the arrival)
    fig = frame(page, "outputs_fig")
    for name in ("outputs_t_r_label", "outputs_arrival_label"):
        label = model_attrs(page, name, "x", "text", "text_align", "x_offset", "visible")
        if label["visible"]:
            left, right, _, _ = _label_box(page, fig, label["x"], fig["y0"], label["text"], label["text_align"],
                                           label["x_offset"], 0, "12pt sans-serif")
            assert left >= 0 and right <= fig["width"], (query, label)
