"""The dashboard's tabs (app/dashboard.py): a view off the first screen is built when its tab is first
active, and only then has models in the page (a cheaper first page, issue 32)."""
from __future__ import annotations

import pytest
from bokeh.document import Document
from panel.io.state import set_curdoc

from app.dashboard import Dashboard
from app.state import DashboardState

LATER = ("compare", "estimators", "tolerance", "campaign")


@pytest.fixture
def served():
    """``(dashboard, document)``: a dashboard whose tabs are drawn in a document, as a page's are."""
    doc = Document()
    with set_curdoc(doc):
        dashboard = Dashboard(state=DashboardState())
        for tabs in (dashboard.left_tabs, dashboard.right_tabs):
            doc.add_root(tabs.get_root(doc))
        yield dashboard, doc


def built(dashboard: Dashboard) -> set[str]:
    return {name for name in ("faults", *LATER) if name in vars(dashboard)}


def named(doc: Document) -> set[str]:
    return {m.name for m in doc.models if m.name}


def test_only_the_first_screens_views_are_built(served):
    dashboard, doc = served
    assert built(dashboard) == {"faults"}
    assert {"faults_fig", "regions_fig"} <= named(doc)
    assert not {"compare_fig", "tolerance_fig"} & named(doc)


def test_a_tab_first_shown_builds_its_view_and_draws_it(served):
    dashboard, doc = served
    dashboard.left_tabs.active = 1
    assert built(dashboard) == {"faults", "compare"} and "compare_fig" in named(doc)
    dashboard.right_tabs.active = 1
    assert "tolerance" in built(dashboard) and "tolerance_fig" in named(doc)
    view = dashboard.compare
    dashboard.left_tabs.active = 0
    dashboard.left_tabs.active = 1                    # shown again: the same view, not a second one
    assert dashboard.compare is view and "compare_fig" in named(doc)


def test_an_unknown_tab_index_builds_nothing(served):
    dashboard, _ = served
    dashboard.left_tabs.active = -1                   # no tab active (Panel's bounds allow it)
    assert built(dashboard) == {"faults"}
