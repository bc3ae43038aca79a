"""A lecture's run computed once per process before its followers are told (app/lecture/shared_run.py), and
the broker's thread doing it before this process's pages hear of another process's change (``prepare``)."""
import threading
import uuid

import pytest

import app.compute as compute_module
import app.state as state_module
from app.dashboard import Dashboard
from app.lecture.redis_store import RedisStore
from app.lecture.shared_run import share_run
from app.lecture.store import Lecture
from app.state import DashboardState
from brokers import running_redis
from test_app_state import LoopDocument, ManualPool, run_loop

WAIT = 10.0     # s: bound of every wait for another process's news (loopback)


@pytest.fixture
def follower(monkeypatch):
    """A served follower's page (a background state on a bare document, a manual worker pool), its first run
    shown, nothing shared from another test."""
    compute_module.SHARED.clear()
    pool = ManualPool()
    monkeypatch.setattr(state_module, "WORKERS", pool)
    doc = LoopDocument()
    dashboard = Dashboard(state=DashboardState(background=True, doc=doc))
    pool.run_next()
    run_loop(doc, timeouts=True)
    assert not pool.jobs
    return dashboard, pool


def test_a_run_shared_ahead_is_shown_by_a_follower_without_a_job(follower):
    dashboard, pool = follower
    dashboard.go_to("?fa1=0.2")                           # nobody computed it: the follower's own job
    assert len(pool.jobs) == 1
    pool.run_next()
    run_loop(dashboard.state._doc, timeouts=True)
    link = "?fa1=0.15&Tf=7&replan=true"
    share_run(Lecture(lecturer="the lecturer", link=link))
    dashboard.go_to(link)                                 # as a follower's page goes (app.lecture.page)
    result = dashboard.state.result
    assert not pool.jobs and result.values["fa1"] == 0.15 and result.values["Tf"] == 7.0
    assert result.values["replan"] and result.complete    # the replanned run, its regions too


@pytest.mark.parametrize("lecture", [Lecture(link="?fa1=0.15"),                     # no lecture live
                                     Lecture(lecturer="l", link=""),                 # no link yet
                                     Lecture(lecturer="l", link="?fa1=70")],         # refused by the page
                         ids=["not-live", "no-link", "refused"])
def test_nothing_is_computed_for_a_lecture_without_a_run_to_share(lecture):
    before = compute_module.SHARED.computed
    share_run(lecture)
    assert compute_module.SHARED.computed == before


def test_another_process_change_is_prepared_before_this_process_pages_are_told(tmp_path):
    with running_redis(tmp_path) as broker:
        prefix, order, told = f"test:{uuid.uuid4().hex}", [], threading.Event()
        lecturer = RedisStore(broker.url, prefix=prefix)
        other = RedisStore(broker.url, prefix=prefix,
                           prepare=lambda lecture: order.append(("prepared", lecture.link)))
        other.subscribe(lambda lecture: (order.append(("told", lecture.link)), told.set()))
        try:
            lecturer.change(lecturer="l", link="?Tf=8")
            assert told.wait(WAIT)
            assert order == [("prepared", "?Tf=8"), ("told", "?Tf=8")]
            other.change(link="?Tf=9")                    # its own change: told, not prepared (its page computes it)
            assert order[-1] == ("told", "?Tf=9") and ("prepared", "?Tf=9") not in order
        finally:
            lecturer.close()
            other.close()
