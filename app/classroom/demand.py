"""How many pages a serving process keeps built ahead: the size its class needed, within a memory budget.

:func:`target_size` is a pure policy (no clock, no server): given the times at which the process was asked
for new pages, it says how large the pool of pages built ahead should grow, so that during and after a burst
(a class opening the link together) the pool is built towards the size of that burst, never beyond what the
memory budget holds. :class:`Demand` keeps those times for the pool (:mod:`app.classroom.pool`), which builds
one page at a time towards the answer and never drops a built page when the answer falls (it goes to the
next student).
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

PAGE_MB = 12.0              # a page built ahead holds some 9-13 MB until a student takes it (docs/journal.md)
BURST_WINDOW_S = 60.0       # arrivals this close together count as one burst (issue 32's hall: 100 over 60 s)
HORIZON_S = 4 * 3600.0      # bursts older than this are forgotten (the next lecture may be smaller)


def largest_burst(arrivals: Sequence[float], window_s: float = BURST_WINDOW_S) -> int:
    """The most arrivals within any ``window_s`` seconds (a half-open window ``[t, t + window_s)``).

    Parameters
    ----------
    arrivals : sequence of float
        Times [s] at which a new page was asked for, in any order.
    window_s : float
        The burst's length [s], > 0.
    """
    if not window_s > 0:
        raise ValueError(f"window_s must be > 0 s, got {window_s!r}")
    times = sorted(arrivals)
    most, first = 0, 0
    for last, t in enumerate(times):
        while t - times[first] >= window_s:
            first += 1
        most = max(most, last - first + 1)
    return most


def target_size(arrivals: Sequence[float], now: float, budget_mb: float, floor: int = 0,
                page_mb: float = PAGE_MB, window_s: float = BURST_WINDOW_S, horizon_s: float = HORIZON_S) -> int:
    """The number of pages to keep built ahead: the largest burst of the last ``horizon_s`` seconds
    (:func:`largest_burst`), at least ``floor``, at most what ``budget_mb`` holds.

    Parameters
    ----------
    arrivals : sequence of float
        Times [s] (the caller's monotonic clock) at which this process was asked for a new page.
    now : float
        The time [s] on the same clock.
    budget_mb : float
        Memory [MB] the pages built ahead may hold, >= 0 (``math.inf``: no limit).
    floor : int
        The size to keep whatever the demand (``--pool``), >= 0; the budget still caps it.
    page_mb : float
        Memory [MB] of one page built ahead, > 0.
    window_s, horizon_s : float
        The burst's length and how long a burst is remembered [s], > 0.

    Returns
    -------
    int
        The target size, ``0 <= size <= budget_mb // page_mb``.
    """
    if not budget_mb >= 0:
        raise ValueError(f"budget_mb must be a number of MB >= 0, got {budget_mb!r}")
    if not (page_mb > 0 and math.isfinite(page_mb)):
        raise ValueError(f"page_mb must be a finite number of MB > 0, got {page_mb!r}")
    if not (isinstance(floor, int) and floor >= 0):
        raise ValueError(f"floor must be a whole number of pages >= 0, got {floor!r}")
    if not horizon_s > 0:
        raise ValueError(f"horizon_s must be > 0 s, got {horizon_s!r}")
    recent = [t for t in arrivals if now - horizon_s <= t <= now]
    wanted = max(floor, largest_burst(recent, window_s))
    return wanted if math.isinf(budget_mb) else min(wanted, int(budget_mb // page_mb))


class Demand:
    """The times [s, monotonic] of a process's page requests of the last ``horizon_s`` seconds, and the
    pool's size they ask for (:func:`target_size`) within ``budget_mb`` MB (``math.inf``: no limit)."""

    def __init__(self, budget_mb: float = math.inf, horizon_s: float = HORIZON_S) -> None:
        target_size([], 0.0, budget_mb, horizon_s=horizon_s)        # the settings checked once, by name
        self.budget_mb, self.horizon_s = budget_mb, horizon_s
        self.times: deque[float] = deque()

    def arrived(self, now: float) -> None:
        """A student asked for a page at ``now``; times older than the horizon are forgotten."""
        self.times.append(now)
        while self.times and self.times[0] < now - self.horizon_s:
            self.times.popleft()

    @property
    def latest(self) -> float:
        """The time [s] of the latest page request (``-inf``: none yet)."""
        return self.times[-1] if self.times else -math.inf

    def covers(self, now: float, pooled: int) -> bool:
        """Whether ``pooled`` pages built ahead cover the rest of a class as large as the largest one before
        the students arriving now (those of the last :data:`BURST_WINDOW_S`): False if none came before (the
        floor is a guess) or if this class is as large already (it may be larger)."""
        recent = sum(t > now - BURST_WINDOW_S for t in self.times)
        seen = largest_burst([t for t in self.times if t <= now - BURST_WINDOW_S])
        return recent < seen <= recent + pooled

    def target(self, now: float, floor: int = 0) -> int:
        """The pages to keep built ahead at ``now``, at least ``floor`` (``--pool``) within the budget."""
        return target_size(self.times, now, self.budget_mb, floor, horizon_s=self.horizon_s)
