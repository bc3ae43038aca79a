"""Classroom presets: named scenarios, each a set of parameter values over the defaults."""
from __future__ import annotations

from dataclasses import dataclass, field

from ftc_core.examples import FIG6_SCENARIO


@dataclass(frozen=True)
class Preset:
    """A named scenario.

    Attributes
    ----------
    label : str
        Button text.
    description : str
        What to look at (button tooltip and the note above the plots).
    values : dict
        Scenario parameters that differ from :class:`ftc_core.Scenario`'s defaults.
    """

    label: str
    description: str
    values: dict = field(default_factory=dict)


PRESETS: dict[str, Preset] = {
    "figs_1_3": Preset(
        "Figs. 1–3",
        "The paper's first example: two step faults, estimated within one window and "
        "compensated; the outputs track the reference. u2' touches its limit for a few samples only, "
        "where the Bézier u2* jumps at the start (the outcome counts them).",
        {}),
    "accommodable": Preset(
        "Accommodable",
        "A fault on actuator 1 before the transfer starts: the limits of u1 shift down, but "
        "the planned u1* still fits, so compensation alone keeps the original plan.",
        {"fa1": -0.5, "ta1": 0.5, "fa2": 0.0}),
    "dynamically_severe": Preset(
        "Dynamically severe",
        "A larger fault on actuator 1: the target stays reachable, but only with a longer "
        "transfer time than T_f (between T_f and T_f,max). Try Apply replanning.",
        {"fa1": -0.7, "ta1": 0.5, "fa2": 0.0}),
    "severe": Preset(
        "Severe",
        "A fault on actuator 2 during the transfer, so large that the target cannot be "
        "reached within T_f,max without saturating: a new target is proposed (star). "
        "Try Apply replanning.",
        {"fa1": 0.0, "fa2": 0.3, "ta2": 3.0}),
    "figs_6_7": Preset(
        "Figs. 6–7",
        "Replanning after a dynamically severe fault during the transfer (the set-up of the "
        "README's Figs. 6–7): the arrival is postponed and the free input u1' touches the "
        "saturation for a sample or so, where the original plan (dashed, bottom) stays cut for seconds.",
        dict(FIG6_SCENARIO, replan=True)),
    "no_fault": Preset(
        "No fault",
        "The fault-free transfer: the reference (9) is tracked; the reachable region is the "
        "fault-free one.",
        {"fa1": 0.0, "fa2": 0.0}),
}
