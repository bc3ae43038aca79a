"""axe-core 4.x (WCAG 2.0/2.1 A and AA rules) on the dashboard: no critical and no serious violation on
the main view and every tab in both themes, nor on a severe, a diverged and a campaign page, nor in
presentation mode (issue 33)."""
from __future__ import annotations

import pytest

from axe import blocking, report
from pagetools import TWO_EVENTS, WORK_TIMEOUT_MS, click_button, show_tab, type_value, wait_class

pytestmark = pytest.mark.browser

TABS = ("Faults", "Replanning comparison", "Estimator shoot-out", "Regions", "Tolerance map", "Campaign")
DIVERGED = "?fa2=0.5&ta2=3&fa1=0.1&ta1=12"          # diverges at 8.44 s (tests/browser/test_diverged_runs.py)


def assert_clean(page, where: str) -> None:
    found = blocking(page)
    assert found == [], f"{where}:\n{report(found)}"


@pytest.mark.stock
@pytest.mark.parametrize("theme", ["default", "dark"])
def test_the_main_view_and_every_tab_have_no_serious_violation(open_dashboard, theme):
    page, errors = open_dashboard(f"?theme={theme}")
    assert_clean(page, f"main view, {theme} theme")
    for title in TABS:
        show_tab(page, title)
        assert_clean(page, f"tab {title}, {theme} theme")
    assert errors == []


@pytest.mark.parametrize("query, kind", [(TWO_EVENTS, "severe"), (DIVERGED, None)])
def test_a_severe_and_a_diverged_page_have_no_serious_violation(open_dashboard, query, kind):
    for theme in ("default", "dark"):
        page, errors = open_dashboard(f"{query}&theme={theme}")
        if kind is not None:
            wait_class(page, kind)
        else:
            page.locator('.ftc-outcome[data-verdict="failed"]').wait_for()
        assert_clean(page, f"{query}, {theme} theme")
        assert errors == []


@pytest.mark.parametrize("theme", ["default", "dark"])
def test_presentation_mode_has_no_serious_violation(open_dashboard, theme):
    page, errors = open_dashboard(f"{TWO_EVENTS}&present=true&theme={theme}", width=1024, height=768)
    wait_class(page, "severe")
    page.wait_for_function("document.documentElement.classList.contains('ftc-present')")
    assert_clean(page, f"presentation mode, {theme} theme")
    show_tab(page, "Faults")
    assert_clean(page, f"presentation mode, Faults tab, {theme} theme")
    assert errors == []


def test_a_campaign_page_has_no_serious_violation(open_dashboard):
    page, errors = open_dashboard()
    show_tab(page, "Campaign")
    type_value(page.locator(".ftc-campaign-points input"), "3")
    page.locator(".ftc-campaign-info", has_text="9 cases").wait_for()
    click_button(page, "Run campaign")
    page.locator(".ftc-campaign-info", has_text="Done").wait_for(timeout=WORK_TIMEOUT_MS)
    assert_clean(page, "campaign done")
    assert errors == []
