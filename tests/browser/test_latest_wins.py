"""A whole class on one server (issue 8): coalesced changes, the work budget, independent sessions.

Slider releases are sent the way the browser sends them: the slider's Bokeh model gets a new
``value_throttled`` (what a release does), from the page's own BokehJS.
"""
from __future__ import annotations

import pytest

from pagetools import show_tab, slider_value, source_column

pytestmark = pytest.mark.browser

JS_RELEASE = """([label, values]) => {
    const doc = window.Bokeh.documents[0];
    const slider = Array.from(doc.all_models).find((m) => m.title === label && 'value_throttled' in m);
    for (const v of values) { slider.value = v; slider.value_throttled = v; }
}"""

JS_COUNT_UPDATES = """(name) => {
    const doc = window.Bokeh.documents[0];
    const source = doc.get_model_by_name(name);
    window.__updates = 0;
    source.properties.data.change.connect(() => { window.__updates += 1; });
}"""

FA1 = "Fault amplitude F_a,1"


def release(page, label: str, *values: float) -> None:
    """Release the slider labelled ``label`` at each of ``values`` in turn, as fast as the page can."""
    page.evaluate(JS_RELEASE, [label, list(values)])


def wait_fault_step(page, amplitude: float, timeout: float = 60_000) -> None:
    """Wait until the plotted true fault on actuator 1 reaches ``amplitude`` after its step."""
    page.wait_for_function(
        """(a) => { const m = window.Bokeh.documents[0].get_model_by_name('faults_source');
                    const v = Array.from(m.data.fa1); return v.length && Math.abs(v[v.length - 1] - a) < 1e-6; }""",
        arg=amplitude, timeout=timeout)


def show_faults(page) -> None:
    """Open the Faults tab (its plot is built when first shown)."""
    show_tab(page, "Faults")
    page.wait_for_function("window.Bokeh.documents[0].get_model_by_name('faults_source') !== null")


def test_many_changes_at_once_draw_the_last_value_once(open_dashboard):
    page, errors = open_dashboard()
    show_faults(page)
    page.evaluate(JS_COUNT_UPDATES, "outputs_source")
    values = [round(0.05 + 0.05 * k, 2) for k in range(10)]          # 0.05 ... 0.5: a fast drag
    release(page, FA1, *values)
    wait_fault_step(page, values[-1])
    page.wait_for_timeout(1500)                                       # anything still queued would land now
    assert source_column(page, "faults_source", "fa1")[-1] == pytest.approx(values[-1])
    assert float(slider_value(page, FA1)) == pytest.approx(values[-1])
    updates = page.evaluate("window.__updates")
    assert 1 <= updates < len(values)                                 # coalesced: not every value was drawn
    assert errors == []


def test_a_run_beyond_the_budget_is_refused_by_name(open_dashboard):
    page, errors = open_dashboard("?Ts=0.00001&T_end=20")
    page.locator(".ftc-message", has_text="Sampling period Ts [s]").wait_for()
    page.locator(".ftc-message", has_text="budget").wait_for()
    assert slider_value(page, "Sampling period Ts [s]") in ("0.0010", "0.001")   # the default is kept
    release(page, FA1, 0.2)                                           # and the page goes on
    page.locator(".ftc-message").wait_for(state="hidden")
    assert errors == []


def test_two_sessions_changed_at_once_stay_independent(open_dashboard):
    page_a, errors_a = open_dashboard()
    page_b, errors_b = open_dashboard()
    for page in (page_a, page_b):
        show_faults(page)
    release(page_a, FA1, 0.45)
    release(page_b, FA1, -0.35)
    wait_fault_step(page_a, 0.45)
    wait_fault_step(page_b, -0.35)
    page_a.wait_for_timeout(1000)
    assert source_column(page_a, "faults_source", "fa1")[-1] == pytest.approx(0.45)
    assert source_column(page_b, "faults_source", "fa1")[-1] == pytest.approx(-0.35)
    assert float(slider_value(page_a, FA1)) == pytest.approx(0.45)
    assert float(slider_value(page_b, FA1)) == pytest.approx(-0.35)
    assert errors_a == [] and errors_b == []
