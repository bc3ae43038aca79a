"""The lecture objects of this serving process, configured from its environment.

``ftc-classroom`` (:mod:`app.serve`) sets the environment of its ``panel serve`` process(es):

* :data:`KEY_ENV` (``FTC_LECTURER_KEY``): the lecturer's secret (unset: no lecture is possible,
  the page is as it always was);
* :data:`LESSON_ENV` (``FTC_LESSON``): the lesson file, checked by ``ftc-classroom`` at start;
* :data:`FOLDER_ENV` (``FTC_LECTURE_DIR``): where the poll record goes (default ``./lectures``);
* :data:`STUDENTS_ENV` (``FTC_STUDENTS_URL``): the students' link that ``ftc-classroom`` prints (for
  the QR code on the lecturer's page);
* :data:`BROKER_ENV` (``FTC_BROKER``): ``redis://[:PASSWORD@]HOST:PORT/DB``, the Redis that holds the
  lecture of several processes (unset: the lecture is in this process's memory).

Everything pages share goes through :func:`store` (the other objects are read-only configuration or
write to disk).
"""
from __future__ import annotations

import os
from functools import cache
from typing import TYPE_CHECKING

from .store import LectureStore, MemoryStore

if TYPE_CHECKING:        # imported when first used: ftc-classroom reads the names below without the page's modules
    from .lesson import Lesson
    from .record import PollRecord

KEY_ENV = "FTC_LECTURER_KEY"
LESSON_ENV = "FTC_LESSON"
FOLDER_ENV = "FTC_LECTURE_DIR"
STUDENTS_ENV = "FTC_STUDENTS_URL"
BROKER_ENV = "FTC_BROKER"
DEFAULT_FOLDER = "lectures"


@cache
def store() -> LectureStore:
    """This process's lecture store, one for all its pages: a
    :class:`~app.lecture.redis_store.RedisStore` at :data:`BROKER_ENV`'s URL (shared with the other
    processes; another process's change has its run computed once here before the pages are told,
    :func:`~app.lecture.shared_run.share_run`), else a :class:`~app.lecture.store.MemoryStore`."""
    url = os.environ.get(BROKER_ENV)
    if not url:
        return MemoryStore()
    from .redis_store import RedisStore
    from .shared_run import share_run

    return RedisStore(url, prepare=share_run)


def lecturer_key() -> str | None:
    """The lecturer's secret, or None if this server has none (no lecture can be led)."""
    return os.environ.get(KEY_ENV) or None


def students_url() -> str | None:
    """The link the students open, as ``ftc-classroom`` printed it, or None if it was not given."""
    return os.environ.get(STUDENTS_ENV) or None


def lesson() -> Lesson | None:
    """The lesson of this server (loaded once), or None without one."""
    path = os.environ.get(LESSON_ENV)
    return _lesson(path) if path else None


@cache
def _lesson(path: str) -> Lesson:
    from .lesson import load_lesson

    return load_lesson(path)


def record() -> PollRecord:
    """The poll record of this process's lecture (one file, named when first asked for)."""
    return _record(os.path.abspath(os.environ.get(FOLDER_ENV) or DEFAULT_FOLDER))


@cache
def _record(folder: str) -> PollRecord:
    from .record import PollRecord

    return PollRecord(folder)
