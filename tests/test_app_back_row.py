"""For the back row and the lecturer, without a browser: what a pinned run is called and said, presentation
mode's sizes there and back, and which writes of the page's link add a history entry (app/history.py)."""
from __future__ import annotations

import json

import pytest

from app.dashboard import Dashboard
from app.history import PageHistory
from app.pin import pin_name, pinned_words
from app.present import Scaled, figures_of, scaled_value
from app.query import updated_link
from app.state import DashboardState
from app.words import outputs_description


@pytest.fixture
def dashboard() -> Dashboard:
    """A page's dashboard computing at once, its history as a served page has it (the query ``""``)."""
    page = Dashboard(state=DashboardState())
    page.history = PageHistory(on_popped=page._popped)
    return page


def entries(page: Dashboard) -> tuple[str, bool] | None:
    """The latest write of the page's link: ``(query, pushed)``."""
    if not page.history.entry:
        return None
    e = json.loads(page.history.entry)
    return e["search"], e["push"]


def test_a_pinned_run_is_named_by_its_values_that_are_not_the_defaults():
    values = {**DashboardState().scenario.values(), "fa1": 0.5}
    assert pin_name(values) == "pinned: F_a,1 = 0.5"
    assert pin_name(DashboardState().scenario.values()) == "pinned: the defaults"
    many = {**values, "Tf": 4.0, "eps1": 0.1, "ftc": False, "S2": 0.5}
    assert pin_name(many) == "pinned: T_f = 4, S2 = 0.5, \u03b51 = 0.1 and 2 more"


def test_the_words_of_a_pinned_run_are_its_description_and_how_it_differs():
    state = DashboardState()
    state.update(fa1=0.5)
    state.pin()
    pinned = state.pinned
    state.update(fa1=0.1)
    words = pinned_words(pinned, state.result, outputs_description)
    assert words.startswith("Dashed, the pinned run (F_a,1 = 0.5, now 0.1): F1 ")
    assert words.endswith(outputs_description(pinned).partition(": ")[2])
    state.unpin()
    assert state.pinned is None


def test_presentation_sizes_go_there_and_back_exactly(dashboard):
    assert scaled_value("12pt", 1.5) == "18pt" and scaled_value(2, 2.0) == 4 and scaled_value(1.5, 2.0) == 3.0
    assert scaled_value("width", 2.0) is None and scaled_value(True, 2.0) is None   # a column, a flag: as they are
    figures = figures_of(dashboard.outputs)
    title, line = dashboard.outputs.figure.title, dashboard.outputs.figure.renderers[0].glyph
    own = (title.text_font_size, line.line_width, dashboard.outputs.figure.height)
    scaled = Scaled()
    scaled.show(figures, True)
    assert (title.text_font_size, line.line_width) == ("18.85pt", 2 * own[1])
    scaled.show(figures, True)                                   # again: from its own size, not the scaled one
    assert title.text_font_size == "18.85pt"
    scaled.show(figures, False)
    assert (title.text_font_size, line.line_width, dashboard.outputs.figure.height) == own


def test_updated_link_adds_only_names_off_their_defaults():
    assert updated_link("?theme=dark&fa1=0.5", {"fa1": "0.2", "Tf": "6", "present": "true"},
                        {"fa1": "0.3", "Tf": "6", "present": "false"}) == "?theme=dark&fa1=0.2&present=true"
    assert updated_link("", {"fa1": "0.3"}, {"fa1": "0.3"}) == ""


def test_a_new_scenario_adds_an_entry_the_view_and_back_replace_it(dashboard):
    state = dashboard.state
    state.update(fa1=0.5)
    dashboard._write_link(state.result.values)
    assert entries(dashboard) == ("?fa1=0.5", True)              # a scenario shown: an entry of its own
    dashboard.present = True
    assert entries(dashboard) == ("?fa1=0.5&present=true", False)    # how it is shown: in place
    state.update(fa2=-0.4)
    dashboard._write_link(state.result.values)
    assert entries(dashboard) == ("?fa1=0.5&present=true&fa2=-0.4", True)
    dashboard._popped("?fa1=0.5")                                 # back: that scenario, no entry added
    assert state.scenario.fa2 == -0.2 and state.scenario.fa1 == 0.5
    dashboard._write_link(state.result.values)
    assert entries(dashboard) == ("?fa1=0.5&present=true", False)     # the entry says the view as it is
    dashboard._write_link(state.result.values)
    assert entries(dashboard) == ("?fa1=0.5&present=true", False)     # nothing new: nothing written


def test_a_following_students_entry_is_the_lectures(dashboard):
    state, writes = dashboard.state, []
    dashboard.follows_lecture = True
    for fa1 in (0.2, 0.25):                                       # the lecture's scenarios: one entry
        dashboard.go_to(f"?fa1={fa1}")
        dashboard._write_link(state.result.values)
        writes.append(entries(dashboard))
    assert writes == [("?fa1=0.2", False), ("?fa1=0.25", False)]
    dashboard.follows_lecture = False                             # exploring alone: entries of its own
    state.update(fa2=-0.4)
    dashboard._write_link(state.result.values)
    assert entries(dashboard) == ("?fa1=0.25&fa2=-0.4", True)
    dashboard.follows_lecture = True                              # following again: one new entry, then in place
    for fa1 in (0.3, 0.35):
        dashboard.go_to(f"?fa1={fa1}")
        dashboard._write_link(state.result.values)
        writes.append(entries(dashboard))
    assert writes[2:] == [("?fa1=0.3&fa2=-0.2", True), ("?fa1=0.35&fa2=-0.2", False)]
