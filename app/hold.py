"""Batching a session's model changes into one patch message."""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator

from bokeh.document import Document

from .compat import collected_patches, locked_session, queue_as_one


@contextmanager
def held(doc: Document | None) -> Iterator[None]:
    """Send the model changes made in the block as one patch message of ``doc`` (nothing to do
    without one).

    Bokeh's own ``Document.hold`` collects the changes; on release Bokeh would
    send each as a message of its own (a publication is some thirty), and the
    browser draws a frame between messages: a dozen frames of every plot per
    change. Here the session's sends are collected while the held changes are
    released (every other callback runs as usual), then queued as one message
    on the session's ordered writes, the path Bokeh itself uses, so that a page
    applies the whole change at once. (With Panel 1.9's ``pn.io.hold``, which
    writes to the socket itself or later when the socket is busy, a page was
    seen to miss the second of two quick patches about one time in three.)
    """
    if doc is None or doc.callbacks.hold_value:      # already held: the outer hold sends
        yield
        return
    doc.hold("combine")
    try:
        yield
    finally:
        session = locked_session(doc)
        if session is None:
            doc.unhold()                             # not in a served session's callback: Bokeh sends
        else:
            with collected_patches(session) as patched:
                doc.unhold()
            queue_as_one(session, patched)
