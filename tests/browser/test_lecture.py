"""Lecture mode in real browsers: one lecturer and three students, each in a browser context of its own,
on one ``ftc-classroom`` server (its own command, with a known ``--lecturer-key``, a lesson and a
poll folder of the test's; two pages built ahead, so that a page's role is decided when it is handed
out, not when it was built).

Each test starts the lecture (the lecturer opens the lecturer's link) and ends it, so the tests do
not depend on one another; the students' counts wait until the pages of a test before are gone
(the server drops a closed page's session some 15 to 30 s later).
"""
from __future__ import annotations

import asyncio
import base64
import contextlib
import csv
import json
import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from playwright.sync_api import expect

from conftest import ROOT, STARTUP_TIMEOUT, free_port, stop, wait_http
from test_classroom_server import ProtocolPage, walk_models
from pagetools import (FA1, FA2, finite, open_page, release_slider, screenshot_viewport, source_column, url_params,
                       wait_drawn, wait_url)

pytestmark = pytest.mark.browser

KEY = "lecture-test-key-0123456789"
PROTOCOL_TIMEOUT = 300.0                 # s for a protocol page's step: a bound for a busy machine, not a speed
SEVERE_LINK = "?fa2=0.3&ta2=3"          # a severe fault on actuator 2 (the badge: severe; the run: saturated)
LESSON = """title = "Test lesson"

[[steps]]
title = "The defaults"
link = ""

[[steps]]
title = "A fault on actuator 1"
link = "?fa1=0.2"
question = "class"
notes = "Lecturer's note: ask before you reveal."
"""


@contextlib.contextmanager
def classroom(tmp: Path, pool: int = 2):
    """``(base URL, poll folder, process)`` of ``python -m app.serve`` on 127.0.0.1 with the lecturer's key
    :data:`KEY`, the lesson :data:`LESSON` and ``pool`` pages built ahead; its output in ``tmp/serve.log``."""
    port, folder, lesson = free_port(), tmp / "lectures", tmp / "lesson.toml"
    lesson.write_text(LESSON)
    cmd = [sys.executable, "-m", "app.serve", "--port", str(port), "--address", "127.0.0.1", "--pool", str(pool),
           "--lecturer-key", KEY, "--lesson", str(lesson), "--lecture-dir", str(folder)]
    log = tmp / "serve.log"
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=out, stderr=subprocess.STDOUT, text=True,
                                env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        wait_http(f"http://127.0.0.1:{port}/static/js/bokeh.min.js", proc, log, STARTUP_TIMEOUT)
        yield f"http://127.0.0.1:{port}", folder, proc
    finally:
        stop(proc)


@pytest.fixture(scope="module")
def lecture_server(tmp_path_factory):
    with classroom(tmp_path_factory.mktemp("lecture")) as served:
        yield served


class Lecture:
    """The pages of one test's lecture (closed, and the lecture ended, at the end)."""

    def __init__(self, browser, base: str):
        self.browser, self.base, self.pages = browser, base, []
        self.lecturer = None

    def open(self, path: str = "/main"):
        page, errors = open_page(self.browser, self.base + path)
        self.pages.append((page, errors))
        return page

    def lead(self, query: str = ""):
        """The lecturer's page: opened at the lecturer's link (``query`` appended), its panel shown."""
        self.lecturer = self.open(f"/main?lecturer={KEY}{query}")
        self.lecturer.locator(".ftc-lecturer").wait_for()
        return self.lecturer

    def student(self):
        """A student's page, its follow switch shown."""
        page = self.open()
        page.locator(".ftc-follow").wait_for()
        return page

    def close(self) -> None:
        if self.lecturer is not None and self.lecturer.locator(".ftc-lecturer").count():
            self.lecturer.locator('button[data-action="end"]').click()
            self.lecturer.locator(".ftc-lecturer").wait_for(state="detached")
        for page, errors in self.pages:
            assert not errors, errors
            page.context.close()


@pytest.fixture
def lecture(browser, lecture_server):
    held = Lecture(browser, lecture_server[0])
    yield held
    held.close()


def wait_presence(lecturer, connected: int, following: int) -> None:
    """Wait until the lecturer's page counts ``connected`` students, ``following`` of them following."""
    lecturer.locator(f'.ftc-presence[data-connected="{connected}"][data-following="{following}"]').wait_for()


def following(page) -> str:
    return page.locator(".ftc-follow").get_attribute("data-following")


def press(page, action: str, value: str = "") -> None:
    """Press the lecture's button ``action`` (with ``value``)."""
    selector = f'button[data-action="{action}"]' + (f'[data-value="{value}"]' if value else "")
    page.locator(selector).click()


def counts(lecturer) -> dict:
    return json.loads(lecturer.locator(".ftc-poll-counts").get_attribute("data-counts"))


def wait_counts(lecturer, expected: dict) -> None:
    """Wait until the lecturer's live counts are ``expected`` (every answer's, in the questions' order)."""
    expect(lecturer.locator(".ftc-poll-counts")).to_have_attribute("data-counts", json.dumps(expected))


def newest_record(folder: Path) -> Path:
    """The poll record written last in ``folder`` (one CSV per lecture)."""
    return max(folder.glob("*.csv"), key=lambda p: p.stat().st_mtime)


def all_html(page) -> str:
    """The page's HTML with that of every shadow root in it (the lecture's panels draw in one)."""
    return page.evaluate("""() => {
        const parts = [];
        const walk = (root) => root.querySelectorAll('*').forEach((e) => {
            if (e.shadowRoot) { parts.push(e.shadowRoot.innerHTML); walk(e.shadowRoot); } });
        parts.push(document.documentElement.outerHTML);
        walk(document);
        return parts.join('\\n');
    }""")


@pytest.mark.stock
def test_follow_explore_alone_and_follow_again(lecture):
    """Students follow the lecturer's slider (sliders and URL); one explores alone and keeps its own
    scenario, then follows again and jumps to the lecturer's; a late student joins at the current state;
    the lecturer sees how many are connected and follow."""
    lecturer = lecture.lead()
    a, b = lecture.student(), lecture.student()
    wait_presence(lecturer, 2, 2)
    assert following(a) == following(b) == "true"
    release_slider(lecturer, FA1, 0.2)                 # from the default 0.3
    for page in (a, b):
        wait_url(page, "fa1", 0.2)
        page.locator(".bk-slider-title", has_text=FA1).locator(".bk-slider-value", has_text="0.20").wait_for()
    press(a, "follow", "false")
    a.locator('.ftc-follow[data-following="false"]').wait_for()
    wait_presence(lecturer, 2, 1)
    release_slider(lecturer, FA1, 0.25)
    wait_url(b, "fa1", 0.25)
    assert url_params(a)["fa1"] == "0.2"              # exploring alone: the lecturer's move is not shown
    late = lecture.student()                           # joins at the lecturer's current scenario
    wait_url(late, "fa1", 0.25)
    wait_presence(lecturer, 3, 2)
    press(a, "follow", "true")                         # follows again: jumps to the lecturer's scenario
    wait_url(a, "fa1", 0.25)
    assert following(a) == "true"
    wait_presence(lecturer, 3, 3)
    release_slider(a, FA1, 0.4)                        # a follower's own move: exploring alone, the lecture unmoved
    a.locator('.ftc-follow[data-following="false"]').wait_for()
    wait_url(a, "fa1", 0.4)
    assert url_params(lecturer)["fa1"] == url_params(b)["fa1"] == "0.25"


def test_a_followers_history_is_not_filled_by_the_lecture(lecture):
    """The lecture's scenarios take the place of a following student's history entry (back never walks
    the lecturer's steps, leaving the lecture); the student's own changes add entries, and back goes to
    the lecture's scenario the student left, exploring alone; the lecturer's own history steps back."""
    lecturer = lecture.lead()
    student = lecture.student()
    wait_presence(lecturer, 1, 1)
    length, lecturer_length = student.evaluate("history.length"), lecturer.evaluate("history.length")
    for value in (0.2, 0.25):
        release_slider(lecturer, FA1, value)
        wait_url(student, "fa1", value)
    assert student.evaluate("history.length") == length                 # followed in place
    assert following(student) == "true"
    release_slider(student, FA2, -0.4)                                   # exploring alone: an entry of its own
    wait_url(student, "fa2", -0.4)
    assert student.evaluate("history.length") == length + 1 and following(student) == "false"
    student.go_back()                                                    # the lecture's scenario it left
    student.locator(".bk-slider-title", has_text=FA2).locator(".bk-slider-value", has_text="-0.20").wait_for()
    assert url_params(student)["fa1"] == "0.25" and following(student) == "false"
    assert lecturer.evaluate("history.length") == lecturer_length + 2    # the lecturer's changes: entries
    lecturer.go_back()                                                   # back on the lecturer's page: the class
    wait_url(lecturer, "fa1", 0.2)                                       # sees it (it is a change of the lecture)
    press(student, "follow", "true")
    wait_url(student, "fa1", 0.2)


@pytest.mark.stock
def test_a_poll_hides_counts_changed_votes_and_reveals(lecture, lecture_server, assets_dir):
    """A *Which class?* poll hides the class on every following page; three votes, one changed, are
    counted exactly on the lecturer's page; the closed poll is in the CSV before the reveal, which shows
    every page the answer and the votes with the right one marked."""
    lecturer = lecture.lead(SEVERE_LINK.replace("?", "&"))
    students = [lecture.student() for _ in range(3)]
    for page in students:
        wait_url(page, "fa2", 0.3)
        wait_drawn(page)
        page.locator('.ftc-badge[data-class="severe"]').wait_for()
    press(lecturer, "open", "class")
    for page in students:
        page.locator('.ftc-poll[data-state="open"]').wait_for()
        page.locator('.ftc-badge[data-class="?"]').wait_for()
        assert page.locator(".ftc-outcome").count() == 0 and page.locator(".ftc-status").count() == 0
        assert "severe" not in page.locator(".ftc-badge").inner_text().lower()
        assert all(c == "?" for c in page.evaluate("() => Array.from(document.querySelectorAll("
                                                   "'table.ftc-timeline tr[data-class]')).map(r => r.dataset.class)"))
        assert source_column(page, "regions_target", "label") == ["?"]
    lecturer.locator('.ftc-badge[data-class="?"]').wait_for()       # the projector does not give it away
    for page, answer in zip(students, ("accommodable", "severe", "dynamically severe")):
        press(page, "vote", answer)
        page.locator(f'button[data-answer="{answer}"][aria-pressed="true"]').wait_for()
    wait_counts(lecturer, {"accommodable": 1, "dynamically severe": 1, "severe": 1})
    press(students[0], "vote", "severe")                # a vote changed: counted once, for its new answer
    wait_counts(lecturer, {"accommodable": 0, "dynamically severe": 1, "severe": 2})
    screenshot_viewport(students[1], assets_dir / "lecture_student_poll.png")
    screenshot_viewport(lecturer, assets_dir / "lecture_lecturer_poll.png")
    press(lecturer, "close")
    for page in students:
        page.locator('.ftc-poll[data-state="closed"]').wait_for()
        assert page.locator('button[data-answer="accommodable"]').is_disabled()
    rows = list(csv.DictReader(newest_record(lecture_server[1]).open()))
    assert rows[-1]["question"] == "class" and rows[-1]["answer"] == "severe"
    assert (rows[-1]["accommodable"], rows[-1]["dynamically severe"], rows[-1]["severe"], rows[-1]["voters"]) == (
        "0", "1", "2", "3")
    press(lecturer, "reveal")
    for page in [*students, lecturer]:
        page.locator('.ftc-poll[data-state="revealed"]').wait_for()
        assert page.locator(".ftc-poll-answer").inner_text() == "Answer: severe"
        bars = page.locator(".ftc-bars").inner_text().split()
        assert "✔" in bars and bars[bars.index("✔") + 1] == "severe"
        page.locator('.ftc-badge[data-class="severe"]').wait_for()   # the class shown again
    screenshot_viewport(students[1], assets_dir / "lecture_student_revealed.png")
    screenshot_viewport(lecturer, assets_dir / "lecture_lecturer_revealed.png")


def test_a_poll_on_the_run_hides_the_run(lecture):
    """*What will the run do?*: a follower's time series show the reference and the limits only."""
    lecturer = lecture.lead(SEVERE_LINK.replace("?", "&"))
    student = lecture.student()
    wait_url(student, "fa2", 0.3)
    wait_drawn(student)
    assert finite(source_column(student, "outputs_source", "F1"))
    press(lecturer, "open", "run")
    student.locator('.ftc-badge[data-class="?"]').wait_for()
    student.locator(".ftc-timeline").wait_for(state="detached")
    student.wait_for_function("""() => { const d = Bokeh.documents[0].get_model_by_name('outputs_source').data;
        return Array.from(d.F1).every((v) => v !== v) && Array.from(d.F1_ref).some((v) => v === v); }""")
    assert not finite(source_column(student, "inputs_source", "u1"))
    press(lecturer, "reveal")
    student.wait_for_function("""() => Array.from(Bokeh.documents[0].get_model_by_name('outputs_source').data.F1)
        .some((v) => v === v)""")


def test_lesson_steps_are_followed_and_the_notes_stay_with_the_lecturer(lecture):
    """Forward shows the next step on the lecturer's and every following page; back returns; the
    lecturer's notes are on the lecturer's page only."""
    lecturer = lecture.lead()
    student = lecture.student()
    lecturer.locator('.ftc-lesson[data-step="1"]').wait_for()
    press(lecturer, "step", "1")
    lecturer.locator('.ftc-lesson[data-step="2"]', has_text="A fault on actuator 1").wait_for()
    assert "ask before you reveal" in lecturer.locator(".ftc-notes").inner_text()
    wait_url(student, "fa1", 0.2)
    assert "ask before you reveal" not in all_html(student)
    press(lecturer, "step", "-1")
    lecturer.locator('.ftc-lesson[data-step="1"]').wait_for()
    wait_url(student, "fa1", 0.3)                       # the first step's link: the defaults


def test_the_secret_is_in_no_page_url_or_token(lecture):
    """After the lecturer's link, neither the lecturer's page (on the projector) nor a student's holds
    the key: not in the address, the page's source, or its session token."""
    lecturer = lecture.lead()
    student = lecture.student()
    for page in (lecturer, student):
        assert KEY not in page.url and "lecturer=" not in page.url
        html = all_html(page)
        assert KEY not in html
        for token in re.findall(r'"token":\s*"([^"]+)"', html):
            payload = token.split(".")[0]
            assert KEY not in base64.urlsafe_b64decode(payload + "=" * (-len(payload) % 4)).decode(errors="replace")
    assert student.locator(".ftc-lecturer").count() == 0
    assert student.locator('button[data-action="open"]').count() == 0
    assert student.locator("text=Download the closed polls").count() == 0


def test_the_closed_poll_is_on_disk_when_the_server_is_killed_right_after(browser, tmp_path):
    """SIGKILL right after the close shows: the row was written (flushed) before the close was published."""
    with classroom(tmp_path, pool=0) as (base, folder, proc):
        lecturer, errors = open_page(browser, f"{base}/main?lecturer={KEY}{SEVERE_LINK.replace('?', '&')}")
        student, _ = open_page(browser, f"{base}/main")
        try:
            lecturer.locator(".ftc-lecturer").wait_for()
            wait_url(student, "fa2", 0.3)
            wait_drawn(lecturer)
            press(lecturer, "open", "class")
            press(student, "vote", "severe")
            wait_counts(lecturer, {"accommodable": 0, "dynamically severe": 0, "severe": 1})
            press(lecturer, "close")
            lecturer.locator('.ftc-lecturer .ftc-poll[data-state="closed"]').wait_for()
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        finally:
            lecturer.context.close()
            student.context.close()
        rows = list(csv.DictReader(newest_record(folder).open()))
        assert [(r["question"], r["severe"], r["voters"], r["answer"]) for r in rows] == [("class", "1", "1", "severe")]
        assert rows[0]["link"] == "?fa2=0.3&ta2=3.0"          # the scenario as the page writes its link


# -- the refusals, at the protocol level: a student's websocket sending forged events ---------------------

class Background:
    """An asyncio loop in a thread of its own, for protocol pages that stay open while Playwright's sync API
    drives the browsers in this one."""

    def __init__(self) -> None:
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()

    def run(self, coroutine, timeout: float = PROTOCOL_TIMEOUT):
        return asyncio.run_coroutine_threadsafe(coroutine, self.loop).result(timeout)

    def stop(self) -> None:
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(timeout=10)


class ProtocolStudent(ProtocolPage):
    """A student's page spoken to over its websocket, as Bokeh's client does (or a forger would)."""

    async def view(self) -> str:
        """The id of this page's lecture view (built once the page knows the lecture is live)."""
        while True:
            for m in self.models.values():
                if "ftc-lecture-view" in (m.get("attributes", {}).get("css_classes") or []):
                    return m["id"]
            message = await self.next()
            if message.msgtype == "PATCH-DOC":
                walk_models(message.content, self.models)

    async def press(self, view: str, data: dict) -> None:
        """Send what the lecture view's button sends (``model.send_msg(data)``), ``data`` as it pleases."""
        await self.send_events([{"kind": "MessageSent", "msg_type": "bokeh_event", "msg_data": {
            "type": "event", "name": "data_event",
            "values": {"type": "map", "entries": [["model", {"id": view}], ["data", data]]}}}])

    async def drain(self) -> None:
        """Read what the server sent so far (its writes never back up)."""
        while True:
            try:
                message = await asyncio.wait_for(self.next(), 0.2)
            except asyncio.TimeoutError:
                return
            if message.msgtype == "PATCH-DOC":
                walk_models(message.content, self.models)


@pytest.fixture
def protocol():
    loop = Background()
    yield loop
    loop.stop()


def test_a_students_forged_messages_neither_lead_nor_poll_nor_change_anothers_vote(lecture, lecture_server, protocol):
    """Every lecturer's action sent from a student's websocket is refused; a forged vote counts as the
    forger's own (one vote per browser) or not at all; a student's forged slider change moves only its own page."""
    base = lecture_server[0]
    lecturer = lecture.lead(SEVERE_LINK.replace("?", "&"))
    wait_drawn(lecturer)
    a, b = ProtocolStudent(base, "a", []), ProtocolStudent(base, "b", [])
    protocol.run(a.open())
    protocol.run(b.open())
    va, vb = protocol.run(a.view()), protocol.run(b.view())
    wait_presence(lecturer, 2, 2)
    for action, value in (("open", "class"), ("open", "run"), ("step", "1"), ("end", "")):
        protocol.run(b.press(vb, {"action": action, "value": value}))
    protocol.run(b.press(vb, {"action": "follow", "value": "false"}))      # after the forgeries, in order
    wait_presence(lecturer, 2, 1)
    assert lecturer.locator(".ftc-lecturer .ftc-poll").count() == 0         # no poll was opened
    lecturer.locator('.ftc-lesson[data-step="0"]').wait_for()               # nor the lesson started, nor it ended
    press(lecturer, "open", "class")
    lecturer.locator('.ftc-lecturer .ftc-poll[data-state="open"]').wait_for()
    protocol.run(a.press(va, {"action": "vote", "value": "accommodable"}))
    wait_counts(lecturer, {"accommodable": 1, "dynamically severe": 0, "severe": 0})
    for forged in ({"action": "vote", "value": "severe", "voter": "a", "user": "a"},    # counts as b's own
                   {"action": "vote", "value": "banana"}, {"action": "close"}, {"action": "reveal"},
                   {"action": "end"}, {"action": "vote", "value": "failed"}):         # not an answer of this poll
        protocol.run(b.press(vb, forged))
    protocol.run(b.press(vb, {"action": "follow", "value": "true"}))
    wait_presence(lecturer, 2, 2)
    wait_counts(lecturer, {"accommodable": 1, "dynamically severe": 0, "severe": 1})
    assert lecturer.locator(".ftc-lecturer .ftc-poll").get_attribute("data-state") == "open"
    protocol.run(b.move_slider(0.45))                     # its own page only: it now explores alone
    protocol.run(a.drain())
    wait_presence(lecturer, 2, 1)
    assert url_params(lecturer).get("fa1") is None and lecturer.locator(".ftc-lecturer").count() == 1
    a.close()
    b.close()
