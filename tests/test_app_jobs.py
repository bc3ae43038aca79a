"""app/jobs.py: the workers shared fairly between sessions; the latest request of a session wins.

The jobs block on events, so each test sets the order of events itself (no clock); a plain
first-come-first-served ``ThreadPoolExecutor`` in place of :class:`FairPool` fails every test.
"""
from __future__ import annotations

import threading

import numba

from app.jobs import LIGHT_COST, FairPool, Job, LatestJob, run_cost
from ftc_core import Scenario

WAIT = 30.0          # a liveness bound only: every awaited event is set by the test's own order of events
HEAVY = 10 * LIGHT_COST


class Recorder:
    """Jobs that note when they start and finish, and block until released."""

    def __init__(self):
        self.started: list[str] = []
        self.lock = threading.Lock()
        self.gates: dict[str, threading.Event] = {}
        self.began: dict[str, threading.Event] = {}
        self.ended: dict[str, threading.Event] = {}
        self.running: set[str] = set()
        self.overlaps: list[tuple[str, str]] = []

    def job(self, name: str, session: str, cost: float = 0.0, block: bool = False, post=None) -> Job:
        gate = self.gates.setdefault(name, threading.Event())
        if not block:
            gate.set()
        began, ended = self.began.setdefault(name, threading.Event()), self.ended.setdefault(name, threading.Event())

        def fn():
            with self.lock:
                self.started.append(name)
                self.overlaps += [(other, name) for other in self.running if other.startswith(session)]
                self.running.add(name)
            began.set()
            gate.wait(WAIT)
            with self.lock:
                self.running.discard(name)
            ended.set()
        return Job(fn, session, cost, post)

    def release(self, name: str) -> None:
        self.gates[name].set()

    def wait_started(self, name: str) -> None:
        assert self.began[name].wait(WAIT), f"{name} never started"

    def wait_ended(self, *names: str) -> None:
        for name in names:
            assert self.ended[name].wait(WAIT), f"{name} never ended"


def test_sessions_are_served_round_robin():
    pool, rec = FairPool(workers=1), Recorder()
    pool.submit(rec.job("a1", "a", block=True))
    rec.wait_started("a1")                                    # the only worker is busy with a's first job
    for name, session in (("a2", "a"), ("a3", "a"), ("b1", "b"), ("c1", "c")):
        pool.submit(rec.job(name, session))
    rec.release("a1")
    rec.wait_ended("a2", "a3", "b1", "c1")
    assert rec.started == ["a1", "b1", "c1", "a2", "a3"]     # first come first served: a1 a2 a3 b1 c1


def test_a_jobs_parallel_kernels_run_on_its_own_thread():
    # the pool is the parallel loop: more kernel threads would compete with the other jobs and spin idle
    pool, seen, done = FairPool(workers=1), [], threading.Event()
    before = numba.get_num_threads()
    for cost in (0.0, HEAVY):                                     # a cheap job's thread and a heavy one's
        done.clear()
        pool.submit(Job(lambda: (seen.append(numba.get_num_threads()), done.set()), "a", cost))
        assert done.wait(WAIT)
    assert seen == [1, 1] and numba.get_num_threads() == before    # the caller's threads are its own


def test_a_sessions_jobs_never_run_concurrently():
    pool, rec = FairPool(workers=2), Recorder()
    pool.submit(rec.job("a1", "a", block=True))
    rec.wait_started("a1")
    pool.submit(rec.job("a2", "a"))                           # a worker is free, but a1 still runs
    pool.submit(rec.job("b1", "b"))
    rec.wait_ended("b1")                                      # the free worker took b's job instead
    assert rec.started == ["a1", "b1"]
    rec.release("a1")
    rec.wait_ended("a2")
    assert rec.overlaps == []


def test_a_heavy_sessions_queued_jobs_do_not_starve_a_light_one():
    # both workers busy with heavy runs of two sessions, which queue more: a light change still starts
    pool, rec = FairPool(workers=2), Recorder()
    for s in ("h", "g"):
        pool.submit(rec.job(f"{s}1", s, HEAVY, block=True))
        rec.wait_started(f"{s}1")
        pool.submit(rec.job(f"{s}2", s, HEAVY, block=True))
    pool.submit(rec.job("l1", "l", run_cost(Scenario())))
    rec.wait_ended("l1")                                      # on the thread kept for cheap jobs
    assert rec.started == ["h1", "g1", "l1"]
    pool.submit(rec.job("k1", "k", HEAVY))                    # a third heavy one waits for a worker
    pool.submit(rec.job("l2", "l"))                           # while a second light change starts at once
    rec.wait_ended("l2")
    assert rec.started == ["h1", "g1", "l1", "l2"]
    for name in ("h1", "g1", "h2", "g2"):
        rec.release(name)
    rec.wait_ended("h2", "g2", "k1")


class Closable:
    """What a :class:`Job` asks of its session's post: whether the session was closed."""

    closed = False


def test_a_closed_sessions_waiting_jobs_are_dropped():
    pool, rec, session = FairPool(workers=1), Recorder(), Closable()
    pool.submit(rec.job("b1", "b", block=True))
    rec.wait_started("b1")
    pool.submit(rec.job("a1", "a", post=session))
    pool.submit(rec.job("a2", "a", post=session))
    pool.submit(rec.job("c1", "c"))
    session.closed = True                                     # the student closed the page meanwhile
    rec.release("b1")
    rec.wait_ended("c1")
    assert rec.started == ["b1", "c1"]


class Loop:
    """A session's event loop run by hand: the callbacks handed over, in order; what a SessionPost does."""

    closed = False

    def __init__(self):
        self.callbacks: list = []
        self.posted = threading.Condition()

    def __call__(self, callback) -> None:
        with self.posted:
            self.callbacks.append(callback)
            self.posted.notify_all()

    def run_next(self) -> None:
        """Wait for the next callback handed over, and run it."""
        with self.posted:
            assert self.posted.wait_for(lambda: self.callbacks, WAIT), "nothing was handed over"
            callback = self.callbacks.pop(0)
        callback()


def latest_job(pool, loop: Loop) -> LatestJob:
    jobs = LatestJob(None, pool)
    jobs.doc, jobs._post = "session", loop                   # served: results go through the loop
    return jobs


def test_of_the_requests_made_during_a_job_only_the_latest_runs():
    pool, rec, loop = FairPool(workers=2), Recorder(), Loop()
    jobs, shown = latest_job(pool, loop), []
    first = rec.job("r1", "session", block=True)
    jobs.request(lambda: (first(), lambda: shown.append("r1"))[1])
    rec.wait_started("r1")
    for k in (2, 3, 4):                                       # three changes while r1 computes
        job = rec.job(f"r{k}", "session")
        jobs.request(lambda job=job, k=k: (job(), lambda: shown.append(f"r{k}"))[1])
    assert jobs.busy and jobs.waiting
    rec.release("r1")
    loop.run_next()                                           # r1 is published, then the latest starts
    loop.run_next()
    assert rec.started == ["r1", "r4"] and shown == ["r1", "r4"] and not jobs.busy and not jobs.waiting


def test_a_failing_job_does_not_leave_its_session_stuck():
    pool, loop = FairPool(workers=1), Loop()
    jobs, done = latest_job(pool, loop), threading.Event()

    def broken():
        raise RuntimeError("a bug")
    jobs.request(broken)
    loop.run_next()
    assert not jobs.busy
    jobs.request(lambda: done.set())
    assert done.wait(WAIT)


def test_the_shoot_out_computes_the_first_and_the_latest_of_quick_requests(monkeypatch):
    # three presses while the first comparison computes: the second is never computed, the first not shown
    from panel.io.state import set_curdoc
    from test_app_state import LoopDocument, ManualPool, run_loop

    import app.jobs as jobs_module
    import app.state as state_module
    from app.state import DashboardState
    from app.views.estimators import EstimatorsView

    pool, doc = ManualPool(), LoopDocument()
    monkeypatch.setattr(state_module, "WORKERS", pool)
    monkeypatch.setattr(jobs_module, "WORKERS", pool)
    state = DashboardState(background=True, doc=doc)
    pool.run_next()
    run_loop(doc)
    with set_curdoc(doc):
        view = EstimatorsView(state=state)
    for names in (["kernel"], ["jacobi1"], ["savgol"]):
        view.choice.value = names
        view.compare()
    assert len(pool.jobs) == 1
    pool.run_next()
    run_loop(doc)                                             # the first is stale: dropped; the latest starts
    assert "Compared" not in view.note.object and len(pool.jobs) == 1
    pool.run_next()
    run_loop(doc)
    assert "Compared savgol" in view.note.object and pool.jobs == []
