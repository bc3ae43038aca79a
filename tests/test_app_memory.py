"""app/memory.py: a full collection follows the end of sessions, once however many end, at most one
per MIN_INTERVAL_S (the clock and the event loop are stand-ins; the collector is the real one)."""
from __future__ import annotations

import gc
import weakref

import pytest

from app import memory


class Loop:
    """An IOLoop that records call_later instead of waiting."""

    def __init__(self):
        self.calls = []

    def call_later(self, delay, callback):
        self.calls.append((delay, callback))

    def fire(self):
        """Run the first scheduled callback when it is due (the clock moves on by its delay)."""
        delay, callback = self.calls.pop(0)
        self.clock[0] += delay
        callback()


@pytest.fixture
def loop(monkeypatch):
    loop, clock = Loop(), [1000.0]
    monkeypatch.setattr(memory.IOLoop, "current", staticmethod(lambda: loop))
    monkeypatch.setattr(memory.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(memory, "_pending", False)
    monkeypatch.setattr(memory, "_last", -float("inf"))
    monkeypatch.setattr(memory, "_ended", -float("inf"))
    loop.clock = clock
    return loop


def test_sessions_ending_together_schedule_one_collection(loop, monkeypatch):
    collected = []
    monkeypatch.setattr(memory.gc, "collect", lambda: collected.append(True) or 0)
    for _ in range(5):
        memory.collect_after_session(None)
    assert [delay for delay, _ in loop.calls] == [memory.DELAY_S]
    loop.fire()
    assert collected == [True]


def test_the_next_collection_waits_for_the_interval(loop, monkeypatch):
    monkeypatch.setattr(memory.gc, "collect", lambda: 0)
    memory.collect_after_session(None)
    loop.fire()                                        # collected at t = 1001 s
    loop.clock[0] += 5.0
    memory.collect_after_session(None)
    (delay, _), = loop.calls
    assert delay == pytest.approx(memory.MIN_INTERVAL_S - 5.0)


def test_a_session_ending_just_before_the_collection_puts_it_off(loop, monkeypatch):
    # a session that ends while a collection waits for its interval: the collection waits DELAY_S
    # more, so that what the late session held is collected too (an idle server never collects again)
    collected = []
    monkeypatch.setattr(memory.gc, "collect", lambda: collected.append(loop.clock[0]) or 0)
    memory.collect_after_session(None)
    loop.fire()                                        # collected at t = 1001 s
    loop.clock[0] += 5.0
    memory.collect_after_session(None)                 # the next one is due at t = 1021 s
    loop.clock[0] += loop.calls[0][0] - 0.2
    memory.collect_after_session(None)                 # another session ends at t = 1020.8 s
    assert len(loop.calls) == 1                        # (no second collection scheduled)
    (delay, release), = loop.calls
    loop.calls.clear()
    loop.clock[0] += 0.2
    release()                                          # due at 1021 s, 0.2 s after that end: put off ...
    assert collected == [1001.0]
    assert loop.calls[0][0] == pytest.approx(memory.DELAY_S - 0.2)
    loop.fire()
    assert collected == [1001.0, pytest.approx(1020.8 + memory.DELAY_S)]   # ... to DELAY_S after that end


def test_a_closed_cycle_is_freed_by_the_release():
    class Page:
        pass

    page = Page()
    page.me = page                                     # a reference cycle, as a session's document and views
    ref = weakref.ref(page)
    gc.disable()
    try:
        del page
        assert ref() is not None                       # only a collection frees a cycle
        memory.release()
        assert ref() is None
    finally:
        gc.enable()


def test_bokeh_takes_it_as_a_session_destroyed_callback():
    """A served page registers it (app/main.py): Bokeh checks the callback's signature."""
    from bokeh.document import Document

    Document().on_session_destroyed(memory.collect_after_session)


@pytest.fixture
def thawed():
    """The collector's frozen objects thawed after the test (a settle freezes the test process's heap)."""
    yield
    gc.unfreeze()


class Page:
    pass


def frozen_cycle() -> weakref.ref:
    """A closed reference cycle (a session's document and views) that was alive, and frozen, as a page
    built ahead is."""
    page = Page()
    page.me = page
    memory.keep_long_lived()
    return weakref.ref(page)


def test_a_collection_while_students_work_skips_what_is_frozen(monkeypatch, thawed):
    monkeypatch.setattr(memory.WORKERS, "quiet_for", lambda: 0.0)       # a student's run in flight
    monkeypatch.setattr(memory, "_ended_since_settle", 1)
    ref = frozen_cycle()
    memory.release()
    assert ref() is not None                           # the pool's pages were not walked: no pause
    monkeypatch.setattr(memory.WORKERS, "quiet_for", lambda: memory.IDLE_S)
    memory.release()                                   # the students idle: the whole heap, once
    assert ref() is None and gc.get_freeze_count() > 0 and memory._ended_since_settle == 0


def test_sessions_ended_while_students_work_are_collected_after_settle_after(loop, monkeypatch, thawed):
    monkeypatch.setattr(memory.WORKERS, "quiet_for", lambda: 0.0)
    monkeypatch.setattr(memory, "_ended_since_settle", 0)
    ref = frozen_cycle()
    for _ in range(memory.SETTLE_AFTER):               # they end apart, each collection as late as allowed
        memory.collect_after_session(None)
        assert ref() is not None
        loop.fire()
    assert ref() is None and memory._ended_since_settle == 0

