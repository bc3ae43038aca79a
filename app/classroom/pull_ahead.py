"""A pooled page's PULL-DOC-REPLY made ahead (its student's open, on the loop).

A page built ahead waits untouched in the pool, yet its student's PULL-DOC serialised it on the
event loop (``Document.to_json``, then its JSON text: docs/journal.md, "A class opening the link at
once"); thirty students arriving
together pulled one after another before any reply was sent, and the students already in waited
meanwhile. The reply is made in the build thread instead (:func:`app.compat.pull_reply`), once the
page's HTML is made (which rewrites its style sheets), addressed when the pull comes; any change of
the document since (its change callbacks) makes Bokeh's own pull serialise it again.
"""
from __future__ import annotations

import asyncio
import weakref

from bokeh.document import Document
from bokeh.document.events import DocumentPatchedEvent

from ..compat import addressed, pull_reply
from .build import handing_over_sooner
from .policy import PULL_GRACE


class _PullAhead:
    """A document's PULL-DOC-REPLY made ahead, and the document's change callback that spoils it: a
    change sent to browsers (a ``DocumentPatchedEvent``), not a session callback added or removed,
    which the reply does not hold (the link's write a while after a result, app.dashboard)."""

    def __init__(self, reply) -> None:
        self.reply, self.changed = reply, False

    def __call__(self, event) -> None:
        if isinstance(event, DocumentPatchedEvent):
            self.changed = True


_pulls_ahead: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def serialise_ahead(doc: Document) -> None:
    """Make ``doc``'s PULL-DOC-REPLY and its JSON text now (in the build thread), for
    :func:`reply_made_ahead`."""
    ahead = _PullAhead(None)
    doc.on_change(ahead)                                # a change while the reply is made spoils it too
    with handing_over_sooner():
        ahead.reply = pull_reply(doc)
    _pulls_ahead[doc] = ahead


def reply_made_ahead(doc: Document, request_id: str, turns: asyncio.Lock):
    """The reply to a PULL-DOC of ``doc`` with id ``request_id`` made by :func:`serialise_ahead`,
    if the document is unchanged since (used once), else None; it is sent when it holds ``turns``
    (FIFO): one reply after the other, in the order of the pulls, instead of all of them a buffer
    at a time each (a page's reply is some 80 websocket messages); a slow student's reply holds
    ``turns`` at most PULL_GRACE s."""
    ahead = _pulls_ahead.pop(doc, None)
    if ahead is None:
        return None
    doc.remove_on_change(ahead)
    if ahead.changed:
        return None

    async def send_in_turn(send, conn) -> int:
        async with turns:
            sending = asyncio.ensure_future(send(conn))
            await asyncio.wait({sending}, timeout=PULL_GRACE)
        return await sending

    return addressed(ahead.reply, request_id, send_in_turn)
