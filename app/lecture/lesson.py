"""A lesson: the steps a lecturer leads the class through, from a TOML file (``ftc-classroom --lesson FILE``).

The file::

    title = "Fault-tolerant control in seven steps"

    [[steps]]
    title = "The estimator's window"       # required: what the class sees
    link = "?T_win=0.05"                    # optional: the scenario, as the page's link, over the defaults
    question = "class"                      # optional: "class" (Which class?) or "run" (What will the run do?)
    notes = "Move T_win to 0.5 s ..."       # optional: shown to the lecturer only

A step's link is read as a page reads its own (:func:`app.query.read_link`: each value of its
parameter's kind, none given twice) and its scenario, the defaults with the link's values, must
pass the page's checks (:func:`app.rules.check_values`), so that every step opens on every
page. Anything else is refused by :class:`LessonError`, naming the step (counted from 1, as the
lecturer's page shows it) and the field.
"""
from __future__ import annotations

import urllib.parse
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import param

from ..rules import check_values
from ..query import read_link
from ..ranges import slider_range
from ..state import DashboardState
from .questions import PROMPTS, QUESTIONS
from ftc_core import Scenario

try:
    import tomllib
except ModuleNotFoundError:          # Python 3.10: the same parser, as a package (pyproject.toml)
    import tomli as tomllib

STEP_FIELDS = ("title", "link", "question", "notes")
LESSON_FIELDS = ("title", "steps")


class LessonError(ValueError):
    """A lesson file that cannot be used; the message names the file, the step and the field."""


@dataclass(frozen=True)
class Step:
    """One step of a lesson.

    Attributes
    ----------
    title : str
        What the class sees as the step's heading.
    link : str
        The step's scenario as the page's query string (``"?fa1=0.4&Tf=7"``; ``""``: the defaults).
    question : str or None
        ``"class"`` or ``"run"`` (:data:`app.lecture.questions.QUESTIONS`) to put to the class at
        this step, or None.
    notes : str
        The lecturer's notes (never shown to a student).
    """

    title: str
    link: str = ""
    question: str | None = None
    notes: str = ""

    @property
    def values(self) -> dict:
        """The values the link sets, by parameter name (``auto_replan`` included, if given)."""
        return link_values(self.link)


@dataclass(frozen=True)
class Lesson:
    """A lesson's title and its steps, in order (a step's number is its index + 1)."""

    title: str
    steps: tuple[Step, ...]


def link_parameters() -> dict[str, param.Parameter]:
    """The parameters a page's link sets, by name: the scenario's and *Replan automatically*."""
    return {**{k: p for k, p in Scenario.param.objects("existing").items() if k != "name"},
            "auto_replan": DashboardState.param.auto_replan}


def link_values(link: str) -> dict:
    """The values of ``link`` by parameter name; ``ValueError`` naming each value refused, each
    name that is not a parameter, and each combination the page refuses."""
    parameters = link_parameters()
    defaults = Scenario.defaults()
    if link and not link.startswith("?"):
        raise ValueError(f"a link is a query string starting with '?' (as ?fa1=0.4&Tf=7), not {link!r}")
    names = [n for n, _ in urllib.parse.parse_qsl(link[1:], keep_blank_values=True)]
    unknown = sorted(set(names) - set(parameters))
    if unknown:
        raise ValueError(f"{', '.join(map(repr, unknown))} is not a parameter of the page "
                         f"(the parameters are {', '.join(parameters)})")

    def bounds(name: str) -> tuple[float, float] | None:
        if name in defaults and isinstance(parameters[name], param.Number):
            return slider_range(defaults, name, soft=False)
        return None

    values, refused = read_link(link, parameters, bounds)
    if refused:
        raise ValueError("; ".join(refused))
    check_values({**defaults, **{k: v for k, v in values.items() if k in defaults}})
    return values


def _text(value: object, where: str, field: str, required: bool) -> str:
    if value is None and not required:
        return ""
    if not isinstance(value, str) or (required and not value.strip()):
        raise LessonError(f"{where}: {field} must be {'a non-empty' if required else 'a'} text, not {value!r}")
    return value


def parse_lesson(data: dict, source: str = "the lesson") -> Lesson:
    """The :class:`Lesson` of ``data`` (a lesson file's TOML as a dict); ``source`` names it in errors."""
    unknown = sorted(set(data) - set(LESSON_FIELDS))
    if unknown:
        raise LessonError(f"{source}: unknown field {', '.join(map(repr, unknown))} "
                          f"(a lesson has {', '.join(LESSON_FIELDS)})")
    title = _text(data.get("title"), source, "title", required=True)
    rows = data.get("steps")
    if not isinstance(rows, list) or not rows:
        raise LessonError(f"{source}: steps must be one or more [[steps]] tables, not {rows!r}")
    return Lesson(title=title, steps=tuple(_step(row, f"{source}, step {k}") for k, row in enumerate(rows, 1)))


def _step(row: object, where: str) -> Step:
    if not isinstance(row, dict):
        raise LessonError(f"{where}: a step is a [[steps]] table, not {row!r}")
    unknown = sorted(set(row) - set(STEP_FIELDS))
    if unknown:
        raise LessonError(f"{where}: unknown field {', '.join(map(repr, unknown))} "
                          f"(a step has {', '.join(STEP_FIELDS)})")
    question = row.get("question")
    if question is not None and question not in QUESTIONS:
        raise LessonError(f"{where}: question must be one of "
                          f"{', '.join(f'{q!r} ({PROMPTS[q]})' for q in QUESTIONS)}, or left out; not {question!r}")
    link = _text(row.get("link"), where, "link", required=False)
    try:
        link_values(link)
    except ValueError as refused:
        raise LessonError(f"{where}: link {link!r}: {refused}") from None
    return Step(title=_text(row.get("title"), where, "title", required=True).strip(), link=link,
                question=question, notes=_text(row.get("notes"), where, "notes", required=False).strip())


def load_lesson(path: str | PathLike) -> Lesson:
    """The :class:`Lesson` in the TOML file at ``path``.

    Raises
    ------
    LessonError
        If the file cannot be read, is not TOML, or a field is missing or wrong (the message names
        the file, the step, counted from 1, and the field).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as failed:
        raise LessonError(f"lesson file {str(path)!r} cannot be read: {failed.strerror or failed}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as bad:
        raise LessonError(f"lesson file {str(path)!r} is not TOML: {bad}") from None
    return parse_lesson(data, f"lesson file {str(path)!r}")
