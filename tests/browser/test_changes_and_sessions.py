"""How changes reach the page: a fast run of changes is drawn once at its last value (latest request
wins), each change arrives whole (its run and its regions, in one message), and two sessions changed at
once stay independent (issue 8).

Slider releases are sent the way the browser sends them (:func:`pagetools.release_slider`). That
nothing stale is drawn after a change is checked with a later change as a barrier: once the barrier's
run is drawn, anything older still queued has been drawn or dropped.
"""
from __future__ import annotations

import pytest

from pagetools import (FA1, FA2, TF, model_attrs, press_slider, release_slider, show_tab, shown, slider,
                       source_column, wait_last, wait_url)

pytestmark = pytest.mark.browser

JS_COUNT_UPDATES = """(name) => {
    const source = window.Bokeh.documents[0].get_model_by_name(name);
    window.__updates = 0;
    // new data replaces the source's, or new values are patched into it (app/views/sources.py)
    for (const signal of [source.properties.data.change, source.patching])
        signal.connect(() => { window.__updates += 1; });
}"""

JS_RECORD_PATCHES = """(names) => {
    // each websocket message is applied in one task; a microtask queued by the first change of a
    // task runs when that task's changes are done, so changes sharing a number came in one message
    const doc = window.Bokeh.documents[0];
    const log = window.__patches = [];
    let message = 0, open = false;
    for (const name of names) {
        const changed = () => {
            log.push([name, message]);
            if (!open) { open = true; queueMicrotask(() => { message += 1; open = false; }); }
        };
        if (name === "link") {                      // the page's URL (its history entries, app/history.py)
            const history = Array.from(doc.all_models).find((m) => m.data && m.data.properties
                                                                 && m.data.properties.entry);
            history.data.properties.entry.change.connect(changed);
            continue;
        }
        const source = doc.get_model_by_name(name);
        source.properties.data.change.connect(changed);           // new data, or new values patched in
        source.patching.connect(changed);
    }
}"""

JS_RECORD_VALUES = """(label) => {
    const doc = window.Bokeh.documents[0];
    const slider = Array.from(doc.all_models).find((m) => m.title === label && 'value_throttled' in m);
    const log = window.__values = [];
    slider.properties.value.change.connect(() => log.push(slider.value));
}"""

JS_SAME_STYLE = """() => {
    const Sheet = Bokeh.require("core/dom").InlineStyleSheet;      // BokehJS's own, as the page patched it
    const sheet = new Sheet(":host { width: 1px; }");
    const text = sheet.el.firstChild;
    sheet.replace(":host { width: 1px; }");                         // what every paint does (app/compat/page.py)
    const kept = sheet.el.firstChild === text;
    sheet.replace(":host { width: 2px; }");
    return [kept, sheet.el.textContent];
}"""


def change_fault(page, value: float, slider_label: str = FA1, column: str = "fa1") -> None:
    """Release a fault amplitude slider at ``value`` and wait until its plotted fault step ends there."""
    release_slider(page, slider_label, value)
    wait_last(page, "faults_source", column, value)


def test_many_changes_at_once_draw_the_last_value_once(open_dashboard):
    page, errors = open_dashboard()
    show_tab(page, "Faults", "faults_source")
    page.evaluate(JS_COUNT_UPDATES, "outputs_source")
    values = [round(0.05 + 0.05 * k, 2) for k in range(10)]          # 0.05 ... 0.5: a fast drag
    release_slider(page, FA1, *values)
    wait_last(page, "faults_source", "fa1", values[-1])
    updates = page.evaluate("window.__updates")
    change_fault(page, -0.1, FA2, "fa2")                              # the barrier
    assert source_column(page, "faults_source", "fa1")[-1] == pytest.approx(values[-1])
    assert slider(page, FA1)["value"] == pytest.approx(values[-1])
    assert 1 <= updates < len(values)                                 # coalesced: not every value was drawn
    assert page.evaluate("window.__updates") == updates + 1           # and nothing stale after the last
    assert errors == []


@pytest.mark.parametrize("released, kept, set_back", [(0.3999999999999999, 0.4, False), (0.404, 0.4, True)])
def test_a_slider_is_set_back_only_if_it_showed_something_else(open_dashboard, released, kept, set_back):
    # the browser's float of a step (start + k step) is not echoed back (the echo was a message of its own,
    # before the result's); a value off the grid is put back on it
    page, errors = open_dashboard()
    show_tab(page, "Faults", "faults_source")
    page.evaluate(JS_RECORD_VALUES, FA1)
    release_slider(page, FA1, released)
    wait_last(page, "faults_source", "fa1", kept)
    wait_url(page, "fa1", kept)
    change_fault(page, -0.1, FA2, "fa2")                              # the barrier
    assert page.evaluate("window.__values") == ([released, kept] if set_back else [released])
    assert slider(page, FA1)["value"] == pytest.approx(kept)
    assert errors == []


def test_a_style_sheet_given_the_text_it_has_is_not_written_again(open_dashboard):
    # each renderer's paint gives its style sheet its text again; written, it made the browser restyle
    # the page once per renderer (app/compat.keep_same_style_sheets)
    page, errors = open_dashboard()
    page.wait_for_function("window.__ftc_same_style_kept === true")
    assert page.evaluate(JS_SAME_STYLE) == [True, ":host { width: 2px; }"]
    show_tab(page, "Faults", "faults_source")
    change_fault(page, 0.42)                                          # and the plots draw as before
    assert errors == []

def test_two_sessions_changed_at_once_stay_independent(open_dashboard):
    page_a, errors_a = open_dashboard()
    page_b, errors_b = open_dashboard()
    for page in (page_a, page_b):
        show_tab(page, "Faults", "faults_source")
    release_slider(page_a, FA1, 0.45)
    release_slider(page_b, FA1, -0.35)
    wait_last(page_a, "faults_source", "fa1", 0.45)
    wait_last(page_b, "faults_source", "fa1", -0.35)
    change_fault(page_a, -0.1, FA2, "fa2")                            # the barriers
    change_fault(page_b, 0.1, FA2, "fa2")
    assert source_column(page_a, "faults_source", "fa1")[-1] == pytest.approx(0.45)
    assert source_column(page_b, "faults_source", "fa1")[-1] == pytest.approx(-0.35)
    assert slider(page_a, FA1)["value"] == pytest.approx(0.45)
    assert slider(page_b, FA1)["value"] == pytest.approx(-0.35)
    assert errors_a == [] and errors_b == []


def test_every_change_arrives_whole(open_dashboard):
    # each change is published in two patches (the run, then its regions); both must reach the page,
    # change after change (Panel's pn.io.hold once dropped the second about one time in three)
    page, errors = open_dashboard()
    for k, key in enumerate(["End", "Home", "End", "ArrowLeft", "Home", "ArrowRight"]):
        assert press_slider(page, TF, key) == "applied", (k, key)
        tf = slider(page, TF)["value"]
        arrival = model_attrs(page, "outputs_arrival", "location")["location"]
        assert arrival == pytest.approx(1 + tf), (k, key)              # t_start + T_f: the run drawn
        assert shown(page) == str(k + 2)                                # its complete result counted
    assert errors == []


class TestOneMessage:
    """A served app whose run waits for its regions as long as they take (``FTC_FIRST_WAIT_MS``), so that
    the one message of a change does not depend on the machine's speed (issue 18, item 8)."""

    @pytest.fixture(scope="class")
    @classmethod
    def server_url(cls, tmp_path_factory):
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
        # some thirty, and the browser draws frames between them), the regions with the time series;
        # the last change is the barrier of the ones before (the target, which keeps its place and class
        # here, is not sent again: app.views.sources)
        page, errors = open_dashboard()
        show_tab(page, "Faults", "faults_source")
        names = ["outputs_source", "inputs_source", "faults_source", "regions_contours"]
        page.evaluate(JS_RECORD_PATCHES, names)
        values = (0.42, 0.17, 0.33, 0.21)
        for k, value in enumerate(values):
            change_fault(page, value)
            page.wait_for_function("(n) => window.__patches.length >= n", arg=(k + 1) * len(names))
        patches = page.evaluate("window.__patches")
        messages = sorted({message for _, message in patches})
        assert len(messages) >= len(values), patches
        for message in messages[:len(values) - 1]:                      # each change: one message, each plot once
            assert sorted(name for name, m in patches if m == message) == sorted(names), patches
        assert errors == []

    def test_the_link_follows_the_change_once_it_is_drawn(self, open_dashboard):
        # the URL's new value comes after the change's one message, in a message of its own: sent before
        # it or with it, the browser's new address (and its answer) came before the plots' redraw
        page, errors = open_dashboard()
        show_tab(page, "Faults", "faults_source")
        names = ["outputs_source", "faults_source", "link"]
        page.evaluate(JS_RECORD_PATCHES, names)
        values = (0.42, 0.17)
        for k, value in enumerate(values):
            change_fault(page, value)
            wait_url(page, "fa1", value)
            page.wait_for_function("(n) => window.__patches.length >= n", arg=(k + 1) * len(names))
        patches = page.evaluate("window.__patches")
        messages = sorted({message for _, message in patches})
        assert len(messages) == 2 * len(values), patches                 # each change: its plots, then its link
        for plots, link in zip(messages[::2], messages[1::2]):
            assert sorted(name for name, m in patches if m == plots) == sorted(names[:2]), patches
            assert [name for name, m in patches if m == link] == ["link"], patches
        assert errors == []
