"""The classroom's policy, as data: how long a build waits, when the pool builds, what it says.

Each figure's measurement is in ``docs/journal.md`` (bench/bench_classroom.py; the current ones in
``docs/performance.md``'s table).
"""
from __future__ import annotations

PULL_GRACE = 0.5        # s a build waits for the page before it to fetch its document
POOL_HEADER = "X-Ftc-Pool"
SESSION_HEADER = "X-Ftc-Session"   # a page's session id, for HAProxy to send its websocket to this process (app.serve)
UPDATES_QUIET = 0.1     # s without a student's update (a job, then its publication on the loop) before one is built
ARRIVING = 5.0          # s since the latest page request during which students are still arriving (a burst)
POOL_IDLE = 2.0         # s without a student's update before the pool is built again once none is arriving
POOL_TIMEOUT = 600.0    # s a page built ahead may wait behind the students' pages
BUILD_SWITCH_INTERVAL = 0.001   # s, only while a page is built (the only time the loop waits on a busy thread)
