"""Batching a session's model changes into one patch message."""
from __future__ import annotations

from contextlib import contextmanager
from typing import Iterator

from bokeh.document import Document
from bokeh.document.events import DocumentPatchedEvent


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
        session = getattr(doc.session_context, "_session", None)
        if session is None or getattr(session, "_pending_writes", None) is None:
            doc.unhold()                             # not in a served session's callback: Bokeh sends
        else:
            _unhold_as_one(doc, session)


def _unhold_as_one(doc: Document, session) -> None:
    """Release ``doc``'s held changes; queue what the session would send as one PATCH-DOC per client."""
    patched: list[DocumentPatchedEvent] = []
    session._document_patched = patched.append       # the receiver Bokeh dispatches each change to
    try:
        doc.unhold()
    finally:
        del session._document_patched
    for conn in session._subscribed_connections:
        events = [e for e in patched                  # a client is not sent back its own change
                  if not (e.setter is session and conn is session._current_patch_connection)]
        if events:
            session._pending_writes.append(conn._socket.send_message(conn.protocol.create("PATCH-DOC", events)))
