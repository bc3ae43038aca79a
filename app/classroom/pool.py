"""The pool of pages built ahead, of one serving process, and its refill.

The pool builds pages (this server's own page, fetched with the pool's secret header) towards the size its
class needs (:mod:`app.classroom.demand`: at least ``--pool``, as many as the largest burst of students of the
last hours, within the memory budget), and hands them out to plain requests (no query), each with its session
token made again as it is handed out (:func:`app.compat.fresh_token`): a token lives 5 minutes
(``--session-token-expiration``), a class may come an hour after the server started, and a page waits in the
pool for it without being rebuilt. A student who finds the pool empty takes the next page built ahead. With
nobody waiting it builds only in the students' pauses (a build would slow their updates): while students
arrive whom the pool may not cover (a page asked for within ARRIVING s, the first class or one larger than
any before: its pages are built while the pool is taken), once no student's update has run for
UPDATES_QUIET s; else for POOL_IDLE s (a lecture's changes reach every page in turn, and a build between them
would slow them all; a class the pool covers takes its pages without a build slowing the students in).
"""
from __future__ import annotations

import asyncio
import logging
import secrets
import time
import typing as t
from collections import deque
from dataclasses import dataclass

from bokeh.server.session import ServerSession
from tornado.ioloop import IOLoop

from ..compat import holds_its_token_once, with_fresh_token
from .demand import Demand
from .policy import ARRIVING, POOL_HEADER, POOL_IDLE, POOL_TIMEOUT, UPDATES_QUIET

log = logging.getLogger(__name__)


@dataclass
class _Ready:
    """A page built ahead: its HTML and its session (kept alive meanwhile), whose token the HTML
    holds once (Bokeh's ``RenderItem``, ``"token":"..."``)."""

    html: bytes
    session: ServerSession

    def handed_out(self, application) -> bytes:
        """The page's HTML with a token made now (:func:`app.compat.fresh_token`)."""
        return with_fresh_token(self.html, self.session, application)

class _Pages:
    """The build queue and the pool of pages built ahead, of one serving process."""

    def __init__(self) -> None:
        self.lock = asyncio.Lock()                      # FIFO: waiters are woken in arrival order
        self.sending = asyncio.Lock()                   # the replies made ahead, one at a time
        self.pulled: dict[str, asyncio.Event] = {}
        self.pool: deque[_Ready] = deque()
        self.size = 0                                   # --pool: the pages kept built ahead whatever the demand
        self.demand = Demand()                          # the students' page requests, and the size they ask for
        self.waiting: deque[asyncio.Future] = deque()  # students who found the pool empty, for the next page built
        self.url = ""
        self.host = ""                                  # the Host of the pool's requests ("": the url's)
        self.secret = secrets.token_hex(16)
        self.refilling = False
        self.ahead = None                               # the session of the page being built ahead
        self.updates_quiet: t.Callable[[], float] = lambda: float("inf")   # s since the students' latest update
        self.handed: dict[str, object] = {}             # session id -> its timeout, of the pages handed out, not pulled
        self.after_build: t.Callable[[], None] = lambda: None       # once a page is built ahead

    def take(self) -> _Ready | None:
        """The oldest pooled page, if any."""
        return self.pool.popleft() if self.pool else None

    def asked(self) -> None:
        """A student asked for a page: counted in the demand, and the pool builds towards it."""
        self.demand.arrived(time.monotonic())
        if self.size:
            IOLoop.current().add_callback(self.refill)

    async def next_ready(self) -> _Ready | None:
        """The oldest pooled page, else the next page built ahead (None if the pool builds none)."""
        if self.pool or not self.size:
            return self.take()
        waiting = asyncio.get_running_loop().create_future()
        self.waiting.append(waiting)
        IOLoop.current().add_callback(self.refill)
        return await waiting

    def target(self) -> int:
        """The pages to keep built ahead now (:meth:`app.classroom.demand.Demand.target`)."""
        return self.demand.target(time.monotonic(), self.size) if self.size else 0

    def hand_out(self, ready: _Ready, application) -> bytes:
        """``ready``'s HTML for its student (:meth:`_Ready.handed_out`); its session stays kept
        until the student's page pulls the document, at most the token's lifetime: Bokeh drops a
        session without a connection whose last one ended 15 s ago, and for a page built ahead
        that is its build, so the check every 17 s could drop it between the page and its
        websocket (whose token then made a new session, unlike the page's roots)."""
        self.handed[ready.session.id] = IOLoop.current().call_later(
            application.session_token_expiration, self.pulled_by_student, ready.session)
        return ready.handed_out(application)

    def pulled_by_student(self, session: ServerSession) -> None:
        """Let a page handed out expire as any other once unused: its student pulled it, or its
        token's lifetime is over (a no-op for any other session)."""
        timeout = self.handed.pop(session.id, None)
        if timeout is not None:
            IOLoop.current().remove_timeout(timeout)
            session.unblock_expiration()

    async def refill(self) -> None:
        """Build pages ahead, one at a time, while the pool is below :meth:`target`: at once for a student
        waiting, else whenever no student's page is being built and the students pause (:meth:`_pause`).
        A page built goes to the first student waiting, else to the pool; if the pool stops, the students
        waiting build their own pages."""
        from tornado.httpclient import AsyncHTTPClient

        if self.refilling:
            return
        self.refilling = True
        client = AsyncHTTPClient(force_instance=True)
        try:
            while len(self.pool) < self.target():
                if not self._someone_waits() and (self.lock.locked() or self.updates_quiet() < self._pause()):
                    await asyncio.sleep(0.05)
                    continue
                headers = {POOL_HEADER: self.secret, **({"Host": self.host} if self.host else {})}
                response = await client.fetch(self.url, headers=headers, raise_error=False,
                                              request_timeout=POOL_TIMEOUT)
                session, self.ahead = self.ahead, None
                if response.code != 200 or session is None:
                    log.warning("building a page ahead failed (%s %s); the pool stops", response.code, response.reason)
                    return
                if not holds_its_token_once(response.body, session):
                    session.unblock_expiration()
                    log.warning("a page built ahead does not hold its session token once; the pool stops")
                    return
                self._place(_Ready(response.body, session))
                self.after_build()
                log.info("a page built ahead: %d of %d ready", len(self.pool), self.target())
        finally:
            client.close()
            self.refilling = False
            while self.waiting:                         # none built for them: they build their own
                if not (waiting := self.waiting.popleft()).done():
                    waiting.set_result(None)

    def _pause(self) -> float:
        """The students' quiet [s] a page is built in when nobody waits for it: UPDATES_QUIET while students
        arrive that the pool may not cover (:meth:`app.classroom.demand.Demand.covers`: the first class, or
        one larger than any before), else POOL_IDLE (the students are in, or the pool holds their pages)."""
        now = time.monotonic()
        short = now - self.demand.latest < ARRIVING and not self.demand.covers(now, len(self.pool))
        return UPDATES_QUIET if short else POOL_IDLE

    def _someone_waits(self) -> bool:
        return any(not w.done() for w in self.waiting)

    def _place(self, ready: _Ready) -> None:
        """A page built ahead: to the first student still waiting, else to the pool."""
        while self.waiting:
            if not (waiting := self.waiting.popleft()).done():
                waiting.set_result(ready)
                return
        self.pool.append(ready)


# -- Bokeh's PULL-DOC-REPLY: a pooled page's reply serialised ahead (its student's open, on the loop) --


PAGES = _Pages()
"""This process's build queue and pool."""
