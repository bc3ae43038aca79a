"""The tab plots in words (their text alternatives): the fault-tolerance map, the campaign's map and
matrix, and the estimator shoot-out, each computed from the data the plot draws (issue 33).

The time series' and the regions' words are in :mod:`app.words`, beside the badge's; these read the
tabs' own data: the map of :func:`ftc_core.fault_tolerance_map` and its margins, a
:class:`ftc_core.campaign.CampaignResult`, and the table of :func:`ftc_core.compare_estimators`.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .compute import Result
from .style import CLASS_NAMES
from .words import HIDDEN_WORDS, MAX_SPANS

if TYPE_CHECKING:
    import pandas as pd

    from ftc_core.campaign import CampaignResult
    from ftc_core.tolerance import FaultToleranceMap

SMALL_SHARE = 0.005
"""A share of a map below this (but above 0) is said as ``"under 1 %"``, never ``"0 %"``."""


def share_words(n: int, total: int) -> str:
    """``n`` of ``total`` as a percentage for a sentence: ``"42 %"``, ``"under 1 %"`` for a sliver
    (a class that is there is never said to be ``0 %``), ``"over 99 %"`` for all but a sliver."""
    if total <= 0:
        return "0 %"
    share = n / total
    if 0 < share < SMALL_SHARE:
        return "under 1 %"
    if 1 - SMALL_SHARE < share < 1:
        return "over 99 %"
    return f"{share:.0%}".replace("%", " %")


def _amplitudes(x: float, y: float) -> str:
    return f"({x:+.2f}, {y:+.2f})"


def map_cell(tmap: FaultToleranceMap, x: float, y: float) -> tuple[int, int] | None:
    """``(row, column)`` of the map's cell holding the amplitudes ``(x, y)``, or ``None`` when the point
    lies outside the map (or is not a number)."""
    if not (math.isfinite(x) and math.isfinite(y)):
        return None
    cells = []
    for grid, v in ((np.asarray(tmap.Fa1), x), (np.asarray(tmap.Fa2), y)):
        half = (grid[1] - grid[0]) / 2 if len(grid) > 1 else 0.5
        if not grid[0] - half <= v <= grid[-1] + half:
            return None
        cells.append(int(np.argmin(np.abs(grid - v))))
    return cells[1], cells[0]


def _interval(pair) -> str | None:
    lo, hi = (float(a) for a in pair)
    return None if math.isnan(lo) or math.isnan(hi) else f"[{lo:+.2f}, {hi:+.2f}]"


def tolerance_description(result: Result, hidden: str = "") -> str:
    """The fault-tolerance map in words: the map's span, each class's share of it, the single faults
    each actuator tolerates (the margins), and the class where the injected fault and its estimate lie;
    ``hidden`` (a poll's question): not the class of the injected fault, which the class votes on."""
    tmap = result.tolerance
    Fa1, Fa2, codes = np.asarray(tmap.Fa1), np.asarray(tmap.Fa2), np.asarray(tmap.classes)
    head = (f"Fault-tolerance map over F_a,1 from {Fa1[0]:+.2f} to {Fa1[-1]:+.2f} and F_a,2 from "
            f"{Fa2[0]:+.2f} to {Fa2[-1]:+.2f}")
    counts = np.bincount(codes.ravel().astype(int), minlength=len(CLASS_NAMES))
    present = [(name, int(n)) for name, n in zip(CLASS_NAMES, counts) if n]
    absent = [name for name, n in zip(CLASS_NAMES, counts) if not n]
    if len(present) == 1:
        classes = f"all of it {present[0][0]}"
    else:
        classes = ", ".join(f"{name} {share_words(n, codes.size)}" for name, n in present)
        classes += f" (no {' and no '.join(absent)} fault)" if absent else ""
    margins = []
    for i in (0, 1):
        tolerated = _interval(result.margins.accommodable[i])
        margins.append(f"F_a,{i + 1} in {tolerated}" if tolerated else f"no F_a,{i + 1}")
    where = HIDDEN_WORDS["class"] if hidden else _points_words(result)
    return (f"{head}: {classes}. A single fault is accommodable for {' and '.join(margins)} "
            f"(the other actuator healthy). {where[0].upper()}{where[1:]}.")


def _points_words(result: Result) -> str:
    """Where the injected fault and its estimate lie on the map, by the class of their cells."""
    tmap, v = result.tolerance, result.values
    said = []
    for what, (x, y) in (("the injected fault", (float(v["fa1"]), float(v["fa2"]))),
                         ("its estimate", tuple(float(a) for a in result.classification.Fa_hat))):
        cell = map_cell(tmap, x, y)
        if not (math.isfinite(x) and math.isfinite(y)):
            said.append(f"{what}: none")
        elif cell is None:
            said.append(f"{what} {_amplitudes(x, y)} lies outside the map")
        else:
            said.append(f"{what} {_amplitudes(x, y)} lies in the {CLASS_NAMES[int(tmap.classes[cell])]} part")
    return "; ".join(said)


def _values_words(name: str, values: np.ndarray) -> str:
    return (f"{name} ({len(values)} value{'s' if len(values) > 1 else ''}, "
            + (f"{values[0]:.3g})" if len(values) == 1 else f"{values[0]:.3g} to {values[-1]:.3g})"))


def campaign_description(result: CampaignResult | None, column: str, shown: str, labels: dict[str, str], crosses: bool) -> str:
    """The campaign's map and matrix in words: what each cell shows (``shown``, the map's colouring by
    ``column``), how many cells show each category, the cells without a case, the crossed cells
    (``crosses``: the map draws them) and the runs per predicted class and verdict; ``labels``: the
    page's label of each varied parameter. ``result`` ``None``: no campaign yet."""
    if result is None:
        return f"No campaign yet: the map will show the {shown} of each cell once a campaign has run."
    kx, ky = result.varied
    cells = result.map(column, kx, ky)
    n = cells.codes.size
    seeds = len(result.design.seeds)
    head = (f"Campaign map of the {shown} over {_values_words(labels[kx], cells.x_values)} \u00d7 "
            f"{_values_words(labels[ky], cells.y_values)}: {n} cells of {seeds} seed{'s' if seeds > 1 else ''} "
            f"each, {len(result.table)} of {result.n_cases} cases run")
    counts = [(c, int((cells.codes == k).sum())) for k, c in enumerate(cells.categories)]
    per = ", ".join(f"{c} in {m} cell{'s' if m != 1 else ''}" for c, m in counts if m)
    empty = int((cells.codes < 0).sum())
    text = f"{head}. Most frequent per cell (ties to the worse): {per or 'none'}"
    text += f"; {empty} cell{'s' if empty != 1 else ''} without a case" if empty else ""
    if crosses:
        rows, cols = np.nonzero(result.disagreement(kx, ky))
        at = [f"({labels[kx]} = {cells.x_values[c]:.3g}, {labels[ky]} = {cells.y_values[r]:.3g})"
              for r, c in zip(rows, cols)]
        more = len(at) - MAX_SPANS
        text += (f". Crossed, the online class differing from the static one: {len(at)} cell"
                 f"{'s' if len(at) != 1 else ''}" + (": " + ", ".join(at[:MAX_SPANS]) if at else "")
                 + (f" and {more} more" if more > 0 else ""))
    return text + ". " + confusion_words(result.confusion("offline_class"))


def confusion_words(table: pd.DataFrame) -> str:
    """The confusion matrix in words: the runs of each predicted (offline) class per verdict."""
    rows = []
    for c in table.index:
        runs = [f"{int(table.loc[c, v])} {v}" for v in table.columns]
        rows.append(f"{c} {', '.join(runs)}")
    return "Runs per predicted class: " + "; ".join(rows) + " (invalid cases left out)."


def _ms(x: float) -> str:
    return "not measured" if not math.isfinite(x) else f"{x * 1e3:.0f} ms"


def _best(table: pd.DataFrame, field: str, what: str, fmt) -> str:
    """``"shortest settling: savgol (60 ms)"``: the estimators with the smallest finite ``field``."""
    values = table[field].astype(float)
    finite = values[np.isfinite(values)]
    if len(table) < 2 or finite.empty:
        return ""
    low = finite.min()
    names = [str(n) for n, x in finite.items() if x == low]
    return f"{what}: {' and '.join(names)} ({fmt(low)})"


def estimators_description(table: pd.DataFrame) -> str:
    """The estimator shoot-out in words, from its table (:func:`ftc_core.compare_estimators`): per
    estimator the response of its estimates to the steps (the two estimate plots), the tracking error
    it ends with (the error plot) and its verdict, then the best of each where several are compared."""
    parts = []
    for name, row in table.iterrows():
        settling, delay, over = float(row["settling"]), float(row["delay"]), float(row["overshoot"])
        response = ("the estimate never settles after a step" if not math.isfinite(settling) else
                    f"the estimate settles {_ms(settling)} after a step (delay {_ms(delay)}, overshoot "
                    + ("not measured" if not math.isfinite(over) else f"{over:.1%}".replace("%", " %")) + ")")
        error = float(row["steady_error"])
        ends = "no steady error" if not math.isfinite(error) else f"tracking error {error:.2g} at the end"
        parts.append(f"{name}: {response}, {ends}, {row['verdict']}")
    best = [b for b in (_best(table, "settling", "shortest settling", _ms),
                        _best(table, "steady_error", "smallest steady error", lambda x: f"{x:.2g}")) if b]
    return ("Estimators compared (the steps' response measured without noise): " + "; ".join(parts) + "."
            + (" " + _sentence("; ".join(best)) if best else ""))


def _sentence(text: str) -> str:
    return text[:1].upper() + text[1:] + "."
