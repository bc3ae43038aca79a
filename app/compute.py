"""What a page computes for one scenario: the run, its classification and outcome, the regions.

:func:`compute_run` (the first phase: what a slider visibly changes) and
:func:`complete` (the second: the region and fault-tolerance maps) are pure
functions of a :class:`ftc_core.Scenario`, or of the :class:`ftc_core.FrozenScenario` that
:func:`check_page` returns, which they do not check again; :class:`app.state.DashboardState`
runs them, in the background on a server. :data:`PAGE_RULES` (the library's rules and
the page's work budget) keep a page's work bounded. Pages asking for the same checked scenario
share one computation and one :class:`Result` (:data:`SHARED`; the runs are bit-deterministic,
so this is exact): thirty pages following a lecturer cost one run.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import lru_cache, partial

import numpy as np

from ftc_core import (ESTIMATORS, FAMILIES, FaultToleranceMap, FaultToleranceMargins, FrozenScenario, Outcome, Scenario,
                      Simulation, classify, fault_tolerance_map, fault_tolerance_margins, jacobi_estimator,
                      min_transfer_time, nominal_limits, outcome, simulate)
# the page's rules live in app.rules; app.compute's public names of them stay (issue 34)
from .rules import PAGE_MAX_SAMPLES, PAGE_MAX_WINDOW, PAGE_RULES, check_page, check_values  # noqa: F401
from .shared import SharedResults

REGION_GRID = 100        # targets per axis of the reachable-region map
TOLERANCE_GRID = 61      # fault amplitudes per axis of the fault-tolerance map
N_LEVELS = 4             # T_min contours drawn: Tf and evenly spaced times up to Tf_max
FAULT_RANGE = 1.25       # the tolerance map spans |F_a,i| <= FAULT_RANGE * S_i (at least the softbounds)
SHARED_ENTRIES = 32      # results kept for the pages to share (runs and completed results together) ...
SHARED_BYTES = 64 << 20  # ... within this many bytes of arrays (a default run holds about 3.5 MB)
# parameters the offline fault-tolerance map does not depend on
TOLERANCE_IGNORES = frozenset({"name", "fa1", "fa2", "ta1", "ta2", "noise", "seed", "ftc", "estimator",
                               "replan", "K1", "K2", "K3", "Ts", "T_win", "T_end"})


@dataclass(frozen=True)
class RegionMap:
    """Minimal transfer times over a grid of targets (paper, Fig. 5).

    Attributes
    ----------
    F1, F2 : (m,), (p,) arrays
        Grid of targets ``F1(Tf)``, ``F2(Tf)``.
    T_min : (p, m) array
        Smallest transfer time from the start with the limits shifted by ``Fa_hat``
        (``inf`` where unreachable).
    T_min_fault_free : (p, m) array
        The same with the fault-free limits.
    levels : tuple of float
        Transfer times whose regions are drawn: ``Tf`` first, ``Tf_max`` last.
    Fa_hat : (2,) array
        Estimated fault amplitudes that shift the limits.
    u_min, u_max : (2,) arrays
        The shifted admissible intervals of the nominal inputs.
    family : str
        The reference family of the transfers (``Scenario.family``).
    """

    F1: np.ndarray
    F2: np.ndarray
    T_min: np.ndarray
    T_min_fault_free: np.ndarray
    levels: tuple
    Fa_hat: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    family: str = "bezier"


@dataclass(frozen=True)
class Result:
    """Everything the views draw, computed once per change.

    Attributes
    ----------
    scenario : ftc_core.FrozenScenario
        The checked scenario this result was computed from (the run's ``sim.scenario``).
    values : dict
        (property) Its parameter values by name, as a new dict.
    sim : ftc_core.Simulation
        The run shown (with the adapted reference when ``replanned``).
    unadapted : ftc_core.Simulation or None
        The same scenario without replanning, for comparison (only when ``replanned``).
    classification : ftc_core.classification.Classification
        Fault class, ``T_min``, replanning instant, estimated amplitudes, new target.
    region : RegionMap or None
        ``None`` until the second phase (:func:`complete`) has run.
    tolerance : ftc_core.FaultToleranceMap or None
        Fault class over a grid of amplitudes ``(F_a1, F_a2)`` (second phase).
    margins : ftc_core.FaultToleranceMargins or None
        Largest tolerated single faults per actuator and sign (second phase).
    outcome : ftc_core.Outcome
        What the shown run did: tracked, saturated or failed.
    delay, cutoff : float
        Delay [s] and cutoff [Hz] of the derivative estimator (eq. (1), or Jacobi N = 1); NaN for
        the Savitzky-Golay and Kalman estimators.
    run_time : float
        Wall time of the whole computation [s].
    """

    scenario: FrozenScenario
    sim: Simulation
    unadapted: Simulation | None
    classification: object
    outcome: Outcome
    delay: float
    cutoff: float
    run_time: float
    region: RegionMap | None = None
    tolerance: FaultToleranceMap | None = None
    margins: FaultToleranceMargins | None = None

    @property
    def values(self) -> dict:
        """The parameter values of :attr:`scenario` by name (a new dict)."""
        return dict(self.scenario)

    @property
    def complete(self) -> bool:
        """Whether the regions and the fault-tolerance map are computed too."""
        return self.region is not None

    @property
    def replanned(self) -> bool:
        """Whether the shown run switched to an adapted reference."""
        return self.unadapted is not None


def region_axes(values: dict) -> tuple[np.ndarray, np.ndarray]:
    """Target grid of the reachable-region map.

    It covers the scenario's soft bounds of the target sliders, widened to
    contain the start and the target, so the axes stay put while faults,
    limits or times change.
    """
    lo1, hi1 = Scenario.param.F1_target.softbounds
    lo2, hi2 = Scenario.param.F2_target.softbounds
    F1s = (values["F1_start"], values["F1_target"])
    F2s = (values["F2_start"], values["F2_target"])
    lo1, hi1 = min(lo1, *F1s), max(hi1, *F1s)
    lo2, hi2 = min(lo2, *F2s), max(hi2, *F2s)
    pad1, pad2 = 0.05 * (hi1 - lo1), 0.05 * (hi2 - lo2)
    return (np.linspace(max(lo1 - pad1, 0.02), hi1 + pad1, REGION_GRID),
            np.linspace(lo2 - pad2, hi2 + pad2, REGION_GRID))


def transfer_levels(Tf: float, Tf_max: float, n: int = N_LEVELS) -> tuple:
    """``Tf`` and ``n - 1`` evenly spaced larger transfer times up to ``Tf_max``."""
    if Tf_max <= Tf:
        return (float(Tf),)
    return tuple(float(v) for v in np.linspace(Tf, Tf_max, n))


def _key(values: dict, ignore: frozenset = frozenset({"name"})) -> tuple:
    return tuple(sorted((k, v) for k, v in values.items() if k not in ignore))


@lru_cache(maxsize=64)
def _fault_free_T_min(start: tuple, lo: tuple, hi: tuple, axes_key: tuple, family: str) -> np.ndarray:
    G1, G2 = np.meshgrid(np.linspace(*axes_key[0]), np.linspace(*axes_key[1]))
    out = min_transfer_time(start, G1, G2, lo, hi, family=FAMILIES[family])
    out.setflags(write=False)
    return out


def compute_region(scenario: Scenario | FrozenScenario, Fa_hat) -> RegionMap:
    """:class:`RegionMap` of ``scenario`` (in its reference family) with the limits shifted by ``Fa_hat``."""
    v = _values(scenario)
    F1, F2 = region_axes(v)
    G1, G2 = np.meshgrid(F1, F2)
    Fa_hat = np.asarray(Fa_hat, dtype=float)
    u_min, u_max = nominal_limits(scenario, Fa_hat)
    start = (v["F1_start"], v["F2_start"])
    family = v["family"]
    T_min = min_transfer_time(start, G1, G2, u_min, u_max, family=FAMILIES[family])
    lo, hi = (tuple(float(a) for a in lim) for lim in nominal_limits(scenario))
    free = _fault_free_T_min(start, lo, hi, ((F1[0], F1[-1], len(F1)), (F2[0], F2[-1], len(F2))), family)
    return RegionMap(F1=F1, F2=F2, T_min=T_min, T_min_fault_free=free,
                     levels=transfer_levels(v["Tf"], v["Tf_max"]), Fa_hat=Fa_hat,
                     u_min=np.asarray(u_min), u_max=np.asarray(u_max), family=family)


def tolerance_axes(values: dict) -> tuple[np.ndarray, np.ndarray]:
    """Fault amplitudes spanned by the fault-tolerance map."""
    axes = []
    for i in (1, 2):
        lo, hi = getattr(Scenario.param, f"fa{i}").softbounds
        half = max(FAULT_RANGE * values[f"S{i}"], -lo, hi)
        axes.append(np.linspace(-half, half, TOLERANCE_GRID))
    return axes[0], axes[1]


@lru_cache(maxsize=32)
def _tolerance(key: tuple) -> tuple[FaultToleranceMap, FaultToleranceMargins]:
    values = dict(key)
    scenario = Scenario(**values)
    return fault_tolerance_map(scenario, *tolerance_axes(values)), fault_tolerance_margins(scenario)


def compute_tolerance(scenario: Scenario | FrozenScenario) -> tuple[FaultToleranceMap, FaultToleranceMargins]:
    """Fault-tolerance map and margins of ``scenario``, cached on the parameters they depend on
    (start, target, limits, margins, transfer times)."""
    return _tolerance(_key(_values(scenario), TOLERANCE_IGNORES))


def _values(scenario: Scenario | FrozenScenario) -> dict:
    """The parameter values of ``scenario`` by name."""
    return dict(scenario) if isinstance(scenario, FrozenScenario) else scenario.values()


@lru_cache(maxsize=64)
def estimator_figures(name: str, T_win: float, Ts: float) -> tuple[float, float]:
    """Delay [s] and cutoff [Hz] of the derivative estimator of fault estimator ``name``: the Jacobi
    differentiator of its ``jacobi_N`` in :data:`ftc_core.ESTIMATORS` (eq. (1) for ``N = 0``); NaN for
    the others (no such pair).
    Cached: the cutoff is a search."""
    N = getattr(ESTIMATORS.get(name), "jacobi_N", None)    # the registry now: an entry added later too
    if N is None:
        return math.nan, math.nan
    est = jacobi_estimator(T_win, Ts, N=N)
    return est.delay, est.cutoff


def _checked(scenario: Scenario | FrozenScenario) -> FrozenScenario:
    """``scenario`` itself if it is frozen (it was checked when it was built, by :func:`check_page` on
    the page), else :func:`check_page` of it."""
    return scenario if isinstance(scenario, FrozenScenario) else check_page(scenario)


SHARED: SharedResults[Result] = SharedResults(SHARED_ENTRIES, SHARED_BYTES)
"""The latest results, shared by every page of this process that asks for the same scenario."""


def shared_key(values) -> tuple:
    """What identifies a scenario's results: every value but ``name``, exactly (``repr``: ``-0.0`` is
    not ``0.0``, ``1`` is not ``1.0``)."""
    return tuple(sorted((k, repr(v)) for k, v in values.items() if k != "name"))


def compute_run(scenario: Scenario | FrozenScenario) -> Result:
    """First phase: the run, its classification and its outcome (what the time series and the
    badge show); the regions and the tolerance map are left to :func:`complete`.

    A run that diverges is a result like any other: its record stops at ``sim.diverged_at``
    and its outcome says it failed there. A ``Scenario`` is checked (:func:`check_page`); a
    ``FrozenScenario`` (what :func:`check_page` returns) is not checked again. The same checked
    scenario asked for again, or by several pages at once, gives the same :class:`Result`,
    computed once (:data:`SHARED`; its arrays are read-only).

    Raises
    ------
    ValueError
        If :mod:`ftc_core` or the page's budget rejects the parameters (the message names them).
    """
    s = _checked(scenario)
    return SHARED.get(("run", shared_key(s)), partial(_run, s))


def is_shared(scenario: FrozenScenario) -> bool:
    """Whether :func:`compute_run` and :func:`complete` of the checked ``scenario`` are both kept in
    :data:`SHARED`: asking for them then computes nothing (a lecture's followers of a run already made)."""
    key = shared_key(scenario)
    return SHARED.holds(("run", key)) and SHARED.holds(("complete", shared_key(_values(scenario))))


def _run(s: FrozenScenario) -> Result:
    t0 = time.perf_counter()
    sim = simulate(s)
    classification = classify(s, sim)                 # a replanned run carries its own
    unadapted = None
    if s.replan:                                      # the run without adaptation (itself if none was needed)
        unadapted = sim if sim.unadapted is None else sim.unadapted
    delay, cutoff = estimator_figures(s.estimator, s.T_win, s.Ts)
    return Result(scenario=s, sim=sim, unadapted=unadapted,
                  classification=classification, outcome=outcome(sim), delay=delay, cutoff=cutoff,
                  run_time=time.perf_counter() - t0)


def complete(result: Result, scenario: Scenario | FrozenScenario) -> Result:
    """Second phase: ``result`` with the region map (limits shifted by the estimated faults)
    and the fault-tolerance map and margins (``scenario`` is not checked: ``result`` was computed
    from it, so the scenario alone identifies the completed result shared in :data:`SHARED`)."""
    return SHARED.get(("complete", shared_key(_values(scenario))), partial(_complete, result, scenario))


def _complete(result: Result, scenario: Scenario | FrozenScenario) -> Result:
    t0 = time.perf_counter()
    region = compute_region(scenario, result.classification.Fa_hat)
    tolerance, margins = compute_tolerance(scenario)
    return replace(result, region=region, tolerance=tolerance, margins=margins,
                   run_time=result.run_time + time.perf_counter() - t0)


def compute(scenario: Scenario | FrozenScenario) -> Result:
    """Both phases: everything the views need for ``scenario``, checked once."""
    s = _checked(scenario)
    return complete(compute_run(s), s)
