"""Sharing the workers between sessions, and "latest request wins, off the event loop".

:class:`FairPool` serves the sessions round-robin (least recently served first), one job of a
session at a time, and keeps one thread for cheap jobs while heavy ones run: the compiled kernels
cannot be cut into slices, and round-robin alone still leaves a light change behind a heavy run of
seconds, so a spare thread is what keeps an ordinary student's update within a fraction of a second.
:class:`LatestJob` is one kind of job of one session (its run, its comparison, its campaign): at most
one in the pool, the latest request waiting runs next, results go to the session on its event loop.
"""
from __future__ import annotations

import logging
import os
import threading
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any

from bokeh.document import Document

from app.post import SessionPost
from ftc_core import Scenario

log = logging.getLogger(__name__)

LIGHT_COST = 2e7
"""A job up to this cost (samples x window samples) is cheap: ten times the default scenario's run,
a twentieth of the heaviest the page allows."""


def run_cost(scenario: Scenario) -> float:
    """A run's cost estimate: its samples ``T_end / Ts`` times the samples of one estimator window
    ``T_win / Ts``, the two quantities the page's work budget (``check_budget``) limits."""
    return (scenario.T_end / scenario.Ts) * (scenario.T_win / scenario.Ts)


@dataclass(eq=False)
class Job:
    """``fn`` to run for ``session`` (any hashable key) at ``cost``; dropped unstarted once ``post``'s
    session is closed."""

    fn: Callable[[], Any]
    session: Hashable
    cost: float = 0.0
    post: SessionPost | None = None

    def __call__(self) -> None:
        self.fn()


class FairPool:
    """Worker threads shared by every session, served fairly.

    A free thread takes the waiting job of the least recently served session that is not running
    one (a session's jobs never run concurrently, each waits its turn); at most ``workers`` jobs run
    at once, except that a cheap job (cost up to ``light_cost``) also starts on one spare thread while
    a heavy one runs.

    Parameters
    ----------
    workers : int
        Jobs run at once (the machine's cores).
    light_cost : float
        The cost up to which a job is cheap.
    """

    def __init__(self, workers: int, light_cost: float = LIGHT_COST, name: str = "ftc-compute"):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers, self.light_cost, self._name = workers, light_cost, name
        self._cond = threading.Condition()
        self._waiting: dict[Hashable, list[Job]] = {}   # by session, in arrival order
        self._turn: dict[Hashable, int] = {}            # when each waiting or running session was last served
        self._ticks = 0
        self._busy: set[Hashable] = set()               # sessions with a job running
        self._heavy = 0                                 # heavy jobs running
        self._threads: list[threading.Thread] = []

    def submit(self, job: Job) -> None:
        """Queue ``job`` behind its session's earlier ones."""
        with self._cond:
            self._waiting.setdefault(job.session, []).append(job)
            self._turn.setdefault(job.session, 0)
            if not self._threads:                       # started on first use
                self._threads = [threading.Thread(target=self._serve, name=f"{self._name}-{k}", daemon=True)
                                 for k in range(self.workers + 1)]
                for t in self._threads:
                    t.start()
            self._cond.notify_all()

    def _serve(self) -> None:
        while True:
            with self._cond:
                while (job := self._pick()) is None:
                    self._cond.wait()
            try:
                job()
            except Exception:                           # a job's failure is its own; the thread serves on
                log.exception("a job of the worker pool failed")
            finally:
                with self._cond:
                    self._busy.discard(job.session)
                    self._heavy -= job.cost > self.light_cost
                    if job.session not in self._waiting:
                        self._turn.pop(job.session, None)
                    self._cond.notify_all()

    def _pick(self) -> Job | None:
        """The next job to start (marked running), or None; drops the jobs of closed sessions."""
        for session in [s for s, q in self._waiting.items() if q[0].post is not None and q[0].post.closed]:
            del self._waiting[session]
            if session not in self._busy:
                del self._turn[session]
        running = len(self._busy)
        ready = [s for s, q in self._waiting.items() if s not in self._busy and (
            running < self.workers
            or (q[0].cost <= self.light_cost and self._heavy and running <= self.workers))]
        if not ready:
            return None
        session = min(ready, key=self._turn.__getitem__)   # the first of the least recently served
        queue = self._waiting[session]
        job = queue.pop(0)
        if not queue:
            del self._waiting[session]
        self._ticks += 1
        self._turn[session] = self._ticks
        self._busy.add(session)
        self._heavy += job.cost > self.light_cost
        return job


class OwnThread:
    """A pool that gives every job a thread of its own: for jobs that mostly wait (a campaign waits on
    its worker processes) and would otherwise hold a compute thread."""

    def __init__(self, name: str):
        self._name = name

    def submit(self, job: Job) -> None:
        """Start ``job`` now in a new daemon thread."""
        threading.Thread(target=job, name=self._name, daemon=True).start()


WORKERS = FairPool(os.cpu_count() or 2)
"""Runs the sessions' computations off the server's event loop (the compiled kernels release the GIL)."""


class LatestJob:
    """One kind of job of one session: the latest request wins, off the event loop.

    :meth:`request` asks for ``work()``, run in ``pool`` (the session's key: its document). While a
    job runs, requests wait; only the latest of them runs next, the others never start. ``work``
    returns the callback that publishes its result (or None); it runs on the session's event loop,
    after which the next request starts. :meth:`send` hands a callback over from ``work`` meanwhile.
    Without a document (a test, a notebook), ``work`` runs at once in the caller's thread.

    Parameters
    ----------
    doc : bokeh.document.Document or None
        The session's document; create the helper on its event loop, as the page is built.
    pool : FairPool, optional
        Where the jobs run (:data:`WORKERS` by default).
    ready : bool
        Whether requests may start yet (see :meth:`open`).
    started : callable, optional
        Called on the event loop as each job is handed to the pool.
    """

    def __init__(self, doc: Document | None, pool=None, ready: bool = True,
                 started: Callable[[], None] | None = None):
        self.doc = doc
        self.pool = pool if pool is not None else WORKERS
        self.ready = ready
        self.busy = False                                 # a job of this kind is in the pool
        self._post = SessionPost(doc) if doc is not None else None
        self._wanted: tuple[Callable[[], Callable[[], None] | None], float] | None = None
        self._started = started

    @property
    def waiting(self) -> bool:
        """A request waits to start."""
        return self._wanted is not None

    def request(self, work: Callable[[], Callable[[], None] | None], cost: float = 0.0) -> None:
        """Ask for ``work`` at ``cost`` (see :func:`run_cost`); it replaces any request still waiting."""
        if self._post is None:
            publish = work()
            if publish is not None:
                publish()
            return
        self._wanted = (work, cost)
        self._start()

    def send(self, callback: Callable[[], None]) -> None:
        """Run ``callback`` on the session's event loop (from any thread); at once without a document."""
        if self._post is None:
            callback()
        else:
            self._post(callback)

    def open(self) -> None:
        """Let requests start (the browser has rendered the page): the waiting one starts now."""
        self.ready = True
        self._start()

    def take(self) -> bool:
        """Withdraw the waiting request (the caller computes it itself); True if there was one."""
        waiting, self._wanted = self._wanted is not None, None
        return waiting

    def _start(self) -> None:
        if self.busy or not self.ready or self._wanted is None:
            return
        (work, cost), self._wanted = self._wanted, None
        self.busy = True
        if self._started is not None:
            self._started()
        self.pool.submit(Job(lambda: self._run(work), self.doc, cost, self._post))

    def _run(self, work: Callable[[], Callable[[], None] | None]) -> None:
        """In the pool: run ``work``, then hand its publication over to the event loop."""
        try:
            publish = work()
        except Exception:                                 # never a session stuck on a failed job
            log.exception("a job of the session failed")
            publish = None
        self._post(lambda: self._finished(publish))

    def _finished(self, publish: Callable[[], None] | None) -> None:
        self.busy = False
        try:
            if publish is not None:
                publish()
        finally:
            self._start()
