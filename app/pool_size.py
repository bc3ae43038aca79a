"""How many pages a serving process should keep built ahead: the size its class needed, within a memory budget.

A pure policy (no clock, no server): :func:`target_size` is given the times at which the process was asked for
new pages and says how large the pool of pages built ahead should grow, so that after a burst (a class that
opened the link together) the pool is built towards the size of that burst, and is never larger than the
memory budget allows. The pool asks it when it is quiet enough to build (``app.compat``'s pool: the caller
keeps the arrival times and builds one page at a time towards the answer; it does not drop built pages when
the answer falls, they go to the next students).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

PAGE_MB = 9.0               # a page built ahead holds some 9 MB until a student takes it (docs/design.md)
BURST_WINDOW_S = 60.0       # arrivals this close together count as one burst (the 100 over 60 s)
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
        Memory [MB] the pages built ahead may hold, >= 0.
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
    if not (budget_mb >= 0 and math.isfinite(budget_mb)):
        raise ValueError(f"budget_mb must be a finite number of MB >= 0, got {budget_mb!r}")
    if not (page_mb > 0 and math.isfinite(page_mb)):
        raise ValueError(f"page_mb must be a finite number of MB > 0, got {page_mb!r}")
    if not (isinstance(floor, int) and floor >= 0):
        raise ValueError(f"floor must be a whole number of pages >= 0, got {floor!r}")
    if not horizon_s > 0:
        raise ValueError(f"horizon_s must be > 0 s, got {horizon_s!r}")
    recent = [t for t in arrivals if now - horizon_s <= t <= now]
    return min(max(floor, largest_burst(recent, window_s)), int(budget_mb // page_mb))
