"""The projector view (issue 7): at 1024 x 768 the badge, the outputs and the regions are in sight
together without scrolling, side by side, and the outputs' labels keep inside their frame."""
from __future__ import annotations

import pytest

from pagetools import TWO_EVENTS, bbox, frame, label_box, model_attrs, screenshot_viewport

pytestmark = pytest.mark.browser


@pytest.mark.parametrize("query", ["", TWO_EVENTS, "?Tf=3"])
def test_projector_shows_badge_outputs_and_regions_at_once(open_dashboard, assets_dir, query):
    page, errors = open_dashboard(query, width=1024, height=768)
    badge = page.locator(".ftc-badge").bounding_box()
    out, reg = bbox(page, "outputs_fig"), bbox(page, "regions_fig")
    for name, box in (("badge", badge), ("outputs", out), ("regions", reg)):
        assert box["x"] >= 0 and box["x"] + box["width"] <= 1024, (name, box)   # no scrolling needed
        assert box["y"] >= 0 and box["y"] + box["height"] <= 768, (name, box)
    assert page.evaluate("window.scrollY") == 0
    assert reg["x"] >= out["x"] + out["width"] - 5 and abs(reg["y"] - out["y"]) < 40   # side by side
    assert out["width"] > 300 and reg["width"] > 300
    # the t_r and arrival labels of the outputs keep inside its frame (?Tf=3: t_r just after the arrival)
    fig = frame(page, "outputs_fig")
    for name in ("outputs_t_r_label", "outputs_arrival_label"):
        label = model_attrs(page, name, "x", "text", "text_align", "x_offset", "visible")
        if label["visible"]:
            left, right, _, _ = label_box(page, fig, label["x"], fig["y0"], label["text"], label["text_align"],
                                          label["x_offset"], 0, "12pt sans-serif")
            assert left >= 0 and right <= fig["width"], (query, label)
    assert errors == []
    if not query:
        screenshot_viewport(page, assets_dir / "dashboard_projector.png")
