"""A lecture's run, computed once per process before its followers are told (another process's change).

On the lecturer's own process the lecturer's page computes the run while its followers are told, and most
of them find it shared (:meth:`app.state.DashboardState.at_once_if_shared`). On another process (``--procs``
> 1, the lecture in Redis) every follower is told at once of a run nobody there has computed, so each went
through the worker pool and drew its busy marks first: some 50 ms of the server a page, twice the lecturer's
process's. :func:`share_run` computes it in the broker's thread (:class:`app.lecture.redis_store.RedisStore`'s
``prepare``), through the same checks and the same shared results (:data:`app.compute.SHARED`) as a follower,
before the followers are told; each then shows it in its own change's patch.
"""
from __future__ import annotations

import logging

from ..state import DashboardState
from .lesson import link_values
from .store import Lecture

log = logging.getLogger(__name__)


def share_run(lecture: Lecture) -> None:
    """Compute the run of ``lecture``'s link in this thread, as a follower's page would (kept in
    :data:`app.compute.SHARED`); nothing for a lecture without a link, or a link the page refuses."""
    if not lecture.live or not lecture.link:
        return
    try:
        values = link_values(lecture.link)
    except ValueError as refused:                 # the followers' pages say why; nothing to share
        log.info("the lecture's link is not shared ahead: %s", refused)
        return
    auto = bool(values.pop("auto_replan", False))
    DashboardState(auto_replan=auto).load(values)  # in the caller's thread (not served): SHARED keeps it
