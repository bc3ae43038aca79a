"""Every use of a Panel or Bokeh private name, fenced here with its reason.

Measured on panel 1.9.6 and bokeh 3.9.2 (:data:`MEASURED_ON`; ``pyproject.toml`` pins their minor
versions). ``tests/test_app_compat.py`` has a canary for each against the real upstream object: the
name is there, with the signature and the behaviour that the workaround assumes.
"""
from __future__ import annotations

import typing as t
from collections.abc import Iterator
from contextlib import contextmanager

import panel.io.resources
from bokeh.document import Document
from bokeh.document.events import DocumentPatchedEvent
from bokeh.server.session import ServerSession

MEASURED_ON = {"panel": "1.9.6", "bokeh": "3.9.2"}


# -- Bokeh's ServerSession: a held block's changes as one PATCH-DOC message (app.hold) ----------------
# Bokeh sends each change of a released hold as a message of its own, and the browser draws a frame
# between messages; no public API queues several changes as one message on the session's writes.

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


# -- Panel's MathJax bundle (app.main) ------------------------------------------------------------------
def skip_mathjax() -> None:
    """Send no MathJax: Panel adds Bokeh's bundle (1.8 of a page's 5.2 MB of scripts) to any page with
    an HTML pane (``panel.io.resources._panel_use_mathjax``), in case it holds TeX; the dashboard
    writes its notation in Unicode."""
    panel.io.resources._panel_use_mathjax = lambda roots: False


# -- Panel's debounce of browser changes (app.widgets.ReleaseSlider) -------------------------------------
class NoDebounce:
    """Browser changes reach Python on the next tick: Panel waits ``_debounce`` (50 ms) for bursts to
    coalesce, but a widget acted on only when released sends one event, so the wait is latency."""

    _debounce: t.ClassVar[int] = 0


# -- Panel's update of an HTML pane (app.widgets HTML, Markdown, Alert) -----------------------------------
class KeptStyleSheets:
    """A text pane whose updates leave its style sheets as the page was built.

    Panel's ``HTMLBasePane._update`` sends every property when the text changes, the style sheets
    worked out as for a pane on its own: the pane gains the template's three theme sheets, already on
    the page, which makes Bokeh walk the whole document again (30 ms of the event loop, once per page
    and pane) and the browser load them again. This is upstream's ``_update`` without its
    ``enable_streaming`` branch (the dashboard never streams) and without ``stylesheets``.
    """

    def _update(self, ref: str, model) -> None:
        props = self._get_properties(model.document)
        props.pop("stylesheets", None)
        model.update(**props)
