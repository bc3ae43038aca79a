"""Orchestration: simulate a scenario, classify its faults, replan (paper, Sections 4-6).

The layers below do one job each: :mod:`ftc_core.simulation` follows a given
reference, :mod:`ftc_core.classification` classifies detected faults and
proposes adaptations. This module puts them together; nothing below imports it.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import replace

from .arguments import require
from .budget import check_work
from .classification import Classification, classify_offline, online_events, summarize
from .model import PAPER_BODY, RigidBody
from .scenario import Scenario
from .simulation import Simulation, follow, scenario_reference


def simulate(scenario: Scenario, body: RigidBody = PAPER_BODY, max_work: float | None = None) -> Simulation:
    """Simulate the closed loop of ``scenario``.

    The plant (2) is integrated by RK4 under zero-order hold (split at the
    fault times); measurements carry uniform noise (deterministic for
    ``seed``); the controller (15) runs at ``Ts`` with the derivative and fault
    estimates of ``scenario.estimator``.

    With ``scenario.replan`` the faults are detected and classified online and
    the loop switches to the adapted reference at each replanning instant
    ``t_r`` (Section 6): the run is repeated from the start with the new
    reference, which is identical up to ``t_r`` because everything is causal.
    The result then carries the run's :class:`Classification` and, if the
    reference was adapted, the ``unadapted`` run.

    Parameters
    ----------
    scenario : Scenario
    body : RigidBody
        The plant model; the paper's by default.
    max_work : float, optional
        Refuse a run whose estimated work exceeds this many multiply-adds
        (:func:`~ftc_core.budget.estimated_work`); default
        :data:`~ftc_core.budget.MAX_WORK`, about 30 s.

    Raises
    ------
    TypeError
        If ``scenario`` is not a :class:`Scenario` or ``body`` not a :class:`RigidBody`.
    ValueError
        If the parameters are inconsistent (see :meth:`Scenario.validate`) or the
        run's estimated work exceeds ``max_work``.

    Returns
    -------
    Simulation
        With ``status="diverged"`` and arrays cut before ``diverged_at`` if ``F1``
        reached 0 or a state blew up; never NaN-filled.
    """
    require("scenario", scenario, Scenario)
    require("body", body, RigidBody)
    scenario.validate()
    check_work(scenario, max_work)
    ref = scenario_reference(scenario)
    sim = follow(scenario, ref, body=body)
    if not scenario.replan:
        return sim
    events, final, _ = online_events(scenario, sim, adapt=True, body=body,
                                     rerun=lambda r: follow(scenario, r, body=body))
    return replace(final, ref_original=ref, unadapted=None if final is sim else sim,
                   classification=summarize(scenario, events, ref, body))


def _check_metric(metric) -> None:
    """Raise ``ValueError`` naming ``metric`` unless it is a pair of finite weights > 0."""
    try:
        ok = len(metric) == 2 and all(isinstance(w, numbers.Real) and not isinstance(w, bool)
                                      and math.isfinite(w) and w > 0 for w in metric)
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"metric must be a pair (w1, w2) of finite weights > 0, got {metric!r}")


def classify(scenario: Scenario, sim: Simulation | None = None, mode: str = "online", metric=(1.0, 1.0),
             body: RigidBody = PAPER_BODY) -> Classification:
    """Classify the scenario's actuator faults.

    Parameters
    ----------
    scenario : Scenario
    sim : Simulation, optional
        Online mode: the run whose fault estimates are used (simulated if omitted).
    mode : {"online", "offline"}
        ``"offline"``: the faults ``fa1, fa2`` are known from the start (Fig. 5).
        ``"online"``: faults are detected and estimated in the closed loop and
        classified at each replanning instant ``t_r`` from the reference state.
    metric : (w1, w2)
        Weights (finite, > 0) of the distance used to propose a new target for a severe fault.
    body : RigidBody
        The plant model; the paper's by default.

    Returns
    -------
    Classification
        Online: the run's class, the worst over its detection ``events``
        (``decisive`` is the event that set it), ``"no fault"`` without a
        detection; ``plan_feasible`` and ``T_min_fault_free`` say whether the
        fault-free plan fits the limits within ``Tf``.

    Raises
    ------
    TypeError
        Naming the argument, if ``scenario``, ``sim`` or ``body`` is of another type.
    ValueError
        If ``mode`` or ``metric`` is not one allowed, or the parameters are inconsistent.
    """
    require("scenario", scenario, Scenario)
    if sim is not None:
        require("sim", sim, Simulation)
    require("body", body, RigidBody)
    if mode not in ("online", "offline"):
        raise ValueError(f"mode must be 'online' or 'offline', got {mode!r}")
    _check_metric(metric)
    scenario.validate()
    if mode == "offline":
        return classify_offline(scenario, metric=metric, body=body)
    if sim is None:
        sim = follow(scenario, scenario_reference(scenario), body=body)
    if sim.classification is not None:                 # a replanned run carries its own
        return sim.classification
    events, _, _ = online_events(scenario, sim, adapt=False, metric=metric, body=body)
    return summarize(scenario, events, sim.ref_original, body)
