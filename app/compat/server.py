"""Bokeh's and Panel's serving of a page, as hooks for :mod:`app.classroom` (performance only: stock mode,
``FTC_STOCK=1``, installs none).

Bokeh builds a session's document synchronously on the server's one event loop, inside the page's HTTP
GET (``panel.io.server.DocHandler.get`` -> ``get_session`` -> ``ApplicationContext.create_session_if_needed``
-> ``Application.initialize_document``), and answers each PULL-DOC by serialising the document then
(``ServerSession.pull``, a classmethod awaited per message). No public API lets a server build a
document elsewhere, answer a GET with a page built before, or answer a pull with a reply made before;
these adapters give :mod:`app.classroom` those three hooks and nothing more (its policy is its own).

Private names: Panel's ``Application.on_session_created``/``initialize_document`` and ``state._thread_id_``;
``BokehSessionContext._document``; ``DocHandler.get``/``get_session``; ``ServerSession.pull``;
``pull_doc_reply.create`` with ``Message.content_json`` (cached by the message) and ``Message.send``; the
token in a served page (``"token":"..."``, once) and how Panel's ``DocHandler.get`` makes it again.
"""
from __future__ import annotations

import asyncio
import contextvars
import threading
import typing as t
import weakref
from collections.abc import Awaitable, Callable
from concurrent.futures import Executor
from contextlib import AbstractContextManager

from bokeh.document import Document
from bokeh.server.session import ServerSession
from bokeh.util.token import generate_jwt_token, get_token_payload

_built_in_thread: weakref.WeakSet = weakref.WeakSet()


def build_documents_in(executor: Executor, around: Callable[[], AbstractContextManager]) -> None:
    """Build each served document in ``executor``, inside ``around()``, awaited from Panel's
    session-created hook (which Bokeh awaits just before it would build on the loop); idempotent.

    The build sees the server's loop as its current one (``IOLoop.current()``, which app.post keeps),
    runs in a context of its own (Panel's ``curdoc`` set by the build does not keep the document alive in
    the thread), and the document belongs to the loop's thread afterwards, as if built there (Panel keys
    its thread checks on ``state._thread_id_``).
    """
    from panel.io.application import Application
    from panel.io.state import state

    if getattr(Application, "_ftc_built_in", None) is not None:
        return
    created, initialize = Application.on_session_created, Application.initialize_document
    loop_thread = threading.get_ident()

    def build(app, doc, loop) -> None:
        asyncio.set_event_loop(loop)
        try:
            with around():
                contextvars.copy_context().run(initialize, app, doc)
        finally:
            state._thread_id_[doc] = loop_thread

    async def on_session_created(self, session_context):
        await created(self, session_context)
        doc, loop = session_context._document, asyncio.get_running_loop()
        await loop.run_in_executor(executor, build, self, doc, loop)
        _built_in_thread.add(doc)

    def initialize_document(self, doc):
        if doc in _built_in_thread:
            _built_in_thread.discard(doc)
            return
        initialize(self, doc)

    Application.on_session_created = on_session_created
    Application.initialize_document = initialize_document
    Application._ftc_built_in = executor


Build = Callable[[], Awaitable[t.Optional[ServerSession]]]


def answer_page_gets(handle: Callable[[t.Any, Build], Awaitable[None]]) -> None:
    """Let ``handle(handler, build)`` answer each page GET (Panel's ``DocHandler``, a tornado handler):
    ``await build()`` is Panel's own answer, and gives the session it built or handed out again (None:
    a redirect or a refusal, nothing built); idempotent."""
    from panel.io.server import DocHandler

    if getattr(DocHandler, "_ftc_answered", False):
        return
    built_get, built_session = DocHandler.get, DocHandler.get_session

    async def get_session(self):
        self._ftc_session = await built_session(self)
        return self._ftc_session

    async def get(self, *args, **kwargs):
        async def build() -> ServerSession | None:
            self._ftc_session = None
            await built_get(self, *args, **kwargs)
            return self._ftc_session
        await handle(self, build)

    DocHandler.get_session, DocHandler.get = get_session, get
    DocHandler._ftc_answered = True


def answer_pulls(handle: Callable[[ServerSession, str, Callable[[], Awaitable]], Awaitable]) -> None:
    """Let ``handle(session, request_id, pull)`` answer each PULL-DOC of a session's document, with the
    reply it returns: ``await pull()`` is Bokeh's own (``ServerSession.pull``); idempotent."""
    pull = ServerSession.pull.__func__
    if getattr(pull, "_ftc_answered", False):
        return

    async def answered(cls, message, connection):
        return await handle(connection.session, message.header["msgid"], lambda: pull(cls, message, connection))

    answered._ftc_answered = True
    ServerSession.pull = classmethod(answered)


def pull_reply(doc: Document):
    """Bokeh's PULL-DOC-REPLY of ``doc`` as it is now, its JSON text worked out (kept by the message)."""
    from bokeh.protocol.messages.pull_doc_reply import pull_doc_reply

    reply = pull_doc_reply.create(None, doc)
    reply.content_json                              # noqa: B018  (worked out now, kept by the message)
    return reply


def addressed(reply, request_id: str, send: Callable[[Callable[[t.Any], Awaitable[int]], t.Any], Awaitable[int]]):
    """``reply`` (:func:`pull_reply`) as the answer to the PULL-DOC ``request_id`` (its header's ``reqid``),
    sent to a connection ``conn`` by ``send(upstream_send, conn)``."""
    reply.header["reqid"] = request_id
    upstream = reply.send

    async def sent(conn) -> int:
        return await send(upstream, conn)

    reply.send = sent
    return reply


def fresh_token(session: ServerSession, application) -> str:
    """``session``'s token made again, its payload kept and its lifetime counted from now, as
    Panel's ``DocHandler.get`` makes one for a session it hands out again (``reuse_sessions``):
    the token in a page built ahead would have expired while the page waited for its student
    (Panel's websocket refuses an expired token even for a session that exists)."""
    payload = dict(get_token_payload(session.token))
    payload.pop("session_expiry", None)
    return generate_jwt_token(session.id, secret_key=application.secret_key, signed=application.sign_sessions,
                              expiration=application.session_token_expiration, extra_payload=payload)


def with_fresh_token(html: bytes, session: ServerSession, application) -> bytes:
    """A served page's ``html`` with its session token (Bokeh's ``RenderItem``, ``"token":"..."``, once)
    made again (:func:`fresh_token`)."""
    return html.replace(session.token.encode(), fresh_token(session, application).encode(), 1)


def holds_its_token_once(html: bytes, session: ServerSession) -> bool:
    """Whether a served page's ``html`` holds ``session``'s token once (:func:`with_fresh_token` needs it)."""
    return html.count(session.token.encode()) == 1
