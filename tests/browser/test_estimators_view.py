"""The estimator comparison view in a real browser: asked for by its button, computed off the event
loop, its overlaid estimates, errors and table read from the page's Bokeh document."""
from __future__ import annotations

import math

import pytest
from playwright.sync_api import expect

from pagetools import button, click_button, figure_title, frame, screenshot_page, show_tab, source_column, text_width

pytestmark = pytest.mark.browser

NAMES = ["kernel", "literal", "jacobi1", "savgol", "ekf"]
HEADS = ".ftc-estimators-table th[data-estimator]"


def compare(page, columns: int) -> None:
    """Press *Compare estimators* and wait until the table has a column for ``columns`` estimators."""
    show_tab(page, "Estimator shoot-out", model="estimators_faults")
    compare_button = button(page, "Compare estimators")
    compare_button.scroll_into_view_if_needed()
    compare_button.click()
    expect(page.locator(HEADS)).to_have_count(columns)


def table_names(page) -> list[str]:
    """The estimators of the table, in its order."""
    return page.locator(HEADS).evaluate_all("els => els.map((e) => e.dataset.estimator)")


def table_row(page, field: str) -> dict:
    """One row of the table by estimator: the raw value (a number), or the text for the verdict."""
    cells = page.locator(f'.ftc-estimators-table td[data-field="{field}"]')
    pairs = cells.evaluate_all("els => els.map((e) => [e.dataset.estimator, e.dataset.value ?? e.innerText])")
    return {n: (v if field == "verdict" else float(v)) for n, v in pairs}


def test_comparison_overlays_the_estimators_with_the_table(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    show_tab(page, "Estimator shoot-out", model="estimators_faults")
    assert page.locator(HEADS).count() == 0 and source_column(page, "estimators_faults", "dt") == []
    compare(page, len(NAMES))                                                   # nothing until asked
    assert table_names(page) == NAMES
    verdict = table_row(page, "verdict")
    assert verdict["kernel"] == verdict["ekf"] == "tracked" and verdict["literal"] == "failed"
    delay = table_row(page, "delay")                                            # s, without noise
    assert delay["kernel"] == pytest.approx(0.051, abs=5e-4) and delay["ekf"] == pytest.approx(0.05, abs=2e-3)
    assert delay["savgol"] < delay["jacobi1"] < delay["kernel"] and math.isnan(delay["literal"])
    noise = table_row(page, "noise_std_1")
    assert noise["ekf"] < noise["kernel"] < noise["jacobi1"] < noise["savgol"] < noise["literal"]
    assert page.locator('.ftc-estimators-table td[data-estimator="kernel"][data-field="delay"]').inner_text() == "51"

    dt = source_column(page, "estimators_faults", "dt")
    assert dt[0] == pytest.approx(-0.1) and dt[-1] == pytest.approx(0.4) and len(dt) == 501
    settled = [k for k, v in enumerate(dt) if v >= 0.25]
    for name in NAMES:                                                          # one line per estimator
        est1 = source_column(page, "estimators_faults", f"{name}_1")
        assert len(est1) == len(dt)
        if name != "literal":
            mean = sum(est1[k] for k in settled) / len(settled)
            assert mean == pytest.approx(0.3, abs=0.03), name                   # the default F_a,1
    assert source_column(page, "estimators_faults", "true2")[-1] == pytest.approx(-0.2)
    t = source_column(page, "estimators_errors", "t")
    assert 0 < len(t) <= 1300 and t[-1] == pytest.approx(20.0)
    for name in NAMES:
        assert len(source_column(page, "estimators_errors", name)) == len(t)
    assert errors == []
    screenshot_page(page, assets_dir / "dashboard_estimators.png")


def test_a_choice_of_estimators_and_a_stale_comparison(open_dashboard):
    page, errors = open_dashboard()
    show_tab(page, "Estimator shoot-out", model="estimators_faults")
    click_button(page, "literal")                                                # deselect two
    click_button(page, "savgol")
    compare(page, 3)
    assert table_names(page) == ["kernel", "jacobi1", "ekf"]
    assert all(v != v for v in source_column(page, "estimators_faults", "literal_1"))   # NaN: not drawn
    click_button(page, "Severe")                                                 # another scenario
    page.locator(".ftc-estimators-note", has_text="earlier scenario").wait_for()
    assert errors == []


@pytest.mark.parametrize("width", [1680, 1024])
def test_the_estimate_titles_fit_their_plots(open_dashboard, width):
    # issue 18, item 6: "Estimates of f_a,1 around its step" was cut at the plot's edge
    page, errors = open_dashboard(width=width, height=768 if width == 1024 else 1050)
    show_tab(page, "Estimator shoot-out", model="estimators_faults")
    for i in (1, 2):
        name = f"estimators_fault{i}_fig"
        title = figure_title(page, name)
        width_px, frame_px = text_width(page, title["text"], title["font"]), frame(page, name)["width"]
        assert width_px <= frame_px, (title, width_px, frame_px)
    assert errors == []
