"""The students of ``ftc-classroom --procs 2`` when something dies (issue 32), in Chromium on 127.0.0.1.

* A backend killed with SIGKILL: its students' pages say so at once (``.ftc-connection``, app/connection.py)
  and, once HAProxy has a live process for them, reload their address and have their scenario back; the other
  process's students notice nothing (their websockets stay open, no connection message ever shows).
* Redis killed: the lecture's pages say that the lecture is away and go on alone, then rejoin the lecture
  once the launcher has started Redis again.

Each student's browser is sent to one process by HAProxy's cookie (``FTCPROC=p1`` or ``p2``, set before its
first page). Every wait is bounded (:data:`pagetools.TIMEOUT_MS`).
"""
from __future__ import annotations

import pytest

from app.connection import BACK
from pagetools import FA1, FA2, TIMEOUT_MS, PageErrors, press_slider, slider, url_params, wait_drawn, wait_url
from test_classroom_hall import family, hall, wait_for
from test_lecture import KEY, Lecture, following, press

pytestmark = pytest.mark.browser

SEEN_STATES = """() => new MutationObserver(() => {
    const el = document.querySelector(".ftc-connection");
    if (el !== null && el.dataset.state !== window.__ftc_last_state) {
        window.__ftc_last_state = el.dataset.state;
        window.ftc_seen(el.dataset.state);
    }
}).observe(document, {subtree: true, childList: true, attributes: true, attributeFilter: ["data-state"]})"""
"""Tells the test every state the connection's message takes, on every page the tab loads (a state shown
for a few milliseconds before a reload included)."""


class Student:
    """A student's browser sent to ``process`` (``p1``, ``p2``) by HAProxy's cookie, at ``/main?fa1=<fa1>``:
    the states its connection message took, its websockets that closed, its page errors."""

    def __init__(self, browser, base: str, process: str, fa1: float) -> None:
        self.process, self.fa1 = process, fa1
        self.context = browser.new_context(viewport={"width": 1280, "height": 900})
        self.context.set_default_timeout(TIMEOUT_MS)
        self.context.add_cookies([{"name": "FTCPROC", "value": process, "url": base}])
        self.states: list[str] = []
        self.closed: list[str] = []
        self.context.expose_function("ftc_seen", self.states.append)
        self.context.add_init_script(f"document.addEventListener('DOMContentLoaded', {SEEN_STATES})")
        self.page = self.context.new_page()
        self.errors = PageErrors()
        self.errors.attach(self.page)
        self.page.on("websocket", lambda ws: ws.on("close", lambda _ws: self.closed.append(ws.url)))
        self.page.goto(f"{base}/main?fa1={fa1}", wait_until="load")
        wait_drawn(self.page)
        assert slider(self.page, FA1)["value"] == pytest.approx(fa1)

    def close(self) -> None:
        self.context.close()


def test_a_dead_backends_students_are_told_and_come_back_with_their_scenario(browser, tmp_path):
    log = tmp_path / "serve.log"
    with hall(log) as (launcher, port):
        base = f"http://127.0.0.1:{port}"
        served = log.read_text().split("panel processes on 127.0.0.1:")[1].split()[0].split(",")
        backends = {f"p{k}": b for k, b in enumerate(served, 1)}      # HAProxy's p1, p2 in their port order
        kids = family(launcher)
        students = []
        try:
            for k, process in enumerate(("p1", "p2", "p1", "p2")):
                students.append(Student(browser, base, process, round(0.31 + 0.01 * k, 2)))
            victims = [s for s in students if s.process == "p1"]
            others = [s for s in students if s.process == "p2"]
            kids[f"backend {backends['p1']}"].kill()                  # SIGKILL: no goodbye to its websockets
            for student in victims:                                     # told at once, then back by themselves
                student.page.locator('.ftc-connection[data-state="back"]').wait_for()
                assert student.page.locator(".ftc-connection").inner_text().startswith(BACK)
                wait_drawn(student.page)
                assert url_params(student.page)["fa1"] == str(student.fa1), student.fa1
                assert slider(student.page, FA1)["value"] == pytest.approx(student.fa1)
                assert student.states[:1] == ["lost"] and student.states[-1] == "back", student.states
                assert student.closed, "the dead backend's websocket was closed"
                assert press_slider(student.page, FA2, "ArrowRight") == "applied"        # live again
            wait_for(lambda: f"(127.0.0.1:{backends['p1']}) exited with status -9: starting it again"
                     in log.read_text(), "the launcher starts the backend again")
            for student in others:                                      # never noticed
                assert press_slider(student.page, FA2, "ArrowRight") == "applied"
                assert student.states == [] and student.closed == [], (student.states, student.closed)
                assert student.page.locator(".ftc-connection").count() == 0
            for student in students:
                assert [e for e in student.errors if not e.startswith("console: Failed to load resource")
                        and "WebSocket" not in e] == [], student.errors
        finally:
            for student in students:
                student.close()


def test_pages_go_on_alone_while_redis_is_away_and_rejoin_the_lecture(browser, tmp_path):
    log = tmp_path / "serve.log"
    with hall(log, KEY) as (launcher, port):
        lecture = Lecture(browser, f"http://127.0.0.1:{port}")
        try:
            lecturer = lecture.lead("&fa1=0.2")
            wait_drawn(lecturer)
            student = lecture.student()
            wait_url(student, "fa1", 0.2)                               # following
            family(launcher)["redis"].kill()
            for page in (student, lecturer):
                away = page.locator('.ftc-lecture[data-away="true"]')
                away.wait_for()
                assert "lecture cannot be reached just now" in away.inner_text()
            assert "does not see your changes" in lecturer.locator(".ftc-lecture").inner_text()
            assert press_slider(student, FA2, "ArrowRight") == "applied"          # alone, still working
            wait_for(lambda: "Redis (127.0.0.1:" in log.read_text() and "exited with status -9"
                     in log.read_text().split("Redis (127.0.0.1:")[-1], "the launcher starts Redis again")
            for page in (student, lecturer):
                page.locator('.ftc-lecture[data-away="true"]').wait_for(state="detached")
            student.locator(".ftc-follow").wait_for()
            assert following(student) == "false"                        # its own change meant exploring alone
            press(student, "follow", "true")
            wait_for(lambda: following(student) == "true", "the student follows again")
            assert press_slider(lecturer, FA1, "ArrowRight") == "applied"
            wait_url(student, "fa1", 0.21)                              # the lecture reaches it again
        finally:
            lecture.close()
