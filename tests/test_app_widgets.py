"""app.widgets: text panes whose updates keep the style sheets of the built page."""
import panel as pn
import pytest
from bokeh.document import Document
from bokeh.document.models import DocumentModelManager
from panel.io.state import set_curdoc

from app.widgets import HTML, Alert, Markdown


@pytest.fixture
def recomputes(monkeypatch):
    """Each time Bokeh walked a document's whole model graph again."""
    calls = []
    original = DocumentModelManager.recompute

    def counting(self):
        calls.append(self)
        original(self)

    monkeypatch.setattr(DocumentModelManager, "recompute", counting)
    return calls


def served_pane(cls, text: str):
    """A pane of class ``cls`` in a page of the dashboard's template; returns the pane and its model."""
    doc = Document()
    with set_curdoc(doc):
        pane = cls(text, stylesheets=[".x {color: red}"])
        pn.template.BootstrapTemplate(main=[pane]).server_doc(doc)
    (model, _parent), *_ = pane._models.values()
    return pane, model


@pytest.mark.parametrize("cls", [HTML, Markdown, Alert])
def test_a_text_update_keeps_the_style_sheets_of_the_built_page(cls, recomputes):
    pane, model = served_pane(cls, "first")
    sheets = list(model.stylesheets)
    recomputes.clear()
    with set_curdoc(model.document):
        pane.object = "second"
    assert "second" in model.text and "first" not in model.text
    assert len(model.stylesheets) == len(sheets) and all(a is b for a, b in zip(model.stylesheets, sheets))
    assert recomputes == []                  # no walk over the whole page


def test_panel_panes_still_change_their_style_sheets_on_the_first_update():
    # why the classes exist; once Panel stops doing this, they can go
    pane, model = served_pane(pn.pane.HTML, "first")
    before = len(model.stylesheets)
    with set_curdoc(model.document):
        pane.object = "second"
    assert len(model.stylesheets) > before
