"""The words of the page against the data: badge, observed outcome, disagreement, timeline (issue 7)."""
from __future__ import annotations

import pytest

import ftc_core
from app.presets import PRESETS
from app.state import DashboardState
from app.style import INFEASIBLE
from app.words import (FTC_OFF, badge_text, comparison_words, cut_samples, disagreement, headline, timeline_rows,
                       transfer_words, verdict_words)
from ftc_core import Scenario


def result(**values):
    state = DashboardState()
    assert state.update(**values), state.message
    return state.result


def test_two_events_badge_names_the_decisive_one():
    r = result(fa2=0.3, ta2=3.0, fa1=0.1, ta1=12.0)
    assert headline(r) == ftc_core.SEVERE
    assert "SEVERE" in badge_text(r) and f"t_r = {r.classification.events[0].t_r:.2f} s" in badge_text(r)
    rows = timeline_rows(r)
    assert [row["class"] for row in rows] == [ftc_core.SEVERE, ftc_core.ACCOMMODABLE]
    assert [row["decisive"] for row in rows] == [True, False]
    assert rows[0]["action"].startswith("proposed: new target")
    assert rows[1]["action"] == "plan kept"
    # the run did saturate: the prediction (severe) and the outcome agree, no contradiction sentence
    assert r.outcome.verdict == ftc_core.SATURATED and "saturated" in verdict_words(r)
    assert disagreement(r) == ""


def test_infeasible_plan_is_said_before_any_class():
    r = result(Tf=3.0)
    assert headline(r) == INFEASIBLE
    assert "PLAN INFEASIBLE" in badge_text(r) and "4.51 s" in badge_text(r)
    assert "ACCOMMODABLE" not in badge_text(r)
    assert r.outcome.verdict != ftc_core.TRACKED


def test_ftc_off_is_said_plainly():
    r = result(ftc=False)
    assert headline(r) == FTC_OFF and badge_text(r).startswith("FTC OFF")
    assert "ACCOMMODABLE" not in badge_text(r)
    assert r.outcome.verdict == ftc_core.FAILED and "missed by 0.30" in verdict_words(r)


def test_no_fault():
    r = result(fa1=0.0, fa2=0.0)
    assert headline(r) == ftc_core.NO_FAULT and "NO FAULT" in badge_text(r)
    assert timeline_rows(r) == [] and verdict_words(r).startswith("observed: tracked") and disagreement(r) == ""


def test_replanned_dynamically_severe_says_what_it_did():
    r = result(F1_target=3.5, fa1=-0.7, ta1=1.0, fa2=0.0, replan=True)
    assert headline(r) == ftc_core.DYNAMICALLY_SEVERE
    assert "replanned: arrival 7.0 s" in badge_text(r)
    assert timeline_rows(r)[0]["action"].startswith("arrival postponed to")
    assert r.outcome.verdict == ftc_core.TRACKED and disagreement(r) == ""


def test_predicted_accommodable_but_not_tracked_is_said_in_words():
    # the fault is accommodable for u*, but noise of 0.05 on the measurements cuts u' all the same
    r = result(noise=0.05)
    assert headline(r) == ftc_core.ACCOMMODABLE and r.outcome.verdict != ftc_core.TRACKED
    assert disagreement(r).startswith("The prediction (accommodable) and the run disagree")


@pytest.mark.parametrize("values", [{}, {"Tf": 3.0}, {"ftc": False}, {"fa2": 0.3, "ta2": 3.0, "fa1": 0.0},
                                    {"fa1": 0.0, "fa2": 0.0}])
def test_badge_class_matches_the_data(values):
    r = result(**values)
    c = r.classification
    kind = headline(r)
    if not c.plan_feasible:
        assert kind == INFEASIBLE
    elif not r.values["ftc"]:
        assert kind == FTC_OFF
    else:
        assert kind == c.fault_class == max(c.events, key=lambda e: e.code, default=c).fault_class


def test_a_plan_that_still_fits_is_called_kept_not_a_minimal_time():
    # online, T_min of a kept plan is the planned T_f itself: not to be read as a minimal time
    r = result()
    c = r.classification
    assert c.fault_class == ftc_core.ACCOMMODABLE and not c.adapted and c.T_min == pytest.approx(6.0)
    words = transfer_words(r)
    assert "plan kept" in words and f"arrival {c.arrival:.2f} s" in words
    assert "6.00 s with the faults" not in words and "4.51 s without" in words


def test_an_infeasible_plan_is_never_called_kept():
    # issue 18, item 5: Tf = 3 saturates without a fault; "plan kept ... arrival 4.00 s" contradicted the badge
    r = result(Tf=3.0)
    c = r.classification
    assert not c.plan_feasible and c.fault_class == ftc_core.ACCOMMODABLE     # the events alone would fit
    words = transfer_words(r)
    assert words.startswith("<b>plan infeasible</b>") and "plan kept" not in words and "4.51 s" in words
    assert [row["action"] for row in timeline_rows(r)] == ["kept; infeasible without faults too"] * 2


def test_ftc_off_claims_no_kept_plan():
    # issue 18, item 5: FTC off, F1 settles 0.30 off target: no "plan kept ... arrival 7.00 s"
    r = result(ftc=False)
    assert r.outcome.verdict == ftc_core.FAILED
    words = transfer_words(r)
    assert words.startswith("<b>FTC off</b>") and "plan kept" not in words and "arrival" not in words
    assert [row["action"] for row in timeline_rows(r)] == ["none: FTC off, the fault is not compensated"] * 2


def test_a_postponed_arrival_is_explained_by_the_margin():
    # issue 18, item 5: "T_min 8.19 s" + 1 s start != arrival 9.6 s was left unexplained
    r = result(fa1=-0.7, ta1=0.5, fa2=0.0, replan=True)
    c, v = r.classification, r.values
    assert c.fault_class == ftc_core.DYNAMICALLY_SEVERE and r.sim.replanned
    words = transfer_words(r)
    earliest = v["t_start"] + c.T_min
    assert f"T_min</b> {c.T_min:.2f} s" in words and f"arrival \u2265 {earliest:.2f} s" in words
    assert f"arrival {r.sim.ref.arrival:.2f} s" in words and "5% margin" in words
    assert r.sim.ref.arrival == pytest.approx(v["t_start"] + c.T_min * 1.05, abs=0.02)   # what the margin says


def test_the_comparison_caption_says_what_the_replanned_inputs_do():
    # issue 18, item 5: a severe fault replanned: the replanned u2' stays cut for seconds, so the caption
    # must not claim that replanning keeps u' inside the limits
    r = result(fa1=0.0, fa2=0.3, ta2=3.0, replan=True)
    text = comparison_words(r)
    mine = cut_samples(r.sim)
    assert mine[1] * r.values["Ts"] > 1.0                                  # u2' cut for over a second
    assert "keeps *u'* inside" not in text and f"u2' {mine[1] * r.values['Ts']:.3g} s" in text
    fine = result(**PRESETS["dynamically_severe"].values, replan=True)
    assert "u1'" in comparison_words(fine)                                 # the original plan's cut is named


def test_a_diverged_run_says_where_it_failed():
    # issue 18, item 2: the outcome of a run that diverges, from its record
    r = result(fa2=0.5, ta2=3.0, fa1=0.1, ta1=12.0)
    assert r.sim.status == "diverged"
    assert verdict_words(r) == f"FAILED \u2014 diverged at t = {r.sim.diverged_at:.2f} s: {r.sim.reason}"
    assert verdict_words(r).startswith("FAILED \u2014 diverged at t = 8.44 s: F1 reached 0")


def test_the_figs_1_3_preset_says_what_its_run_does():
    # issue 18, item 5: the preset said "no input saturates" while u2' exceeds S2 on 3 samples
    preset = PRESETS["figs_1_3"]
    r = result(**preset.values)
    touched = cut_samples(r.sim)
    assert touched[1] > 0 and "no input saturates" not in preset.description
    assert f"u2' beyond \u00b1S2 on {touched[1]} samples" in verdict_words(r)


def test_the_estimator_tooltip_claims_no_delay_that_the_shoot_out_measures():
    # issue 18, item 5: the savgol tooltip said "no delay" while the shoot-out measures 21 ms
    from ftc_core.compare import comparison_table, estimator_runs

    doc = Scenario.param.estimator.help()                    # the tooltip: the doc and the registry's entries
    table = comparison_table(estimator_runs(Scenario(), ["savgol"], repeats=1))
    assert table.loc["savgol", "delay"] > 0.005
    assert "no delay" not in doc


def test_no_fault_says_so_beside_the_fault_free_time():
    r = result(fa1=0.0, fa2=0.0)
    assert not r.classification.detected
    assert transfer_words(r).startswith("<b>no fault</b>") and "with the faults" not in transfer_words(r)


def test_a_postponed_or_unreachable_transfer_gives_its_time_with_the_faults():
    r = result(fa2=0.3, ta2=3.0, fa1=0.1, ta1=12.0)          # severe: nothing reaches the target
    assert "∞ (unreachable) with the faults" in transfer_words(r)
    slow = result(**PRESETS["dynamically_severe"].values)     # the target only later: T_f < T_min <= T_f,max
    c = slow.classification
    assert c.fault_class == ftc_core.DYNAMICALLY_SEVERE and 6.0 < c.T_min <= 15.0
    assert f"{c.T_min:.2f} s with the faults" in transfer_words(slow) and "plan kept" not in transfer_words(slow)


def test_pages_showing_one_result_make_its_words_once_each_with_its_own_count():
    from bokeh.models import Range1d

    from app.shared import DERIVED
    from app.views.status import StatusView
    from app.views.timeseries import OutputsView

    first, second = DashboardState(), DashboardState()
    assert first.update(fa1=0.25) and second.update(fa1=0.25)
    assert second.result is first.result                     # shared (app.compute.SHARED)
    views = [StatusView(state=first), OutputsView(state=first, x_range=Range1d(0, 20))]
    made = DERIVED.computed
    again = [StatusView(state=second), OutputsView(state=second, x_range=Range1d(0, 20))]
    assert DERIVED.computed == made                           # the second page's words were made by the first
    assert again[0].badge.object == views[0].badge.object and again[1].description.object == views[1].description.object
    assert 'data-results="1"' in again[0].badge.object and badge_text(first.result) in again[0].badge.object
    assert second.update(fa1=0.26)                            # its own next result: its count goes on
    assert 'data-results="2"' in again[0].badge.object and 'data-results="1"' in views[0].badge.object
