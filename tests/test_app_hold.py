"""app/hold.py: a held block's model changes leave as one PATCH-DOC message per client."""
from __future__ import annotations

import weakref

from bokeh.document import Document
from bokeh.models import ColumnDataSource, Range1d
from bokeh.protocol import Protocol

from app.hold import held


class FakeSocket:
    def __init__(self):
        self.sent = []

    def send_message(self, msg):
        self.sent.append(msg)
        return f"write {len(self.sent)}"


class FakeConnection:
    def __init__(self):
        self.protocol = Protocol()
        self._socket = FakeSocket()


class FakeSession:
    """What ``held`` uses of Bokeh's ``ServerSession``: it receives the document's changes and
    queues one write per message and client, in a callback holding the document lock."""

    def __init__(self, doc: Document, clients: int = 2):
        self._subscribed_connections = [FakeConnection() for _ in range(clients)]
        self._current_patch_connection = None
        self._pending_writes = []
        self.per_event = []
        doc.callbacks.on_change_dispatch_to(self)

    def _document_patched(self, event):          # Bokeh's own path: one message per change
        self.per_event.append(event)


class FakeContext:
    def __init__(self, session):
        self._session = session


def served_document(clients: int = 2):
    doc = Document()
    source, x_range = ColumnDataSource(data={"y": [0.0]}), Range1d(0, 1)
    doc.add_root(source)
    doc.add_root(x_range)
    session = FakeSession(doc, clients)
    context = FakeContext(session)
    doc._session_context = weakref.ref(context)
    return doc, session, context, source, x_range


def events_of(msg) -> list[dict]:
    return msg.content["events"]


def test_a_held_block_goes_out_as_one_message_per_client():
    doc, session, _context, source, x_range = served_document(clients=2)
    with held(doc):
        source.data = {"y": [1.0, 2.0]}
        x_range.start, x_range.end = -1.0, 3.0
    assert session.per_event == []                            # not sent change by change
    for conn in session._subscribed_connections:
        (msg,) = conn._socket.sent
        assert msg.msgtype == "PATCH-DOC"
        kinds = sorted(e["kind"] for e in events_of(msg))
        assert kinds == ["ColumnDataChanged", "ModelChanged", "ModelChanged"]
    assert session._pending_writes == ["write 1", "write 1"]  # queued on the session's ordered writes
    assert "_document_patched" not in vars(session)           # the session's own receiver is back


def test_nested_holds_send_once_at_the_outer_end():
    doc, session, _context, source, x_range = served_document(clients=1)
    with held(doc):
        with held(doc):
            source.data = {"y": [5.0]}
        assert session._subscribed_connections[0]._socket.sent == []
        x_range.end = 9.0
    assert len(session._subscribed_connections[0]._socket.sent) == 1


def test_outside_a_session_callback_bokeh_sends_as_usual():
    doc, session, _context, source, _x = served_document(clients=1)
    session._pending_writes = None                            # not inside a locked session callback
    with held(doc):
        source.data = {"y": [7.0]}
    assert len(session.per_event) == 1                        # Bokeh's own path, unchanged
    assert session._subscribed_connections[0]._socket.sent == []


def test_no_document_no_session():
    with held(None):
        pass
    doc = Document()
    source = ColumnDataSource(data={"y": [0.0]})
    doc.add_root(source)
    with held(doc):
        source.data = {"y": [1.0]}
    assert doc.callbacks.hold_value is None and source.data["y"] == [1.0]
