"""A run that diverges is a result (issue 18, item 2): shown, marked where it stops, its values kept,
whether it comes from a click in the regions plane or from a link."""
from __future__ import annotations

import pytest

from pagetools import (FA1, FA2, act, click_at, message_text, model_attrs, outcome, screenshot_both, slider,
                       source_column, url_params, wait_message)

pytestmark = pytest.mark.browser


def test_a_click_on_a_diverging_target_shows_its_run(open_dashboard):
    # issue 7, item 6 refused such a click; the target (1.25, 5) asks u2* far beyond S2: F1 reaches 0
    page, errors = open_dashboard()
    assert act(page, lambda: click_at(page, "regions_fig", 1.25, 5.0)) == "applied"
    assert message_text(page) == ""
    assert (source_column(page, "regions_target", "x"), source_column(page, "regions_target", "y")) == \
        ([pytest.approx(1.25)], [pytest.approx(5.0)])
    assert slider(page, "Target F1(T_f)")["value"] == pytest.approx(1.25)
    assert slider(page, "Target F2(T_f)")["value"] == pytest.approx(5.0)
    verdict, words = outcome(page)
    assert verdict == "failed" and words.startswith("FAILED \u2014 diverged at t = ")
    assert model_attrs(page, "outputs_diverged", "visible")["visible"]
    # a click on a target that tracks: the marker goes
    assert act(page, lambda: click_at(page, "regions_fig", 3.0, 1.5)) == "applied"
    assert message_text(page) == ""
    assert outcome(page)[0] != "failed"
    assert not model_attrs(page, "outputs_diverged", "visible")["visible"]
    assert errors == []


def test_a_link_whose_run_diverges_keeps_every_value(open_dashboard, assets_dir):
    # issue 18, item 2: this link lost all four values (the harmless fa1 = 0.1 too) and its URL was rewritten
    page, errors = open_dashboard("?fa2=0.5&ta2=3&fa1=0.1&ta1=12")
    verdict, words = outcome(page)
    assert verdict == "failed" and words.startswith("FAILED \u2014 diverged at t = 8.44 s: F1 reached 0")
    assert message_text(page) == ""
    assert slider(page, FA1)["value"] == pytest.approx(0.1)
    assert slider(page, FA2)["value"] == pytest.approx(0.5)
    params = url_params(page)
    assert {k: float(params.get(k, "nan")) for k in ("fa2", "ta2", "fa1", "ta1")} == \
        {"fa2": 0.5, "ta2": 3, "fa1": 0.1, "ta1": 12}, params              # the link is not rewritten
    for name in ("outputs", "inputs", "faults"):
        marker = model_attrs(page, f"{name}_diverged", "visible", "location")
        assert marker["visible"] and marker["location"] == pytest.approx(8.44, abs=0.005), name
        assert max(source_column(page, f"{name}_source", "t")) < 8.44          # the plots stop there
    # an invalid value beside them is named, the others are kept
    page2, errors2 = open_dashboard("?fa2=0.5&ta2=3&fa1=100&ta1=12")
    wait_message(page2, "F_a,1")
    assert "F_a,2" not in message_text(page2)
    assert slider(page2, FA2)["value"] == pytest.approx(0.5)
    assert slider(page2, FA1)["value"] == pytest.approx(0.3)
    assert errors == [] and errors2 == []
    screenshot_both(page, assets_dir, "diverged")
