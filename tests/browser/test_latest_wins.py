"""A whole class on one server (issue 8): coalesced changes, the work budget, independent sessions.

Slider releases are sent the way the browser sends them: the slider's Bokeh model gets a new
``value_throttled`` (what a release does), from the page's own BokehJS.
"""
from __future__ import annotations

import pytest

from pagetools import model_attrs, press_slider, show_tab, shown, slider, slider_value, source_column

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

JS_RECORD_PATCHES = """(names) => {
    // each websocket message is applied in one task; a microtask queued by the first change of a
    // task runs when that task's changes are done, so changes sharing a number came in one message
    const doc = window.Bokeh.documents[0];
    const log = window.__patches = [];
    let message = 0, open = false;
    for (const name of names) {
        doc.get_model_by_name(name).properties.data.change.connect(() => {
            log.push([name, message]);
            if (!open) { open = true; queueMicrotask(() => { message += 1; open = false; }); }
        });
    }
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


def test_toggles_have_accessible_names_and_the_figs_6_7_preset_replans_again(open_dashboard):
    # issue 7, item 7: switches named by their state; the Figs. 6-7 preset replans from any state
    page, errors = open_dashboard()
    ftc = page.get_by_role("button", name="Fault compensation (FTC): on", exact=True)
    ftc.click()
    page.get_by_role("button", name="Fault compensation (FTC): off", exact=True).wait_for()
    page.locator('.ftc-badge[data-class="ftc off"]').wait_for()
    for _ in range(2):                                                # a second press after a replanned run
        page.get_by_role("button", name="Figs. 6–7", exact=True).click()
        page.locator(".ftc-badge", has_text="replanned: arrival").wait_for()
    assert float(slider_value(page, "Target F1(T_f)")) == pytest.approx(3.5)
    assert errors == []


def test_slider_ends_by_keyboard_are_accepted(open_dashboard):
    # issue 7, items 4-5: End on T_f reaches its end, min(T_end - t_start, T_f,max) = 15 s, a valid value;
    # Home its start; neither is refused or snaps back, and the page stays live
    page, errors = open_dashboard()
    handle = page.locator(".bk-input-group", has_text="Desired transfer time T_f [s]").locator(".noUi-handle").first
    handle.scroll_into_view_if_needed()
    handle.focus()
    handle.press("End")
    page.locator(".ftc-status", has_text="T_f = 15 s").wait_for(timeout=60_000)
    assert float(slider_value(page, "Desired transfer time T_f [s]")) == 15.0
    assert not page.locator(".ftc-message").is_visible()
    handle.press("Home")
    page.locator(".ftc-status", has_text="T_f = 0.5 s").wait_for(timeout=60_000)
    release(page, FA1, 0.2)                                           # another slider still works
    page.locator(".ftc-status", has_text="(+0.2").wait_for(timeout=60_000)
    assert errors == []


def test_a_diverging_click_moves_the_target_and_shows_the_failed_run(open_dashboard):
    # issue 18, item 2 (issue 7, item 6 refused it): a click whose run diverges is a result, shown
    from pagetools import click_in_figure

    page, errors = open_dashboard()
    x_range = page.evaluate("(() => { const r = window.Bokeh.documents[0].get_model_by_name('regions_fig')"
                            ".x_range; return [r.start, r.end]; })()")
    y_range = page.evaluate("(() => { const r = window.Bokeh.documents[0].get_model_by_name('regions_fig')"
                            ".y_range; return [r.start, r.end]; })()")
    fx = (1.25 - x_range[0]) / (x_range[1] - x_range[0])             # target (1.25, 5): u2* far beyond S2
    fy = (y_range[1] - 5.0) / (y_range[1] - y_range[0])
    click_in_figure(page, "regions_fig", fx, fy)
    page.locator(".ftc-outcome", has_text="diverged at t =").wait_for(timeout=60_000)
    assert float(slider_value(page, "Target F2(T_f)")) == pytest.approx(5.0, abs=0.05)
    assert page.locator(".ftc-message").is_hidden()
    assert errors == []


def test_every_change_arrives_whole(open_dashboard):
    # each change is published in two patches (the run, then its regions); both must reach the page,
    # change after change (Panel's pn.io.hold once dropped the second about one time in three)
    page, errors = open_dashboard()
    for k, key in enumerate(["End", "Home", "End", "ArrowLeft", "Home", "ArrowRight"]):
        assert press_slider(page, "Desired transfer time T_f [s]", key) == "applied", (k, key)
        tf = slider(page, "Desired transfer time T_f [s]")["value"]
        arrival = model_attrs(page, "outputs_arrival", "location")["location"]
        assert arrival == pytest.approx(1 + tf), (k, key)              # t_start + T_f: the run drawn
        assert shown(page) == str(k + 2)                                # its complete result counted
    assert errors == []


class TestOneMessage:
    """A served app whose run waits for its regions as long as they take (``FTC_FIRST_WAIT_MS``), so that
    the one message of a change does not depend on the machine's speed (issue 18, item 8)."""

    @pytest.fixture(scope="class")
    def server_url(self, tmp_path_factory):
        import os

        from conftest import ROOT, free_port, panel_serve

        port = free_port()
        log = tmp_path_factory.mktemp("one_message") / "panel.log"
        with panel_serve([str(ROOT / "app" / "main.py"), "--port", str(port), "--address", "127.0.0.1",
                          "--allow-websocket-origin", f"127.0.0.1:{port}", "--warm"], port, log,
                         {**os.environ, "FTC_FIRST_WAIT_MS": "600000"}) as url:
            yield url

    def test_a_change_is_drawn_from_one_message(self, open_dashboard):
        # every plot of a change arrives in one patch (Bokeh alone sends each change as its own message,
        # some thirty, and the browser draws frames between them), the regions with the time series
        page, errors = open_dashboard()
        show_faults(page)
        names = ["outputs_source", "inputs_source", "faults_source", "regions_contours", "regions_target"]
        for k, value in enumerate((0.42, 0.17, 0.33)):
            page.evaluate(JS_RECORD_PATCHES, names)
            release(page, FA1, value)
            wait_fault_step(page, value)
            page.wait_for_function("(n) => window.__patches.length >= n", arg=len(names), timeout=120_000)
            page.wait_for_timeout(500)
            patches = page.evaluate("window.__patches")
            assert sorted(name for name, _ in patches) == sorted(names), patches   # each plot once
            assert len({message for _, message in patches}) == 1, patches            # all in one message
        assert errors == []
