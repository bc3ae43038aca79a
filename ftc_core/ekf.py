"""Extended Kalman filter on the state of (2) augmented with the two faults (``Scenario.estimator="ekf"``).

The standard alternative to estimating derivatives: a recursive filter on
``x = (x1, x2, x3, f_a,1, f_a,2)`` with the plant (2) as its model and the
faults as random walks::

    M_i x_i' = C_i x_j x_k + u_i + f_a,i,   f_a,i' = w_i  (i = 1, 2),   M3 x3' = C3 x1 x2
    y = (x1, x2, x3) + v

At every sample ``k`` the filter predicts over one sample with the input
applied during it (zero-order hold: ``u_{k-1}``), by one Heun step of the plant
with the faults held at their estimates, and the covariance by
``Phi = I + Ts A`` with the Jacobian ``A`` of the augmented model at the last
estimate; it then corrects with ``y_k``. The loop reads ``f_hat = x_hat[3:]``
and the flat outputs' derivatives ``F1' = x1'``, ``F2' = x3'`` from the model at
``x_hat`` (with ``u_{k-1}``, the input of the last sample: the current one is
not known yet).

Tuning (all of it)
------------------
* Measurement noise ``R = sigma^2 I`` with ``sigma^2 = noise^2 / 3``, the variance
  of the uniform noise ``+-noise``.
* No process noise on ``x1, x2, x3``: the model is the plant.
* Process noise on the faults, intensity ``q_i = M_i^2 sigma^2 Ts omega^4``
  (discrete: ``Q_i = q_i Ts``). Per actuator the filter is then the steady-state
  Kalman filter of a double integrator with ``omega^4 = q_i / (M_i^2 r)``,
  ``r = sigma^2 Ts`` the measurement noise density: its fault estimate follows a
  fault through the second-order Butterworth low-pass of natural frequency
  ``omega``. The choice ``omega = 2 HALF_RISE / T_win`` puts half of a step in
  the estimate ``T_win / 2`` after the step, as in the kernel form (10)-(11):
  the comparison is then made at equal speed. (``T_win = 0.1 s``: 28.7 rad/s.)

Since ``Q`` and ``R`` both scale with ``sigma^2``, the gains depend on
``omega`` only; a noise-free run (``noise = 0``) runs the same filter with
``sigma = 1``. The filter starts from the rest state of the loop with the
steady-state covariance of its linearisation there (discrete Riccati equation).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit
from scipy.linalg import solve_discrete_are, solve_discrete_lyapunov

from .derivative import window_samples
from .model import C1, C2, C3, IM1, IM2, IM3, PAPER_BODY, RigidBody
from .plant import rhs

HALF_RISE = 1.4332787816903480
"""``omega t`` at which the step response of the second-order Butterworth low-pass reaches 1/2."""
N_STATES, N_MEASURED = 5, 3


@dataclass(frozen=True, eq=False)
class KalmanFaultEstimator:
    """The EKF fault estimator for one window and sampling period (see the module docstring).

    Attributes
    ----------
    name : str
        ``"ekf"``, its key in :data:`ftc_core.fault_estimation.ESTIMATORS`.
    T_win, Ts : float
        Window (rounded to whole samples) that sets the speed, and sampling period [s].
    bandwidth : float
        ``omega = 2 HALF_RISE / T_win`` [rad/s].
    noise_gain : float
        Measurement noise of std ``sigma`` gives fault estimates of std
        ``M_i sigma noise_gain`` (as ``M_i sigma ||w||`` for a FIR form): the
        steady-state filter of one actuator, linearised where the axes decouple,
        with a constant fault (discrete Lyapunov equation of the estimation error).
    """

    name: str
    T_win: float
    Ts: float
    bandwidth: float
    noise_gain: float

    def covariances(self, noise: float, body: RigidBody = PAPER_BODY) -> tuple[np.ndarray, np.ndarray]:
        """Discrete process and measurement noise covariances ``(Q, R)`` (5 x 5, 3 x 3) for the
        uniform measurement noise ``+-noise`` (``sigma = 1`` if it is 0)."""
        sigma2 = noise * noise / 3.0 if noise > 0 else 1.0
        q = sigma2 * (self.Ts * self.bandwidth**2) ** 2
        Q = np.diag([0.0, 0.0, 0.0, q * body.M[0] ** 2, q * body.M[1] ** 2])
        return Q, sigma2 * np.eye(N_MEASURED)

    def start(self, x: np.ndarray, noise: float, body: RigidBody = PAPER_BODY) -> tuple[np.ndarray, ...]:
        """What the filter needs to start at rest at the state ``x``, fault-free.

        Returns
        -------
        x_hat : (5,) array
            ``(x1, x2, x3, 0, 0)``.
        P : (5, 5) array
            The steady-state (corrected) covariance of the filter linearised at ``x``.
        Q, R : arrays
            As :meth:`covariances`.
        """
        Q, R = self.covariances(noise, body)
        P = _steady_covariance(body, tuple(float(v) for v in x[:3]), self.Ts, Q[3, 3], Q[4, 4], R[0, 0])
        return np.array([x[0], x[1], x[2], 0.0, 0.0]), P.copy(), Q, R

    def loop_state(self, x: np.ndarray, noise: float, body: RigidBody = PAPER_BODY) -> np.ndarray:
        """:meth:`start` and a :func:`filter_workspace` packed into one array (:func:`pack_filter`), the
        state that :func:`ekf_packed_step` and the loop's seam (:mod:`ftc_core.recursive`) run on."""
        return pack_filter(*self.start(x, noise, body))


@lru_cache(maxsize=64)
def _steady_covariance(body: RigidBody, x: tuple, Ts: float, q1: float, q2: float, r: float) -> np.ndarray:
    """Corrected steady-state covariance of the EKF linearised at ``x`` (discrete Riccati equation)."""
    Phi = np.eye(N_STATES) + Ts * jacobian(body.coef, *x)
    H = np.eye(N_MEASURED, N_STATES)
    R = r * np.eye(N_MEASURED)
    predicted = solve_discrete_are(Phi.T, H.T, np.diag([0.0, 0.0, 0.0, q1, q2]), R)
    K = predicted @ H.T @ np.linalg.inv(H @ predicted @ H.T + R)
    P = predicted - K @ H @ predicted
    P = 0.5 * (P + P.T)
    P.setflags(write=False)
    return P


@lru_cache(maxsize=64)
def kalman_estimator(T_win: float, Ts: float) -> KalmanFaultEstimator:
    """The EKF fault estimator whose fault estimate rises as fast as the kernel form's (window ``T_win``).

    Raises
    ------
    ValueError
        Naming the parameter, for a non-finite ``T_win`` or ``Ts`` or a window shorter than ``2 Ts``.
    """
    L = window_samples(T_win, Ts)
    T = L * Ts
    omega = 2.0 * HALF_RISE / T
    # one actuator in units where M_i = sigma = 1: x' = f, f a random walk of intensity Ts omega^4
    Phi = np.array([[1.0, Ts], [0.0, 1.0]])
    H = np.array([[1.0, 0.0]])
    predicted = solve_discrete_are(Phi.T, H.T, np.diag([0.0, (Ts * omega**2) ** 2]), np.eye(1))
    K = predicted @ H.T / (1.0 + predicted[0, 0])
    error = solve_discrete_lyapunov((np.eye(2) - K @ H) @ Phi, K @ K.T)   # noise alone, f constant
    return KalmanFaultEstimator("ekf", T, float(Ts), omega, float(np.sqrt(error[1, 1])))


@njit(cache=True, error_model="numpy")
def _fill_jacobian(s, o: int, mc, x1: float, x2: float, x3: float) -> None:
    """The nonzero entries of the Jacobian of the augmented model into the 5 x 5 block of ``s`` at
    ``o`` (row by row; zeros elsewhere kept)."""
    s[o + 1], s[o + 2], s[o + 3] = mc[C1] * x3 * mc[IM1], mc[C1] * x2 * mc[IM1], mc[IM1]
    s[o + 5], s[o + 7], s[o + 9] = mc[C2] * x3 * mc[IM2], mc[C2] * x1 * mc[IM2], mc[IM2]
    s[o + 10], s[o + 11] = mc[C3] * x2 * mc[IM3], mc[C3] * x1 * mc[IM3]


@njit(cache=True, error_model="numpy")
def jacobian(mc, x1: float, x2: float, x3: float) -> np.ndarray:
    """Jacobian ``A = d(x1', x2', x3', f1', f2') / d(x1, x2, x3, f1, f2)`` of the augmented (2), 5 x 5.

    It does not depend on the inputs or the faults (they enter (2) additively).
    """
    A = np.zeros(N_STATES * N_STATES)
    _fill_jacobian(A, 0, mc, x1, x2, x3)
    return A.reshape((N_STATES, N_STATES))


def filter_workspace() -> np.ndarray:
    """Scratch array of :func:`ekf_step`: (3, 5, 5), zeros off the Jacobian's pattern."""
    return np.zeros((3, N_STATES, N_STATES))


_X, _P, _Q, _R, _A, _B, _HP = 0, 5, 30, 55, 64, 89, 114
"""Where ``x_hat`` (5), ``P``, ``Q`` (5 x 5), ``R`` (3 x 3) and the workspace ``A``, ``B``, ``HP`` (5 x 5)
start in a packed filter state, each row by row (:func:`pack_filter`)."""
N = N_STATES


def pack_filter(xh: np.ndarray, P: np.ndarray, Q: np.ndarray, R: np.ndarray,
                work: np.ndarray | None = None) -> np.ndarray:
    """``x_hat, P, Q, R`` and ``work`` (default a fresh :func:`filter_workspace`) in one float array,
    the state :func:`ekf_packed_step` runs on (one array: the loop's seam, :mod:`ftc_core.recursive`)."""
    work = filter_workspace() if work is None else work
    return np.concatenate([np.ravel(a) for a in (xh, P, Q, R, work)]).astype(float)


def unpack_filter(state: np.ndarray, xh: np.ndarray, P: np.ndarray, work: np.ndarray) -> None:
    """Copy ``x_hat``, ``P`` and the workspace of a packed ``state`` back into the arrays."""
    xh[:] = state[_X: _P]
    P[:] = state[_P: _Q].reshape(P.shape)
    work[:] = state[_A: _HP + N * N].reshape(work.shape)


@njit(cache=True, error_model="numpy")
def predict_state(mc, xh, u1: float, u2: float, Ts: float) -> None:
    """``xh`` one sample ahead under the plant (2) with the held input ``u`` and the faults held at
    ``xh[3:5]``, in place: one Heun step (explicit trapezoid, local error ``O(Ts^3)``: ``1e-9`` times
    the third derivative at 1 kHz, far below the noise; half the latency of RK4)."""
    f1, f2 = xh[3], xh[4]
    a1, a2, a3 = rhs(mc, xh[0], xh[1], xh[2], u1, u2, f1, f2)
    b1, b2, b3 = rhs(mc, xh[0] + Ts * a1, xh[1] + Ts * a2, xh[2] + Ts * a3, u1, u2, f1, f2)
    xh[0] += 0.5 * Ts * (a1 + b1)
    xh[1] += 0.5 * Ts * (a2 + b2)
    xh[2] += 0.5 * Ts * (a3 + b3)


@njit(cache=True, error_model="numpy")
def ekf_packed_step(mc, s, y1: float, y2: float, y3: float, u1: float, u2: float, Ts: float) -> tuple:
    """One sample of the EKF on a packed filter state ``s`` (:func:`pack_filter`), in place: predict
    ``x_hat`` and ``P`` over ``Ts`` with the held input ``u``, then correct them with the measurement
    ``y``. Returns what the loop reads: ``(f_hat_1, f_hat_2, F1', F2')``, the derivatives from the
    model at the new estimate.

    Indexed in the one array (``P[i, j]`` is ``s[_P + N i + j]``): views of it would cost the loop a
    reference count each, per sample.
    """
    _fill_jacobian(s, _A, mc, s[0], s[1], s[2])
    predict_state(mc, s, u1, u2, Ts)                         # x_hat = s[:5]
    # P <- Phi P Phi' + Q with Phi = I + Ts A = P + Ts (A P + P A') + Ts^2 A P A' + Q; A's rows 3, 4 are 0
    for i in range(N_MEASURED):
        for j in range(N):
            acc = 0.0
            for m in range(N):
                acc += s[_A + N * i + m] * s[_P + N * m + j]
            s[_B + N * i + j] = acc                          # A P
    for i in range(N):
        for j in range(i, N):
            acc = s[_P + N * i + j] + s[_Q + N * i + j]
            if i < N_MEASURED:
                acc += Ts * s[_B + N * i + j]
            if j < N_MEASURED:
                acc += Ts * s[_B + N * j + i]
                if i < N_MEASURED:
                    apa = 0.0
                    for m in range(N):
                        apa += s[_B + N * i + m] * s[_A + N * j + m]
                    acc += Ts * Ts * apa
            s[_HP + N * i + j] = acc
    for i in range(N):
        for j in range(i, N):
            s[_P + N * i + j] = s[_P + N * j + i] = s[_HP + N * i + j]
    # correction: S = H P H' + R with H = [I 0] (x1, x2, x3 measured); K = P H' S^-1 into B[:, :3]
    s00, s01, s02 = s[_P] + s[_R], s[_P + 1] + s[_R + 1], s[_P + 2] + s[_R + 2]
    s11, s12, s22 = s[_P + N + 1] + s[_R + 4], s[_P + N + 2] + s[_R + 5], s[_P + 2 * N + 2] + s[_R + 8]
    c00, c01, c02 = s11 * s22 - s12 * s12, s02 * s12 - s01 * s22, s01 * s12 - s02 * s11   # adjugate of S
    c11, c12, c22 = s00 * s22 - s02 * s02, s01 * s02 - s00 * s12, s00 * s11 - s01 * s01
    inv = 1.0 / (s00 * c00 + s01 * c01 + s02 * c02)
    for i in range(N):
        p0, p1, p2 = s[_P + N * i] * inv, s[_P + N * i + 1] * inv, s[_P + N * i + 2] * inv
        s[_B + N * i] = p0 * c00 + p1 * c01 + p2 * c02
        s[_B + N * i + 1] = p0 * c01 + p1 * c11 + p2 * c12
        s[_B + N * i + 2] = p0 * c02 + p1 * c12 + p2 * c22
    e0, e1, e2 = y1 - s[0], y2 - s[1], y3 - s[2]
    for i in range(N):
        s[i] += s[_B + N * i] * e0 + s[_B + N * i + 1] * e1 + s[_B + N * i + 2] * e2
    for m in range(N_MEASURED):
        for j in range(N):
            s[_HP + N * m + j] = s[_P + N * m + j]
    for i in range(N):                                       # P <- P - K H P
        for j in range(i, N):
            acc = (s[_P + N * i + j] - s[_B + N * i] * s[_HP + j] - s[_B + N * i + 1] * s[_HP + N + j]
                   - s[_B + N * i + 2] * s[_HP + 2 * N + j])
            s[_P + N * i + j] = acc
            s[_P + N * j + i] = acc
    dF1, dF2 = model_derivatives(mc, s, u1, u2)
    return s[3], s[4], dF1, dF2


def ekf_step(mc, xh, P, Q, R, work, y1: float, y2: float, y3: float, u1: float, u2: float, Ts: float) -> None:
    """One sample of the EKF, in place: predict ``xh`` and ``P`` over ``Ts`` with the held input ``u``,
    then correct them with the measurement ``y`` (:func:`ekf_packed_step` on the arrays packed).
    ``work``: :func:`filter_workspace`."""
    state = pack_filter(xh, P, Q, R, work)
    ekf_packed_step(mc, state, y1, y2, y3, u1, u2, Ts)
    unpack_filter(state, xh, P, work)


@njit(cache=True, error_model="numpy")
def model_derivatives(mc, xh, u1: float, u2: float) -> tuple:
    """``(F1', F2') = (x1', x3')`` of (2) at the estimate ``xh`` (faults included) with the input ``u``."""
    d1, _, d3 = rhs(mc, xh[0], xh[1], xh[2], u1, u2, xh[3], xh[4])
    return d1, d3
