"""The pool of pages built ahead waits for the students' updates (app.serve, app.jobs, app.classroom)."""
from __future__ import annotations

import threading

from app import serve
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


def test_an_update_made_without_a_job_is_no_quiet_either():
    pool = FairPool(1)
    pool.updated()                                            # a shared run shown at once (a lecture's follower)
    assert pool.quiet_for() < 1.0


def test_a_process_behind_the_proxy_answers_its_pools_requests():
    """Its pool asks for pages as from the proxy's address: the process answers only the hosts of
    its students' URL (app/guard.py), and refused the backend's own address, so no page was built
    ahead with ``--procs`` > 1."""
    from app.guard import host_refusal

    args = serve.backend_args("192.168.1.20", 5006, 40001)
    origins = [a.split("=", 1)[1] for a in args if a.startswith("--allow-websocket-origin=")]
    env = serve.pool_env({}, 40001, 3, public_port=5006)
    assert env["FTC_POOL_URL"] == "http://127.0.0.1:40001/main"
    assert host_refusal(env["FTC_POOL_HOST"], origins) is None
    assert host_refusal("127.0.0.1:40001", origins) is not None              # the backend's own address
    assert serve.pool_env({}, 5006, 3)["FTC_POOL_HOST"] == "127.0.0.1:5006"  # one process: its own port
