"""The range each slider offers: its soft bounds, narrowed by the other parameters and the budget.

Every end of a slider is then a value the page accepts (:func:`slider_range`).
"""
from __future__ import annotations

import math
from decimal import Decimal

from .compute import PAGE_MAX_SAMPLES, PAGE_MAX_WINDOW
from ftc_core import Scenario


def decimals_of(x: float) -> int:
    """Decimals of ``x`` as written: 0.005 -> 3, 2.25 -> 2, 1.0 -> 0."""
    return max(0, -Decimal(repr(float(x))).normalize().as_tuple().exponent)


def on_step(value: float, step: float) -> float:
    """A slider's ``value`` written with its ``step``'s decimals: the browser's
    ``start + k step`` in binary floating point (``-0.020000000000000018``) becomes ``-0.02``."""
    return round(float(value), decimals_of(step))


def _dynamic_limits(v: dict, name: str) -> tuple[float, float, bool, bool]:
    """Limits of parameter ``name`` set by the other values ``v`` (``lo, hi`` and whether each is
    inclusive), from :meth:`Scenario.validate` and :func:`app.compute.check_budget`."""
    limits = {
        "Tf": (-math.inf, min(v["T_end"] - v["t_start"], v["Tf_max"]), True, True),
        "Tf_max": (v["Tf"], math.inf, True, True),
        "T_end": (v["t_start"] + v["Tf"], PAGE_MAX_SAMPLES * v["Ts"], True, True),
        "t_start": (-math.inf, v["T_end"] - v["Tf"], True, True),
        "T_win": (2 * v["Ts"], PAGE_MAX_WINDOW * v["Ts"], True, True),
        "Ts": (max(v["T_end"] / PAGE_MAX_SAMPLES, v["T_win"] / PAGE_MAX_WINDOW), v["T_win"] / 2, True, True),
        "eps1": (-math.inf, v["S1"], True, False), "eps2": (-math.inf, v["S2"], True, False),
        "S1": (v["eps1"], math.inf, False, True), "S2": (v["eps2"], math.inf, False, True),
    }
    return limits.get(name, (-math.inf, math.inf, True, True))


def _on_grid(b: float, step: float, up: bool, inclusive: bool) -> float:
    """The grid value ``k * step`` nearest to ``b`` on the valid side (beyond ``b`` if not inclusive)."""
    k = math.ceil(b / step - 1e-9) if up else math.floor(b / step + 1e-9)
    if not inclusive and abs(k * step - b) <= 1e-9 * step:
        k += 1 if up else -1
    return k * step


def slider_range(values: dict, name: str, soft: bool = True) -> tuple[float, float]:
    """Start and end of the slider of parameter ``name``: its soft bounds, narrowed to what its own
    bounds and the other ``values`` allow, on the grid of its step. Both ends are valid values
    (the current value is kept inside, should it lie off the grid). With ``soft=False``, the whole
    range the scenario accepts now (a link may go beyond the sliders)."""
    p = Scenario.param[name]
    step = p.step or 0.01
    lo, hi = p.softbounds if soft and p.softbounds is not None else p.bounds
    (blo, bhi), (ilo, ihi) = p.bounds, p.inclusive_bounds
    dlo, dhi, idlo, idhi = _dynamic_limits(values, name)
    start = max(_on_grid(b, step, True, inc) for b, inc in ((lo, True), (blo, ilo), (dlo, idlo)) if math.isfinite(b))
    end = min(_on_grid(b, step, False, inc) for b, inc in ((hi, True), (bhi, ihi), (dhi, idhi)) if math.isfinite(b))
    value = values[name]
    return float(min(start, value)), float(max(end, value))
