"""What a closed-loop run actually did: tracked, saturated or failed.

The fault classes of Section 5 are *predictions* made at the replanning instant.
:func:`outcome` judges the *record* of a run against the reference it followed
(``sim.ref``: the adapted one after replanning), so that the two can be put side
by side. The verdicts, in order of precedence:

* **failed** -- the run diverged, or the outputs missed the followed target by
  more than the tolerance once the loop had settled;
* **saturated** -- the target was reached, but a free input ``u'_i`` of (15)
  left ``[-S_i, S_i]`` for at least ``SATURATION_WINDOWS`` estimator windows in
  total: condition (2) of Section 4 did not hold;
* **tracked** -- the target was reached with the free inputs inside the limits.

The loop has *settled* a settling time of the error dynamics of (13)-(14) after
the last event that excites them: the arrival of the followed reference, or a
fault step, whose estimate (10)-(11) settles one window ``T_win`` after it.
When the record ends before that, the target cannot be judged: ``final_error``
is ``None`` and the run is judged on its last window instead, against the
reference it was following (the ``reason`` says so).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import inf, log, sqrt

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from . import display
from .arguments import require
from .simulation import OK, Simulation

TRACKED, SATURATED, FAILED = "tracked", "saturated", "failed"
VERDICTS = (TRACKED, SATURATED, FAILED)

SETTLING_FRACTION = 0.02
"""The error dynamics have settled when a unit offset has decayed below 2 %. After
a saturated transfer the error at arrival reaches 0.28 (Figs. 6-7 without
replanning); 2 % of it, 0.006, plus the noise-driven error 0.0045 stays well
inside the tolerance."""

TOLERANCE_PER_NOISE = 2.0
"""Tolerance on the final error per unit of noise half-width. The noise drives a
steady error of about 0.45 times its half-width (0.0045 for ±0.01, < 0.0065 over
seeds); twice the half-width, 0.02, is three times that and 15 times below the
0.30 left without compensation (``ftc=False``)."""

TOLERANCE_FLOOR = 0.01
"""Smallest tolerance, for runs without noise: the noise-free loop settles to
2e-4, and 0.01 is still 30 times below the uncompensated error 0.30."""

SATURATION_WINDOWS = 1.0
"""A run counts as saturated when the free inputs were outside the limits for at
least this many estimator windows ``T_win`` in total. The estimates (1), (10),
(11) average over a window, so isolated noise spikes do not count: the default
run has 3 such samples (3 ms), while the plan with ``Tf = 3`` saturates for
0.87 s; 0.1 s lies between them by a factor of about 10 either way."""

_PARAMS = ("S1", "S2", "K1", "K2", "K3", "Ts", "T_win", "noise", "fa1", "ta1", "fa2", "ta2", "loss1", "loss2")


@dataclass(frozen=True)
class Outcome:
    """Observed outcome of a closed-loop run, returned by :func:`outcome`.

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`: ``"tracked"``, ``"saturated"`` or ``"failed"``.
    reason : str
        The verdict in words, with the numbers it rests on.
    saturated_share : float
        Share of the samples in which ``|u'_i| > S_i`` for either input.
    saturated_share_per_input : tuple of float
        The same share for ``u'_1`` and ``u'_2`` separately.
    final_error : float or None
        Largest ``|F_j - F_j,target|`` over both outputs and ``t >= settled_from``;
        ``None`` if the record ends before ``settled_from`` or the run diverged.
    tolerance : float
        Largest final error that counts as reaching the target.
    arrival : float
        Arrival time of the followed reference [s].
    settled_from : float
        Time from which the loop has settled on the target [s]; may lie beyond the
        record, ``inf`` for gains without asymptotic stability.
    target : tuple of float
        Rest target ``(F1, F2)`` of the followed reference.
    """

    verdict: str
    reason: str
    saturated_share: float
    saturated_share_per_input: tuple[float, float]
    final_error: float | None
    tolerance: float
    arrival: float
    settled_from: float
    target: tuple[float, float]

    def __repr__(self) -> str:
        return display.text("Outcome", display.outcome_rows(self))

    def _repr_html_(self) -> str:
        """A summary table for Jupyter (:mod:`ftc_core.display`)."""
        return display.html("Outcome", display.outcome_rows(self))


@lru_cache(maxsize=256)
def settling_time(K1: float, K2: float, K3: float, fraction: float = SETTLING_FRACTION) -> float:
    """Settling time of the tracking-error dynamics of (13)-(14) [s].

    ``e1' = -K1 e1`` and ``e2'' + K2 e2' + K3 e2 = 0`` start from a unit offset
    (``e2'(0) = 0``); the result is the later of the times after which ``|e1|``,
    ``|e2|`` stay below ``fraction``. Exact for real poles; for complex poles the
    envelope ``(w_n / w_d) exp(-sigma t)`` is used (later by under half a period).
    ``inf`` if a gain leaves the dynamics not asymptotically stable.
    """
    if K1 <= 0 or K2 <= 0 or K3 <= 0:
        return inf
    T1 = log(1 / fraction) / K1
    disc = K2 * K2 - 4 * K3
    sigma = (K2 - sqrt(max(disc, 0.0))) / 2           # slowest decay rate of e2
    if disc < 0:
        T2 = log(sqrt(K3) / (sqrt(-disc) / 2) / fraction) / sigma
    else:                                             # monotone response: one crossing
        A = np.array([[0.0, 1.0], [-K3, -K2]])

        def e2(t: float) -> float:
            return expm(A * t)[0, 0] - fraction

        hi = 1 / sigma
        while e2(hi) > 0:
            hi *= 2
        T2 = brentq(e2, 0.0, hi, xtol=1e-12)
    return max(T1, T2)


def outcome(sim: Simulation) -> Outcome:
    """Judge what the run ``sim`` did: tracked, saturated or failed.

    Parameters
    ----------
    sim : Simulation
        A run of :func:`~ftc_core.simulate`; ``sim.params`` must hold the scenario
        values used here (limits, gains, ``Ts``, ``T_win``, noise and faults).

    Returns
    -------
    Outcome
        Verdict, reason and the numbers behind them; no field is NaN.

    Raises
    ------
    TypeError
        If ``sim`` is not a :class:`~ftc_core.Simulation`.
    ValueError
        If ``sim.params`` lacks a value, the record holds a non-finite value, or
        a run that did not diverge has no samples.
    """
    require("sim", sim, Simulation)
    p = sim.params
    missing = [k for k in _PARAMS if k not in p]
    if missing:
        raise ValueError(f"sim.params lacks {', '.join(missing)}")
    for name in ("t", "x", "u_free", "reference"):
        if not np.all(np.isfinite(getattr(sim, name))):
            raise ValueError(f"sim.{name} holds non-finite values")
    t, F, n = sim.t, sim.outputs, len(sim.t)
    if n == 0 and sim.status == OK:
        raise ValueError("sim has no samples")

    outside = np.abs(sim.u_free) > np.array([p["S1"], p["S2"]])
    count = int(outside.any(axis=1).sum())
    share = count / n if n else 0.0
    per_input = tuple(float(s) for s in outside.mean(axis=0)) if n else (0.0, 0.0)
    saturated_for = count * p["Ts"]
    saturated = saturated_for >= SATURATION_WINDOWS * p["T_win"]

    arrival, target = sim.ref.arrival, sim.ref.target
    tol = max(TOLERANCE_FLOOR, TOLERANCE_PER_NOISE * p["noise"])
    t_excited, cause = arrival, f"the followed reference arrives at {arrival:.3g} s"
    for i in (1, 2):                                  # fault steps within the record
        ta = p[f"ta{i}"]
        if (p[f"fa{i}"] != 0 or p[f"loss{i}"] != 0) and n and ta <= t[-1] and ta + p["T_win"] > t_excited:
            t_excited, cause = ta + p["T_win"], f"fault on actuator {i} at {ta:.3g} s, estimated one window later"
    settled_from = t_excited + settling_time(p["K1"], p["K2"], p["K3"])

    names = [f"u{i + 1}'" for i in range(2) if per_input[i] > 0]
    if names:
        sat_text = (f"{' and '.join(names)} left ±S on {100 * share:.3g} % of the samples "
                    f"({saturated_for:.3g} s, {'>=' if saturated else '<'} "
                    f"{SATURATION_WINDOWS:g} T_win = {SATURATION_WINDOWS * p['T_win']:.3g} s)")
    else:
        sat_text = "the free inputs stayed within ±S"
    goal = f"({target[0]:.3g}, {target[1]:.3g})"
    common = dict(saturated_share=share, saturated_share_per_input=per_input, tolerance=tol,
                  arrival=arrival, settled_from=settled_from, target=(float(target[0]), float(target[1])))

    if sim.status != OK:
        at = "" if sim.diverged_at is None else f" at {sim.diverged_at:.3g} s"
        return Outcome(FAILED, f"diverged{at}: {sim.reason}; {sat_text}", final_error=None, **common)
    judged = t >= settled_from
    if judged.any():
        final_error = float(np.max(np.abs(F[judged] - target)))
        missed = final_error > tol
        target_text = (f"{'missed' if missed else 'reached'} the target {goal}: error {final_error:.3g} "
                       f"from {settled_from:.3g} s on (tolerance {tol:.3g})")
    else:                                             # judge the last window against the followed reference
        final_error = None
        last = t >= t[-1] - p["T_win"]
        end_error = float(np.max(np.abs(F[last] - sim.reference[last])))
        missed = end_error > tol
        target_text = (f"target {goal} not judged: the loop settles at {settled_from:.3g} s ({cause}), "
                       f"after the record ends at {t[-1]:.3g} s; over the last window the outputs are "
                       f"{end_error:.3g} off the followed reference (tolerance {tol:.3g})")
    verdict = FAILED if missed else SATURATED if saturated else TRACKED
    return Outcome(verdict, f"{target_text}; {sat_text}", final_error=final_error, **common)
