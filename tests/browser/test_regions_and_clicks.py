"""The reachable regions: a click moves the target and both target sliders, two quick clicks land on
the second point, the regions follow the reference family, and their labels are readable and inside."""
from __future__ import annotations

import math
import re

import pytest
from playwright.sync_api import expect

from pagetools import (TWO_EVENTS, act, click_at, frame, label_box, message_text, model_attrs, slider,
                       source_column, source_image, wait_class, wait_last)

pytestmark = pytest.mark.browser


def target(page) -> tuple[float, float]:
    """The plotted target of the regions plane."""
    return source_column(page, "regions_target", "x")[0], source_column(page, "regions_target", "y")[0]


def test_a_click_moves_the_target_and_both_sliders(open_dashboard):
    page, errors = open_dashboard()
    assert target(page) == (2.0, 2.5)
    assert act(page, lambda: click_at(page, "regions_fig", 3.0, 1.5)) == "applied"
    assert message_text(page) == ""
    assert target(page) == (pytest.approx(3.0), pytest.approx(1.5))
    assert slider(page, "Target F1(T_f)")["value"] == pytest.approx(3.0)
    assert slider(page, "Target F2(T_f)")["value"] == pytest.approx(1.5)
    assert errors == []


def test_two_quick_clicks_move_the_target_to_the_second_point(open_dashboard):
    # BokehJS calls a click within 300 ms of the one before a double tap, wherever it lands
    page, errors = open_dashboard()

    def two_clicks():
        click_at(page, "regions_fig", 3.5, 1.0)
        click_at(page, "regions_fig", 3.0, 1.5)

    assert act(page, two_clicks) == "applied"
    wait_last(page, "regions_target", "x", 3.0)                      # the first click's run may come first
    wait_last(page, "regions_target", "y", 1.5)
    assert slider(page, "Target F1(T_f)")["value"] == pytest.approx(3.0)
    assert slider(page, "Target F2(T_f)")["value"] == pytest.approx(1.5)
    assert errors == []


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
    values, n = source_image(page, "regions_shading"), 100
    col, row = round((2.0 - F1) / dw * (n - 1)), round((2.5 - F2) / dh * (n - 1))
    assert values[row * n + col] == pytest.approx(3.37, abs=0.08)
    assert errors == []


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
            left, right, bottom, top = label_box(page, fig, xs[i], ys[i], texts[i], "left", -14, -9,
                                                 "bold 12pt sans-serif")
            assert left >= 0 and right <= fig["width"] and bottom >= 0 and top <= fig["height"], (query, texts[i])
        label = model_attrs(page, "regions_target_label", "x", "y", "text", "text_align", "x_offset", "y_offset")
        left, right, _, _ = label_box(page, fig, label["x"], label["y"], label["text"], label["text_align"],
                                      label["x_offset"], label["y_offset"], "bold 12pt sans-serif")
        assert left >= 0 and right <= fig["width"], (query, width, label, fig)   # the target's class: inside
        if query.endswith("F1_target=3.9"):
            assert label["x"] == pytest.approx(3.9)
            assert label["text_align"] == "right" and label["x_offset"] < 0   # flipped near the right edge
        else:
            assert label["text_align"] == "center"                      # target F1 = 2, mid-plane
        assert errors == []
