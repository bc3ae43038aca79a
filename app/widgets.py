"""Widgets tuned for the dashboard."""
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
