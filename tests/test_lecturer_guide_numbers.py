"""What the lecturer's guide quotes holds on the page (issue 33, "also seen"): exercise 4's hint leads from
a named preset to one link, predicted accommodable and observed saturated, at the top edge of the margin
it names; exercise 6's two errors are the words of the outcome chip, in the guide and in the lesson."""
from __future__ import annotations

import re
from pathlib import Path

import ftc_core
from app.lecture.lesson import link_values, load_lesson
from app.presets import PRESETS
from app.state import DashboardState
from app.words import verdict_words

ROOT = Path(__file__).resolve().parents[1]


def exercise(k: int) -> str:
    """The text of exercise ``k`` of the guide's *Suggested exercises*, on one line."""
    section = (ROOT / "docs" / "lecturer.md").read_text().split("## Suggested exercises")[1].split("\n## ")[0]
    found = re.search(rf"^{k}\. (.*?)(?=^\d\. |\Z)", section, re.M | re.S)
    return " ".join(found.group(1).split())


def step(title: str):
    return next(s for s in load_lesson(ROOT / "lessons" / "lecturers-guide.toml").steps if s.title.startswith(title))


def result(values: dict):
    state = DashboardState()
    assert state.update(**values), state.message
    return state.result


def test_exercise_4s_hint_names_one_preset_one_change_and_its_link():
    text = exercise(4)
    hint = re.search(r"load the \*(\w+)\* preset and lower `F_a,2` from ([\d.]+) to ([\d.]+).*?the link `(\?[^`]+)`", text)
    assert hint, text
    preset, before, after, link = hint.groups()
    (key,) = [k for k, p in PRESETS.items() if p.label == preset]
    assert PRESETS[key].values["fa2"] == float(before)
    assert link_values(link) == {**PRESETS[key].values, "fa2": float(after)}       # the change is the link
    assert link_values(step("4. Predicted accommodable").link) == link_values(link)  # the lesson's step too
    r = result(link_values(link))
    assert r.classification.fault_class == ftc_core.ACCOMMODABLE and r.outcome.verdict == ftc_core.SATURATED
    top = float(r.margins.accommodable[1][1])                                       # the margin it names
    assert float(after) <= top < float(after) + 0.01, top


def test_exercise_6s_errors_are_the_outcome_chips():
    found = re.search(r"\*missed by ([\d.]+)\* against \*target error ([\d.]+)\*", exercise(6))
    assert found, exercise(6)
    off, on = found.groups()
    figs = PRESETS["figs_1_3"].values
    assert f"missed by {off}" in verdict_words(result({**figs, "ftc": False}))
    assert f"observed: tracked, target error {on}" in verdict_words(result(figs))   # on the chip, not a tooltip
    assert f"({off} against {on})" in " ".join(step("6. FTC off").notes.split())

