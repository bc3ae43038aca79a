"""Accepting, refusing and rolling back the values of one session's scenario.

:class:`Admission` decides whether a change may run (the parameters' ranges, the combination
rules and the page's budget), says why it may not (by the slider's label, with the range it
allows given the other values) and puts the scenario back where a refused change left it, so
that the page never stays on a value that it does not plot.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import param

from .ranges import allowed_span, on_step, slider_range
from .rules import beyond_slider, check_values, out_of_range, whole_number
from ftc_core import FrozenScenario, Scenario

Refused = tuple[object, Exception]
"""A refused value and why it was refused."""


class Admission:
    """The gate of one session's scenario: what it accepts, the words of a refusal, the roll-back.

    Parameters
    ----------
    scenario : Scenario
        The session's scenario; a roll-back sets it in place, with :attr:`adjusting` raised so that
        its watchers know that the change is not a request.
    """

    def __init__(self, scenario: Scenario):
        self.scenario = scenario
        self.accepted = scenario.values()
        """The values of the latest accepted request (shown, or being computed): a refusal goes back to them."""
        self.adjusting = False
        """True while :meth:`set_quietly` sets the scenario (a roll-back, a kept choice, not a request)."""

    def accept(self, checked: FrozenScenario | None = None) -> None:
        """The scenario as it is now (``checked``: its values, as :meth:`probe` checked them, not read
        again) is the latest accepted request."""
        self.accepted = dict(checked) if checked is not None else self.scenario.values()

    def probe(self, values: dict) -> FrozenScenario:
        """The scenario with ``values``, checked (:func:`app.rules.check_page`: what the computation
        takes without checking again); raise ``ValueError`` or ``TypeError`` if it is refused (a
        parameter's range, a combination of :meth:`Scenario.validate`, the page's budget), without
        building a scenario (:func:`app.rules.check_values`)."""
        return check_values({**self.scenario.values(), **values})

    def probe_link(self, values: dict) -> None:
        """:meth:`probe` ``values``, and refuse a number beyond the range its slider offers with them
        (:func:`app.ranges.allowed_span`, the range a refusal quotes): a link is no way around a
        slider (``Tf=0.001`` below its first step 0.1, ``Tf=1e-100``). Raise ``ValueError`` or ``TypeError``."""
        self.probe(values)
        now = {**self.scenario.values(), **values}
        for name, value in values.items():
            p = Scenario.param[name]
            if isinstance(p, param.Number) and not isinstance(p, param.Integer):
                lo, hi = allowed_span(now, name, soft=False)
                tol = 1e-9 * (p.step or 0.01)               # the ends are k * step in binary floating point
                if not lo - tol <= value <= hi + tol:
                    raise beyond_slider(p.step or 0.01)

    def fitting(self, values: dict) -> tuple[dict, dict[str, Refused]]:
        """The values that the scenario accepts together (:meth:`probe_link`: all of them if it can;
        else grown one at a time, in passes until none more fits), and the others with the reason
        each fails."""
        try:
            self.probe_link(values)
            return dict(values), {}
        except (ValueError, TypeError):
            pass
        kept, pending, why = {}, dict(values), {}
        grew = True
        while pending and grew:
            grew = False
            for k, v in list(pending.items()):
                try:
                    self.probe_link({**kept, k: v})
                except (ValueError, TypeError) as exc:
                    why[k] = (v, exc)
                else:
                    kept[k] = pending.pop(k)
                    grew = True
        return kept, {k: why[k] for k in pending}

    def apply_fitting(self, values: dict, apply: Callable[..., object]) -> list[str]:
        """Pass to ``apply`` (in one call, if any) the ``values`` that fit together; the refusal of each other.

        A value outside its parameter's own range is named with the range beside the values before
        the call; one that contradicts the others, with the range it allows after it.
        """
        good, bad = {}, []
        alone = Scenario()
        for k, v in values.items():
            try:
                setattr(alone, k, v)
            except (ValueError, TypeError) as exc:
                bad.append(self.refusal({k: v}, exc))
            else:
                good[k] = v
        kept, refused = self.fitting(good)
        if kept:
            apply(**kept)
        return bad + [self.refusal({k: v}, exc) for k, (v, exc) in refused.items()]

    def on_slider(self, name: str, value: float) -> float:
        """``value`` of parameter ``name`` rounded to its slider's step and clipped to its range now."""
        step = self.scenario.param[name].step or 0.01
        return on_step(np.clip(round(value / step) * step, *slider_range(self.scenario.values(), name)), step)

    def refusal(self, asked: dict, exc: Exception, now: dict | None = None) -> str:
        """Why ``asked`` was refused; for one number, its label and the range it allows beside the
        values ``now`` (the scenario's, by default)."""
        asked = {k: v for k, v in asked.items() if k != "replan"}
        if len(asked) == 1:
            (name, value), = asked.items()
            p = Scenario.param[name]
            if isinstance(p, param.Integer) and isinstance(value, (int, float)) and not isinstance(value, bool):
                try:
                    whole_number(value, Scenario.label_of(name), *p.bounds)
                except ValueError as refusal:
                    return str(refusal)
            elif isinstance(p, param.Number) and isinstance(value, (int, float)):
                lo, hi = slider_range(now if now is not None else self.scenario.values(), name, soft=False)
                return out_of_range(name, value, lo, hi, exc)
        return str(exc)

    def refuse(self, text: str, back_to: dict | None = None) -> tuple[str, list[tuple[str, object]]]:
        """The message of a refusal for ``text``, after putting the scenario back to ``back_to`` (if
        given); and what the roll-back changed (the message names it)."""
        changed = self.roll_back(back_to) if back_to is not None else []
        back = ""
        if changed:
            labels = ", ".join(f"{Scenario.label_of(k)} = {v:g}" if isinstance(v, float) else f"{Scenario.label_of(k)} = {v}"
                               for k, v in changed)
            back = f" Back to {labels}."
        return f"{text.rstrip('.')}.{back}", changed

    def set_quietly(self, values: dict) -> None:
        """Set scenario parameters without running them (a roll-back, a kept choice)."""
        self.adjusting = True
        try:
            self.scenario.param.update(**values)
        finally:
            self.adjusting = False

    def roll_back(self, good: dict) -> list[tuple[str, object]]:
        """Put the scenario back to the values ``good``; return what changed."""
        now = self.scenario.values()
        changed = {k: v for k, v in good.items() if now.get(k) != v}
        if changed:
            self.set_quietly(changed)
        return [(k, v) for k, v in changed.items() if k != "replan"]
