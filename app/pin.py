"""A pinned run: what it is called in the legends and what the described plots say of it.

*Pin this run* keeps the run shown drawn, dashed, beside the runs that follow until it is unpinned
(``DashboardState.pinned``): before and after on one plot. It is named by the values it has that are
not the defaults (``"pinned: F_a,1 = 0.5"``), in the paper's notation; the words below a plot say
the same of it as of the run shown, from the same description function.
"""
from __future__ import annotations

from collections.abc import Callable

from .compute import Result
from ftc_core import Scenario

SYMBOLS = {"F1_start": "F1(0)", "F2_start": "F2(0)", "F1_target": "F1(T_f)", "F2_target": "F2(T_f)",
           "Tf": "T_f", "Tf_max": "T_f,max", "eps1": "\u03b51", "eps2": "\u03b52", "fa1": "F_a,1", "ta1": "T_a,1",
           "fa2": "F_a,2", "ta2": "T_a,2", "ftc": "FTC"}
"""The paper's symbol of each scenario parameter whose name is not its symbol already (T_win, S1, K1, Ts ...)."""
MAX_NAMED = 3
"""How many values a pinned run's name lists before it counts the others."""


def symbol(name: str) -> str:
    """The symbol of scenario parameter ``name`` (``"fa1"`` -> ``"F_a,1"``)."""
    return SYMBOLS.get(name, name)


def said(value: object) -> str:
    """A parameter's value as a name says it: ``0.5``, ``on``/``off``, ``kernel``."""
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def differences(values: dict, other: dict) -> list[str]:
    """``"F_a,1 = 0.5"`` for each scenario parameter whose value in ``values`` is not the one in ``other``,
    in the scenario's order."""
    return [f"{symbol(k)} = {said(values[k])}" for k in Scenario.defaults() if values[k] != other[k]]


def pin_name(values: dict) -> str:
    """The pinned run's name in a legend: ``"pinned: F_a,1 = 0.5, T_f = 4"`` (its values that are not
    the defaults, at most :data:`MAX_NAMED` of them and a count of the others)."""
    named = differences(values, Scenario.defaults())
    if not named:
        return "pinned: the defaults"
    more = len(named) - MAX_NAMED
    return "pinned: " + ", ".join(named[:MAX_NAMED]) + (f" and {more} more" if more > 0 else "")


def pinned_words(pinned: Result, shown: Result, describe: Callable[[Result], str]) -> str:
    """What a described plot adds for the pinned run: how it differs from the run shown
    (``"F_a,1 = 0.5, now 0.3"``) and ``describe`` of it (the plot's own description function, as for the
    run shown)."""
    changed = [f"{symbol(k)} = {said(pinned.values[k])}, now {said(shown.values[k])}"
               for k in Scenario.defaults() if pinned.values[k] != shown.values[k]]
    versus = "; ".join(changed) if changed else "the same values as the run shown"
    _, _, body = describe(pinned).partition(": ")
    return f"Dashed, the pinned run ({versus}): {body}"
