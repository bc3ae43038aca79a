"""Sharing the workers between sessions, and "latest request wins, off the event loop".

:class:`FairPool` serves the sessions round-robin (least recently served first), one job of a
session at a time, cheap and heavy jobs on threads of their own, the heavy ones at a lower OS
priority: the compiled kernels cannot be cut into slices that yield, and round-robin alone leaves a
light change behind heavy runs of seconds; so heavy runs take what CPU the light ones leave.
:class:`LatestJob` is one kind of job of one session (its run, its comparison, its campaign): at most
one in the pool, the latest request waiting runs next, results go to the session on its event loop.
"""
from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any

import numba
from bokeh.document import Document

from .post import SessionPost
from ftc_core import Scenario

log = logging.getLogger(__name__)

LIGHT_COST = 2e7
"""A job up to this cost (samples x window samples) is cheap: ten times the default scenario's run,
a twentieth of the heaviest the page allows."""
HEAVY_NICE = 10
"""The heavy jobs' threads run this much nicer (Linux: a thread's own priority), a tenth of a core's
share against a cheap job's thread."""


def run_cost(scenario: Scenario) -> float:
    """A run's cost estimate: its samples ``T_end / Ts`` times the samples of one estimator window
    ``T_win / Ts``, the two quantities the page's work budget (``app.rules.PAGE_RULES``) limits."""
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
    one (a session's jobs never run concurrently, each waits its turn). Cheap jobs (cost up to
    ``light_cost``) and heavy ones have ``workers`` threads each, so that a cheap job never waits
    for a heavy one; the heavy ones' threads run at :data:`HEAVY_NICE`, on what CPU is left. A job's
    numba kernels run on its thread alone: the pool is the parallel loop.

    Parameters
    ----------
    workers : int
        Jobs of each kind run at once (the machine's cores).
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
        self._threads: list[threading.Thread] = []
        self._last_end = -float("inf")                  # time.monotonic() when the latest job ended

    def submit(self, job: Job) -> None:
        """Queue ``job`` behind its session's earlier ones."""
        with self._cond:
            self._waiting.setdefault(job.session, []).append(job)
            self._turn.setdefault(job.session, 0)
            if not self._threads:                       # started on first use
                self._threads = [threading.Thread(target=self._serve, args=(heavy,), daemon=True,
                                                  name=f"{self._name}-{'heavy' if heavy else 'light'}-{k}")
                                 for heavy in (False, True) for k in range(self.workers)]
                for t in self._threads:
                    t.start()
            self._cond.notify_all()

    def quiet_for(self) -> float:
        """Seconds since the latest job ended or update was made without one (:meth:`updated`); 0 while one
        runs or waits (the sessions' updates)."""
        with self._cond:
            if self._waiting or self._busy:
                return 0.0
            return time.monotonic() - self._last_end

    def updated(self) -> None:
        """A session's update was made now without a job (a run already shared, shown at once): the sessions
        are not quiet (:meth:`quiet_for`), as after a job."""
        with self._cond:
            self._last_end = time.monotonic()

    def _serve(self, heavy: bool) -> None:
        # the pool is the parallel loop: a job's parallel kernels (the region map) run on its own thread;
        # on more, each job's kernels would compete with the other jobs' and the event loop for the cores
        numba.set_num_threads(1)                        # this thread's kernels only
        if heavy and hasattr(os, "setpriority"):
            try:
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), HEAVY_NICE)   # this thread only
            except OSError:                             # not Linux: the same priority as the cheap jobs
                pass
        while True:
            with self._cond:
                while (job := self._pick(heavy)) is None:
                    self._cond.wait()
            try:
                job()
            except Exception:                           # a job's failure is its own; the thread serves on
                log.exception("a job of the worker pool failed")
            finally:
                with self._cond:
                    self._last_end = time.monotonic()
                    self._busy.discard(job.session)
                    if job.session not in self._waiting:
                        self._turn.pop(job.session, None)
                    self._cond.notify_all()

    def _pick(self, heavy: bool) -> Job | None:
        """The next cheap or ``heavy`` job for a free thread of that kind (marked running), or None;
        drops the jobs of closed sessions."""
        for session in [s for s, q in self._waiting.items() if q[0].post is not None and q[0].post.closed]:
            del self._waiting[session]
            if session not in self._busy:
                del self._turn[session]
        ready = [s for s, q in self._waiting.items()
                 if s not in self._busy and (q[0].cost > self.light_cost) == heavy]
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
