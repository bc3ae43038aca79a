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


@pytest.fixture
def loop(monkeypatch):
    loop, clock = Loop(), [1000.0]
    monkeypatch.setattr(memory.IOLoop, "current", staticmethod(lambda: loop))
    monkeypatch.setattr(memory.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(memory, "_pending", False)
    monkeypatch.setattr(memory, "_last", -float("inf"))
    loop.clock = clock
    return loop


def test_sessions_ending_together_schedule_one_collection(loop, monkeypatch):
    collected = []
    monkeypatch.setattr(memory.gc, "collect", lambda: collected.append(True) or 0)
    for _ in range(5):
        memory.collect_after_session(None)
    assert [delay for delay, _ in loop.calls] == [memory.DELAY_S]
    loop.calls[0][1]()
    assert collected == [True]


def test_the_next_collection_waits_for_the_interval(loop, monkeypatch):
    monkeypatch.setattr(memory.gc, "collect", lambda: 0)
    memory.collect_after_session(None)
    loop.calls.pop()[1]()                              # collected at t = 1000 s
    loop.clock[0] += 5.0
    memory.collect_after_session(None)
    (delay, _), = loop.calls
    assert delay == pytest.approx(memory.MIN_INTERVAL_S - 5.0)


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
