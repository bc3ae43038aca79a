"""Give back what a closed page held: a full collection, then the allocator's free pages, after sessions end.

A session's document, views and results form reference cycles, freed only by a full collection,
which a server tuned by :func:`app.warmup.warm_up` runs rarely and an idle one never.
:func:`collect_after_session` (an ``on_session_destroyed`` hook) schedules one on the event loop, at
most one per :data:`MIN_INTERVAL_S` (it pauses the loop), then returns free pages to the system
(glibc's ``malloc_trim``, where there is one).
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
_last = -float("inf")      # the latest collection
_ended = -float("inf")     # the latest end of a session


def _libc_trim():
    """glibc's ``malloc_trim`` (None elsewhere)."""
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return None


_TRIM = _libc_trim()


def release() -> None:
    """A full collection, then the allocator's free pages back to the system; put off until
    :data:`DELAY_S` after the latest session's end (its last references may not be gone yet)."""
    global _pending, _last
    now = time.monotonic()
    if _pending and now < _ended + DELAY_S:
        IOLoop.current().call_later(_ended + DELAY_S - now, release)
        return
    _pending, _last = False, now
    gc.collect()
    if _TRIM is not None:
        _TRIM(0)


def collect_after_session(session_context) -> None:
    """Schedule :func:`release` on the event loop (once, however many sessions end meanwhile)."""
    global _pending, _ended
    _ended = time.monotonic()
    if _pending:
        return
    _pending = True
    wait = max(DELAY_S, _last + MIN_INTERVAL_S - time.monotonic())
    IOLoop.current().call_later(wait, release)
