"""What the page says agrees with what it plots (issue 7): the badge, the event timeline and the
observed outcome chip, held against the named sources and annotations of the page's Bokeh document,
on the awkward cases: two events, two severe faults, an infeasible plan, FTC off."""
from __future__ import annotations

import re

import pytest

from pagetools import (FTC, TF, TWO_EVENTS, TWO_SEVERE, act, badge_text, button, finite, model_attrs, outcome,
                       screenshot_both, slider, source_column, timeline, wait_class)

pytestmark = pytest.mark.browser


def t_r_of(text: str) -> float:
    """The replanning instant the badge names."""
    match = re.search(r"t_r = ([0-9.]+) s", text)
    assert match, f"no t_r in the badge {text!r}"
    return float(match.group(1))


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
    assert leaves_band(page, 2)                                        # and the plotted u2' is cut indeed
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
    assert leaves_band(page, 2)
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
    assert act(page, button(page, f"{FTC}: on").click) == "applied"
    button(page, f"{FTC}: off").wait_for()                             # the switch is named by its state
    assert button(page, f"{FTC}: on").count() == 0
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
    assert act(page, button(page, f"{FTC}: off").click) == "applied"
    wait_class(page, "accommodable")
    assert outcome(page)[0] == "tracked"
    assert errors == []
