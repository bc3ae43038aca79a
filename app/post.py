"""Handing a worker thread's result to a session: only the event loop touches a document.

Bokeh's ``Document.add_next_tick_callback`` is documented as the way for
threads to update a served document, but it pushes the document on Bokeh's
process-wide ``curdoc`` stack, in the calling thread, while the session is told
of the new callback. A callback of another session running meanwhile on the
event loop then takes that document for its own wherever Panel asks for
``pn.state.curdoc`` (Panel falls back to that stack when it has set none
itself). Panel's style-sheet caches are kept per ``curdoc``: such a callback
hands its session's models a style sheet of the other document, and the next
change of either page whose style sheets change raises "Models must be owned by
only a single document" and is not drawn. Measured with 30 protocol students
changing a slider every 0.5 s: 3 lost changes in some 40 runs of 700-850
changes; with that window widened to 3 ms, lost changes in 3 of 6 runs, and in
none of 6 once the workers hand over through the loop.

:class:`SessionPost` therefore crosses over to the event loop first (Tornado's
``IOLoop.add_callback`` is safe from any thread) and adds the next-tick callback
there, under the session's lock as before.
"""
from __future__ import annotations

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
            self._loop.add_callback(self._add, callback)

    def _add(self, callback: Callable[[], None]) -> None:
        if self.closed:
            return                                     # the session was closed meanwhile
        self.doc.add_next_tick_callback(callback)
