"""Handing a worker thread's result to a session: only the event loop touches a document.

Bokeh's ``Document.add_next_tick_callback``, called from a worker, pushes the document on Bokeh's
process-wide ``curdoc`` stack in that thread, where another session's callback can take it for its
own (docs/design.md: the lost change); :class:`SessionPost` crosses over to the event loop first
(``IOLoop.add_callback`` is thread-safe) and adds the next-tick callback there.

The callback runs in a context of its own, not the poster's: asyncio runs a callback in a copy of
the context it was added in, and Panel's current document (``pn.state.curdoc``) is a context
variable before Bokeh's. A lecturer's change, announced to thirty followers from the lecturer's
callback, would otherwise run each follower's update with the lecturer's document as Panel's
current one: Panel then defers every parameter-to-model change of the follower's page to a later
tick and sends each as a message of its own (outside :func:`app.hold.held`), about twice the
server's work per follower (docs/performance.md).
"""
from __future__ import annotations

import contextvars
from typing import Callable

from bokeh.document import Document
from tornado.ioloop import IOLoop


class SessionPost:
    """Run callbacks as next-tick callbacks of ``doc``, from any thread.

    Parameters
    ----------
    doc : bokeh.document.Document
        The session's document.
    loop : tornado.ioloop.IOLoop, optional
        The event loop serving ``doc``. By default the current one when ``doc``
        is served (create the post on the event loop, as a page is built); an
        unserved document (a test, a notebook) gets its callbacks added at once,
        in the calling thread.
    """

    def __init__(self, doc: Document, loop: IOLoop | None = None):
        self.doc = doc
        self._served = doc.session_context is not None
        self._loop = loop if loop is not None or not self._served else IOLoop.current()

    @property
    def closed(self) -> bool:
        """The session was served and has been closed since."""
        return self._served and self.doc.session_context is None

    def __call__(self, callback: Callable[[], None]) -> None:
        """Have ``callback`` run on the event loop, as a callback of the session's document."""
        if self._loop is None:
            self.doc.add_next_tick_callback(callback)
        else:
            contextvars.Context().run(self._loop.add_callback, self._add, callback)

    def _add(self, callback: Callable[[], None]) -> None:
        if self.closed:
            return                                     # the session was closed meanwhile
        self.doc.add_next_tick_callback(callback)
