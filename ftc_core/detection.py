"""Noise-aware detection of step actuator faults from the fault estimates (10)-(11).

The dominant noise of ``f_hat_i`` is the derivative term: ``M_i`` times the
derivative FIR ``w`` of the fault estimator (eq. (1) by default) applied to noise
of std ``sigma = noise / sqrt(3)`` (uniform), i.e. ``std(f_hat_i) ~ M_i sigma ||w||``
with ``M = (0.5, 0.4)`` from (2); for the EKF (``estimator="ekf"``), ``||w||`` is
replaced by the equivalent from its steady-state gain
(:attr:`ftc_core.ekf.KalmanFaultEstimator.noise_gain`). A fault on
actuator ``i`` is *detected* at the first sample after one full window where
``|f_hat_i|`` exceeds ``DETECT_SIGMAS`` such standard deviations (at least
``DETECT_FLOOR``). The kernel estimate is exact one window after the step,
which happened before the detection, so it has *settled* at ``t_d + T_win``;
the amplitude is the mean of ``f_hat_i`` over ``[t_d + T_win, t_r]`` with the
replanning instant ``t_r = t_d + SETTLE_WINDOWS * T_win``. Everything uses data
up to ``t_r`` only (causal).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fault_estimation import EstimatorForm, fault_estimator
from .model import M1, M2, PAPER_BODY, RigidBody

DETECT_SIGMAS = 6.0
DETECT_FLOOR = 1e-3
SETTLE_WINDOWS = 2.0


@dataclass(frozen=True)
class Detection:
    """A detected step fault: actuator index (0 or 1), detection time, replanning
    instant and the settled amplitude estimate."""

    actuator: int
    t_d: float
    t_r: float
    amplitude: float


def thresholds(noise: float, T_win: float, Ts: float, estimator: EstimatorForm | str = "kernel",
               body: RigidBody = PAPER_BODY) -> np.ndarray:
    """Detection thresholds on ``|f_hat_1|, |f_hat_2|``."""
    sigma = noise / np.sqrt(3.0)
    gain = fault_estimator(estimator, T_win, Ts).noise_gain
    return np.maximum(DETECT_SIGMAS * body.coef[[M1, M2]] * sigma * gain, DETECT_FLOOR)


def detect_faults(t: np.ndarray, fault_estimate: np.ndarray, noise: float, T_win: float, Ts: float,
                  estimator: EstimatorForm | str = "kernel", body: RigidBody = PAPER_BODY) -> list[Detection]:
    """Detect a step fault on each actuator in a record of fault estimates.

    Parameters
    ----------
    t : (n,) sample times; fault_estimate : (n, 2) ``f_hat``
    noise : half-width of the uniform measurement noise
    T_win, Ts : window and sampling period [s]
    estimator : the fault estimator that produced ``fault_estimate`` (its noise gain): an
        :class:`~ftc_core.fault_estimation.EstimatorForm` or its name
    body : the plant model (its ``M1, M2``)

    Returns
    -------
    list of Detection
        At most one per actuator, sorted by ``t_r``; a fault whose estimate has
        not settled before the record ends is not reported.
    """
    thr = thresholds(noise, T_win, Ts, estimator, body)
    k0 = int(round(T_win / Ts)) + 1
    out = []
    for i in (0, 1):
        above = np.nonzero(np.abs(fault_estimate[k0:, i]) > thr[i])[0]
        if above.size == 0:
            continue
        kd = k0 + above[0]
        t_d = float(t[kd])
        t_r = t_d + SETTLE_WINDOWS * T_win
        settled = (t >= t_d + T_win) & (t <= t_r)
        if t_r > t[-1] or not settled.any():
            continue
        out.append(Detection(i, t_d, t_r, float(np.mean(fault_estimate[settled, i]))))
    return sorted(out, key=lambda d: d.t_r)
