"""Widgets and text panes tuned for the dashboard (the Panel internals they override: :mod:`app.compat`)."""
from __future__ import annotations

import panel as pn

from .compat import KeptStyleSheets, NoDebounce


class ReleaseSlider(NoDebounce, pn.widgets.FloatSlider):
    """A float slider whose changes reach Python on the next tick.

    The dashboard acts on the release only (``value_throttled``), a single
    event, so Panel's debounce would only add latency; the ``value`` updates
    sent while dragging have no watcher and cost next to nothing.
    """


class HTML(KeptStyleSheets, pn.pane.HTML):
    """``pn.pane.HTML`` whose text updates keep its style sheets."""


class Markdown(KeptStyleSheets, pn.pane.Markdown):
    """``pn.pane.Markdown`` whose text updates keep its style sheets."""


class Alert(KeptStyleSheets, pn.pane.Alert):
    """``pn.pane.Alert`` whose text updates keep its style sheets."""
