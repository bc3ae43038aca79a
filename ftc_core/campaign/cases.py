"""One case of a campaign: simulate, classify online and offline, judge the outcome, time the detections.

:func:`run_chunk` is what a worker runs: some cases of a
:class:`~ftc_core.campaign.design.Design`, given by a ``range`` of case indices
and rebuilt from the design, returned as columns (:data:`COLUMNS`). It imports nothing but :mod:`ftc_core`, so any
process with the package installed (a local process, a Dask worker on another
machine) can run it.
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import numba
import numpy as np
from threadpoolctl import threadpool_limits

from ..classification import FAULT_CLASSES, NO_FAULT
from ..budget import check_work
from ..detection import detect_faults
from ..outcome import VERDICTS, outcome
from ..run import classify, simulate
from ..scenario import Scenario
from ..simulation import DIVERGED, OK, Simulation
from .design import Design

INVALID = "invalid"
STATUSES = (OK, DIVERGED, INVALID)
"""``status`` of a case: the run was ``"ok"`` or ``"diverged"``, or its parameters were ``"invalid"``."""

CATEGORIES = {"status": STATUSES, "offline_class": FAULT_CLASSES, "fault_class": (NO_FAULT, *FAULT_CLASSES),
              "verdict": VERDICTS}
"""The categorical columns and their categories, in order (mildest first)."""
MEASURES = ("saturated_share", "final_error", "detection_delay1", "detection_delay2")
"""The real-valued columns (NaN where undefined)."""
COLUMNS = (*CATEGORIES, *MEASURES, "false_alarms", "message")
"""The columns computed per case, after the varied values and ``seed``."""


def detections(scenario: Scenario, sim: Simulation) -> tuple[tuple[float, float], int]:
    """Detection delay ``t_d - T_a,i`` of each actuator's fault, and the number of false alarms.

    The detections are those of :func:`~ftc_core.detect_faults` on the run's fault
    estimates. A detection counts for a fault if the actuator has one (``F_a,i``
    or a loss of effectiveness) and it comes at or after ``T_a,i``; any other
    detection is a false alarm. The delay is NaN where a fault is not detected,
    or there is none.
    """
    s = scenario
    delays, false_alarms = [math.nan, math.nan], 0
    for d in detect_faults(sim.t, sim.fault_estimate, s.noise, s.T_win, s.Ts, s.estimator):
        i = d.actuator + 1
        faulty = getattr(s, f"fa{i}") != 0 or getattr(s, f"loss{i}") != 0
        if faulty and d.t_d >= getattr(s, f"ta{i}"):
            delays[d.actuator] = d.t_d - getattr(s, f"ta{i}")
        else:
            false_alarms += 1
    return (delays[0], delays[1]), false_alarms


def evaluate(values: dict, max_work: float | None = None) -> dict:
    """The row of the case with parameter ``values`` (every :data:`COLUMNS` entry).

    Parameters that :class:`Scenario` rejects, alone or in combination
    (:meth:`Scenario.validate`), or a run over ``max_work`` (see :func:`~ftc_core.simulate`)
    give ``status="invalid"`` with the reason in ``message``, the other entries None or
    NaN. Otherwise the run's ``status``, the offline class (the fault known from the start), the online ``fault_class``
    of the run, the :func:`~ftc_core.outcome` (``verdict``, ``saturated_share``,
    ``final_error``, NaN if not judged), the :func:`detections` and, for a
    diverged run, the reason in ``message``.
    """
    try:
        scenario = Scenario(**values)
        scenario.validate()
        check_work(scenario, max_work)
    except (ValueError, TypeError) as exc:
        return {"status": INVALID, "offline_class": None, "fault_class": None, "verdict": None,
                **dict.fromkeys(MEASURES, math.nan), "false_alarms": None, "message": str(exc)}
    sim = simulate(scenario, max_work=max_work)
    judged = outcome(sim)
    (delay1, delay2), false_alarms = detections(scenario, sim)
    return {"status": sim.status, "offline_class": classify(scenario, mode="offline").fault_class,
            "fault_class": classify(scenario, sim).fault_class, "verdict": judged.verdict,
            "saturated_share": judged.saturated_share,
            "final_error": math.nan if judged.final_error is None else judged.final_error,
            "detection_delay1": delay1, "detection_delay2": delay2, "false_alarms": false_alarms,
            "message": sim.reason}


@contextmanager
def single_threaded() -> Iterator[None]:
    """Run numba's parallel kernels and the BLAS of NumPy/SciPy on one thread meanwhile.

    A campaign is the parallel loop: threads inside a case only compete with the other workers
    for the cores, and idle ones spin.
    """
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        with threadpool_limits(1):
            yield
    finally:
        numba.set_num_threads(threads)


def run_chunk(base: dict, design: Design, cases: range, max_work: float | None = None) -> dict[str, np.ndarray]:
    """Run the ``cases`` (indices) of ``design`` around the ``base`` parameter values, each
    within ``max_work`` (:func:`evaluate`).

    The cases run :func:`single_threaded`: the campaign is the parallel loop.

    Returns
    -------
    dict of str to ndarray
        One array of ``len(cases)`` entries per varied name, ``seed`` and each of
        :data:`COLUMNS`: categories as int8 codes into :data:`CATEGORIES` (-1 for
        none), ``false_alarms`` as int8 (-1 for none), ``message`` as objects.

    Raises
    ------
    RuntimeError
        If a case fails other than by invalid parameters, naming the case.
    """
    varied = [design.case(i) for i in cases]
    rows = []
    with single_threaded():
        for i, case in zip(cases, varied):
            try:
                rows.append(evaluate({**base, **case}, max_work))
            except Exception as exc:                      # a bug, not a rejected value: say which case
                raise RuntimeError(f"case {i} {case} failed: {type(exc).__name__}: {exc}") from exc
    out = {name: np.array([case[name] for case in varied], dtype=dtype)
           for name, dtype in {**design.dtypes(), "seed": np.dtype(np.int64)}.items()}
    for name, categories in CATEGORIES.items():
        out[name] = np.array([-1 if r[name] is None else categories.index(r[name]) for r in rows], dtype=np.int8)
    for name in MEASURES:
        out[name] = np.array([r[name] for r in rows], dtype=float)
    out["false_alarms"] = np.array([-1 if r["false_alarms"] is None else r["false_alarms"] for r in rows],
                                   dtype=np.int8)
    out["message"] = np.array([r["message"] for r in rows], dtype=object)
    return out
