"""The page's place in the browser's history: one entry per scenario shown, back and forward go there.

Panel's :class:`~panel.io.location.Location` writes each new query with ``history.pushState`` and
never listens to ``popstate``, so the back button changed the address but not the page, and a
change of the replanning mode gave two entries (the mode at once, its run later). The page's link
is written here instead (:meth:`app.dashboard.Dashboard.sync_url`): a new scenario shown adds an
entry, a change of how it is shown (presentation mode) or the fitting of a shared link replaces the
entry the browser is at; back and forward (``popstate``) tell the server the entry's query, and the
page goes to that scenario (:meth:`app.dashboard.Dashboard.go_to`).
"""
from __future__ import annotations

import json
from collections.abc import Callable

import panel as pn
import param


class PageHistory(pn.custom.JSComponent):
    """The browser's history entries of one page (draws nothing).

    :meth:`write` puts a query string into the address bar, as a new entry or in place of the
    entry shown; ``on_popped(search)`` is called (on the session's event loop) with the query of
    the entry that back or forward went to.
    """

    entry = param.String(default="", doc="The latest write, JSON: {search, push, n} (n: a write count).")

    _esm = """
    export function render({ model }) {
      const write = () => {
        if (!model.entry) return
        const e = JSON.parse(model.entry)
        if (e.search === window.location.search) return
        const url = window.location.pathname + e.search + window.location.hash
        if (e.push) window.history.pushState({ftc: e.search}, "", url)
        else window.history.replaceState({ftc: e.search}, "", url)
      }
      // one listener per window, whatever becomes of the view
      if (window.__ftc_popped) window.removeEventListener("popstate", window.__ftc_popped)
      window.__ftc_popped = () => model.send_msg({search: window.location.search})
      window.addEventListener("popstate", window.__ftc_popped)
      model.on("entry", write)
      write()
      return document.createElement("span")
    }"""

    def __init__(self, on_popped: Callable[[str], None] | None = None, **params):
        params.setdefault("width", 0)
        params.setdefault("height", 0)
        params.setdefault("margin", 0)
        super().__init__(**params)
        self.on_popped = on_popped
        self._writes = 0

    def write(self, search: str, push: bool) -> None:
        """Show ``search`` (``""`` or ``"?..."``) in the address bar: as a new history entry if
        ``push``, else in place of the entry shown (nothing if the address has it already)."""
        self._writes += 1
        self.entry = json.dumps({"search": search, "push": push, "n": self._writes})

    def _handle_msg(self, msg) -> None:
        if self.on_popped is not None and isinstance(msg, dict) and isinstance(msg.get("search"), str):
            self.on_popped(msg["search"])
