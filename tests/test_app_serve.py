"""The pool of pages built ahead waits for the students' updates (app.serve, app.jobs, app.compat)."""
from __future__ import annotations

import threading

from app import compat, serve
from app.jobs import FairPool, Job


def test_the_worker_pool_is_quiet_only_once_no_job_waits_or_runs():
    pool, started, release = FairPool(1), threading.Event(), threading.Event()
    assert pool.quiet_for() == float("inf")                   # never used

    def update() -> None:
        started.set()
        release.wait(10)

    pool.submit(Job(update, session="a"))
    pool.submit(Job(lambda: None, session="a"))               # waits behind the first
    assert started.wait(10)
    assert pool.quiet_for() == 0.0
    release.set()
    done = threading.Event()
    pool.submit(Job(done.set, session="b"))
    assert done.wait(10)
    while pool.quiet_for() == 0.0:                            # the last job's end is recorded after it returns
        threading.Event().wait(0.01)
    assert 0.0 < pool.quiet_for() < float("inf")


def test_a_serving_process_builds_ahead_only_while_the_students_updates_are_quiet(monkeypatch):
    from app.jobs import WORKERS

    seen = {}
    monkeypatch.setattr(compat, "serve_pages_in_order", lambda **kwargs: seen.update(kwargs))
    serve.arrange_pages({"FTC_POOL": "4", "FTC_POOL_URL": "http://127.0.0.1:5006/main"})
    assert seen == {"pool": 4, "url": "http://127.0.0.1:5006/main", "updates_quiet": WORKERS.quiet_for}
