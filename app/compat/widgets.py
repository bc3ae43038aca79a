"""Panel's widgets and text panes (:mod:`app.widgets`): no debounce of a released slider
(``Syncable._debounce``), text panes whose updates keep their style sheets (``HTMLBasePane._update``,
``._get_properties``)."""
from __future__ import annotations

import typing as t

from panel.io.state import state as panel_state


# -- Panel's debounce of browser changes (app.widgets.ReleaseSlider) -------------------------------------
class NoDebounce:
    """Browser changes reach Python on the next tick: Panel waits ``_debounce`` (50 ms) for bursts to
    coalesce, but a widget acted on only when released sends one event, so the wait is latency."""

    _debounce: t.ClassVar[int] = 0


# -- Panel's update of an HTML pane (app.widgets HTML, Markdown, Alert) -----------------------------------

class KeptStyleSheets:
    """A text pane whose updates leave its style sheets as the page was built.

    Panel's ``HTMLBasePane._update`` sends every property when the text changes, the style sheets
    worked out as for a pane on its own: the pane gains the template's three theme sheets, already on
    the page, which makes Bokeh walk the whole document again (on the event loop) and the browser
    load them again. This is upstream's ``_update`` without its
    ``enable_streaming`` branch (the dashboard never streams) and without ``stylesheets``; of the other
    properties, only those that changed are set (mostly the text alone), by the subclass's
    ``_set_properties(model, **props)`` (:class:`app.widgets.TextPane`: ``app.views.sources.set_changed``).
    """

    _set_properties: t.ClassVar[t.Callable[..., None]]

    def _update(self, ref: str, model) -> None:
        # a pane of a tab not shown has a model out of the document: its properties are still worked out
        # for the page's document, else Panel takes the CDN for the page's address and rewrites the
        # page's shared style sheets (loading.css) to a URL a classroom without internet cannot load
        doc = model.document if model.document is not None else panel_state.curdoc
        props = self._get_properties(doc)
        props.pop("stylesheets", None)
        self._set_properties(model, **props)

