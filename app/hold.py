"""Batching a session's model changes into one patch."""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator

from bokeh.document import Document


@contextmanager
def held(doc: Document | None) -> Iterator[None]:
    """Send the model changes made in the block as one patch of ``doc`` (nothing to do without one).

    Bokeh's own ``Document.hold``, so that everything a callback of the state
    changes goes out through Bokeh's session, in order. With Panel 1.9's
    ``pn.io.hold`` (which writes to the socket itself, or later when the socket
    is busy), a page was seen to miss the second of two quick patches (the
    regions after the time series) about one time in three, and mixing the two
    ways sent a reference to a model before the model.
    """
    if doc is None or doc.callbacks.hold_value:      # already held: the outer hold sends
        yield
        return
    doc.hold("combine")
    try:
        yield
    finally:
        doc.unhold()
