"""The range each slider offers: its soft bounds, narrowed by the other parameters and the budget.

Every end of a slider is then a value the page accepts (:func:`slider_range`).
"""
from __future__ import annotations

import math
from decimal import Decimal

from .rules import PAGE_RULES
from ftc_core import Scenario


def decimals_of(x: float) -> int:
    """Decimals of ``x`` as written: 0.005 -> 3, 2.25 -> 2, 1.0 -> 0."""
    return max(0, -Decimal(repr(float(x))).normalize().as_tuple().exponent)


def on_step(value: float, step: float) -> float:
    """A slider's ``value`` written with its ``step``'s decimals: the browser's
    ``start + k step`` in binary floating point (``-0.020000000000000018``) becomes ``-0.02``."""
    return round(float(value), decimals_of(step))


def _on_grid(b: float, step: float, up: bool, inclusive: bool) -> float:
    """The grid value ``k * step`` nearest to ``b`` on the valid side (beyond ``b`` if not inclusive)."""
    k = math.ceil(b / step - 1e-9) if up else math.floor(b / step + 1e-9)
    if not inclusive and abs(k * step - b) <= 1e-9 * step:
        k += 1 if up else -1
    return k * step


def allowed_span(values: dict, name: str, soft: bool = True) -> tuple[float, float]:
    """Start and end of the grid of parameter ``name``'s step that its soft bounds (with
    ``soft=False``, its own bounds), its own bounds and the other ``values`` allow; the value of
    ``name`` in ``values`` is not kept inside (:func:`slider_range` keeps it)."""
    p = Scenario.param[name]
    step = p.step or 0.01
    lo, hi = p.softbounds if soft and p.softbounds is not None else p.bounds
    (blo, bhi), (ilo, ihi) = p.bounds, p.inclusive_bounds
    dlo, dhi, idlo, idhi = Scenario.allowed_range(name, values, PAGE_RULES)
    start = max(_on_grid(b, step, True, inc) for b, inc in ((lo, True), (blo, ilo), (dlo, idlo)) if math.isfinite(b))
    end = min(_on_grid(b, step, False, inc) for b, inc in ((hi, True), (bhi, ihi), (dhi, idhi)) if math.isfinite(b))
    return float(start), float(end)


def slider_range(values: dict, name: str, soft: bool = True) -> tuple[float, float]:
    """Start and end of the slider of parameter ``name``: its soft bounds, narrowed to what its own
    bounds and the other ``values`` allow, on the grid of its step (:func:`allowed_span`). Both ends
    are valid values (the current value is kept inside, should it lie off the grid). With
    ``soft=False``, the whole range the scenario accepts now (a link may go beyond the sliders)."""
    start, end = allowed_span(values, name, soft)
    value = values[name]
    return float(min(start, value)), float(max(end, value))
