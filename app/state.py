"""The per-session state: one :class:`ftc_core.Scenario`, one computed :class:`Result`.

:class:`DashboardState` is the dashboard's data store. It watches every
parameter of its scenario and, once per change (a preset or a click sets
several parameters in one batch), runs the heavy work: the simulation, the
classification, the reachable-region map and the fault-tolerance map. It then
publishes a :class:`Result` that the views draw from. A parameter
combination that :mod:`ftc_core` rejects, a diverged run or any other failure
sets :attr:`DashboardState.message` and keeps the last good result.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import panel as pn
import param

from ftc_core import (FaultToleranceMap, FaultToleranceMargins, Outcome, Scenario, Simulation, classify,
                      fault_tolerance_map, fault_tolerance_margins, jacobi_estimator, min_transfer_time,
                      nominal_limits, outcome, simulate)

log = logging.getLogger(__name__)

REGION_GRID = 100        # targets per axis of the reachable-region map
TOLERANCE_GRID = 61      # fault amplitudes per axis of the fault-tolerance map
N_LEVELS = 4             # T_min contours drawn: Tf and evenly spaced times up to Tf_max
FAULT_RANGE = 1.25       # the tolerance map spans |F_a,i| <= FAULT_RANGE * S_i (at least the softbounds)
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
    """

    F1: np.ndarray
    F2: np.ndarray
    T_min: np.ndarray
    T_min_fault_free: np.ndarray
    levels: tuple
    Fa_hat: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray


@dataclass(frozen=True)
class Result:
    """Everything the views draw, computed once per change.

    Attributes
    ----------
    values : dict
        The scenario's parameter values of this run.
    sim : ftc_core.Simulation
        The run shown (with the adapted reference when ``replanned``).
    unadapted : ftc_core.Simulation or None
        The same scenario without replanning, for comparison (only when ``replanned``).
    classification : ftc_core.classification.Classification
        Fault class, ``T_min``, replanning instant, estimated amplitudes, new target.
    region : RegionMap
    tolerance : ftc_core.FaultToleranceMap
        Fault class over a grid of amplitudes ``(F_a1, F_a2)``.
    margins : ftc_core.FaultToleranceMargins
        Largest tolerated single faults per actuator and sign.
    outcome : ftc_core.Outcome
        What the shown run did: tracked, saturated or failed.
    delay, cutoff : float
        Delay [s] and cutoff [Hz] of the derivative estimator eq. (1).
    run_time : float
        Wall time of the whole computation [s].
    """

    values: dict
    sim: Simulation
    unadapted: Simulation | None
    classification: object
    region: RegionMap
    tolerance: FaultToleranceMap
    margins: FaultToleranceMargins
    outcome: Outcome
    delay: float
    cutoff: float
    run_time: float

    @property
    def replanned(self) -> bool:
        """Whether the shown run switched to an adapted reference."""
        return self.unadapted is not None


class RunDiverged(RuntimeError):
    """The closed loop left the domain of the model; the message says where."""


def scenario_values(scenario: Scenario) -> dict:
    """The parameter values of ``scenario`` without its name."""
    return {k: v for k, v in scenario.param.values().items() if k != "name"}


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
def _fault_free_T_min(start: tuple, lo: tuple, hi: tuple, axes_key: tuple) -> np.ndarray:
    G1, G2 = np.meshgrid(np.linspace(*axes_key[0]), np.linspace(*axes_key[1]))
    out = min_transfer_time(start, G1, G2, lo, hi)
    out.setflags(write=False)
    return out


def compute_region(scenario: Scenario, Fa_hat) -> RegionMap:
    """:class:`RegionMap` of ``scenario`` with the limits shifted by ``Fa_hat``."""
    v = scenario_values(scenario)
    F1, F2 = region_axes(v)
    G1, G2 = np.meshgrid(F1, F2)
    Fa_hat = np.asarray(Fa_hat, dtype=float)
    u_min, u_max = nominal_limits(scenario, Fa_hat)
    start = (v["F1_start"], v["F2_start"])
    T_min = min_transfer_time(start, G1, G2, u_min, u_max)
    lo, hi = (tuple(float(a) for a in lim) for lim in nominal_limits(scenario))
    free = _fault_free_T_min(start, lo, hi, ((F1[0], F1[-1], len(F1)), (F2[0], F2[-1], len(F2))))
    return RegionMap(F1=F1, F2=F2, T_min=T_min, T_min_fault_free=free,
                     levels=transfer_levels(v["Tf"], v["Tf_max"]), Fa_hat=Fa_hat,
                     u_min=np.asarray(u_min), u_max=np.asarray(u_max))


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


def compute_tolerance(scenario: Scenario) -> tuple[FaultToleranceMap, FaultToleranceMargins]:
    """Fault-tolerance map and margins of ``scenario``, cached on the parameters they depend on
    (start, target, limits, margins, transfer times)."""
    return _tolerance(_key(scenario_values(scenario), TOLERANCE_IGNORES))


@lru_cache(maxsize=64)
def estimator_figures(T_win: float, Ts: float) -> tuple[float, float]:
    """Delay [s] and cutoff [Hz] of the derivative estimator eq. (1) (cached: the cutoff is a search)."""
    est = jacobi_estimator(T_win, Ts)
    return est.delay, est.cutoff


def compute(scenario: Scenario) -> Result:
    """Run everything the views need for ``scenario``, once.

    Raises
    ------
    ValueError
        If :mod:`ftc_core` rejects the parameters (the message names them).
    RunDiverged
        If the shown run diverged.
    """
    t0 = time.perf_counter()
    scenario.validate()
    sim = simulate(scenario)
    if sim.status != "ok":
        raise RunDiverged(f"The run diverged at t = {sim.diverged_at:.2f} s ({sim.reason}).")
    classification = classify(scenario, sim)          # a replanned run carries its own
    unadapted = None
    if scenario.replan:                               # the run without adaptation (itself if none was needed)
        unadapted = sim if sim.unadapted is None else sim.unadapted
    region = compute_region(scenario, classification.Fa_hat)
    tolerance, margins = compute_tolerance(scenario)
    delay, cutoff = estimator_figures(scenario.T_win, scenario.Ts)
    return Result(values=scenario_values(scenario), sim=sim, unadapted=unadapted,
                  classification=classification, region=region, tolerance=tolerance, margins=margins,
                  outcome=outcome(sim), delay=delay, cutoff=cutoff, run_time=time.perf_counter() - t0)


class DashboardState(param.Parameterized):
    """One session's scenario and its latest good :class:`Result`.

    Every accepted change of the scenario (one parameter, or a batch from a
    preset, a click or a link) triggers one :func:`compute`. A change that
    :mod:`ftc_core` rejects, or whose run diverges or fails, is rolled back: the
    scenario returns to the values of the shown result, :attr:`message` says
    what was refused (by the slider's label) and why, and :attr:`rejected` fires
    so that the widgets show the restored values. The page therefore never
    stays on a value that it does not plot.
    """

    scenario = param.ClassSelector(class_=Scenario, constant=True,
                                   doc="The single source of truth of this session.")
    auto_replan = param.Boolean(False, label="Replan automatically",
                                doc="Replan automatically as soon as a fault is classified.")
    result = param.ClassSelector(class_=Result, default=None, allow_None=True, constant=True,
                                 doc="Latest good result.")
    message = param.String("", constant=True,
                           doc="Why the latest change was not applied (empty when it was).")
    rejected = param.Event(doc="Fires after a rejected change has been rolled back.")

    def __init__(self, scenario: Scenario | None = None, **params):
        super().__init__(scenario=scenario if scenario is not None else Scenario(), **params)
        self._adjusting = False
        names = [p for p in self.scenario.param if p != "name"]
        self.scenario.param.watch(self._on_scenario, names)
        self.recompute()

    # -- user actions -------------------------------------------------------------
    def apply_replanning(self) -> None:
        """Rerun the current scenario with the adapted reference (``Scenario.replan``)."""
        self.update(replan=True)

    def update(self, **values) -> bool:
        """Set several scenario parameters at once (one run); ``True`` if applied.

        The values are checked on a copy first (each parameter's range and the
        combinations of :meth:`Scenario.validate`); a rejected change leaves the
        scenario as it was and sets :attr:`message`. Unless ``replan`` is among
        the values, a change runs the original plan (or replans, with
        :attr:`auto_replan`).
        """
        asked = values
        values = {"replan": self.auto_replan, **values}
        if self.auto_replan:
            values["replan"] = True
        try:
            probe = self.scenario.copy()
            probe.param.update(**values)
            probe.validate()
        except (ValueError, TypeError) as exc:
            self._reject(self._refusal(asked, exc))
            return False
        self._adjusting = True
        try:
            self.scenario.param.update(**values)
        finally:
            self._adjusting = False
        return self.recompute()

    def apply_each(self, values: dict) -> None:
        """Apply the acceptable ones of ``values`` (one run) and report the others.

        Used for values from a shared link, which may be out of bounds or malformed.
        """
        good, bad = {}, []
        probe = Scenario()
        for k, v in values.items():
            try:
                setattr(probe, k, v)
            except (ValueError, TypeError) as exc:
                bad.append(str(exc))
            else:
                good[k] = v
        applied = self.update(**good)
        if bad:
            self._reject("Some values of the link were ignored: " + "; ".join(bad), roll_back=False)
        elif not applied:
            self._reject(f"The link's values were not applied: {self.message}", roll_back=False)

    def load(self, values: dict) -> bool:
        """Reset the scenario to its defaults, then apply ``values`` (one run)."""
        defaults = {k: p.default for k, p in Scenario.param.objects("existing").items() if k != "name"}
        return self.update(**{**defaults, **values})

    def set_target(self, F1: float, F2: float) -> bool:
        """Move the target, rounded to the sliders' step and clipped to their ranges.

        If the run to the new target is refused (it diverges, say), the target
        stays where it was and :attr:`message` says why.
        """
        new, values = {}, scenario_values(self.scenario)
        for name, v in (("F1_target", F1), ("F2_target", F2)):
            step = self.scenario.param[name].step or 0.01
            new[name] = float(np.clip(round(v / step) * step, *slider_range(values, name)))
        return self.update(**new)

    # -- machinery -----------------------------------------------------------------
    @param.depends("auto_replan", watch=True)
    def _on_auto(self) -> None:
        self.update(replan=self.auto_replan)

    def _on_scenario(self, *events: param.parameterized.Event) -> None:
        """A parameter was set directly (not through :meth:`update`): run it, or roll it back."""
        if self._adjusting:
            return
        names = {e.name for e in events}
        want = self.auto_replan or ("replan" in names and self.scenario.replan)
        if self.scenario.replan != want:
            self._adjusting = True
            try:
                self.scenario.replan = want
            finally:
                self._adjusting = False
        try:
            self.scenario.validate()
        except ValueError as exc:
            self._reject(str(exc))
            return
        self.recompute()

    def recompute(self) -> bool:
        """Compute the current scenario; publish the result, or roll back and say why."""
        try:
            result = compute(self.scenario)
        except (ValueError, RunDiverged) as exc:
            self._reject(str(exc))
            return False
        except Exception as exc:        # never a traceback in the page; the log keeps it
            log.exception("computation failed")
            self._reject(f"The computation failed ({type(exc).__name__}: {exc})")
            return False
        with pn.io.hold(), param.edit_constant(self):
            self.param.update(result=result, message="")
        return True

    def _refusal(self, asked: dict, exc: Exception) -> str:
        """Why ``asked`` was refused; for one slider, its label and the range it allows now."""
        if len(asked) == 1:
            (name, value), = asked.items()
            p = Scenario.param[name]
            if isinstance(p, param.Number) and not isinstance(p, param.Integer) and isinstance(value, (int, float)):
                lo, hi = slider_range(scenario_values(self.scenario), name, soft=False)
                return f"{label_of(name)} = {value:g} is not allowed: it must be in [{lo:g}, {hi:g}] now ({exc})"
        return str(exc)

    def _reject(self, text: str, roll_back: bool = True) -> None:
        """Say why a change was refused; restore the shown result's values (or the defaults)."""
        changed = self._roll_back() if roll_back else []
        back = ""
        if changed:
            labels = ", ".join(f"{label_of(k)} = {v:g}" if isinstance(v, float) else f"{label_of(k)} = {v}"
                               for k, v in changed)
            back = f" Back to {labels}."
        with param.edit_constant(self):
            self.message = f"{text.rstrip('.')}.{back}"
        self.param.trigger("rejected")

    def _roll_back(self) -> list[tuple[str, object]]:
        """Put the scenario back to the values of the shown result; return what changed."""
        good = self.result.values if self.result is not None else None
        if good is None:                                    # nothing shown yet: the defaults
            good = {k: p.default for k, p in Scenario.param.objects("existing").items() if k != "name"}
        now = scenario_values(self.scenario)
        changed = {k: v for k, v in good.items() if now.get(k) != v}
        if changed:
            self._adjusting = True
            try:
                self.scenario.param.update(**changed)
            finally:
                self._adjusting = False
        if self.result is None and changed:
            self.recompute()
        return [(k, v) for k, v in changed.items() if k != "replan"]


def _dynamic_limits(v: dict, name: str) -> tuple[float, float, bool, bool]:
    """Limits of parameter ``name`` set by the other values ``v`` (``lo, hi`` and whether each is
    inclusive), from :meth:`Scenario.validate`."""
    limits = {
        "Tf": (-math.inf, min(v["T_end"] - v["t_start"], v["Tf_max"]), True, True),
        "Tf_max": (v["Tf"], math.inf, True, True),
        "T_end": (v["t_start"] + v["Tf"], math.inf, True, True),
        "t_start": (-math.inf, v["T_end"] - v["Tf"], True, True),
        "T_win": (2 * v["Ts"], math.inf, True, True),
        "Ts": (-math.inf, v["T_win"] / 2, True, True),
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


def label_of(name: str) -> str:
    """The page's label of scenario parameter ``name``."""
    return Scenario.param[name].label or name
