"""A lesson walked with the keyboard alone (issue 33): every control and tab reached in the page's order,
tabs opened with arrows, Enter and Space (the ARIA tabs pattern), the focus kept where the user was
after the FTC switch, *Replan automatically* and *Apply replanning*, a focus ring of at least 3:1, and
the live region and the plots' words following each change."""
from __future__ import annotations

import re

import pytest

from app.contrast import NON_TEXT_MIN, contrast
from pagetools import FA1, FTC, act, badge_text, outcome, slider_titles, wait_class

pytestmark = pytest.mark.browser

MAX_STOPS = 200                         # Tab presses to go once round the page (about 90 stops)
JS_FOCUSED = """() => {
    let a = document.activeElement;
    while (a && a.shadowRoot && a.shadowRoot.activeElement) a = a.shadowRoot.activeElement;
    const s = getComputedStyle(a);
    return {tag: a.tagName, text: (a.innerText || "").trim(), role: a.getAttribute("role"),
            label: a.getAttribute("aria-label"), selected: a.getAttribute("aria-selected"),
            outline: [s.outlineStyle, parseFloat(s.outlineWidth), s.outlineColor], halo: s.boxShadow,
            background: getComputedStyle(document.body).backgroundColor};
}"""


def focused(page) -> dict:
    """The element that has the keyboard focus, through the shadow roots."""
    return page.evaluate(JS_FOCUSED)


def name_of(f: dict) -> str:
    return f["label"] or f["text"]


def tab_to(page, wanted, key: str = "Tab") -> dict:
    """Press ``key`` until the focused element is ``wanted`` (its name, or a test of it)."""
    test = wanted if callable(wanted) else (lambda f: name_of(f) == wanted)
    for _ in range(MAX_STOPS):
        page.keyboard.press(key)
        f = focused(page)
        if test(f):
            return f
    raise AssertionError(f"{wanted!r} not reached in {MAX_STOPS} presses of {key}")


def hex_of(css: str) -> str:
    r, g, b = (int(x) for x in re.findall(r"\d+", css)[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


def assert_ring(f: dict) -> None:
    """The focus is drawn: a ring at least 2 px wide, it or its halo >= 3:1 on the page's background."""
    style, width, color = f["outline"]
    assert style != "none" and width >= 2, f
    bg = hex_of(f["background"])
    halo = re.search(r"rgba?\([^)]*\)", f["halo"] or "")
    best = max(contrast(hex_of(color), bg), contrast(hex_of(halo.group(0)), bg) if halo else 1.0)
    assert best >= NON_TEXT_MIN, f


@pytest.mark.stock
@pytest.mark.parametrize("theme", ["default", "dark"])
def test_a_lesson_without_a_mouse(open_dashboard, theme):
    page, errors = open_dashboard(f"?theme={theme}")
    page.on("requestfailed", lambda r: errors.append(f"failed {r.url}"))  # TEMP
    # once round the page: every slider of the open cards, in the sidebar's order, then the plots' tabs
    stops = [focused(page)]
    for _ in range(MAX_STOPS):
        page.keyboard.press("Tab")
        stops.append(focused(page))
        if stops[-1]["tag"] == "BODY" and len(stops) > 2:
            break
    names = [name_of(f) for f in stops]
    sliders = [name_of(f) for f in stops if f["role"] == "slider"]
    assert sliders == [t for t in slider_titles(page) if t in sliders] and FA1 in sliders
    tabs = [name_of(f) for f in stops if f["role"] == "tab"]
    assert tabs == ["Faults", "Regions"], tabs                      # one stop per tab list: the open tab
    assert names.index("Apply replanning") < names.index(FA1) < names.index("Faults") < names.index("Regions")
    for f in stops:
        if f["role"] in ("slider", "tab") or f["tag"] == "BUTTON" and f["text"]:
            assert_ring(f)

    # a preset, then the FTC switch: the focus stays on the switch, which says its state
    tab_to(page, "Severe")
    assert act(page, lambda: page.keyboard.press("Enter")) == "applied"
    wait_class(page, "severe")
    assert name_of(focused(page)) == "Severe"
    tab_to(page, f"{FTC}: on")
    assert act(page, lambda: page.keyboard.press("Space")) == "applied"
    page.locator(".ftc-badge", has_text="FTC OFF").wait_for()
    page.wait_for_function(f"() => ({JS_FOCUSED})().text === '{FTC}: off'")
    assert act(page, lambda: page.keyboard.press("Space")) == "applied"
    page.wait_for_function(f"() => ({JS_FOCUSED})().text === '{FTC}: on'")
    # the live region and the plots' words follow the change
    live = page.locator("#ftc-live")
    assert live.get_attribute("aria-live") == "polite" and live.get_attribute("role") == "status"
    page.wait_for_function("(b) => document.getElementById('ftc-live').textContent.startsWith(b)",
                           arg=badge_text(page))
    assert outcome(page)[1] in live.text_content()
    described = page.locator(".ftc-described p").all_inner_texts()
    assert any(t.startswith("In words. Outputs: F1 ") for t in described), described
    assert any(t.startswith("In words. Inputs: u1\u2032 ") for t in described), described

    # Apply replanning (back up the sidebar): it is done, disabled, and the focus stays in its place
    apply = tab_to(page, "Apply replanning", key="Shift+Tab")
    assert apply["tag"] == "BUTTON"
    assert act(page, lambda: page.keyboard.press("Enter")) == "applied"
    page.wait_for_function(f"() => ({JS_FOCUSED})().text === 'Apply replanning'")   # its group, in its place
    page.keyboard.press("Tab")
    assert name_of(focused(page)) == "Replan automatically: off"
    page.keyboard.press("Space")
    page.wait_for_function(f"() => ({JS_FOCUSED})().text === 'Replan automatically: on'")

    # a slider with the arrows
    tab_to(page, FA1)
    assert act(page, lambda: page.keyboard.press("ArrowRight")) == "applied"
    assert name_of(focused(page)) == FA1

    # the tab lists: arrows move, Enter and Space open, Home and End go to the ends
    first = tab_to(page, lambda f: f["role"] == "tab")
    assert first["text"] == "Replanning comparison" and first["selected"] == "true"   # opened by the replanning
    page.keyboard.press("Home")
    assert name_of(focused(page)) == "Faults"
    page.keyboard.press("ArrowRight")
    assert name_of(focused(page)) == "Replanning comparison"
    page.keyboard.press("ArrowRight")
    f = focused(page)
    assert f["text"] == "Estimator shoot-out" and f["selected"] == "false"
    page.keyboard.press("Enter")
    page.get_by_role("button", name="Compare estimators", exact=True).wait_for()
    assert focused(page)["selected"] == "true" and focused(page)["text"] == "Estimator shoot-out"
    tab_to(page, lambda f: f["role"] == "tab" and f["text"] == "Regions")
    page.keyboard.press("End")
    assert focused(page)["text"] == "Campaign"
    page.keyboard.press("Space")
    page.locator(".ftc-campaign-points input").wait_for()
    page.keyboard.press("Home")
    page.keyboard.press("ArrowRight")
    assert focused(page)["text"] == "Tolerance map"
    page.keyboard.press("Enter")
    page.locator('[role="tab"][aria-selected="true"]', has_text="Tolerance map").wait_for()
    assert focused(page)["text"] == "Tolerance map"
    assert errors == [], errors
