"""Bokeh's ServerSession: a held block's changes as one PATCH-DOC message (:mod:`app.hold`).

Bokeh sends each change of a released hold as a message of its own, and the browser draws a frame
between messages; no public API queues several changes as one message on the session's writes.
Private names: ``ServerSession._pending_writes``, ``._document_patched``, ``._subscribed_connections``,
``._current_patch_connection``; ``ServerConnection._socket``.
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from bokeh.document import Document
from bokeh.document.events import DocumentPatchedEvent
from bokeh.server.session import ServerSession


def locked_session(doc: Document) -> ServerSession | None:
    """The server session of ``doc`` while one of its callbacks holds the document lock (its writes
    are then queued, ``_pending_writes``), else None."""
    session = getattr(doc.session_context, "session", None)
    if session is None or getattr(session, "_pending_writes", None) is None:
        return None
    return session


@contextmanager
def collected_patches(session: ServerSession) -> Iterator[list[DocumentPatchedEvent]]:
    """Collect the changes that ``session`` would send one message each (its receiver
    ``_document_patched``, which the document dispatches to) instead of sending them."""
    patched: list[DocumentPatchedEvent] = []
    session._document_patched = patched.append
    try:
        yield patched
    finally:
        del session._document_patched


def queue_as_one(session: ServerSession, events: list[DocumentPatchedEvent]) -> None:
    """Queue ``events`` as one PATCH-DOC per client on the session's ordered writes, the path Bokeh's
    own ``_document_patched`` takes; a client is not sent back its own change."""
    for conn in session._subscribed_connections:
        mine = [e for e in events if not (e.setter is session and conn is session._current_patch_connection)]
        if mine:
            session._pending_writes.append(conn._socket.send_message(conn.protocol.create("PATCH-DOC", mine)))

