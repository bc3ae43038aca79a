"""Widgets and text panes tuned for the dashboard."""
from __future__ import annotations

import typing as t

import panel as pn


class ReleaseSlider(pn.widgets.FloatSlider):
    """A float slider whose changes reach Python on the next tick.

    Panel debounces changes coming from the browser by 50 ms so that bursts
    coalesce. The dashboard acts on the release only (``value_throttled``), a
    single event, so the wait would only add latency; the ``value`` updates
    sent while dragging have no watcher and cost next to nothing.
    """

    _debounce: t.ClassVar[int] = 0


class WholeNumberInput(pn.widgets.FloatInput):
    """A number box for a whole number, checked in Python, not in the browser.

    Bokeh's integer box drops a typed ``.`` ("1.5" becomes 15) and clamps a value
    beyond its ``low``/``high`` without redrawing, so the box can show a number
    its model does not hold. This box sends every number typed; its owner accepts
    it or refuses it with the reason (:func:`whole_number`) and puts the box back.
    """


def whole_number(value, label: str, lo: int, hi: int) -> int:
    """``value`` as an ``int`` in ``[lo, hi]``; ``ValueError`` naming ``label`` and the range otherwise."""
    ok = isinstance(value, (int, float)) and float(value).is_integer() and lo <= value <= hi
    if not ok:
        shown = (repr(value) if not isinstance(value, (int, float)) else
                 str(int(value)) if float(value).is_integer() else f"{value:g}")
        raise ValueError(f"{label} = {shown} is not allowed: it must be a whole number in [{lo}, {hi}]")
    return int(value)


class _KeptStyleSheets:
    """A text pane whose updates leave its style sheets as the page was built.

    Panel 1.9 sends every property of an HTML or Markdown pane when its text
    changes, the style sheets included, and works those out as for a pane on
    its own: on the first change the pane gains the template's three theme
    sheets (Bootstrap among them), which are already on the page. That change
    of references makes Bokeh walk the whole document again (30 ms of the event
    loop, measured, once per page and pane) and the browser load the sheets
    into the pane once more. The text and the other properties are sent as
    before.
    """

    def _update(self, ref: str, model) -> None:
        props = self._get_properties(model.document)
        props.pop("stylesheets", None)
        model.update(**props)


class HTML(_KeptStyleSheets, pn.pane.HTML):
    """``pn.pane.HTML`` whose text updates keep its style sheets."""


class Markdown(_KeptStyleSheets, pn.pane.Markdown):
    """``pn.pane.Markdown`` whose text updates keep its style sheets."""


class Alert(_KeptStyleSheets, pn.pane.Alert):
    """``pn.pane.Alert`` whose text updates keep its style sheets."""
