"""The lecture on one page: its role, following, polls and votes, the lesson's steps.

:class:`LecturePage` is made with each page of a server that has a lecturer's key (app/main.py) and
costs nothing until its browser has loaded the page: then its role is decided, from the browser the
session is bound to (:func:`app.compat.session_user`, which a page built ahead gets when it is handed
out) against the store's lecturer, and decided again with every new :class:`~app.lecture.store.Lecture`
the store announces (handed to this session's event loop, :class:`app.post.SessionPost`).

* Without a live lecture the page is as always (its lecture slot is empty).
* A **student's** page follows the lecturer by default: each new link of the lecture is shown through
  :meth:`app.dashboard.Dashboard.go_to` (sliders, plots and URL follow), in place of the page's
  history entry (``Dashboard.follows_lecture``), so that back never steps through the lecturer's
  scenarios. A change the student makes (a slider, a preset, a click, back or forward) means exploring
  alone, each in an entry of its own; the switch follows again, jumping to the lecturer's current
  scenario (one new entry, the lecture's). It votes (one vote per browser, changeable while the poll is open).
* The **lecturer's** page publishes its scenario's link after each change, opens, closes and reveals
  polls (the closed poll is written to the record before its new state is published) and steps
  through the lesson; it counts the students connected and following, and the votes, every
  :data:`COUNT_PERIOD_MS`.

Every press is checked here, on the server, when it comes: a lecturer's action against the store's
lecturer at that moment (:func:`app.lecture.roles.is_lecturer`), never the role the page was drawn
with; a vote is this browser's, for the poll open now, among its question's answers. A student's
page holds none of the lecturer's widgets.

While a poll is open or closed (not yet revealed), a page whose scenario (or shown result) is the
poll's hides its answer (``DashboardState.hidden``: the question).

While the lecture's broker cannot be reached (``store.connected`` is False; the store tells its
subscribers when it goes and when it is back) the page works alone and says so in its lecture part
(``.ftc-lecture[data-away]``); an action that needs the broker is not done (:func:`alone_when_away`).
"""
from __future__ import annotations

import dataclasses
import functools
import io
import logging
import time
import uuid
from collections.abc import Callable
from functools import partial
from pathlib import Path

import panel as pn

from ..compat import session_user
from ..compute import Result
from ..post import SessionPost
from ..views.lecture import LECTURE_CSS, away_html, lecturer_html, student_html
from ..widgets import ActionHTML
from .lesson import Lesson
from .qr import qr_svg
from .questions import QUESTIONS
from .record import PollRecord
from .roles import is_lecturer
from .store import Lecture, LectureStore, Poll, StoreUnavailable

log = logging.getLogger(__name__)

COUNT_PERIOD_MS = 1000      # the lecturer's counts of students, followers and votes are this fresh
SHOWN_UNTIL_REVEALED = ("open", "closed")


def alone_when_away(method: Callable) -> Callable:
    """``method`` of a :class:`LecturePage`, not done while the lecture's broker cannot be reached
    (:class:`~app.lecture.store.StoreUnavailable`): the page is drawn again, saying it works alone."""
    @functools.wraps(method)
    def run(self, *args, **kwargs):
        try:
            return method(self, *args, **kwargs)
        except StoreUnavailable as away:
            log.info("%s not done: %s", method.__name__, away)
            self._draw()
    return run


def right_answer(question: str, result: Result) -> str | None:
    """The answer to ``question`` that ``result`` gives: its fault class as the page words it (None
    without one: no fault, an infeasible plan) or its run's verdict."""
    if question == "run":
        return result.outcome.verdict
    c = result.classification
    return c.fault_class if c.plan_feasible and c.fault_class in QUESTIONS["class"] else None


class LecturePage:
    """The lecture's controller of one page (see the module's docstring).

    Parameters
    ----------
    dashboard : app.dashboard.Dashboard
        The page.
    store : LectureStore
        The lecture's shared state.
    lesson : Lesson or None
        The server's lesson.
    record : callable
        Gives the poll record (made when the first poll closes).
    students_url : str or None
        The link students open (its QR code is on the lecturer's page); None: this page's host's.
    """

    def __init__(self, dashboard, store: LectureStore, lesson: Lesson | None, record: Callable[[], PollRecord],
                 students_url: str | None = None):
        self.dashboard, self.state, self.store = dashboard, dashboard.state, store
        self.lesson, self._record, self.students_url = lesson, record, students_url
        self.slot = pn.Column(sizing_mode="stretch_width", margin=0, name="lecture_slot")
        self.view: ActionHTML | None = None
        self.role: str | None = None          # None (no lecture, or not loaded), "student" or "lecturer"
        self.following = True
        self.lecture = Lecture()
        self.message = ""                     # why the lecturer's latest action was refused
        self.chosen: dict[str, str] = {}      # poll id -> this browser's vote
        self.user: str | None = None
        self.page = ""
        self._applying = False                # the page is being moved to the lecture's link
        self._publish_due = False
        self._counted = None
        self._periodic = None
        self._qr = ""
        self._unsubscribe: Callable[[], None] | None = None
        pn.state.onload(self._load)

    # -- the page's life ------------------------------------------------------------------------
    def _load(self) -> None:
        """The browser has loaded the page: whose it is is known now; follow the store from here on."""
        doc = pn.state.curdoc
        self.user = session_user(doc)
        if self.user is None or doc is None or doc.session_context is None:
            return                            # a page bound to no browser takes no part in a lecture
        self.page = doc.session_context.id
        self._doc, self._post = doc, SessionPost(doc)
        if self.students_url is None:
            host = doc.session_context.request.headers.get("Host", "localhost")
            self.students_url = f"http://{host}/main"
        names = [p for p in self.state.scenario.param if p != "name"]
        self.state.scenario.param.watch(self._changed, names)
        self.state.param.watch(self._changed, "auto_replan")
        self.state.param.watch(lambda _e: self._hide(), "result")
        self._unsubscribe = self.store.subscribe(self._told)
        doc.on_session_destroyed(self._destroyed)
        self._show(self.store.snapshot())

    def _told(self, lecture: Lecture) -> None:
        """The store's announcement (from any thread): shown on this session's event loop."""
        self._post(partial(self._show, lecture))

    def _destroyed(self, _context) -> None:
        if self._unsubscribe is not None:
            self._unsubscribe()
        self._stop_counting()
        self.store.gone(self.page)

    # -- showing the lecture ------------------------------------------------------------------------
    @alone_when_away
    def _show(self, lecture: Lecture) -> None:
        """Show ``lecture`` (older snapshots, arriving late, are skipped)."""
        if lecture.version < self.lecture.version:
            return
        self.lecture = lecture
        role = None if not lecture.live else "lecturer" if lecture.lecturer == self.user else "student"
        if role != self.role:
            self._become(role, lecture)
        elif role == "student" and self.following:
            self._go(lecture.link)
        self._hide()
        self._draw()

    def _become(self, role: str | None, lecture: Lecture) -> None:
        """This page's role is now ``role``: its part of the lecture is built (or removed)."""
        if self.role == "student":
            self.store.gone(self.page)
        self._stop_counting()
        self.role = role
        self.dashboard.follows_lecture = role == "student"      # its history: one entry for the lecture
        if role is None:
            self.view, self.slot.objects = None, []
            return
        self.view = ActionHTML(on_action=self._pressed, stylesheets=[LECTURE_CSS], sizing_mode="stretch_width",
                               margin=(5, 10), css_classes=["ftc-lecture-view"])
        objects = [self.view]
        if role == "lecturer":
            self._qr = qr_svg(self.students_url)
            objects.append(pn.widgets.FileDownload(callback=self._csv, filename="lecture_polls.csv",
                                                   label="Download the closed polls (CSV)", color="default",
                                                   sizing_mode="stretch_width", margin=(2, 10)))
            self._periodic = pn.state.add_periodic_callback(self._count, COUNT_PERIOD_MS)
            if self.dashboard.asked or (lecture.step is None and not lecture.link and self.lesson is None):
                self._publish()               # the lecture goes to the link the lecturer opened
            elif lecture.step is None and self.lesson is not None:
                self._go_step(0)
            else:
                self._go(lecture.link)        # the lecturer's other page, or the same one reloaded
        else:
            self.following = True
            self.store.here(self.page, True)
            self._go(lecture.link)
        self.slot.objects = objects

    def _go(self, link: str) -> None:
        """Show the scenario of ``link`` here, unless it is shown already."""
        if self.dashboard.shows_link(link):
            return
        self._applying = True
        try:
            self.dashboard.go_to(link)
        finally:
            self._applying = False

    def _hide(self) -> None:
        """Hide the answer while the poll is not revealed, if this page shows the poll's scenario."""
        poll, result = self.lecture.poll, self.state.result
        hidden = ""
        if self.role is not None and poll is not None and poll.state in SHOWN_UNTIL_REVEALED:
            shown = {self.dashboard.link()} | ({self.dashboard.link(result.values)} if result is not None else set())
            if poll.link in shown:
                hidden = poll.question
        if self.state.hidden != hidden:
            self.state.hidden = hidden

    def _draw(self) -> None:
        """Draw this page's part of the lecture (sent only if it changed)."""
        if self.view is None:
            return
        try:
            text = self._html() if self.store.connected else away_html(self.role)
        except StoreUnavailable:
            text = away_html(self.role)
        if text != self.view.html:
            self.view.html = text

    def _html(self) -> str:
        """This page's part of the lecture, as the store has it now."""
        lecture, poll = self.lecture, self.lecture.poll
        tally = (self.store.tally(poll.id) if poll is not None and (self.role == "lecturer" or poll.state == "revealed")
                 else None)
        if self.role == "student":
            return student_html(lecture, self.following, tally, self.chosen.get(poll.id) if poll else None)
        presence = self.store.presence()
        self._counted = (presence, tally)
        return lecturer_html(lecture, presence, tally, self.lesson, self._qr, self.students_url, self.message)

    @alone_when_away
    def _count(self) -> None:
        """The lecturer's counts: drawn again when students came, left, (un)followed or voted."""
        poll = self.lecture.poll
        counted = (self.store.presence(), self.store.tally(poll.id) if poll is not None else None)
        if counted != self._counted:
            self._draw()

    def _stop_counting(self) -> None:
        if self._periodic is not None:
            self._periodic.stop()
            self._periodic = None

    # -- the page's own changes -----------------------------------------------------------------------
    def _changed(self, *_events) -> None:
        """The page's scenario changed: the lecturer's is published; a follower's own change means
        exploring alone (the lecture's link, being shown, is neither)."""
        if self._applying:
            return
        if self.role == "lecturer" and not self._publish_due:
            self._publish_due = True
            self._doc.add_next_tick_callback(self._publish)     # once for a batch of parameters
        elif self.role == "student" and self.following:
            self._set_following(False)
        self._hide()

    @alone_when_away
    def _publish(self) -> None:
        """The lecturer's scenario becomes the lecture's (its link)."""
        self._publish_due = False
        if self._may_lead() and (link := self.dashboard.link()) != self.store.snapshot().link:
            self.store.change(link=link)

    def _may_lead(self) -> bool:
        """Whether this page's browser is the lecturer's now (asked of the store at each action)."""
        return self.user is not None and is_lecturer(self.user)

    # -- presses -------------------------------------------------------------------------------------
    @alone_when_away
    def _pressed(self, action: str, value: str) -> None:
        """A press in this page's part of the lecture (or a message claiming one): checked, then done."""
        student = {"follow": self._follow, "vote": self._vote}
        lecturer = {"open": self._open, "close": self._close, "reveal": self._reveal, "step": self._step,
                    "end": self._end}
        if action in student and self.role == "student":
            student[action](value)
        elif action in lecturer and self._may_lead():
            lecturer[action](value)
            self._draw()
        else:
            log.warning("a page's %r (%r) was refused: not this page's to do", action, value)

    def _set_following(self, following: bool) -> None:
        self.following = following
        self.dashboard.follows_lecture = following
        self.store.here(self.page, following)
        self._draw()

    def _follow(self, value: str) -> None:
        """The student's switch: follow again (jumping to the lecturer's scenario) or explore alone."""
        self._set_following(value == "true")
        if self.following:
            self._go(self.store.snapshot().link)
        self._hide()

    def _vote(self, answer: str) -> None:
        """This browser's vote for the open poll (a vote again replaces it)."""
        poll = self.store.snapshot().poll
        if poll is None or poll.state != "open" or answer not in QUESTIONS[poll.question]:
            log.warning("a vote %r was refused: no open poll has that answer", answer)
            return
        self.store.vote(poll.id, self.user, answer)
        self.chosen[poll.id] = answer
        self._draw()

    def _open(self, question: str) -> None:
        """Put ``question`` to the class, on the scenario shown (its run complete)."""
        lecture, result = self.store.snapshot(), self.state.result
        if question not in QUESTIONS:
            return
        if lecture.poll is not None and lecture.poll.state in SHOWN_UNTIL_REVEALED:
            self.message = "Reveal the poll before asking another question."
            return
        if result is None or not result.complete or result.values != self.state.scenario.values():
            self.message = "Wait until this scenario's run and regions are drawn, then ask."
            return
        answer = right_answer(question, result)
        if answer is None:
            self.message = ("This scenario has no fault class to ask about (no fault detected, or the plan is "
                            "infeasible): put a fault in first.")
            return
        self.message = ""
        self.store.change(poll=Poll(id=uuid.uuid4().hex, question=question, state="open", link=self.dashboard.link(),
                                    answer=answer, step=lecture.step, opened_at=time.time()))

    def _written(self, poll: Poll) -> bool:
        """Write the closing ``poll``'s row to the record (on disk when this returns); False, and
        the lecturer told why, if it could not be written (the poll then stays as it is)."""
        tally = {a: n for a, n in self.store.tally(poll.id).items() if a in QUESTIONS[poll.question]}
        record = self._record()
        try:
            record.write(poll, tally, sum(tally.values()))
        except OSError as exc:
            self.message = f"The poll could not be written to {record.path} ({exc}); it stays open."
            log.error("a closed poll could not be written", exc_info=exc)
            return False
        return True

    def _close(self, _value: str = "") -> None:
        poll = self.store.snapshot().poll
        if poll is not None and poll.state == "open" and self._written(poll):
            self.store.change(poll=dataclasses.replace(poll, state="closed"))

    def _reveal(self, _value: str = "") -> None:
        poll = self.store.snapshot().poll
        if poll is None or poll.state == "revealed" or (poll.state == "open" and not self._written(poll)):
            return
        self.store.change(poll=dataclasses.replace(poll, state="revealed"))

    def _step(self, value: str) -> None:
        """The lesson's step before (``"-1"``) or after (``"1"``) the one shown."""
        lecture = self.store.snapshot()
        if self.lesson is None or value not in ("-1", "1"):
            return
        if lecture.poll is not None and lecture.poll.state in SHOWN_UNTIL_REVEALED:
            self.message = "Reveal the poll before the next step."
            return
        now = lecture.step if lecture.step is not None else -1      # not started: forward is the first step
        self._go_step(min(max(now + int(value), 0), len(self.lesson.steps) - 1))

    @alone_when_away
    def _go_step(self, step: int) -> None:
        """Show the lesson's ``step`` here, then to the class."""
        self.message = ""
        self._go(self.lesson.steps[step].link)
        self.store.change(step=step, link=self.dashboard.link(), poll=None)

    def _end(self, _value: str = "") -> None:
        """End the lecture (an open poll is written first): every page is as without one again."""
        poll = self.store.snapshot().poll
        if poll is not None and poll.state == "open" and not self._written(poll):
            return
        self.store.change(lecturer=None, poll=None, step=None, link="")

    def _csv(self) -> io.BytesIO | None:
        """The closed polls' record, for the lecturer's download."""
        if not self._may_lead():
            return None
        path = Path(self._record().path)
        return io.BytesIO(path.read_bytes() if path.exists() else self._record().text().encode())
