"""app/hold.py: a held block's model changes leave as one PATCH-DOC message per client, on Bokeh's own
ServerSession and ServerConnection (only the websocket is a stand-in)."""
from __future__ import annotations

import asyncio
import weakref
from concurrent.futures import ThreadPoolExecutor

from bokeh.document import Document
from bokeh.models import ColumnDataSource, Range1d
from bokeh.protocol import Protocol
from bokeh.server.connection import ServerConnection
from bokeh.server.contexts import BokehSessionContext
from bokeh.server.session import ServerSession

from app.hold import held


class RecordingSocket:
    """The websocket a ServerConnection writes to: records each message when the session sends it."""

    def __init__(self):
        self.sent = []

    async def send_message(self, msg):
        self.sent.append(msg)


def served_session(clients: int = 2):
    """``(doc, session, sockets, source, x_range)``: a document served by a Bokeh ServerSession with
    ``clients`` connections, as Bokeh's server sets them up."""
    doc = Document()
    source, x_range = ColumnDataSource(data={"y": [0.0]}), Range1d(0, 1)
    doc.add_root(source)
    doc.add_root(x_range)
    session = ServerSession("a-session", doc)
    context = BokehSessionContext("a-session", None, doc)
    context._set_session(session)
    doc._session_context = weakref.ref(context)
    doc.context_alive = context                       # the document holds it only weakly
    sockets = [RecordingSocket() for _ in range(clients)]
    for socket in sockets:
        ServerConnection(Protocol(), socket, None, session)
    return doc, session, sockets, source, x_range


def locked(session: ServerSession, fn) -> None:
    """Run ``fn`` as a session callback runs: holding the document lock; then its writes go out (on an
    event loop in a thread of its own: the browser tests leave one running in the main thread)."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        pool.submit(asyncio.run, session.with_document_locked(fn)).result()


def events_of(msg) -> list[dict]:
    return msg.content["events"]


def test_a_held_block_goes_out_as_one_message_per_client():
    doc, session, sockets, source, x_range = served_session(clients=2)

    def change():
        with held(doc):
            source.data = {"y": [1.0, 2.0]}
            x_range.start, x_range.end = -1.0, 3.0
    locked(session, change)
    for socket in sockets:
        (msg,) = socket.sent                                  # Bokeh alone: three messages
        assert msg.msgtype == "PATCH-DOC"
        kinds = sorted(e["kind"] for e in events_of(msg))
        assert kinds == ["ColumnDataChanged", "ModelChanged", "ModelChanged"]
    assert "_document_patched" not in vars(session)           # the session's own receiver is back


def test_without_a_hold_bokeh_sends_a_message_per_change():
    doc, session, sockets, source, x_range = served_session(clients=1)

    def change():
        source.data = {"y": [1.0, 2.0]}
        x_range.end = 3.0
    locked(session, change)
    assert len(sockets[0].sent) == 2


def test_nested_holds_send_once_at_the_outer_end():
    doc, session, sockets, source, x_range = served_session(clients=1)
    inner = []

    def change():
        with held(doc):
            with held(doc):
                source.data = {"y": [5.0]}
            inner.append(len(session._pending_writes))
            x_range.end = 9.0
    locked(session, change)
    assert inner == [0] and len(sockets[0].sent) == 1


def test_a_client_is_not_sent_back_its_own_change():
    doc, session, sockets, source, x_range = served_session(clients=2)
    sender = next(c for c in session._subscribed_connections if c._socket is sockets[0])

    def change():                                             # as Bokeh applies a client's PATCH-DOC
        session._current_patch_connection = sender
        try:
            with held(doc):
                x_range.set_from_json("start", -2.0, setter=session)     # the client's own change
                source.data = {"y": [4.0]}
        finally:
            session._current_patch_connection = None
    locked(session, change)
    (own,), (other,) = sockets[0].sent, sockets[1].sent
    assert {e["kind"] for e in events_of(own)} == {"ColumnDataChanged"}
    assert len(events_of(other)) > len(events_of(own))


def test_no_document_no_session():
    with held(None):
        pass
    doc = Document()
    source = ColumnDataSource(data={"y": [0.0]})
    doc.add_root(source)
    with held(doc):
        source.data = {"y": [1.0]}
    assert doc.callbacks.hold_value is None and source.data["y"] == [1.0]
