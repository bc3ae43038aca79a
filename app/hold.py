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

    Bokeh's own ``Document.hold`` would send each change as a message of its own, and the browser
    draws a frame between messages; here they are queued as one message on the session's ordered
    writes, the path Bokeh itself uses (Panel's ``pn.io.hold`` writes to the socket itself and can
    lose a patch: docs/design.md), so that a page applies the whole change at once.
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
