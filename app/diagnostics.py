"""A loopback-only count of what the server's sessions hold: ``panel serve --plugins app.diagnostics``.

``GET /ftc-live`` (from this machine only, to a loopback ``Host``) collects
garbage, then answers with JSON: the number of live Bokeh sessions and documents, and of
:class:`app.state.DashboardState` and :class:`app.dashboard.Dashboard`
objects. Once the sessions of
closed pages have been destroyed, the counts come back to those of a server
that never had them; one that keeps growing is a leak. A full collection
stops the event loop for a moment, so it runs only when asked, and only a
local user may ask (``tests/test_serve_memory.py``, ``bench/bench_classroom.py --soak``).
"""
from __future__ import annotations

import gc
import ipaddress
import json

from bokeh.document import Document
from bokeh.server.session import ServerSession
from tornado.web import HTTPError, RequestHandler

from app.dashboard import Dashboard
from app.guard import LOOPBACK
from app.state import DashboardState

PATH = "/ftc-live"
COUNTED = {"sessions": ServerSession, "documents": Document, "states": DashboardState, "dashboards": Dashboard}


def live_counts() -> dict[str, int]:
    """Live objects of each kind of :data:`COUNTED`, after a full collection."""
    gc.collect()
    counts = dict.fromkeys(COUNTED, 0)
    for obj in gc.get_objects():
        for name, kind in COUNTED.items():
            if isinstance(obj, kind):
                counts[name] += 1
    return counts


class LiveHandler(RequestHandler):
    """``GET /ftc-live``: :func:`live_counts` as JSON, to a client on this machine only."""

    def get(self) -> None:
        remote = ipaddress.ip_address(self.request.remote_ip.removeprefix("::ffff:"))
        if not remote.is_loopback or self.request.host_name.lower().strip("[]") not in {h.strip("[]") for h in LOOPBACK}:
            raise HTTPError(403, reason="Forbidden: diagnostics are answered to this machine only")
        self.set_header("Content-Type", "application/json")
        self.set_header("Cache-Control", "no-store")
        self.finish(json.dumps(live_counts()))


ROUTES = [(PATH, LiveHandler)]
