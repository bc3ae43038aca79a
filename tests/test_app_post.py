"""app.post: a worker thread's result reaches its session through the event loop only."""
import contextlib
import threading
import weakref

import bokeh.io.doc
import pytest
from panel.io.state import set_curdoc, state as panel_state
from bokeh.document import Document
from bokeh.server.contexts import BokehSessionContext
from tornado.ioloop import IOLoop

from app.post import SessionPost


@pytest.fixture
def curdoc_threads(monkeypatch):
    """The threads in which Bokeh put a document on its process-wide ``curdoc`` stack."""
    threads = []
    original = bokeh.io.doc.patch_curdoc

    @contextlib.contextmanager
    def recording(doc):
        threads.append(threading.current_thread())
        with original(doc):
            yield

    monkeypatch.setattr(bokeh.io.doc, "patch_curdoc", recording)
    return threads


def served_document() -> Document:
    """A document with a session context, as Bokeh's server gives each page."""
    doc = Document()
    context = BokehSessionContext("a-session", None, doc)
    doc._session_context = weakref.ref(context)
    doc.context_alive = context             # the document holds it only weakly
    doc.receiver = lambda event: None       # stands in for the session, which listens to the document
    doc.on_change(doc.receiver)
    return doc


def hand_over(doc: Document, callback, close_first: bool = False) -> threading.Thread:
    """Serve ``doc`` from an event loop in a thread of its own; call the session's post with
    ``callback`` from a worker thread (the session closed first, if asked), let the loop run what
    the worker handed it, and return the loop's thread."""
    loop = IOLoop(make_current=False)
    loop_thread = threading.Thread(target=loop.start, name="event-loop")
    loop_thread.start()
    post = SessionPost(doc, loop=loop)                       # made with the page
    if close_first:                                          # as the server closes a session
        doc.destroy(doc.receiver)
    worker = threading.Thread(target=post, args=(callback,), name="worker")
    worker.start()
    worker.join(5)
    handed = threading.Event()
    loop.add_callback(handed.set)                            # runs after the worker's hand-over
    handed.wait(5)
    loop.add_callback(loop.stop)
    loop_thread.join(5)
    loop.close()
    return loop_thread


def test_a_worker_never_puts_its_document_on_bokehs_curdoc_stack(curdoc_threads):
    # another session's callback running on the loop meanwhile would take that document for its own
    doc, ran = served_document(), []
    loop_thread = hand_over(doc, lambda: ran.append(True))
    assert len(doc.session_callbacks) == 1
    assert curdoc_threads and {t.name for t in curdoc_threads} == {loop_thread.name}
    doc.session_callbacks[0].callback()     # what the session runs on its next tick
    assert ran == [True]


def test_a_result_for_a_closed_session_is_dropped(caplog):
    doc = served_document()
    hand_over(doc, lambda: None, close_first=True)           # the student closed the page meanwhile
    assert doc.session_callbacks == []
    assert not [r for r in caplog.records if r.levelname == "ERROR"]     # nothing raised on the loop


def test_an_unserved_document_gets_its_callback_at_once():
    doc = Document()
    SessionPost(doc)(lambda: None)          # a test or a notebook: no event loop to cross to
    assert len(doc.session_callbacks) == 1


def test_a_post_from_another_pages_callback_does_not_carry_that_page_as_panels_curdoc():
    # asyncio runs a callback in a copy of the context it was added in, and Panel's current document is
    # a context variable: a lecturer's change announced from the lecturer's callback would run each
    # follower's update as the lecturer's page, and Panel would defer every change of the follower's
    # models to a message of its own
    doc, lecturers = served_document(), served_document()
    seen, done = [], threading.Event()

    def noted(callback):                    # the context Bokeh will schedule the session's callback in
        seen.append(panel_state.curdoc)
        done.set()

    doc.add_next_tick_callback = noted
    loop = IOLoop(make_current=False)
    loop_thread = threading.Thread(target=loop.start, name="event-loop")
    loop_thread.start()
    post = SessionPost(doc, loop=loop)

    def lecturers_callback():
        with set_curdoc(lecturers):
            post(lambda: None)

    loop.add_callback(lecturers_callback)
    done.wait(5)
    loop.add_callback(loop.stop)
    loop_thread.join(5)
    loop.close()
    assert len(seen) == 1 and seen[0] is not lecturers
