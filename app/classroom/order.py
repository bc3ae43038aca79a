"""Pages built in arrival order, each sent before the next build, off the event loop.

When a class arrives together, every GET is read before the first page's websocket is, so each
student's PULL-DOC waited behind all the builds queued before it: the first page was complete when
the last was (issue 19, p50 = max), and the students already in waited a whole build for each slider
move. Here

* a document is built in the build thread (:data:`app.classroom.build.BUILDER`,
  :func:`app.compat.build_documents_in`); the loop meanwhile answers websockets, pulls and slider
  moves (the build shares the interpreter with them, but holds it for 5 ms at a time instead of a
  whole second);
* the GETs are built one at a time, in arrival order, and a build waits (at most PULL_GRACE s)
  until the page before it has pulled its document;
* optionally pages are built ahead (:mod:`app.classroom.pool`), as many as the class needs
  (:mod:`app.classroom.demand`), their pull replies made ahead (:mod:`app.classroom.pull_ahead`).
"""
from __future__ import annotations

import asyncio
import logging
import math
import typing as t

from tornado.ioloop import IOLoop

from ..compat import answer_page_gets, answer_pulls, build_documents_in, hand_over
from .build import BUILDER, handing_over_sooner
from .demand import Demand
from .policy import POOL_HEADER, PULL_GRACE, SESSION_HEADER
from .pool import PAGES
from .pull_ahead import reply_made_ahead, serialise_ahead

log = logging.getLogger(__name__)


async def answer_page(handler, build) -> None:
    """Answer one page GET: from the pool (a plain request, a page ready), else built in turn; the
    pool's own request is built, its reply made ahead, and kept for the pool."""
    internal = handler.request.headers.get(POOL_HEADER) == PAGES.secret
    if not internal and not handler.request.query:
        PAGES.asked()
        if (ready := await PAGES.next_ready()) is not None and _gone(handler):
            PAGES.pool.appendleft(ready)                # its student left while it was built: the next one's
            return
        if ready is not None:
            # the page was built for the pool's own request: it is this student's now (app/guard.py binds a
            # session to the browser whose request created it, and refuses the websocket of any other)
            hand_over(ready.session, handler.current_user)
            handler.set_header("Cache-Control", "no-store")
            handler.set_header(POOL_HEADER, "built ahead")     # says so (tests, benchmarks); never the secret
            handler.set_header(SESSION_HEADER, ready.session.id)
            handler.set_header("Content-Type", "text/html")
            handler.write(PAGES.hand_out(ready, handler.application))
            return
    async with PAGES.lock:
        session = await build()
        if session is None:                             # a redirect or a refusal: nothing built
            return
        if internal:
            session.block_expiration()                  # Bokeh drops a session unused for 15 s
            try:
                await asyncio.get_running_loop().run_in_executor(BUILDER, serialise_ahead, session.document)
            except Exception:                           # its student's pull serialises it, as without a pool
                log.exception("serialising a page built ahead failed")
            PAGES.ahead = session
            return
        pulled = PAGES.pulled.setdefault(session.id, asyncio.Event())
        handler.set_header(SESSION_HEADER, session.id)
        handler.finish()
        try:
            await asyncio.wait_for(pulled.wait(), PULL_GRACE)
        except asyncio.TimeoutError:
            pass
        finally:
            PAGES.pulled.pop(session.id, None)
    if PAGES.size:
        IOLoop.current().add_callback(PAGES.refill)


def _gone(handler) -> bool:
    """Whether the client of ``handler``'s request has closed its connection."""
    stream = getattr(handler.request.connection, "stream", None)
    return stream is not None and stream.closed()


async def answer_pull(session, request_id: str, pull):
    """Answer one PULL-DOC: with the reply made ahead if the document is unchanged since, else
    Bokeh's own; then the page handed out may expire, and the build waiting for this pull goes on."""
    try:
        reply = reply_made_ahead(session.document, request_id, PAGES.sending)
    except Exception:                                   # Bokeh's own pull then serialises the document
        log.exception("the reply made ahead could not be used")
        reply = None
    if reply is None:
        reply = await pull()
    PAGES.pulled_by_student(session)
    if (event := PAGES.pulled.get(session.id)) is not None:
        event.set()
    return reply


def serve_pages_in_order(pool: int = 0, url: str = "", host: str = "",
                         updates_quiet: t.Callable[[], float] | None = None,
                         after_build: t.Callable[[], None] | None = None, budget_mb: float = math.inf) -> None:
    """Build the pages of this process in arrival order, each sent before the next build starts;
    with ``pool`` > 0, also keep at least that many pages built ahead, and as many as the students'
    largest burst asked for within ``budget_mb`` MB (:class:`app.classroom.demand.Demand`), fetched from
    ``url``, this server's page, with the ``Host`` header ``host`` if given, for requests without a query,
    in the pauses of the students' updates (``updates_quiet()``: seconds since the latest;
    :mod:`app.classroom.pool`), calling ``after_build()`` once each is built.
    Idempotent; a no-op outside ``panel serve``."""
    if updates_quiet is not None:
        PAGES.updates_quiet = updates_quiet
    if after_build is not None:
        PAGES.after_build = after_build
    if pool and not PAGES.size:
        PAGES.size, PAGES.url, PAGES.host = pool, url, host
        PAGES.demand = Demand(budget_mb)
        IOLoop.current().add_callback(PAGES.refill)
    answer_page_gets(answer_page)
    answer_pulls(answer_pull)
    build_documents_in(BUILDER, handing_over_sooner)
