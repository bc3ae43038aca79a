"""Lecture mode on the page, without a server: what a poll hides, the lecture's views, the page's link.

The roles, the store's announcements and the presses of real pages are tested in browsers and at the
protocol level (tests/browser/test_lecture.py).
"""
from __future__ import annotations

import json
import math

import pytest

import ftc_core
from app.dashboard import Dashboard
from app.lecture.page import right_answer
from app.lecture.store import Lecture, Poll
from app.state import DashboardState
from app.style import HIDDEN, OFF_COLOR
from app.views.lecture import counts_html, lecturer_html, student_html
from app.views.regions import RegionsView
from app.views.status import StatusView
from app.views.timeseries import InputsView, OutputsView

SEVERE = {"fa2": 0.3, "ta2": 3.0, "fa1": 0.1, "ta1": 12.0}       # two events: severe, then accommodable


@pytest.fixture(scope="module")
def dashboard():
    board = Dashboard(state=DashboardState())
    assert board.state.update(**SEVERE), board.state.message
    return board


def finite(values) -> list[float]:
    return [v for v in values if math.isfinite(v)]


def test_a_poll_on_the_class_hides_the_class_and_what_follows_from_it(dashboard):
    state, status = dashboard.state, StatusView(state=dashboard.state)
    regions = RegionsView(state=state)
    shown = status.badge.object
    assert 'data-class="severe"' in shown and "ftc-outcome" in shown and "ftc-status" in shown
    state.hidden = "class"
    try:
        hidden = status.badge.object
        assert f'data-class="{HIDDEN}"' in hidden and "WHICH CLASS?" in hidden
        for word in ("ftc-outcome", "ftc-disagree", "ftc-status", "severe", "accommodable", "★ decisive"):
            assert word not in hidden.lower().replace("which class", "")
        assert hidden.count(f'data-class="{HIDDEN}"') == 3            # the badge and both timeline rows
        assert regions.target.data["label"] == [HIDDEN] and regions.target.data["color"] == [OFF_COLOR]
        assert regions.new_target.data["x"] == [] and not regions.arrow.visible
        assert 'data-results="' in hidden                              # the page's count of results stays
    finally:
        state.hidden = ""
    assert status.badge.object == shown
    assert regions.target.data["label"] == [ftc_core.SEVERE] and regions.arrow.visible


def test_a_poll_on_the_run_shows_the_reference_and_the_limits_only(dashboard):
    state = dashboard.state
    outputs = OutputsView(state=state, x_range=dashboard.time_range)
    inputs = InputsView(state=state, x_range=dashboard.time_range)
    status = StatusView(state=state)
    assert finite(outputs.source.data["F1"]) and finite(inputs.source.data["u1"])
    state.hidden = "run"
    try:
        assert not finite(outputs.source.data["F1"]) and not finite(outputs.source.data["F2"])
        assert finite(outputs.source.data["F1_ref"]) and finite(outputs.source.data["F2_ref"])
        assert not any(finite(inputs.source.data[k]) for k in ("u1", "u2", "u1_free", "u2_free"))
        assert inputs.limits.data["hi1"] == [state.scenario.S1] * 2
        assert not outputs.t_r.visible and not outputs.diverged.visible
        assert "WHAT WILL THE RUN DO?" in status.badge.object and "ftc-timeline" not in status.badge.object
    finally:
        state.hidden = ""
    assert finite(outputs.source.data["F1"]) and outputs.t_r.visible


def test_a_poll_on_the_run_of_a_replanned_scenario_shows_the_plan_asked_for():
    state = DashboardState()
    assert state.update(**SEVERE, replan=True), state.message
    assert state.result.replanned
    outputs = OutputsView(state=state, x_range=Dashboard(state=state).time_range)
    adapted = list(outputs.source.data["F1_ref"])
    state.hidden = "run"
    planned = finite(outputs.source.data["F1_ref"])
    assert planned and planned != finite(adapted)
    assert not finite(outputs.source.data["F1_orig"])                  # no second reference gives it away


def test_the_right_answers(dashboard):
    result = dashboard.state.result
    assert right_answer("class", result) == ftc_core.SEVERE
    assert right_answer("run", result) == result.outcome.verdict == ftc_core.SATURATED
    quiet = DashboardState()
    assert quiet.update(fa1=0.0, fa2=0.0), quiet.message
    assert right_answer("class", quiet.result) is None                 # no fault: nothing to ask about


def test_the_link_goes_there_and_back():
    board = Dashboard(state=DashboardState())
    assert board.link() == "" and board.shows_link("")
    board.go_to("?fa1=0.2&Tf=7")
    assert (board.state.scenario.fa1, board.state.scenario.Tf) == (0.2, 7.0)
    assert board.shows_link(board.link()) and not board.shows_link("")
    assert board.link() == "?Tf=7.0&fa1=0.2"                          # in the parameters' order
    board.go_to("")
    assert board.state.scenario.values() == ftc_core.Scenario.defaults() and board.link() == ""
    board.go_to("?fa1=50")                                             # out of range: said, as for a shared link
    assert "F_a,1" in board.state.message and board.state.scenario.fa1 == ftc_core.Scenario.defaults()["fa1"]


def test_going_to_a_link_sets_only_the_values_that_change_and_keeps_the_links_replanning():
    # a follower's update: one slider of ~30 moved; ``replan`` is always given (else the mode's)
    board = Dashboard(state=DashboardState())
    values = {**ftc_core.Scenario.defaults(), **SEVERE, "replan": True}
    board.go_to(board.link(values))
    assert board.state.scenario.replan and not board.state.auto_replan and board.state.result.replanned
    scenario = board.state.scenario
    names = [p for p in scenario.param if p != "name"]
    set_now = []
    scenario.param.watch(lambda *events: set_now.extend(e.name for e in events), names, onlychanged=False)
    moved = board.link({**values, "fa1": 0.15})
    board.go_to(moved)
    assert sorted(set(set_now)) == ["fa1", "replan"]
    assert board.shows_link(moved) and board.state.scenario.replan and board.state.result.values["fa1"] == 0.15
    assert board.state.result.replanned and board.state.message == ""


def poll(state: str, question: str = "class") -> Poll:
    return Poll(id="p1", question=question, state=state, link="?fa1=0.2", answer="severe", step=None)


def test_a_students_poll_offers_the_answers_then_shows_the_votes():
    open_ = student_html(Lecture(lecturer="x", poll=poll("open")), True, None, "severe")
    for answer in ("accommodable", "dynamically severe", "severe"):
        assert f'data-answer="{answer}"' in open_
    assert 'data-answer="severe" aria-pressed="true"' in open_ and "disabled" not in open_
    assert 'data-following="true"' in open_ and 'data-state="open"' in open_
    closed = student_html(Lecture(lecturer="x", poll=poll("closed")), False, None, None)
    assert closed.count("disabled") == 3 and 'data-following="false"' in closed
    revealed = student_html(Lecture(lecturer="x", poll=poll("revealed")), True, {"severe": 2, "accommodable": 1},
                            "accommodable")
    assert "Answer: severe" in revealed and 'data-bar="severe">✔ severe' in revealed
    assert "data-answer" not in revealed and "You voted accommodable." in revealed


def test_the_lecturers_counts_are_every_answers_as_json():
    text = counts_html(poll("open", "run"), {"failed": 2, "banana": 5})
    data = json.loads(text.split("data-counts='")[1].split("'")[0].replace("&quot;", '"'))
    assert data == {"tracked": 0, "saturated": 0, "failed": 2} and "2 voted" in text


def test_the_lecturers_panel_has_no_secret_and_escapes_its_texts():
    text = lecturer_html(Lecture(lecturer="x"), (3, 2), None, None, "<svg></svg>", "http://h:1/main?<b>", "a <b> c")
    assert 'data-connected="3" data-following="2"' in text and "&lt;b&gt;" in text and "<b> c" not in text
    assert 'data-action="open" data-value="class"' in text and 'data-action="end"' in text


@pytest.mark.parametrize("question", ["class", "run"])
def test_a_poll_hides_the_answer_from_the_plots_words_and_the_live_region_too(dashboard, question):
    # the described plots (issue 33) read the class and the run: while the class votes they must not say them
    state = dashboard.state
    status, regions = StatusView(state=state), RegionsView(state=state)
    outputs = OutputsView(state=state, x_range=dashboard.time_range)
    shown = (status.announce.text, regions.description.object, outputs.description.object)
    assert "severe" in shown[0].lower() and "saturated" in shown[0].lower() and "severe" in shown[1].lower()
    state.hidden = question
    try:
        said = [status.announce.text, regions.description.object]
        if question == "run":
            said.append(outputs.description.object)
        for text in said:
            assert "vote first" in text.lower()
            for word in ("severe", "accommodable", "tracked", "saturated", "failed", "within"):
                assert word not in text.lower(), (question, text)
    finally:
        state.hidden = ""
    assert (status.announce.text, regions.description.object, outputs.description.object) == shown
