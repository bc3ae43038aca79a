"""Give back what a closed page held, without pausing the students: the heap's long-lived part frozen.

A session's document, views and results form reference cycles, freed only by a full collection,
which a server tuned by :func:`app.warmup.warm_up` runs rarely and an idle one never.
:func:`collect_after_session` (an ``on_session_destroyed`` hook) schedules one on the event loop, at
most one per :data:`MIN_INTERVAL_S`, then returns free pages to the system (glibc's
``malloc_trim``, where there is one).

A full collection walks every object the collector tracks, and holds the interpreter meanwhile:
with thirty pages built ahead (a million objects) every student's answer waited for it
(docs/journal.md, 21 Dec 2026, morning). So what lives long is frozen (:func:`gc.freeze`): what the warm-up loaded,
and each page built ahead once built (:func:`keep_long_lived`); a collection then walks only what
came after. A frozen session's garbage waits for
:func:`settle` (thaw, collect everything, freeze what lives), run once no student's run has run
for :data:`IDLE_S`, or once :data:`SETTLE_AFTER` sessions have ended while students work
(each holding its page's memory meanwhile: docs/journal.md, "A day of class").
"""
from __future__ import annotations

import ctypes
import ctypes.util
import gc
import time

from tornado.ioloop import IOLoop

from .jobs import WORKERS

DELAY_S = 1.0               # after the destruction: the session's last references are gone by then
MIN_INTERVAL_S = 20.0       # at most one collection this often, however many sessions end
IDLE_S = 2.0                # s without a student's run before the whole heap is collected (a pause)
SETTLE_AFTER = 10           # sessions ended since the last settle: the whole heap collected even while students work
_pending = False
_last = -float("inf")      # the latest collection
_ended = -float("inf")     # the latest end of a session
_ended_since_settle = 0


def _libc_trim():
    """glibc's ``malloc_trim`` (None elsewhere)."""
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return None


_TRIM = _libc_trim()


def keep_long_lived() -> None:
    """Freeze every object the collector tracks (a page just built ahead): later collections skip
    them; the garbage among them waits for :func:`settle`."""
    gc.freeze()


def settle() -> None:
    """Collect the whole heap, frozen or not, then freeze what lives on."""
    global _ended_since_settle
    gc.unfreeze()
    gc.collect()
    gc.freeze()
    _ended_since_settle = 0


def release() -> None:
    """A collection (of the whole heap, :func:`settle`, once the students' runs are idle or many
    sessions have ended; else of what is not frozen), then the allocator's free pages back to the
    system; put off until :data:`DELAY_S` after the latest session's end (its last references may
    not be gone yet)."""
    global _pending, _last
    now = time.monotonic()
    if _pending and now < _ended + DELAY_S:
        IOLoop.current().call_later(_ended + DELAY_S - now, release)
        return
    _pending, _last = False, now
    if _ended_since_settle >= SETTLE_AFTER or WORKERS.quiet_for() >= IDLE_S:
        settle()
    else:
        gc.collect()
    if _TRIM is not None:
        _TRIM(0)


def collect_after_session(session_context) -> None:
    """Schedule :func:`release` on the event loop (once, however many sessions end meanwhile)."""
    global _pending, _ended, _ended_since_settle
    _ended = time.monotonic()
    _ended_since_settle += 1
    if _pending:
        return
    _pending = True
    wait = max(DELAY_S, _last + MIN_INTERVAL_S - time.monotonic())
    IOLoop.current().call_later(wait, release)
