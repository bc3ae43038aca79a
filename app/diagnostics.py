"""A loopback-only count of what the server's sessions hold: ``panel serve --plugins app.diagnostics``.

``GET /ftc-live`` (from this machine only, to a loopback ``Host``) answers with JSON: the Bokeh
sessions and documents, the :class:`app.state.DashboardState` and :class:`app.dashboard.Dashboard`
objects that the server holds (uncollected garbage included) and its resident memory; counts that
stay up once closed pages are collected (:mod:`app.memory`) are memory the server keeps;
``?collect=1`` collects the whole heap first (:func:`app.memory.settle`), so that only what is
still referenced is counted. The objects that :mod:`app.memory` froze are counted too. Walking
every object pauses the event loop, so it runs only when a local user asks.
"""
from __future__ import annotations

import gc
import ipaddress
import json

from bokeh.document import Document
from bokeh.server.session import ServerSession
from tornado.web import HTTPError, RequestHandler

from .dashboard import Dashboard
from .guard import LOOPBACK
from .memory import settle
from .state import DashboardState

PATH = "/ftc-live"
COUNTED = {"sessions": ServerSession, "documents": Document, "states": DashboardState, "dashboards": Dashboard}


def live_counts() -> dict[str, float]:
    """Objects of each kind of :data:`COUNTED` that the server holds (garbage not collected yet
    included: what it costs in memory until then), frozen or not, and its resident memory [MB]."""
    counts = dict.fromkeys(COUNTED, 0)
    frozen = gc.get_freeze_count() > 0
    gc.unfreeze()                                   # gc.get_objects() leaves the frozen ones out
    try:
        for obj in gc.get_objects():
            for name, kind in COUNTED.items():
                if isinstance(obj, kind):
                    counts[name] += 1
    finally:
        if frozen:
            gc.freeze()
    with open("/proc/self/status") as f:
        counts["rss_mb"] = next(int(line.split()[1]) / 1024 for line in f if line.startswith("VmRSS:"))
    return counts


class LiveHandler(RequestHandler):
    """``GET /ftc-live``: :func:`live_counts` as JSON, to a client on this machine only."""

    def get(self) -> None:
        remote = ipaddress.ip_address(self.request.remote_ip.removeprefix("::ffff:"))
        if not remote.is_loopback or self.request.host_name.lower().strip("[]") not in {h.strip("[]") for h in LOOPBACK}:
            raise HTTPError(403, reason="Forbidden: diagnostics are answered to this machine only")
        if self.get_argument("collect", "") == "1":     # what is still referenced, not garbage awaiting a collection
            settle()
        self.set_header("Content-Type", "application/json")
        self.set_header("Cache-Control", "no-store")
        self.finish(json.dumps(live_counts()))


ROUTES = [(PATH, LiveHandler)]
