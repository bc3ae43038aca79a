"""bench_classroom's ``--soak``: a day of class, many sessions one after another; the server's RSS and
what it holds."""
from __future__ import annotations

import asyncio
import collections
import json
import time
import urllib.request
from collections.abc import Sequence

from bench_classroom_client import free_port, rss_mb, run_students, start_server, stop_server


# -- a day of class: many sessions, one after another ---------------------------------------------

SOAK_PLUGIN = ["--plugins", "app.diagnostics"]   # GET /ftc-live: the server's live sessions, documents, states
SOAK_SETTLE = 90.0               # wait at most this long for the server to drop closed pages' sessions


def live_objects(base: str) -> dict[str, float]:
    """What the server holds, garbage not yet collected included, and its RSS (``app/diagnostics.py``)."""
    with urllib.request.urlopen(f"{base}/ftc-live", timeout=60) as r:
        return json.loads(r.read())


def settled(base: str, sessions: float) -> dict[str, float]:
    """:func:`live_objects` once the server holds at most ``sessions`` sessions (those of before the
    students), or after :data:`SOAK_SETTLE` s."""
    deadline = time.monotonic() + SOAK_SETTLE
    while (live := live_objects(base))["sessions"] > sessions and time.monotonic() < deadline:
        time.sleep(2.0)
    return live


def soak(sessions: int, at_once: int, seconds: float, period: float, extra: Sequence[str] = ()) -> None:
    """``sessions`` protocol students, ``at_once`` at a time, each moving its slider every ``period``
    s for ``seconds`` s; print the server's RSS and live objects once it has dropped the first 30
    sessions and at the end (the goal: the end within +150 MB of the first level)."""
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    proc = start_server(port, [*SOAK_PLUGIN, *extra])
    rows, errors, done = [], collections.Counter(), 0
    try:
        start = live_objects(base)
        rows.append((0, rss_mb(proc.pid), start))
        while done < sessions:
            n = min(at_once, sessions - done)
            students = asyncio.run(run_students(base, n, seconds, period))
            errors.update(s.error for s in students if s.error)
            done += n
            if done == min(30, sessions) or done == sessions:
                live = settled(base, start["sessions"])
                rows.append((done, rss_mb(proc.pid), live))
    finally:
        stop_server(proc)
    print(f"soak: {sessions} sessions, {at_once} at a time, a slider move every {period:g} s for {seconds:g} s each")
    for n, rss, live in rows:
        print(f"  after {n:>4} sessions: RSS {rss:6.0f} MB; held {live}")
    first, end = rows[1][1], rows[-1][1]
    print(f"RSS at the end {end - first:+.0f} MB against the level after the first 30 sessions "
          f"(goal: within +150 MB); {sum(errors.values())} sessions with errors")
    for error, count in errors.items():
        print(f"  {count} x {error}")
