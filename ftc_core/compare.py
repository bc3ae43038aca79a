"""The fault estimators side by side: one scenario, the same closed loop, the same noise.

:func:`compare_estimators` runs the scenario once per estimator of
:data:`~ftc_core.fault_estimation.ESTIMATORS` (only ``Scenario.estimator``
changes; the seed, hence the measurement noise at every sample, is the same)
and measures, per estimator, one row of :data:`COLUMNS`:

``delay``, ``settling``, ``overshoot``
    The response of ``f_hat_i`` to the fault steps in the same run *without
    noise*: the time after ``T_a,i`` from which the estimate stays beyond half
    the step; from which it stays within ``SETTLING_BAND`` of the fault; and its
    largest excursion beyond the step, as a fraction of the step. Averaged over
    the steps of the scenario; NaN if the estimate never stays there (the
    literal form oscillates).
``noise_std_1``, ``noise_std_2``
    Standard deviation of ``f_hat_i - f_a,i`` over the run with noise, leaving
    out the first window and ``QUIET_WINDOWS`` windows after each fault step.
``peak_error_1``, ``peak_error_2``
    Largest tracking error ``max(|e1|, |e2|)`` (true outputs against the
    reference) after the fault step on actuator ``i``, until the error dynamics
    of (13)-(14) have settled (:func:`ftc_core.outcome.settling_time`) or the
    next step comes.
``steady_error``, ``verdict``
    :func:`ftc_core.outcome`'s final error (after everything has settled) and
    verdict of the run with noise.
``detection_delay``
    ``t_d - T_a,i`` of :func:`ftc_core.detect_faults` (thresholds from each
    estimator's noise gain), averaged over the steps; NaN if none was detected
    at or after its step.
``false_alarms``
    Episodes (runs of consecutive samples) in which ``|f_hat_i|`` exceeded its
    detection threshold while the actuator was healthy, both actuators.
``run_time``
    Median wall time of the closed loop (:func:`ftc_core.follow`) over
    ``repeats`` runs after the first [s] (``repeats = 0``: the first run's,
    which includes numba's compilation if it was not warm).

The runs follow the scenario's reference without replanning, so that every
estimator sees the same plan.
"""
from __future__ import annotations

import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .detection import detect_faults, thresholds
from .fault_estimation import ESTIMATORS, EstimatorForm, estimator_of
from .model import PAPER_BODY, RigidBody
from .outcome import outcome, settling_time
from .scenario import FrozenScenario, Scenario
from .simulation import Simulation, follow, scenario_reference

COLUMNS = ("delay", "settling", "overshoot", "noise_std_1", "noise_std_2", "peak_error_1", "peak_error_2",
           "steady_error", "verdict", "detection_delay", "false_alarms", "run_time")
ESTIMATOR_COLORS = {"kernel": "#0072B2", "literal": "#999999", "jacobi1": "#E69F00", "savgol": "#009E73",
                    "ekf": "#CC79A7"}
"""One colour per estimator (Okabe-Ito), shared by the figure and the dashboard."""
SETTLING_BAND = 0.02
"""``settling``: the estimate stays within 2 % of the step around the fault."""
QUIET_WINDOWS = 5.0
"""``noise_std`` leaves out this many windows after each fault step (every estimator has settled
to 2 % within 2.1 windows on the default run)."""


@dataclass(frozen=True)
class EstimatorRun:
    """One estimator's runs of the compared scenario.

    Attributes
    ----------
    name : str
        The estimator (key of :data:`~ftc_core.fault_estimation.ESTIMATORS`).
    sim : Simulation
        The run with the scenario's noise.
    noise_free : Simulation
        The same run without noise (``delay``, ``settling``, ``overshoot``).
    run_time : float
        Median wall time of ``sim``'s closed loop [s].
    form : EstimatorForm or None
        The estimator's form (``None``: the one named ``name`` in ``ESTIMATORS``).
    """

    name: str
    sim: Simulation
    noise_free: Simulation
    run_time: float
    form: EstimatorForm | None = None

    @property
    def estimator(self) -> EstimatorForm | str:
        """The form, or its name: what :func:`~ftc_core.detection.thresholds` takes."""
        return self.name if self.form is None else self.form


def estimator_runs(scenario: Scenario | FrozenScenario, estimators: Sequence[EstimatorForm | str] | None = None,
                   body: RigidBody = PAPER_BODY, repeats: int = 3) -> dict[str, EstimatorRun]:
    """Run ``scenario`` with each of ``estimators`` (forms or their names; default: all of
    ``ESTIMATORS``), with and without noise; keyed by the forms' names.

    Raises
    ------
    ValueError
        For an unknown estimator, two of the same name, ``repeats`` not an integer ``>= 0``, or
        parameters that :meth:`Scenario.validate` rejects.
    """
    given = list(ESTIMATORS) if estimators is None else list(estimators)
    try:
        forms = [estimator_of(e) for e in given]
    except ValueError:
        forms = []
    names = [f.name for f in forms]
    if not forms or len(set(names)) < len(names):
        raise ValueError(f"estimators must be a non-empty selection of distinct EstimatorForms or names of "
                         f"{tuple(ESTIMATORS)}, got {given!r:.200}")
    if isinstance(repeats, bool) or not (isinstance(repeats, int) and repeats >= 0):
        raise ValueError(f"repeats must be an integer >= 0, got {repeats!r}")
    frozen = scenario.frozen().copy(replan=False)           # checked here, not by each run
    quiet = frozen.copy(noise=0.0)
    ref = scenario_reference(frozen)
    runs = {}
    for form in forms:
        times = []
        for _ in range(repeats + 1):                       # the first compiles or loads numba's cache
            t0 = time.perf_counter()
            sim = follow(frozen, ref, body=body, estimator=form)
            times.append(time.perf_counter() - t0)
        run_time = statistics.median(times[1:] or times)
        runs[form.name] = EstimatorRun(form.name, sim, follow(quiet, ref, body=body, estimator=form), run_time, form)
    return runs


def _steps(sim: Simulation) -> list[tuple[int, float, int, int]]:
    """``(actuator, T_a, k_a, k_end)`` of each fault step inside the record: its time, its first
    sample, and the first sample of the next later step (or the end of the record)."""
    p, t = sim.params, sim.t
    times = [(p[f"ta{i + 1}"], i) for i in (0, 1)
             if (p[f"fa{i + 1}"] != 0 or p[f"loss{i + 1}"] != 0) and t[0] < p[f"ta{i + 1}"] <= t[-1]]
    out = []
    for ta, i in times:
        later = [tb for tb, _ in times if tb > ta]
        end = int(np.searchsorted(t, min(later))) if later else len(t)
        out.append((i, ta, int(np.searchsorted(t, ta)), end))
    return out


def _last_outside(inside: np.ndarray) -> int:
    """Index from which ``inside`` holds to the end (``len`` if its last entry is False)."""
    out = np.nonzero(~inside)[0]
    return 0 if out.size == 0 else int(out[-1]) + 1


def step_response(sim: Simulation) -> tuple[float, float, float]:
    """``(delay, settling, overshoot)`` of the fault estimates at the steps of a (noise-free) run."""
    rows = []
    for i, ta, ka, kb in _steps(sim):
        f, fh = sim.fault[ka:kb, i], sim.fault_estimate[ka:kb, i]
        jump = f[0] - sim.fault[ka - 1, i]
        if jump == 0:
            continue
        rel = (fh - sim.fault[ka - 1, i]) / jump                 # 0 before the step, 1 on it
        half, settled = _last_outside(rel >= 0.5), _last_outside(np.abs(fh - f) <= SETTLING_BAND * abs(jump))
        dt = sim.t[ka:kb] - ta
        rows.append((dt[half] if half < len(dt) else np.nan, dt[settled] if settled < len(dt) else np.nan,
                     max(float(np.max(rel)) - 1.0, 0.0)))
    return tuple(float(np.mean(c)) for c in zip(*rows)) if rows else (np.nan, np.nan, np.nan)


def _row(run: EstimatorRun, body: RigidBody) -> dict:
    sim, p = run.sim, run.sim.params
    t, T_win = sim.t, p["T_win"]
    steps = _steps(sim)
    quiet = t >= t[0] + T_win
    for _, ta, _, _ in steps:
        quiet &= ~((t >= ta) & (t < ta + QUIET_WINDOWS * T_win))
    err = np.max(np.abs(sim.tracking_error), axis=1)
    settle = settling_time(p["K1"], p["K2"], p["K3"])
    peaks = [np.nan, np.nan]
    for i, ta, ka, kb in steps:
        peaks[i] = float(np.max(err[ka:min(kb, int(np.searchsorted(t, ta + settle)) + 1)]))
    detected = {d.actuator: d.t_d for d in detect_faults(t, sim.fault_estimate, p["noise"], T_win, p["Ts"],
                                                          run.estimator, body)}
    delays = [detected[i] - ta for i, ta, _, _ in steps if detected.get(i, -np.inf) >= ta]
    thr = thresholds(p["noise"], T_win, p["Ts"], run.estimator, body)
    alarm = (np.abs(sim.fault_estimate) > thr) & (sim.fault == 0) & (t >= t[0] + T_win)[:, None]
    episodes = int(np.sum(alarm[0])) + int(np.sum(alarm[1:] & ~alarm[:-1]))
    o = outcome(sim)
    delay, settling, overshoot = step_response(run.noise_free)
    return {"delay": delay, "settling": settling, "overshoot": overshoot,
            "noise_std_1": float(np.std((sim.fault_estimate - sim.fault)[quiet, 0])),
            "noise_std_2": float(np.std((sim.fault_estimate - sim.fault)[quiet, 1])),
            "peak_error_1": peaks[0], "peak_error_2": peaks[1],
            "steady_error": np.nan if o.final_error is None else o.final_error, "verdict": o.verdict,
            "detection_delay": float(np.mean(delays)) if delays else np.nan, "false_alarms": episodes,
            "run_time": run.run_time}


def comparison_table(runs: dict[str, EstimatorRun], body: RigidBody = PAPER_BODY):
    """The table of :func:`compare_estimators` for given runs (:func:`estimator_runs`): a
    ``pandas.DataFrame`` indexed by estimator, with :data:`COLUMNS`."""
    import pandas as pd          # here, not at the top: ``import ftc_core`` does not need pandas

    table = pd.DataFrame([_row(r, body) for r in runs.values()], index=pd.Index(list(runs), name="estimator"))
    return table[list(COLUMNS)]


def compare_estimators(scenario: Scenario, estimators: Sequence[EstimatorForm | str] | None = None,
                       body: RigidBody = PAPER_BODY,
                       repeats: int = 3):
    """Compare fault estimators on ``scenario``: the same closed loop and noise, one row each.

    Parameters
    ----------
    scenario : Scenario
        Its ``estimator`` and ``replan`` are overridden; the rest is shared.
    estimators : sequence of EstimatorForm or str, optional
        :class:`~ftc_core.fault_estimation.EstimatorForm` objects or their names in
        :data:`~ftc_core.fault_estimation.ESTIMATORS`; default all of them. Rows are named by the forms.
    body : RigidBody
        The plant model.
    repeats : int
        Timed runs per estimator after the first, for ``run_time``.

    Returns
    -------
    pandas.DataFrame
        Indexed by estimator, columns :data:`COLUMNS` (see the module docstring):
        times in seconds, errors in the units of the outputs, noise in input units.

    Raises
    ------
    ValueError
        For an unknown estimator, ``repeats`` not an integer ``>= 0``, or parameters the scenario rejects.
    """
    return comparison_table(estimator_runs(scenario, estimators, body, repeats), body)
