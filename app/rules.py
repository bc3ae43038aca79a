"""The page's rules and the words of its refusals, in one place.

:data:`PAGE_RULES` are the library's combination rules (:attr:`ftc_core.Scenario.rules`) and the page's
work budget: they refuse a page's request (:func:`check_page`, :func:`check_values`) and give its
sliders' ranges (:func:`app.ranges.slider_range`). The other refusals a page words itself are here too:
a whole number out of its box's range (:func:`whole_number`), a number out of the range its slider
allows now (:func:`out_of_range`), a link's number beyond its slider's grid (:func:`beyond_slider`).
Each names the parameter by its label in the page and states the allowed range (tests grep the words).
"""
from __future__ import annotations

from ftc_core import FrozenScenario, Scenario
from ftc_core.rules import ratio_rule
from ftc_core.scenario import MAX_SAMPLES

PAGE_MAX_SAMPLES = 200_000   # samples of one run on the page: T_end / Ts (60 s at 0.3 ms)
PAGE_MAX_WINDOW = 2_000      # samples of one estimator window on the page: T_win / Ts


def _budget_message(what: str, num: str, limit: int, tail: str = ""):
    """The words of a page-budget rule: the ratio ``num / Ts`` that exceeds ``limit`` samples."""
    label = Scenario.label_of
    return lambda v: (f"{label(num)} / {label('Ts')} = {v[num] / v['Ts']:.0f} samples{what} exceeds the page's budget "
                      f"of {limit} ({num} = {v[num]:g} s, Ts = {v['Ts']:g} s){tail}")


PAGE_RULES = Scenario.rules + (
    # a page serves a whole class from one machine, so one run stays short; the library's own limit
    # (ftc_core.scenario.MAX_SAMPLES) is larger: such runs belong in a script
    ratio_rule("T_end", "Ts", PAGE_MAX_SAMPLES, slack=1e-9, message=_budget_message(
        "", "T_end", PAGE_MAX_SAMPLES, f"; longer runs belong in a script: ftc_core allows {MAX_SAMPLES}")),
    ratio_rule("T_win", "Ts", PAGE_MAX_WINDOW, slack=1e-9, message=_budget_message(
        " per window", "T_win", PAGE_MAX_WINDOW)),
)
"""The library's combination rules (:attr:`Scenario.rules`) and the page's work budget: they refuse a
page's request and give its sliders' ranges (:func:`app.ranges.slider_range`)."""


def check_page(scenario: Scenario | FrozenScenario) -> FrozenScenario:
    """The checked, frozen ``scenario`` that the computation takes without checking again; refuse it
    if :data:`PAGE_RULES` do, naming the parameters by their labels."""
    if isinstance(scenario, FrozenScenario):         # checked against the library's rules when built
        Scenario.check(scenario, PAGE_RULES)
        return scenario
    return scenario.frozen(PAGE_RULES)


def check_values(values: dict) -> FrozenScenario:
    """The checked, frozen scenario of ``values`` (every parameter), as :func:`check_page` of a
    scenario holding them would return it, without building the scenario."""
    return FrozenScenario(values, PAGE_RULES)


def whole_number(value, label: str, lo: int, hi: int) -> int:
    """``value`` as an ``int`` in ``[lo, hi]``; ``ValueError`` naming ``label`` and the range otherwise."""
    ok = isinstance(value, (int, float)) and float(value).is_integer() and lo <= value <= hi
    if not ok:
        shown = (repr(value) if not isinstance(value, (int, float)) else
                 str(int(value)) if float(value).is_integer() else f"{value:g}")
        raise ValueError(f"{label} = {shown} is not allowed: it must be a whole number in [{lo}, {hi}]")
    return int(value)


def out_of_range(name: str, value: float, lo: float, hi: float, why: Exception) -> str:
    """The refusal of number ``value`` for parameter ``name``: its label, the range ``[lo, hi]`` its
    slider allows beside the other values now, and the check's own words ``why``."""
    return f"{Scenario.label_of(name)} = {value:g} is not allowed: it must be in [{lo:g}, {hi:g}] now ({why})"


def beyond_slider(step: float) -> ValueError:
    """The refusal of a link's number within the scenario's range but beyond its slider's grid of ``step``."""
    return ValueError(f"beyond the values its slider offers, in steps of {step:g}")
