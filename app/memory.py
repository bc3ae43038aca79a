"""Give back what a closed page held: a full collection, then the allocator's free pages, after sessions end.

A session's document, views and results form reference cycles, so they are
freed only by a full collection of the garbage collector, which the server
runs rarely (:func:`app.warmup.warm_up` makes it wait for 100 middle-generation
collections, so that page builds are not paused). An idle server allocates
nothing and so never collects: the sessions of a finished class stayed in
memory. :func:`collect_after_session` (an ``on_session_destroyed`` hook)
schedules one full collection on the event loop shortly after a session is
destroyed, at most one per :data:`MIN_INTERVAL_S` (a collection pauses the loop
for up to a few tenths of a second), then asks glibc to return free pages
to the system (``malloc_trim``; nothing where there is no glibc).
"""
from __future__ import annotations

import ctypes
import ctypes.util
import gc
import time

from tornado.ioloop import IOLoop

DELAY_S = 1.0               # after the destruction: the session's last references are gone by then
MIN_INTERVAL_S = 20.0       # at most one collection this often, however many sessions end
_pending = False
_last = -float("inf")


def _libc_trim():
    """glibc's ``malloc_trim`` (None elsewhere)."""
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return None


_TRIM = _libc_trim()


def release() -> None:
    """A full collection, then the allocator's free pages back to the system."""
    global _pending, _last
    _pending, _last = False, time.monotonic()
    gc.collect()
    if _TRIM is not None:
        _TRIM(0)


def collect_after_session(session_context) -> None:
    """Schedule :func:`release` on the event loop (once, however many sessions end meanwhile)."""
    global _pending
    if _pending:
        return
    _pending = True
    wait = max(DELAY_S, _last + MIN_INTERVAL_S - time.monotonic())
    IOLoop.current().call_later(wait, release)
